#pragma once
// The SLAM system of the paper (sections II–V), generic over its policies.
//
// Per frame: features; a two-view estimate from the last keyframe (the tracking edge, strict
// threshold on s); a keyframe when motion (1) or appearance (2) says so, or when the frame is
// lost (3). Per keyframe: loop-closure edges to the top-k place-recognition hits far enough back
// (lax threshold), each with a switchable constraint. A frame with no edge at all starts a new
// submap at the origin, so the system never stops. The graph is optimized every T_e new edges
// ("regular") and, on a worker thread, whenever the front-end is idle ("free-time").
//
// Threading: `process`, `finish` and the accessors are called from one thread. With
// `SystemOptions::synchronous = false` a worker optimizes a snapshot of the graph and writes the
// result back under a lock that the front-end holds only briefly; vertices added meanwhile move
// with their reference keyframe. With `synchronous = true` there is no worker and the output is
// the same, bit for bit, for the same input.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <limits>
#include <mutex>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "subslam/core/camera.hpp"
#include "subslam/core/disjoint_sets.hpp"
#include "subslam/core/error.hpp"
#include "subslam/core/log.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/small_cholesky.hpp"
#include "subslam/features/projection_search.hpp"
#include "subslam/features/two_view.hpp"
#include "subslam/graph/pose_graph.hpp"
#include "subslam/policies.hpp"
#include "subslam/solver/bundle_adjustment.hpp"
#include "subslam/solver/consistent_bundle_adjustment.hpp"
#include "subslam/solver/pose_refinement.hpp"
#include "subslam/system/end_condition.hpp"
#include "subslam/system/frame_result.hpp"
#include "subslam/system/keyframe.hpp"
#include "subslam/system/local_map.hpp"
#include "subslam/system/map.hpp"
#include "subslam/system/options.hpp"
#include "subslam/system/scale.hpp"
#include "subslam/system/detail/pnp.hpp"
#include "subslam/system/scale_drift.hpp"

namespace subslam {

/// One processed frame, stored relative to its reference keyframe so that it moves with the
/// optimized graph.
struct FrameRecord {
  FrameId id = invalid_id<FrameId>;
  double timestamp = 0.0;
  FrameStatus status = FrameStatus::invalid_input;
  KeyframeId reference = invalid_id<KeyframeId>;
  SE3 reference_to_frame;  ///< T_ref_frame
  /// No translation of its own (too little parallax from a keyframe without points): its
  /// position is interpolated by time between its keyframe and the next one tracked from it;
  /// its rotation is `reference_to_frame`'s (the turn that explains its matches).
  bool interpolated = false;
};

struct StampedFramePose {
  FrameId frame;
  double timestamp;
  SE3 pose;  ///< camera-to-world
  SubmapId submap;
  bool is_keyframe;
  bool active;  ///< false when the keyframe's vertex was discarded (its pose was never constrained)
};

struct SystemStatistics {
  std::size_t frames = 0;
  std::size_t invalid_frames = 0;
  std::size_t keyframes = 0;
  std::size_t submaps = 0;
  std::size_t tracking_edges = 0;
  std::size_t loops_tried = 0;
  std::size_t loops_accepted = 0;
  std::size_t promoted_frames = 0;
  std::size_t submap_rescales = 0;
  std::size_t scale_drift_corrections = 0;  ///< loops inside a component that rescaled its chain
  std::size_t local_refinements = 0;
  std::size_t final_refinements = 0;  ///< finish()'s whole-map refinement kept (0 or 1 per finish)
  std::size_t final_reposed_frames = 0;  ///< frames between keyframes posed again on its landmarks
  std::size_t final_refinement_left_out = 0;  ///< keyframes left out of it: mostly outliers
  std::size_t final_projected_observations = 0;  ///< its second pass's observations found by projection
  std::size_t final_fused_observations = 0;  ///< features its kept passes gave a landmark (found across loops and by projection)
  std::size_t recovered_frames = 0;  ///< tracked from an older keyframe after the last one failed
  std::size_t map_tracked_frames = 0;  ///< posed against the local map (SystemOptions::local_map_keyframes)
  std::size_t culled_landmarks = 0;    ///< left the map: rarely found where they should be
  std::size_t regular_optimizations = 0;
  std::size_t free_time_optimizations = 0;
  double frontend_seconds = 0.0;
  double optimization_seconds = 0.0;
};

template <SystemPolicies Policies = DefaultPolicies>
class System : public PolicyTypes<Policies> {
  using Types = PolicyTypes<Policies>;

 public:
  using typename Types::Detector, typename Types::Matcher, typename Types::PlaceRecognizer,
      typename Types::Solver;

  System(const Camera& camera, const SystemOptions& options, PlaceRecognizer place_recognizer,
         Detector detector = Detector(), Matcher matcher = Matcher(), Solver solver = Solver(),
         TwoView two_view = TwoView())
      : camera_(camera),
        options_((options.validate(), options)),
        place_(std::move(place_recognizer)),
        detector_(std::move(detector)),
        matcher_(std::move(matcher)),
        solver_(std::move(solver)),
        two_view_(std::move(two_view)),
        end_condition_(options.regular_optimization_edges, options.loop_candidates,
                       options.end_condition_count) {
    detail::check_vocabulary_descriptors<Detector>(place_, "System");
    if (!options_.synchronous) worker_ = std::thread([this] { worker_loop(); });
  }

  System(const System&) = delete;
  System& operator=(const System&) = delete;

  ~System() { stop_worker(); }

  /// Processes one image (8-bit gray or BGR, the camera's size) taken at `timestamp` seconds.
  /// Refused input (empty, wrong size or type, non-increasing or non-finite timestamp) returns
  /// `FrameStatus::invalid_input` with a message and changes nothing.
  FrameResult process(const cv::Mat& image, double timestamp) {
    const auto started = std::chrono::steady_clock::now();
    busy_.store(true);
    FrameResult result = process_frame(image, timestamp);
    busy_.store(false);
    stats_.frontend_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (!options_.synchronous) work_ready_.notify_one();
    return result;
  }

  /// Stops the worker and runs the final optimization (SystemOptions::final_iterations).
  void finish() {
    stop_worker();
    std::lock_guard lock(graph_mutex_);
    optimize_locked(options_.final_iterations);
    discard_locked();
    if (options_.edge_scale == EdgeScale::propagated && options_.final_refinement_iterations > 0)
      refine_whole_map_locked();
  }

  bool exploration_complete() const {
    std::lock_guard lock(graph_mutex_);
    return end_condition_.complete();
  }

  /// Adds a loop-closure edge from outside the front-end (another place recognizer, a user's
  /// own verification): T_ab = X_a⁻¹·X_b between keyframes `a` and `b` at the graph's scale,
  /// information diag(1,1,1,Ω,Ω,Ω) from s = `inliers` of n = `features`, and a switchable
  /// constraint like every loop edge, so that a wrong one is switched off. It counts towards
  /// the next regular optimization. Throws Error(invalid_argument) for unknown or equal
  /// keyframes, a non-finite measurement or a count out of range.
  EdgeId add_loop_constraint(KeyframeId a, KeyframeId b, const SE3& measurement, int inliers,
                             int features) {
    if (a >= keyframes_.size() || b >= keyframes_.size() || a == b)
      throw Error(ErrorKind::invalid_argument, "add_loop_constraint: keyframes " + std::to_string(a) +
                                                   " and " + std::to_string(b) + " are not two known keyframes");
    if (!measurement.is_finite())
      throw Error(ErrorKind::invalid_argument, "add_loop_constraint: the measurement is not finite");
    if (inliers <= 0 || features < inliers)
      throw Error(ErrorKind::invalid_argument, "add_loop_constraint: need 0 < inliers <= features");
    EdgeId edge;
    {
      std::lock_guard lock(graph_mutex_);
      edge = graph_.add_edge(EdgeKind::loop, keyframes_[a].vertex, keyframes_[b].vertex, measurement,
                             edge_information(inliers, features),
                             Switch{1.0, options_.switch_prior_information});
      ++new_edges_;
    }
    ++stats_.loops_accepted;
    if (regular_due()) regular_optimization();
    return edge;
  }

  const Camera& camera() const { return camera_; }
  const SystemOptions& options() const { return options_; }
  const std::vector<Keyframe>& keyframes() const { return keyframes_; }
  const std::vector<FrameRecord>& frame_records() const { return frames_; }
  const SystemStatistics& statistics() const { return stats_; }
  const PlaceRecognizer& place_recognizer() const { return place_; }

  /// A copy of the graph, consistent at the time of the call.
  PoseGraph graph() const {
    std::lock_guard lock(graph_mutex_);
    return graph_;
  }

  /// Optimized camera-to-world pose of a keyframe.
  SE3 keyframe_pose(KeyframeId id) const {
    std::lock_guard lock(graph_mutex_);
    return graph_.vertex(keyframes_.at(id).vertex).pose;
  }

  /// Whether a keyframe's vertex is still active (not discarded by the paper's rule).
  bool keyframe_active(KeyframeId id) const {
    std::lock_guard lock(graph_mutex_);
    return graph_.vertex(keyframes_.at(id).vertex).active;
  }

  /// A pose for every accepted frame, each through its reference keyframe's optimized pose.
  std::vector<StampedFramePose> frame_poses() const {
    std::lock_guard lock(graph_mutex_);
    std::vector<StampedFramePose> out;
    out.reserve(frames_.size());
    for (const FrameRecord& record : frames_) {
      if (record.reference == invalid_id<KeyframeId>) continue;
      const Keyframe& kf = keyframes_[record.reference];
      const Vertex& vertex = graph_.vertex(kf.vertex);
      out.push_back({record.id, record.timestamp, frame_pose_locked(record), kf.submap,
                     kf.frame == record.id, vertex.active});
    }
    return out;
  }

  /// Keyframe poses only (same order as `keyframes()`).
  std::vector<StampedFramePose> keyframe_poses() const {
    std::lock_guard lock(graph_mutex_);
    std::vector<StampedFramePose> out;
    out.reserve(keyframes_.size());
    for (const Keyframe& kf : keyframes_)
      out.push_back({kf.frame, kf.timestamp, graph_.vertex(kf.vertex).pose, kf.submap, true,
                     graph_.vertex(kf.vertex).active});
    return out;
  }

  /// Component label per keyframe: keyframes joined by tracking edges or by loop edges whose
  /// switch is on share a label (the merged submaps).
  std::vector<std::size_t> keyframe_components() const {
    std::lock_guard lock(graph_mutex_);
    const std::vector<std::size_t> by_vertex = vertex_components_locked();
    std::vector<std::size_t> out;
    out.reserve(keyframes_.size());
    for (const Keyframe& kf : keyframes_) out.push_back(by_vertex[kf.vertex]);
    return out;
  }

  /// Share of the mapped frames (those whose keyframe is still active) that lie in the largest
  /// merged component. Frames of discarded keyframes (no edge ever reached them) do not count.
  double merged_fraction() const {
    std::lock_guard lock(graph_mutex_);
    const std::vector<std::size_t> components = vertex_components_locked();
    std::vector<std::size_t> frames_in(components.size() + 1, 0);
    std::size_t mapped = 0;
    for (const FrameRecord& record : frames_) {
      if (record.reference == invalid_id<KeyframeId>) continue;
      const VertexId vertex = keyframes_[record.reference].vertex;
      if (!graph_.vertex(vertex).active) continue;
      ++mapped;
      ++frames_in[components[vertex]];
    }
    if (mapped == 0) return 0.0;
    return static_cast<double>(*std::max_element(frames_in.begin(), frames_in.end())) /
           static_cast<double>(mapped);
  }

  // --- Maps (system/map.hpp, saved and loaded by system/map_file.hpp) ---

  /// Continues mapping from a saved map with `options` (often `map.options`): keyframes, graph,
  /// trajectory and scales are restored and the place recognizer is refilled from the
  /// keyframes' descriptors; the next frame is tracked from the map's last keyframe, and a frame
  /// that cannot be is relocalized by loop edges or starts a new submap, as always. Throws
  /// Error(invalid_argument) for an inconsistent map, Error(version_mismatch) when the place
  /// recognizer's vocabulary is not the map's.
  System(const Map& map, const SystemOptions& options, PlaceRecognizer place_recognizer,
         Detector detector = Detector(), Matcher matcher = Matcher(), Solver solver = Solver(),
         TwoView two_view = TwoView())
      : System(map.camera, options, std::move(place_recognizer), std::move(detector),
               std::move(matcher), std::move(solver), std::move(two_view)) {
    // Throwing here runs the destructor (the delegated constructor completed): the worker stops.
    auto refuse_map = [](ErrorKind kind, const std::string& why) {
      throw Error(kind, "System: cannot continue from the map: " + why);
    };
    if (const std::string why = map.problem(); !why.empty()) refuse_map(ErrorKind::invalid_argument, why);
    check_map_descriptors<Detector>(map, "System: cannot continue from the map");
    if constexpr (requires { place_.vocabulary().checksum(); }) {
      if (place_.vocabulary().checksum() != map.vocabulary_checksum)
        refuse_map(ErrorKind::version_mismatch, "the place recognizer's vocabulary is not the map's");
    }
    for (std::size_t i = 0; i < map.frames.size(); ++i)
      if (map.frames[i].id != i) refuse_map(ErrorKind::invalid_argument, "frame ids are not 0, 1, 2, ...");
    std::lock_guard lock(graph_mutex_);
    graph_ = map.graph;
    keyframes_ = map.keyframes;
    last_edge_scale_ = map.edge_scales;
    parent_of_vertex_.assign(graph_.vertex_count(), invalid_id<VertexId>);
    for (const Edge& e : graph_.edges())
      if (e.kind == EdgeKind::tracking) parent_of_vertex_[e.to] = e.from;
    tracking_parent_.assign(keyframes_.size(), invalid_id<KeyframeId>);
    tracking_edge_.assign(keyframes_.size(), invalid_id<EdgeId>);
    std::vector<KeyframeId> keyframe_of_vertex(graph_.vertex_count(), invalid_id<KeyframeId>);
    for (const Keyframe& kf : keyframes_) keyframe_of_vertex[kf.vertex] = kf.id;
    for (const Edge& e : graph_.edges()) {
      if (e.kind != EdgeKind::tracking) continue;
      const KeyframeId child = keyframe_of_vertex[e.to];
      if (child == invalid_id<KeyframeId>) continue;
      tracking_parent_[child] = keyframe_of_vertex[e.from];
      tracking_edge_[child] = e.id;
    }
    for (const Keyframe& kf : keyframes_)
      for (LandmarkId l : kf.landmarks)
        if (l != invalid_id<LandmarkId>) next_landmark_ = std::max(next_landmark_, l + 1);
    for (const MapFrame& f : map.frames)
      frames_.push_back({f.id, f.timestamp, f.status, f.reference, f.reference_to_frame, f.interpolated});
    for (const Keyframe& kf : keyframes_) place_.add(kf.id, kf.features);
    reference_ = keyframes_.empty() ? 0 : keyframes_.size() - 1;
    vertices_at_last_regular_ = graph_.vertex_count();
    stats_.frames = frames_.size();
    stats_.keyframes = keyframes_.size();
    stats_.submaps = graph_.submap_count();
    for (const Edge& e : graph_.edges()) {
      stats_.tracking_edges += e.kind == EdgeKind::tracking ? 1 : 0;
      stats_.loops_accepted += e.kind == EdgeKind::loop ? 1 : 0;
    }
  }

  /// Everything needed to save the map, relocalize in it or continue mapping from it.
  Map export_map() const {
    std::lock_guard lock(graph_mutex_);
    Map map(camera_);
    map.options = options_;
    if constexpr (requires { place_.vocabulary().checksum(); })
      map.vocabulary_checksum = place_.vocabulary().checksum();
    map.keyframes = keyframes_;
    map.edge_scales = last_edge_scale_;
    map.edge_scales.resize(keyframes_.size(), 1.0);
    for (const FrameRecord& r : frames_)
      if (r.reference != invalid_id<KeyframeId>)
        map.frames.push_back({r.id, r.timestamp, r.status, r.reference, r.reference_to_frame, r.interpolated});
    map.graph = graph_;
    return map;
  }

 private:
  // ---------------------------------------------------------------------------------------
  // Two-view estimates

  /// A point of the new features b, with the feature of a it was matched to.
  struct PairPoint {
    int feature_b;
    int feature_a;
    Vector3 point;  ///< in b's frame, at a's scale
  };

  /// A feature of b found by projection to observe a landmark of the local map.
  struct MapPoint {
    int feature_b;
    LandmarkId landmark;
    Vector3 point;  ///< in b's frame
  };

  /// A relative pose T_ab between a stored keyframe a and new features b, with the evidence.
  struct PairEstimate {
    bool ok = false;
    /// Too little evidence to become a keyframe (too little parallax, or too few points): the
    /// frame is tracked, its pose is PnP's when `from_pnp`, else the keyframe's.
    bool low_parallax = false;
    bool from_pnp = false;  ///< pose from the reference keyframe's points, at their scale
    SE3 relative;             ///< T_ab with the edge scale applied
    int inliers = 0;          ///< s
    int features = 0;         ///< n
    double parallax_deg = 0.0;
    bool scale_known = false;  ///< the scale came from shared points, not from a fallback
    /// A low-parallax pair: the turn that explains at least the pair's threshold of matches
    /// (TwoView's pure-rotation fit), and how many it explains.
    std::optional<SO3> turn;
    int turn_inliers = 0;
    /// A low-parallax loop pair's two-view inliers, (a's feature, b's feature): a loop posed by
    /// its turn has no points of its own, and these tie its landmarks for the final refinement.
    std::vector<std::pair<int, int>> turn_matches;
    /// The points of b at a's scale (propagated mode only).
    std::vector<PairPoint> points_b;
    /// The local map's landmarks b observes, when the pose came from the local map.
    std::vector<MapPoint> map_points;
  };

  /// Which edge a pair would become. A failed two-view check is read differently for each: a
  /// tracking pair is posed by its turn only where the turn explains the strict s (else PnP or
  /// the local map must pose it), and by a degenerate F's turn at a submap's start; a loop is
  /// never taken from a degenerate F's turn (a view far back in time that F cannot explain is
  /// more often another place than a fast turn), and a loop without parallax may have no turn.
  enum class PairRole { tracking, loop };

  PairEstimate estimate_pair(const Keyframe& a, const Features& b, int min_inliers,
                             double fallback_scale, PairRole role) {
    PairEstimate estimate;
    matcher_.match(a.features, b, matches_);
    if (!matches_.empty()) {
      // What the matcher accepts as a match is the ceiling of the search by projection.
      int ceiling = 0;
      for (const Match& m : matches_) ceiling = std::max(ceiling, m.distance);
      descriptor_ceiling_ = ceiling;
    }
    if (static_cast<int>(matches_.size()) < min_inliers) {
      log_message(LogLevel::debug, "pair ", a.id, " -> new: ", matches_.size(), " matches, need ",
                  min_inliers);
      return estimate;
    }
    const TwoViewResult result = two_view_.estimate(a.features, b, matches_, camera_);
    if (!result.ok) {
      log_message(LogLevel::debug, "pair ", a.id, " -> new: ", matches_.size(), " matches, two-view ",
                  to_string(result.reason), " (s ", result.relative.inlier_count, ", turn explains ",
                  result.relative.rotation_inliers, ")");
      // Close to the keyframe: tracked (not lost), but not a keyframe. The view may still have
      // turned far (a hand-held turn): keep the turn that explains the matches, if one does. A
      // fast turn's F triangulates nothing in front (degenerate): where the keyframe has too
      // few points for PnP (a submap's start) nothing else can pose the frame, so it is tracked
      // by that turn.
      const bool turn_explains = result.relative.rotation_inliers >= min_inliers;
      // A frame that neither parallax nor a turn explains is not posed from the two views (PnP or
      // the local map may still pose it): the keyframe's pose would stand for a frame that turned,
      // and the next frames would pair with a keyframe ever further away.
      if (role == PairRole::tracking && !turn_explains) return estimate;
      const bool turned = role == PairRole::tracking && result.reason == TwoViewFailure::degenerate &&
                          a.point_count() < static_cast<std::size_t>(options_.pnp_min_inliers);
      if (result.reason == TwoViewFailure::no_parallax || turned) {
        estimate.ok = true;
        estimate.low_parallax = true;
        estimate.turn_inliers = result.relative.rotation_inliers;
        if (turn_explains) {
          estimate.turn = result.relative.pose.so3();
          estimate.relative = SE3(*estimate.turn, Vector3::Zero());
          if (role == PairRole::loop)
            for (int i : result.relative.inliers) {
              const Match& m = matches_[static_cast<std::size_t>(i)];
              estimate.turn_matches.emplace_back(m.query, m.train);
            }
        }
        estimate.inliers = static_cast<int>(matches_.size());
        estimate.features = static_cast<int>(b.size());
      }
      return estimate;
    }
    const RelativePose& relative = result.relative;
    if (relative.inlier_count < min_inliers) {
      log_message(LogLevel::debug, "pair ", a.id, " -> new: s ", relative.inlier_count, " < ",
                  min_inliers);
      return estimate;
    }
    estimate.ok = true;
    estimate.inliers = relative.inlier_count;
    estimate.features = std::max(1, relative.feature_count);
    estimate.parallax_deg = relative.median_parallax_deg;
    if (options_.edge_scale == EdgeScale::unit) {
      estimate.relative = relative.pose;  // a rotation-only pose has no translation
      estimate.scale_known = true;
      return estimate;
    }

    if (relative.rotation_only) {
      // A turn on the spot: a's points, turned into b, keep their depths (the translation is
      // below what parallax shows), so the keyframe chain keeps its points and its scale.
      estimate.relative = relative.pose;
      points_from_pose(a, b, estimate);
      estimate.parallax_deg = 0.0;
      estimate.scale_known = estimate.points_b.size() >= options_.min_scale_points;
      return estimate;
    }

    // Propagated scale: the same points seen in a's frame at a's scale and at unit scale.
    ratios_.clear();
    for (std::size_t i = 0; i < relative.points.size(); ++i) {
      const int feature_a = matches_[static_cast<std::size_t>(relative.point_match[i])].query;
      if (!a.has_point(static_cast<std::size_t>(feature_a))) continue;
      ratios_.push_back(a.points[static_cast<std::size_t>(feature_a)].norm() /
                        relative.points[i].norm());
    }
    double scale = fallback_scale;
    if (const auto measured = median_ratio(ratios_, options_.min_scale_points)) {
      scale = *measured;
      estimate.scale_known = true;
    }
    estimate.relative = SE3(relative.pose.so3(), relative.pose.translation() * scale);
    if (scale > 0.0) {
      const SE3 b_from_a = estimate.relative.inverse();
      estimate.points_b.reserve(relative.points.size());
      for (std::size_t i = 0; i < relative.points.size(); ++i) {
        const Match& m = matches_[static_cast<std::size_t>(relative.point_match[i])];
        estimate.points_b.push_back({m.train, m.query, b_from_a * (relative.points[i] * scale)});
      }
    }
    return estimate;
  }

  void add_pnp_correspondence(const Vector3& point, const Vector2& undistorted) {
    pnp_object_.emplace_back(static_cast<float>(point.x()), static_cast<float>(point.y()),
                             static_cast<float>(point.z()));
    pnp_image_.emplace_back(static_cast<float>(undistorted.x()), static_cast<float>(undistorted.y()));
  }

  detail::PnpSettings pnp_settings() const {
    detail::PnpSettings settings;
    settings.reprojection_px = options_.pnp_reprojection_px;
    settings.min_inliers = options_.pnp_min_inliers;
    return settings;
  }

  /// Pose of b from a's triangulated points (PnP, RANSAC) over the current `matches_`, at a's
  /// scale. Used for frames between keyframes, where two views may lack the parallax.
  bool refine_with_pnp(const Keyframe& a, const Features& b, PairEstimate& estimate) {
    pnp_object_.clear();
    pnp_image_.clear();
    for (const Match& m : matches_) {
      if (!a.has_point(static_cast<std::size_t>(m.query))) continue;
      add_pnp_correspondence(a.points[static_cast<std::size_t>(m.query)],
                             b.undistorted[static_cast<std::size_t>(m.train)]);
    }
    if (static_cast<int>(pnp_object_.size()) < options_.pnp_min_inliers) return false;
    const int two_view_inliers =
        options_.keyframe_strict_on_two_view && estimate.ok && !estimate.low_parallax ? estimate.inliers : 0;
    int inliers = 0;
    const std::optional<SE3> b_from_a =
        detail::solve_pnp(pnp_object_, pnp_image_, camera_, pnp_settings(), pnp_scratch_, inliers);
    if (!b_from_a) {
      log_message(LogLevel::debug, "pnp from ", a.id, ": no pose from ", pnp_object_.size(), " points");
      return false;
    }
    estimate.relative = b_from_a->inverse();
    estimate.from_pnp = true;
    estimate.scale_known = true;
    estimate.ok = true;
    estimate.inliers = std::max(estimate.inliers, inliers);
    estimate.features = static_cast<int>(std::min(a.features.size(), b.size()));
    points_from_pose(a, b, estimate);
    // A keyframe needs the strict s (SystemOptions::keyframe_strict_on_two_view: of the two
    // views where they gave a pose, else of PnP) and enough points to hand the scale on.
    estimate.low_parallax = std::max(inliers, two_view_inliers) < options_.tracking_min_inliers ||
                            estimate.points_b.size() < options_.min_scale_points;
    return true;
  }

  /// The points of b (in b's frame) for a known pose T_ab at a's scale: a's own points carried
  /// over where a has them, new ones triangulated (midpoint) where the rays part enough.
  /// Keeps only points that reproject within `pnp_reprojection_px`; sets the median parallax.
  void points_from_pose(const Keyframe& a, const Features& b, PairEstimate& estimate) {
    const SE3 b_from_a = estimate.relative.inverse();
    const Matrix3 r_ab = estimate.relative.rotation_matrix();
    const Vector3 t_ab = estimate.relative.translation();
    const double max_error = options_.pnp_reprojection_px / std::max(camera_.fx(), camera_.fy());
    const double min_parallax = options_.triangulation_min_parallax_deg * 3.14159265358979323846 / 180.0;
    estimate.points_b.clear();
    ratios_.clear();  // parallax angles
    auto reprojects = [&](const Vector3& p, const Vector2& xy) {
      return p.z() > 0.0 && (p.head<2>() / p.z() - xy).norm() <= max_error;
    };
    for (const Match& m : matches_) {
      const auto qa = static_cast<std::size_t>(m.query);
      const auto tb = static_cast<std::size_t>(m.train);
      const Vector3 fa(a.features.normalized[qa].x(), a.features.normalized[qa].y(), 1.0);
      const Vector3 fb(b.normalized[tb].x(), b.normalized[tb].y(), 1.0);
      const Vector3 fb_in_a = r_ab * fb;
      const double parallax = std::acos(std::clamp(fa.normalized().dot(fb_in_a.normalized()), -1.0, 1.0));
      ratios_.push_back(parallax);
      Vector3 point_a;
      if (a.has_point(qa)) {
        point_a = a.points[qa];
      } else {
        if (parallax < min_parallax) continue;
        // Midpoint of the closest approach of λ·fa and t + μ·R·fb.
        Eigen::Matrix<double, 3, 2> m2;
        m2.col(0) = fa;
        m2.col(1) = -fb_in_a;
        const Eigen::Vector2d lm = SmallCholesky<2>(m2.transpose() * m2).solve(m2.transpose() * t_ab);
        if (!(lm.x() > 0.0 && lm.y() > 0.0)) continue;
        point_a = 0.5 * (lm.x() * fa + t_ab + lm.y() * fb_in_a);
      }
      const Vector3 point_b = b_from_a * point_a;
      if (!point_a.allFinite() || !reprojects(point_a, a.features.normalized[qa]) ||
          !reprojects(point_b, b.normalized[tb]))
        continue;
      estimate.points_b.push_back({m.train, m.query, point_b});
    }
    const auto median = median_ratio(ratios_, 1);
    estimate.parallax_deg = median ? *median * 180.0 / 3.14159265358979323846 : 0.0;
  }

  Matrix6 edge_information(int inliers, int features) const {
    const double omega = options_.information_scale * static_cast<double>(inliers) /
                         static_cast<double>(std::max(1, features));
    Matrix6 information = Matrix6::Identity();
    information.bottomRightCorner<3, 3>() *= omega;
    return information;
  }

  // ---------------------------------------------------------------------------------------
  // The per-frame pipeline

  FrameResult refuse(const char* why) {
    ++stats_.invalid_frames;
    log_message(LogLevel::warning, "frame refused: ", why);
    FrameResult result;
    result.status = FrameStatus::invalid_input;
    result.message = why;
    return result;
  }

  FrameResult process_frame(const cv::Mat& image, double timestamp) {
    if (image.empty()) return refuse("empty image");
    if (image.cols != camera_.width() || image.rows != camera_.height())
      return refuse("image size differs from the camera's");
    if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
      return refuse("image must be 8-bit gray or 8-bit BGR");
    if (!std::isfinite(timestamp)) return refuse("timestamp is not finite");
    if (!frames_.empty() && !(timestamp > frames_.back().timestamp))
      return refuse("timestamp does not increase");

    if (image.channels() == 3) {
      cv::cvtColor(image, gray_, cv::COLOR_BGR2GRAY);
    } else {
      gray_ = image;
    }
    detector_.detect(gray_, camera_, current_);
    ++stats_.frames;

    FrameRecord record;
    record.id = frames_.size();
    record.timestamp = timestamp;
    current_timestamp_ = timestamp;

    if (keyframes_.empty()) {
      const FrameResult result = start_submap(record, FrameStatus::first_frame);
      frames_.push_back(record);
      return result;
    }

    PairEstimate tracking = track_from_reference();
    if (!tracking.ok && options_.promote_last_tracked_frame && last_tracked_.valid) {
      promote_last_tracked();
      tracking = track_from_reference();
    }
    bool recovered = false;
    if (!tracking.ok) recovered = track_from_recent(tracking);

    FrameResult result;
    const bool make_keyframe =
        tracking.ok && ((recovered && !tracking.low_parallax) || needs_keyframe(tracking));
    if (tracking.ok) {
      if (!make_keyframe) {
        result = track_only(record, std::move(tracking));
      } else {
        result = add_tracked_keyframe(record, tracking, image);
      }
    } else {
      result = add_untracked_keyframe(record, image);
    }
    update_motion_model(record);
    frames_.push_back(record);
    return result;
  }

  /// The tracking estimate of the current frame from the reference keyframe: two views, and
  /// (EdgeScale::propagated) PnP on the keyframe's points, which gives the pose at the
  /// submap's scale even where the two views alone cannot (little parallax, forward motion).
  PairEstimate track_from_reference() {
    const Keyframe& ref = keyframes_[reference_];
    PairEstimate tracking =
        estimate_pair(ref, current_, options_.tracking_min_inliers, expected_length_from(ref.id), PairRole::tracking);
    if (options_.edge_scale == EdgeScale::propagated &&
        static_cast<int>(matches_.size()) >= options_.pnp_min_inliers &&
        ref.point_count() >= static_cast<std::size_t>(options_.pnp_min_inliers))
      refine_with_pnp(ref, current_, tracking);
    if (options_.edge_scale == EdgeScale::propagated && options_.local_map_keyframes > 0)
      track_local_map(tracking);
    log_message(LogLevel::debug, "track from ", ref.id, " (", ref.point_count(), " points): ",
                tracking.ok ? "ok" : "failed", tracking.from_pnp ? " pnp" : "",
                tracking.low_parallax ? " low-parallax" : "", " s ", tracking.inliers, " points ",
                tracking.points_b.size(), " parallax ", tracking.parallax_deg);
    return tracking;
  }

  // ---------------------------------------------------------------------------------------
  // Tracking against the local map (SystemOptions::local_map_keyframes)

  /// Poses the current frame against the landmarks of the reference keyframe's tracking chain:
  /// they are projected with the predicted pose (the two-view or PnP estimate where it has one,
  /// else the motion model), searched near their projection, and the pose refined on all found;
  /// a second, narrower search with the refined pose adds the landmarks the prediction missed.
  /// On success the estimate takes that pose, at the map's scale, and the landmarks found.
  void track_local_map(PairEstimate& tracking) {
    local_keyframes_.clear();
    local_poses_.clear();
    const SubmapId submap = keyframes_[reference_].submap;
    for (KeyframeId k = reference_;
         k != invalid_id<KeyframeId> && local_keyframes_.size() < options_.local_map_keyframes;
         k = tracking_parent_[k]) {
      if (keyframes_[k].submap != submap) break;
      local_keyframes_.push_back(&keyframes_[k]);
      local_poses_.push_back(keyframe_pose_unlocked(k));
    }
    build_local_map(local_keyframes_, local_poses_, local_map_, local_map_index_);
    if (local_map_.size() < static_cast<std::size_t>(options_.map_min_inliers)) return;

    const SE3& reference_pose = local_poses_.front();
    const bool has_pose = tracking.ok && (!tracking.low_parallax || tracking.from_pnp);
    SE3 predicted = reference_pose;
    double radius = 2.0 * options_.map_search_radius_px;  // a poor prediction: a wider search
    if (has_pose) {
      predicted = reference_pose * tracking.relative;
      radius = options_.map_search_radius_px;
    } else if (const auto motion = predicted_from_motion()) {
      predicted = *motion;
    } else if (tracking.ok) {
      predicted = reference_pose * tracking.relative;  // a turn (no translation) or no motion
    }
    feature_grid_.build(current_);
    PoseRefinementReport refined = pose_from_map(predicted, radius, !has_pose);
    if (!refined.ok || refined.inlier_count < static_cast<std::size_t>(options_.map_min_inliers)) {
      std::size_t in_view = 0;
      for (const Vector2& uv : map_pixels_) in_view += uv.allFinite() ? 1 : 0;
      log_message(LogLevel::debug, "local map of ", local_map_.size(), " landmarks (", in_view,
                  " in view, ", map_matches_.size(), " found within ", radius, " px, distance <= ",
                  descriptor_ceiling_, "): ", refined.inlier_count, " inliers, not enough");
      return;
    }
    PoseRefinementReport narrow = pose_from_map(refined.camera_to_world, radius / 3.0, false);
    if (narrow.ok && narrow.inlier_count >= refined.inlier_count) refined = std::move(narrow);
    const SE3 pose = refined.camera_to_world;
    tally_landmarks(pose);

    tracking.ok = true;
    tracking.from_pnp = true;
    tracking.scale_known = true;
    tracking.relative = reference_pose.inverse() * pose;
    tracking.inliers = static_cast<int>(refined.inlier_count);
    tracking.features = static_cast<int>(std::max<std::size_t>(1, current_.size()));
    const SE3 world_to_frame = pose.inverse();
    tracking.map_points.clear();
    for (std::size_t k = 0; k < map_matches_.size(); ++k) {
      if (!refined.inlier[k]) continue;
      const Match& m = map_matches_[k];
      const auto row = static_cast<std::size_t>(m.query);
      tracking.map_points.push_back(
          {m.train, local_map_.ids[row], world_to_frame * local_map_.positions[row]});
    }
    points_from_pose(keyframes_[reference_], current_, tracking);
    tracking.low_parallax = tracking.inliers < options_.tracking_min_inliers ||
                            tracking.map_points.size() + tracking.points_b.size() <
                                options_.min_scale_points;
    ++stats_.map_tracked_frames;
  }

  /// The landmarks of `local_map_` projected with `predicted`, searched within `radius` pixels
  /// (into `map_matches_`), and the pose refined on them; from PnP's pose when `robust_start`
  /// (the prediction may be far off) and PnP finds one.
  PoseRefinementReport pose_from_map(const SE3& predicted, double radius, bool robust_start) {
    project_local_map(predicted);
    ProjectionSearchOptions search;
    search.radius_px = radius;
    search.max_distance = descriptor_ceiling_ * options_.map_distance_factor;
    search.ratio = options_.map_ratio;
    search_by_projection(map_pixels_, local_map_.descriptors, {}, current_, feature_grid_, search,
                         map_matches_);
    map_world_.clear();
    map_observed_.clear();
    for (const Match& m : map_matches_) {
      map_world_.push_back(local_map_.positions[static_cast<std::size_t>(m.query)]);
      map_observed_.push_back(current_.normalized[static_cast<std::size_t>(m.train)]);
    }
    SE3 start = predicted;
    if (robust_start && map_world_.size() >= static_cast<std::size_t>(options_.pnp_min_inliers)) {
      pnp_object_.clear();
      pnp_image_.clear();
      for (std::size_t k = 0; k < map_matches_.size(); ++k)
        add_pnp_correspondence(map_world_[k],
                               current_.undistorted[static_cast<std::size_t>(map_matches_[k].train)]);
      int inliers = 0;
      if (const auto frame_from_world =
              detail::solve_pnp(pnp_object_, pnp_image_, camera_, pnp_settings(), pnp_scratch_, inliers))
        start = frame_from_world->inverse();
    }
    PoseRefinementOptions refine;
    refine.focal = std::max(camera_.fx(), camera_.fy());
    refine.huber_px = options_.pnp_reprojection_px / 1.5;
    refine.outlier_px = options_.pnp_reprojection_px;
    return refine_camera_pose(start, map_world_, map_observed_, {}, refine);
  }

  /// Undistorted pixel positions of the local map's landmarks seen from `camera_to_world`
  /// (NaN behind the camera or outside the image) into `map_pixels_`.
  void project_local_map(const SE3& camera_to_world) {
    const SE3 world_to_camera = camera_to_world.inverse();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    map_pixels_.assign(local_map_.size(), Vector2(nan, nan));
    for (std::size_t i = 0; i < local_map_.size(); ++i)
      if (const auto uv = undistorted_pixel_in_image(world_to_camera * local_map_.positions[i])) map_pixels_[i] = *uv;
  }

  /// The undistorted pixel of a point in the camera frame, when it lies in front and inside the
  /// image (the coordinates the features are searched in).
  std::optional<Vector2> undistorted_pixel_in_image(const Vector3& p) const {
    if (!(p.z() > 0.0)) return std::nullopt;
    const Vector2 uv(camera_.fx() * p.x() / p.z() + camera_.cx(), camera_.fy() * p.y() / p.z() + camera_.cy());
    if (uv.x() < 0.0 || uv.y() < 0.0 || uv.x() >= camera_.width() || uv.y() >= camera_.height())
      return std::nullopt;
    return uv;
  }

  /// Counts, for every landmark the final pose sees, that it was expected and whether it was
  /// found; culls those rarely found from the keyframes that observe them.
  /// Frames a landmark must have been expected in before it can be judged rarely found.
  static constexpr std::uint32_t cull_min_visible = 8;

  void tally_landmarks(const SE3& pose) {
    project_local_map(pose);
    found_rows_.assign(local_map_.size(), 0);
    for (const Match& m : map_matches_) found_rows_[static_cast<std::size_t>(m.query)] = 1;
    bool cull = false;
    for (std::size_t i = 0; i < local_map_.size(); ++i) {
      if (!map_pixels_[i].allFinite()) continue;
      LandmarkTally& tally = landmark_tally_[local_map_.ids[i]];
      ++tally.visible;
      tally.found += found_rows_[i];
      cull = cull || tally.rarely_found(cull_min_visible, options_.map_cull_found_share);
    }
    if (!cull) return;
    for (const Keyframe* kf : local_keyframes_) {
      Keyframe& keyframe = keyframes_[kf->id];
      for (std::size_t f = 0; f < keyframe.landmarks.size(); ++f) {
        const LandmarkId id = keyframe.landmarks[f];
        if (id == invalid_id<LandmarkId>) continue;
        const auto it = landmark_tally_.find(id);
        if (it == landmark_tally_.end() ||
            !it->second.rarely_found(cull_min_visible, options_.map_cull_found_share))
          continue;
        keyframe.landmarks[f] = invalid_id<LandmarkId>;
        keyframe.points[f] = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());
      }
    }
    for (auto it = landmark_tally_.begin(); it != landmark_tally_.end();) {
      if (it->second.rarely_found(cull_min_visible, options_.map_cull_found_share)) {
        ++stats_.culled_landmarks;
        it = landmark_tally_.erase(it);
      } else {
        ++it;
      }
    }
  }

  /// The current frame's pose by the motion model: the previous frame's pose moved by the
  /// motion between the two frames before it; nothing after a break (lost, new submap).
  std::optional<SE3> predicted_from_motion() const {
    if (!motion_.valid || frames_.empty() || frames_.back().reference == invalid_id<KeyframeId>)
      return std::nullopt;
    std::lock_guard lock(graph_mutex_);
    return frame_pose_locked(frames_.back()) * motion_.velocity;
  }

  /// After a frame: the motion model's step from the previous frame to it, where both have a
  /// pose estimate of their own in one submap.
  void update_motion_model(const FrameRecord& record) {
    motion_.valid = false;
    if (frames_.empty() || record.reference == invalid_id<KeyframeId> || record.interpolated) return;
    if (record.status != FrameStatus::tracked && record.status != FrameStatus::keyframe) return;
    const FrameRecord& previous = frames_.back();
    if (previous.reference == invalid_id<KeyframeId> || previous.interpolated ||
        keyframes_[previous.reference].submap != keyframes_[record.reference].submap)
      return;
    std::lock_guard lock(graph_mutex_);
    motion_.velocity = frame_pose_locked(previous).inverse() * frame_pose_locked(record);
    motion_.valid = motion_.velocity.is_finite();
  }

  /// The last keyframe lost the frame: try the keyframes before it on its tracking chain,
  /// newest first (they may still share the view, e.g. after a brief occlusion). The one that
  /// tracks the frame becomes the reference.
  bool track_from_recent(PairEstimate& tracking) {
    if (keyframes_.empty()) return false;
    KeyframeId candidate = tracking_parent_[reference_];
    for (std::size_t tried = 0; tried < options_.recovery_keyframes && candidate != invalid_id<KeyframeId>;
         ++tried, candidate = tracking_parent_[candidate]) {
      const KeyframeId previous_reference = reference_;
      reference_ = candidate;
      PairEstimate estimate = track_from_reference();
      if (estimate.ok) {
        log_message(LogLevel::debug, "recovered from keyframe ", candidate, " after ",
                    previous_reference, " lost the frame");
        reference_best_inliers_ = 0;
        ++stats_.recovered_frames;
        tracking = std::move(estimate);
        return true;
      }
      reference_ = previous_reference;
    }
    return false;
  }

  double reference_scale() const {
    return reference_ < last_edge_scale_.size() ? last_edge_scale_[reference_] : 1.0;
  }

  /// The translation from keyframe `ref` to the current frame when the two views share too few
  /// of ref's points to measure it: ref's own edge length at the speed it was driven, since
  /// keyframes are not evenly spaced in time (the length alone stretches or shrinks the scale).
  double expected_length_from(KeyframeId ref) const {
    const double length = reference_scale_of(ref);
    const KeyframeId parent = tracking_parent_[ref];
    if (parent == invalid_id<KeyframeId>) return length;
    const double driven = keyframes_[ref].timestamp - keyframes_[parent].timestamp;
    const double elapsed = current_timestamp_ - keyframes_[ref].timestamp;
    if (!(driven > 0.0) || !(elapsed > 0.0)) return length;
    return length * elapsed / driven;
  }

  bool needs_keyframe(const PairEstimate& tracking) {
    // Hand tracking on while it is still good: once s falls well below the best s any frame
    // reached from this keyframe, the shared view is shrinking.
    reference_best_inliers_ = std::max(reference_best_inliers_, tracking.inliers);
    if (tracking.low_parallax) return false;  // nothing to triangulate yet
    const double rotation_deg = tracking.relative.so3().log().norm() * 180.0 / 3.14159265358979323846;
    if (rotation_deg >= options_.keyframe_min_rotation_deg) return true;          // (1)
    if (tracking.parallax_deg >= options_.keyframe_min_parallax_deg) return true;  // (1)
    const Keyframe& ref = keyframes_[reference_];
    if (tracking.inliers < options_.keyframe_min_inlier_share * reference_best_inliers_)
      return true;
    const double distance = place_.distance(current_, ref.id);
    log_message(LogLevel::debug, "descriptor distance to keyframe ", ref.id, ": ", distance);
    if (distance >= options_.keyframe_min_descriptor_distance) return true;  // (2)
    return false;
  }

  FrameResult track_only(FrameRecord& record, PairEstimate tracking) {
    record.status = FrameStatus::tracked;
    record.reference = reference_;
    record.reference_to_frame = tracking.relative;
    // Without points and without an edge before it, the reference keyframe gives the frame's
    // translation no length: the next keyframe's will (by time).
    const bool length_unknown =
        !tracking.scale_known && tracking_parent_[reference_] == invalid_id<KeyframeId>;
    record.interpolated = (tracking.low_parallax && !tracking.from_pnp) || length_unknown;

    FrameResult result = make_result(record, false);
    result.tracking_edge = false;
    result.inliers = tracking.inliers;
    result.pose = keyframe_pose_unlocked(reference_) * record.reference_to_frame;

    // Keep this frame so that it can become a keyframe if the next one cannot be tracked.
    // Only a frame with a real pose estimate can become a keyframe, so one without (matched,
    // but too close to the keyframe for PnP or two views) does not displace a kept one that
    // has it: when the view then breaks off, the newest posed frame is still there to hand on.
    const bool has_pose = !tracking.low_parallax || tracking.from_pnp;
    if (has_pose && !record.interpolated) remember_frame_track(record, tracking);
    if (!has_pose && last_tracked_.valid) return result;
    last_tracked_.valid = has_pose;
    last_tracked_.record_index = frames_.size();
    last_tracked_.timestamp = record.timestamp;
    // The detector reuses current_'s buffers: give it the previous tracked frame's back.
    std::swap(last_tracked_.features, current_);
    last_tracked_.estimate = std::move(tracking);
    last_tracked_.image = options_.keep_keyframe_images ? gray_.clone() : cv::Mat();
    return result;
  }

  /// Turns the last tracked frame into a keyframe (with its tracking edge and loops).
  void promote_last_tracked() {
    FrameRecord& record = frames_[last_tracked_.record_index];
    Features features = std::move(last_tracked_.features);
    PairEstimate estimate = std::move(last_tracked_.estimate);
    last_tracked_.valid = false;
    insert_keyframe(record, std::move(features), estimate, last_tracked_.image,
                    keyframes_[reference_].submap);
    record.status = FrameStatus::keyframe;
    // A keyframe is refined as a camera of the map, not posed again as a frame.
    if (record.id < frame_tracks_.size()) frame_tracks_[record.id] = FrameTrack{};
    ++stats_.promoted_frames;
    log_message(LogLevel::debug, "frame ", record.id, " promoted to keyframe ", keyframes_.size() - 1);
  }

  FrameResult add_tracked_keyframe(FrameRecord& record, const PairEstimate& tracking,
                                   const cv::Mat& image) {
    last_tracked_.valid = false;
    const std::size_t loops_before_tried = stats_.loops_tried;
    const std::size_t loops_before_accepted = stats_.loops_accepted;
    insert_keyframe(record, std::move(current_), tracking, image, keyframes_[reference_].submap);
    current_ = Features();
    record.status = FrameStatus::keyframe;
    FrameResult result = make_result(record, true);
    result.tracking_edge = true;
    result.inliers = tracking.inliers;
    result.loops_tried = stats_.loops_tried - loops_before_tried;
    result.loops_accepted = stats_.loops_accepted - loops_before_accepted;
    return result;
  }

  /// The frame could not be tracked: attach it by loop edges alone, or start a new submap.
  FrameResult add_untracked_keyframe(FrameRecord& record, const cv::Mat& image) {
    last_tracked_.valid = false;
    Keyframe probe;
    probe.id = keyframes_.size();
    probe.features = std::move(current_);
    current_ = Features();
    const std::vector<LoopEstimate> loops = find_loops(probe);
    stats_.loops_tried += loops_tried_last_;
    if (loops.empty()) {
      current_ = std::move(probe.features);
      FrameResult result = start_submap(record, FrameStatus::new_submap);
      result.loops_tried = loops_tried_last_;
      return result;
    }
    // Relocalized: the keyframe joins the submap of its best loop, posed from it.
    const LoopEstimate& best = loops.front();
    const Keyframe& target = keyframes_[best.candidate];
    const SE3 initial = vertex_pose_unlocked(target.vertex) * best.estimate.relative;
    const KeyframeId id = create_keyframe(record, std::move(probe.features), image, target.submap,
                                          initial, 0);
    // Its points come from the best loop pair, at the target's scale.
    adopt_points(keyframes_[best.candidate], keyframes_[id], best.estimate.points_b);
    Keyframe& kf = keyframes_[id];
    last_edge_scale_.push_back(std::max(best.estimate.relative.translation().norm(),
                                        reference_scale()));
    add_loop_edges(kf, loops);
    finish_keyframe(kf);
    record.status = FrameStatus::relocalized;
    FrameResult result = make_result(record, true);
    result.loops_tried = loops_tried_last_;
    result.loops_accepted = loops.size();
    return result;
  }

  FrameResult start_submap(FrameRecord& record, FrameStatus status) {
    last_tracked_.valid = false;
    SubmapId submap;
    {
      std::lock_guard lock(graph_mutex_);
      submap = graph_.new_submap();
    }
    ++stats_.submaps;
    const KeyframeId id = create_keyframe(record, std::move(current_), gray_, submap, SE3(), 0);
    current_ = Features();
    last_edge_scale_.push_back(1.0);
    finish_keyframe(keyframes_[id]);
    record.status = status;
    return make_result(record, true);
  }

  /// Adds a keyframe reached by `tracking` from the reference keyframe, its tracking edge and
  /// its loop-closure edges.
  void insert_keyframe(FrameRecord& record, Features features, const PairEstimate& tracking,
                       const cv::Mat& image, SubmapId submap) {
    const KeyframeId parent = reference_;
    const SE3 initial = vertex_pose_unlocked(keyframes_[parent].vertex) * tracking.relative;
    const KeyframeId id =
        create_keyframe(record, std::move(features), image, submap, initial, tracking.inliers);
    adopt_points(keyframes_[parent], keyframes_[id], tracking.points_b, tracking.map_points);
    Keyframe& kf = keyframes_[id];
    const double length = tracking.relative.translation().norm();
    last_edge_scale_.push_back(length > 0.0 ? length : reference_scale_of(parent));
    {
      std::lock_guard lock(graph_mutex_);
      tracking_edge_[id] =
          graph_.add_edge(EdgeKind::tracking, keyframes_[parent].vertex, kf.vertex,
                          tracking.relative, edge_information(tracking.inliers, tracking.features));
      ++new_edges_;
    }
    ++stats_.tracking_edges;
    parent_of_vertex_[kf.vertex] = keyframes_[parent].vertex;
    tracking_parent_[id] = parent;
    if (options_.edge_scale == EdgeScale::propagated && options_.local_refinement_window > 0)
      refine_local_window(id);
    const std::vector<LoopEstimate> loops = find_loops(kf);
    stats_.loops_tried += loops_tried_last_;
    add_loop_edges(kf, loops);
    finish_keyframe(kf);
  }

  /// Gives b the points of a pair with a, and the landmarks they observe: a's where a has one,
  /// a new one (observed by both) where the pair triangulated it.
  void adopt_points(Keyframe& a, Keyframe& b, const std::vector<PairPoint>& points,
                    const std::vector<MapPoint>& map_points = {}) {
    // Landmarks found by the local map first: b observes them, it does not copy them.
    adopted_.clear();
    for (const MapPoint& p : map_points) {
      const auto fb = static_cast<std::size_t>(p.feature_b);
      if (fb >= b.points.size()) continue;
      b.points[fb] = p.point;
      b.landmarks[fb] = p.landmark;
      adopted_.push_back(p.landmark);
    }
    std::sort(adopted_.begin(), adopted_.end());
    for (const PairPoint& p : points) {
      const auto fb = static_cast<std::size_t>(p.feature_b);
      const auto fa = static_cast<std::size_t>(p.feature_a);
      if (fb >= b.points.size() || fa >= a.landmarks.size()) continue;
      if (b.landmarks[fb] != invalid_id<LandmarkId>) continue;
      if (a.landmarks[fa] != invalid_id<LandmarkId> &&
          std::binary_search(adopted_.begin(), adopted_.end(), a.landmarks[fa]))
        continue;  // b already observes that landmark through another feature
      b.points[fb] = p.point;
      if (a.landmarks[fa] == invalid_id<LandmarkId>) a.landmarks[fa] = next_landmark_++;
      b.landmarks[fb] = a.landmarks[fa];
    }
  }

  double reference_scale_of(KeyframeId id) const {
    return id < last_edge_scale_.size() ? last_edge_scale_[id] : 1.0;
  }

  KeyframeId create_keyframe(FrameRecord& record, Features features, const cv::Mat& image,
                             SubmapId submap, const SE3& initial, int tracking_inliers) {
    Keyframe kf;
    kf.id = keyframes_.size();
    kf.frame = record.id;
    kf.timestamp = record.timestamp;
    kf.submap = submap;
    kf.features = std::move(features);
    kf.points.assign(kf.features.size(),
                     Vector3::Constant(std::numeric_limits<double>::quiet_NaN()));
    kf.landmarks.assign(kf.features.size(), invalid_id<LandmarkId>);
    kf.tracking_inliers = tracking_inliers;
    if (options_.keep_keyframe_images && !image.empty()) kf.image = image.clone();
    {
      std::lock_guard lock(graph_mutex_);
      kf.vertex = graph_.add_vertex(initial, submap, false);
    }
    if (parent_of_vertex_.size() <= kf.vertex) parent_of_vertex_.resize(kf.vertex + 1, invalid_id<VertexId>);
    tracking_parent_.push_back(invalid_id<KeyframeId>);
    tracking_edge_.push_back(invalid_id<EdgeId>);
    record.reference = kf.id;
    record.reference_to_frame = SE3();
    record.interpolated = false;
    keyframes_.push_back(std::move(kf));
    ++stats_.keyframes;
    return keyframes_.back().id;
  }

  /// Registers the keyframe for place recognition, makes it the reference and schedules the
  /// regular optimization.
  void finish_keyframe(Keyframe& kf) {
    place_.add(kf.id, kf.features);
    reference_ = kf.id;
    reference_best_inliers_ = 0;
    if (regular_due()) regular_optimization();
  }

  FrameResult make_result(const FrameRecord& record, bool is_keyframe) const {
    FrameResult result;
    result.frame = record.id;
    result.status = record.status;
    result.is_keyframe = is_keyframe;
    result.keyframe = record.reference;
    result.submap = keyframes_[record.reference].submap;
    result.pose = vertex_pose_unlocked(keyframes_[record.reference].vertex) * record.reference_to_frame;
    return result;
  }

  // ---------------------------------------------------------------------------------------
  // Local refinement (EdgeScale::propagated)

  /// Bundle-adjusts the newest keyframes of `newest`'s tracking chain and the landmarks they
  /// share, then hands the result on: vertex poses, tracking-edge measurements, each keyframe's
  /// points. Observations the adjustment rejects lose their landmark.
  void refine_local_window(KeyframeId newest) {
    window_.clear();
    for (KeyframeId k = newest; k != invalid_id<KeyframeId> && window_.size() < options_.local_refinement_window;
         k = tracking_parent_[k])
      window_.push_back(k);
    if (window_.size() < 3) return;
    std::reverse(window_.begin(), window_.end());  // oldest first: the first two stay fixed

    // Landmarks with a position (from the newest keyframe holding their point) and ≥ 2 views.
    landmark_index_.clear();
    ba_points_.clear();
    ba_observations_.clear();
    for (std::size_t w = window_.size(); w-- > 0;) {
      const Keyframe& kf = keyframes_[window_[w]];
      const SE3 pose = keyframe_pose_unlocked(kf.id);
      for (std::size_t f = 0; f < kf.landmarks.size(); ++f) {
        if (kf.landmarks[f] == invalid_id<LandmarkId> || !kf.has_point(f)) continue;
        if (landmark_index_.emplace(kf.landmarks[f], ba_points_.size()).second)
          ba_points_.push_back(pose * kf.points[f]);
      }
    }
    std::vector<std::uint32_t> views(ba_points_.size(), 0);
    auto for_each_view = [&](auto&& visit) {
      for (std::size_t w = 0; w < window_.size(); ++w) {
        const Keyframe& kf = keyframes_[window_[w]];
        for (std::size_t f = 0; f < kf.landmarks.size(); ++f) {
          if (kf.landmarks[f] == invalid_id<LandmarkId>) continue;
          const auto it = landmark_index_.find(kf.landmarks[f]);
          if (it != landmark_index_.end()) visit(w, f, it->second);
        }
      }
    };
    for_each_view([&](std::size_t, std::size_t, std::size_t point) { ++views[point]; });
    observation_feature_.clear();
    for_each_view([&](std::size_t w, std::size_t f, std::size_t point) {
      if (views[point] < 2) return;
      ba_observations_.push_back({static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(point),
                                  keyframes_[window_[w]].features.normalized[f]});
      observation_feature_.push_back(f);
    });
    if (ba_observations_.size() < 2 * options_.min_scale_points) return;

    ba_poses_.clear();
    for (KeyframeId k : window_) ba_poses_.push_back(keyframe_pose_unlocked(k));
    ba_fixed_.assign(window_.size(), 0);
    ba_fixed_[0] = ba_fixed_[1] = 1;
    BundleOptions bundle;
    bundle.focal = std::max(camera_.fx(), camera_.fy());
    bundle.max_iterations = options_.local_refinement_iterations;
    bundle.outlier_px = 2.0 * options_.pnp_reprojection_px;
    bundle.huber_px = options_.pnp_reprojection_px;
    const BundleReport report =
        bundle_adjust(ba_poses_, ba_fixed_, ba_points_, ba_observations_, bundle);
    for (const SE3& pose : ba_poses_)
      if (!pose.is_finite()) return;  // keep the unrefined state rather than a broken one
    ++stats_.local_refinements;
    log_message(LogLevel::debug, "local refinement of ", window_.size(), " keyframes, ",
                ba_points_.size(), " landmarks: cost ", report.initial_cost, " -> ",
                report.final_cost, ", ", report.outliers, " outliers");

    {
      std::lock_guard lock(graph_mutex_);
      for (std::size_t w = 2; w < window_.size(); ++w) {
        graph_.set_pose(keyframes_[window_[w]].vertex, ba_poses_[w]);
        const EdgeId edge = tracking_edge_[window_[w]];
        graph_.set_measurement(edge, ba_poses_[w - 1].between(ba_poses_[w]));
        last_edge_scale_[window_[w]] = (ba_poses_[w].translation() - ba_poses_[w - 1].translation()).norm();
      }
    }
    for (std::size_t k = 0; k < ba_observations_.size(); ++k) {
      const BundleObservation& o = ba_observations_[k];
      Keyframe& kf = keyframes_[window_[o.camera]];
      // The observation's feature: the one of this keyframe that sees the landmark.
      const auto f = observation_feature_[k];
      if (report.inlier[k]) {
        kf.points[f] = ba_poses_[o.camera].inverse() * ba_points_[o.point];
      } else {
        kf.points[f] = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());
        kf.landmarks[f] = invalid_id<LandmarkId>;
      }
    }
  }

  /// The whole map as one bundle-adjustment problem: every active keyframe a camera, every
  /// landmark seen by two of them a point (landmarks joined by a loop's matches are one).
  struct MapBundle {
    struct View {
      std::uint32_t cam;
      std::uint32_t point;
      std::size_t feature;
    };
    explicit MapBundle(std::size_t landmark_count) : landmarks(landmark_count) {}
    DisjointSets<LandmarkId> landmarks;
    std::vector<KeyframeId> cams;
    std::vector<std::size_t> cam_of;  ///< per keyframe id; npos when not a camera
    std::unordered_map<LandmarkId, std::size_t> point_of;  ///< per joined landmark (root)
    std::vector<Vector3> points;
    std::vector<SE3> poses;
    std::vector<View> views;
    std::vector<BundleObservation> observations;
    std::vector<std::size_t> observation_view;  ///< per observation, its view
    static constexpr std::size_t npos = static_cast<std::size_t>(-1);

    /// The point a landmark of the map stands for, or npos.
    std::size_t point(LandmarkId id) {
      const auto it = point_of.find(landmarks.find(id));
      return it == point_of.end() ? npos : it->second;
    }
  };

  /// Joins the landmarks on the two sides of every switched-on loop's matches; a match with a
  /// landmark on one side only becomes an extra observation of it (per keyframe id: feature,
  /// landmark). Returns how many matches joined or added something.
  std::size_t join_loop_landmarks_locked(MapBundle& map,
                                         std::vector<std::vector<std::pair<std::size_t, LandmarkId>>>& extra) const {
    const auto active = [&](KeyframeId k) { return graph_.vertex(keyframes_[k].vertex).active; };
    std::size_t joined = 0;
    for (const LoopMatches& m : loop_matches_) {
      const Edge& e = graph_.edge(m.edge);
      if (!e.is_on() || !active(m.target) || !active(m.keyframe)) continue;
      const Keyframe& a = keyframes_[m.target];
      const Keyframe& b = keyframes_[m.keyframe];
      for (const auto& [fa, fb] : m.features) {
        const auto ua = static_cast<std::size_t>(fa), ub = static_cast<std::size_t>(fb);
        if (ua >= a.landmarks.size() || ub >= b.landmarks.size()) continue;
        const LandmarkId la = a.landmarks[ua], lb = b.landmarks[ub];
        if (la != invalid_id<LandmarkId> && lb != invalid_id<LandmarkId>) map.landmarks.unite(la, lb);
        else if (la != invalid_id<LandmarkId>) extra[m.keyframe].emplace_back(ub, la);
        else if (lb != invalid_id<LandmarkId>) extra[m.target].emplace_back(ua, lb);
        else continue;
        ++joined;
      }
    }
    return joined;
  }

  /// Observations found by projection, for the final refinement's second pass: each active
  /// keyframe's features without a landmark are searched (search_by_projection) for the
  /// landmarks of every keyframe it shares at least `min_scale_points` landmarks with,
  /// projected with the graph's poses, within the refinement's outlier bound
  /// 2·`pnp_reprojection_px`, by the local map's descriptor rules (`map_distance_factor`,
  /// `map_ratio`). Adds them to `extra` (per keyframe id: feature, landmark); returns how many.
  std::size_t fuse_by_projection_locked(MapBundle& map,
                                        std::vector<std::vector<std::pair<std::size_t, LandmarkId>>>& extra) const {
    const auto active = [&](KeyframeId k) { return graph_.vertex(keyframes_[k].vertex).active; };
    // Per keyframe, the joined landmarks it observes (each once), and the features with a point
    // that the others may find; per joined landmark, the keyframes observing it. Dense over
    // keyframe and landmark ids: every pass of the final refinement runs this over the whole
    // map, whose landmarks gain views with each pass.
    std::vector<std::vector<LandmarkId>> roots_of(keyframes_.size());
    std::vector<std::vector<std::pair<std::size_t, LandmarkId>>> projectable(keyframes_.size());
    std::vector<std::vector<KeyframeId>> seen_by(map.landmarks.size());
    std::vector<char> sees(map.landmarks.size(), 0);
    const auto observe = [&](KeyframeId k, LandmarkId id) {
      const LandmarkId root = map.landmarks.find(id);
      if (sees[root]) return;
      sees[root] = 1;
      roots_of[k].push_back(root);
      seen_by[root].push_back(k);
    };
    for (KeyframeId k = 0; k < keyframes_.size(); ++k) {
      if (!active(k)) continue;
      const Keyframe& kf = keyframes_[k];
      for (std::size_t f = 0; f < kf.landmarks.size(); ++f) {
        if (kf.landmarks[f] == invalid_id<LandmarkId>) continue;
        observe(k, kf.landmarks[f]);
        if (kf.has_point(f)) projectable[k].emplace_back(f, map.landmarks.find(kf.landmarks[f]));
      }
      for (const auto& [f, id] : extra[k]) observe(k, id);
      for (LandmarkId root : roots_of[k]) sees[root] = 0;
    }
    ProjectionSearchOptions search;
    search.radius_px = 2.0 * options_.pnp_reprojection_px;
    search.max_distance = descriptor_ceiling_ * options_.map_distance_factor;
    search.ratio = options_.map_ratio;
    FeatureGrid grid;
    std::vector<Vector2> predicted;
    std::vector<std::size_t> rows;
    std::vector<Match> found;
    std::vector<char> taken;
    std::vector<std::uint32_t> shared(keyframes_.size(), 0);
    std::vector<KeyframeId> neighbours;
    std::size_t added = 0;
    for (KeyframeId b = 0; b < keyframes_.size(); ++b) {
      if (!active(b)) continue;
      neighbours.clear();
      for (LandmarkId root : roots_of[b])
        for (KeyframeId a : seen_by[root])
          if (a != b && shared[a]++ == 0) neighbours.push_back(a);
      std::sort(neighbours.begin(), neighbours.end());  // the same order on every run
      std::erase_if(neighbours, [&](KeyframeId a) {
        const bool few = shared[a] < static_cast<std::uint32_t>(options_.min_scale_points);
        shared[a] = 0;
        return few;
      });
      if (neighbours.empty()) continue;
      const Keyframe& kb = keyframes_[b];
      grid.build(kb.features);
      taken.assign(kb.features.size(), 0);
      for (std::size_t f = 0; f < kb.landmarks.size(); ++f)
        if (kb.landmarks[f] != invalid_id<LandmarkId>) taken[f] = 1;
      for (const auto& [f, id] : extra[b]) taken[f] = 1;
      for (LandmarkId root : roots_of[b]) sees[root] = 1;
      const SE3 world_to_b = graph_.vertex(kb.vertex).pose.inverse();
      for (KeyframeId a : neighbours) {
        const Keyframe& ka = keyframes_[a];
        const SE3 a_to_b = world_to_b * graph_.vertex(ka.vertex).pose;
        predicted.clear();
        rows.clear();
        for (const auto& [f, root] : projectable[a]) {
          if (sees[root]) continue;
          const auto uv = undistorted_pixel_in_image(a_to_b * ka.points[f]);
          if (!uv) continue;
          predicted.push_back(*uv);
          rows.push_back(f);
        }
        if (rows.empty()) continue;
        cv::Mat descriptors(static_cast<int>(rows.size()), ka.features.descriptors.cols, ka.features.descriptors.type());
        for (std::size_t i = 0; i < rows.size(); ++i)
          ka.features.descriptors.row(static_cast<int>(rows[i])).copyTo(descriptors.row(static_cast<int>(i)));
        search_by_projection(predicted, descriptors, {}, kb.features, grid, search, found);
        for (const Match& m : found) {
          const auto f = static_cast<std::size_t>(m.train);
          const LandmarkId root = map.landmarks.find(ka.landmarks[rows[static_cast<std::size_t>(m.query)]]);
          if (taken[f] || sees[root]) continue;
          taken[f] = 1;
          sees[root] = 1;
          roots_of[b].push_back(root);
          extra[b].emplace_back(f, ka.landmarks[rows[static_cast<std::size_t>(m.query)]]);
          ++added;
        }
      }
      for (LandmarkId root : roots_of[b]) sees[root] = 0;
    }
    return added;
  }

  /// Cameras, points (positions from the newest keyframe holding one) and the observations of
  /// every point seen by two cameras.
  void collect_map_bundle_locked(MapBundle& map,
                                 const std::vector<std::vector<std::pair<std::size_t, LandmarkId>>>& extra) const {
    map.cam_of.assign(keyframes_.size(), MapBundle::npos);
    for (KeyframeId k = 0; k < keyframes_.size(); ++k)
      if (graph_.vertex(keyframes_[k].vertex).active) {
        map.cam_of[k] = map.cams.size();
        map.cams.push_back(k);
        map.poses.push_back(graph_.vertex(keyframes_[k].vertex).pose);
      }
    for (std::size_t c = map.cams.size(); c-- > 0;) {
      const Keyframe& kf = keyframes_[map.cams[c]];
      for (std::size_t f = 0; f < kf.landmarks.size(); ++f) {
        if (kf.landmarks[f] == invalid_id<LandmarkId> || !kf.has_point(f)) continue;
        if (map.point_of.emplace(map.landmarks.find(kf.landmarks[f]), map.points.size()).second)
          map.points.push_back(map.poses[c] * kf.points[f]);
      }
    }
    std::vector<std::uint32_t> count(map.points.size(), 0);
    std::unordered_set<std::size_t> seen;
    for (std::size_t c = 0; c < map.cams.size(); ++c) {
      const Keyframe& kf = keyframes_[map.cams[c]];
      seen.clear();
      const auto add = [&](std::size_t f, LandmarkId id) {
        const std::size_t point = map.point(id);
        if (point == MapBundle::npos || !seen.insert(point).second) return;
        map.views.push_back({static_cast<std::uint32_t>(c), static_cast<std::uint32_t>(point), f});
        ++count[point];
      };
      for (std::size_t f = 0; f < kf.landmarks.size(); ++f)
        if (kf.landmarks[f] != invalid_id<LandmarkId>) add(f, kf.landmarks[f]);
      for (const auto& [f, id] : extra[map.cams[c]]) add(f, id);
    }
    for (std::size_t k = 0; k < map.views.size(); ++k) {
      const auto& v = map.views[k];
      if (count[v.point] < 2) continue;
      map.observations.push_back({v.cam, v.point, keyframes_[map.cams[v.cam]].features.normalized[v.feature]});
      map.observation_view.push_back(k);
    }
  }

  /// Projection passes of the final refinement after its first: each searches with the poses
  /// the pass before refined and starts from the associations it kept, so the map gains views
  /// and the poses follow (docs/benchmarks.md, "Repeated projection passes"). Each is a
  /// whole-map bundle adjustment, so a pass after the first projection pass runs only while the
  /// search still finds a share of the map's observations: below it the associations have
  /// settled (the rendered room's second search finds 3 %, fr1_rpy's 15-25 %).
  static constexpr int final_projection_passes = 4;
  static constexpr double final_pass_min_found_share = 0.1;

  /// Final refinement: the whole map's geometry after the last optimization, where a
  /// switched-on loop joins landmarks. A first pass on the landmarks as the front-end made them;
  /// where it is kept, up to final_projection_passes more on those and on the observations found
  /// by projection with the refined poses (fuse_by_projection_locked), until one is not kept:
  /// the front-end's landmarks are mostly seen by two keyframes, though more saw them. Then the
  /// frames between keyframes are posed again on the landmarks they matched (with the last kept
  /// pass's map). Caller holds graph_mutex_.
  void refine_whole_map_locked() {
    MapBundle kept(next_landmark_);
    if (!refine_map_pass_locked(kept, false)) return;
    ++stats_.final_refinements;
    for (int pass = 0; pass < final_projection_passes; ++pass) {
      MapBundle next(next_landmark_);
      if (!refine_map_pass_locked(next, true, pass == 0 ? 0.0 : final_pass_min_found_share)) break;
      kept = std::move(next);
    }
    repose_frames_locked(kept);
  }

  /// One pass of the final refinement: every active keyframe and every landmark seen twice
  /// (MapBundle, with the observations found by projection where `search_by_projection`)
  /// refined by bundle_adjust_consistent_part, its outlier bound 2·`pnp_reprojection_px` and
  /// its consistency bound `pnp_reprojection_px`² per observation: keyframes it leaves out keep
  /// their pose relative to their tracking parent, and a map with no consistent part is left as
  /// it was. Kept, poses, tracking-edge measurements and points take the result. A pass whose
  /// search finds fewer than `min_found_share` of its observations is not run (false).
  bool refine_map_pass_locked(MapBundle& map, bool search_by_projection, double min_found_share = 0.0) {
    std::vector<std::vector<std::pair<std::size_t, LandmarkId>>> extra(keyframes_.size());
    // Without a loop to close, this would be the local refinement over a longer window: on
    // KITTI 07 (no loop) that drifts the scale further (docs/benchmarks.md, "Final refinement").
    if (join_loop_landmarks_locked(map, extra) == 0) return false;
    const std::size_t found = search_by_projection ? fuse_by_projection_locked(map, extra) : 0;
    collect_map_bundle_locked(map, extra);
    const std::size_t cameras = map.cams.size();
    if (cameras < 3) return false;
    if (static_cast<double>(found) < min_found_share * static_cast<double>(map.observations.size())) return false;
    const std::vector<SE3> graph_poses = map.poses;
    BundleOptions bundle;
    bundle.focal = std::max(camera_.fx(), camera_.fy());
    bundle.max_iterations = options_.final_refinement_iterations;
    bundle.outlier_px = 2.0 * options_.pnp_reprojection_px;
    bundle.huber_px = options_.pnp_reprojection_px;
    const std::size_t observations = map.observations.size();
    const ConsistentBundleReport refined = bundle_adjust_consistent_part(
        map.poses, map.points, map.observations, bundle, 2 * options_.min_scale_points);
    const auto left_out = static_cast<std::size_t>(std::count(refined.left_out.begin(), refined.left_out.end(), 1));
    if (!refined.ok) {
      log_message(LogLevel::info, "final refinement not kept: mean cost ",
                  refined.first.final_cost / static_cast<double>(std::max<std::size_t>(map.observations.size(), 1)),
                  " px², ", left_out, " keyframes left out, ", found, " observations found by projection");
      return false;
    }
    for (std::size_t c = 0; c < cameras; ++c) {
      if (!refined.left_out[c]) continue;
      const KeyframeId p = tracking_parent_[map.cams[c]];
      if (p == invalid_id<KeyframeId> || map.cam_of[p] == MapBundle::npos) continue;
      // Parents are older, so already moved.
      const std::size_t pc = map.cam_of[p];
      map.poses[c] = map.poses[pc] * graph_poses[pc].between(graph_poses[c]);
    }
    stats_.final_refinement_left_out += left_out;
    stats_.final_projected_observations += found;
    log_message(LogLevel::info, "final refinement of ", cameras, " keyframes (", left_out, " left out), ",
                map.points.size(), " landmarks: cost ", refined.first.initial_cost, " -> ", refined.last.final_cost,
                " on ", map.observations.size(), " of ", observations, " observations (", found,
                " found by projection)");
    for (std::size_t c = 0; c < cameras; ++c) graph_.set_pose(keyframes_[map.cams[c]].vertex, map.poses[c]);
    for (std::size_t c = 0; c < cameras; ++c) {
      const KeyframeId k = map.cams[c];
      const EdgeId edge = tracking_edge_[k];
      const KeyframeId p = tracking_parent_[k];
      if (edge == invalid_id<EdgeId> || p == invalid_id<KeyframeId> || map.cam_of[p] == MapBundle::npos) continue;
      graph_.set_measurement(edge, map.poses[map.cam_of[p]].between(map.poses[c]));
    }
    // The pass's consistent associations become the keyframes' own: a feature it found on a
    // landmark (across a loop, or by projection) observes that landmark from now on, and the
    // landmarks a loop joined carry one id, so the saved map and a continued run hold the map
    // the refinement made, not the front-end's pairs. Points stay with the features that
    // triangulated them (a found feature observes its landmark without a point of its own, as
    // Keyframe::landmarks allows): the relocalizer pools the keyframes' points and measured
    // worse with found ones among them (docs/benchmarks.md). Only associations within
    // `pnp_reprojection_px` of the refined map are taken (the refinement itself tolerates twice
    // that); the others keep what the front-end gave them, except that a keyframe sees a
    // landmark once: another of its features on a landmark it now observes (two of the
    // front-end's landmarks a loop joined) gives that landmark up.
    std::vector<LandmarkId> landmark_of(map.points.size(), invalid_id<LandmarkId>);
    for (const auto& [root, point] : map.point_of) landmark_of[point] = root;
    std::vector<std::unordered_map<LandmarkId, std::size_t>> observed(cameras);  // root -> feature
    for (std::size_t k = 0; k < map.observations.size(); ++k) {
      if (!refined.last.inlier[k]) continue;
      const auto& v = map.views[map.observation_view[refined.kept[k]]];
      Keyframe& kf = keyframes_[map.cams[v.cam]];
      LandmarkId& id = kf.landmarks[v.feature];
      const Vector3 point = map.poses[v.cam].inverse() * map.points[v.point];
      const bool gained = id == invalid_id<LandmarkId>;
      if (!gained) kf.points[v.feature] = point;
      if (!(point.z() > 0.0)) continue;
      const Vector2 error = point.head<2>() / point.z() - kf.features.normalized[v.feature];
      if (bundle.focal * error.norm() > options_.pnp_reprojection_px) continue;
      if (gained) ++stats_.final_fused_observations;
      id = landmark_of[v.point];
      observed[v.cam].emplace(id, v.feature);
    }
    for (std::size_t c = 0; c < cameras; ++c) {
      if (observed[c].empty()) continue;
      Keyframe& kf = keyframes_[map.cams[c]];
      for (std::size_t f = 0; f < kf.landmarks.size(); ++f) {
        if (kf.landmarks[f] == invalid_id<LandmarkId>) continue;
        const auto it = observed[c].find(map.landmarks.find(kf.landmarks[f]));
        if (it == observed[c].end() || it->second == f) continue;
        kf.landmarks[f] = invalid_id<LandmarkId>;
        kf.points[f] = Vector3::Constant(std::numeric_limits<double>::quiet_NaN());
      }
    }
    return true;
  }

  /// The frames between keyframes kept the pose they were tracked with, relative to their
  /// keyframe: each is posed again on the refined landmarks it matched.
  void repose_frames_locked(MapBundle& map) {
    PoseRefinementOptions refine;
    refine.focal = std::max(camera_.fx(), camera_.fy());
    refine.huber_px = options_.pnp_reprojection_px / 1.5;
    refine.outlier_px = options_.pnp_reprojection_px;
    std::vector<Vector3> world;
    std::vector<Vector2> observed;
    for (std::size_t f = 0; f < frame_tracks_.size() && f < frames_.size(); ++f) {
      const FrameTrack& track = frame_tracks_[f];
      FrameRecord& record = frames_[f];
      // A frame promoted to a keyframe since has another reference.
      if (track.matches.empty() || record.reference != track.reference) continue;
      const std::size_t cam = map.cam_of[track.reference];
      if (cam == MapBundle::npos) continue;
      const Keyframe& kf = keyframes_[track.reference];
      world.clear();
      observed.clear();
      for (const FrameMatch& m : track.matches) {
        if (m.keyframe_feature >= kf.landmarks.size()) continue;
        const LandmarkId id = kf.landmarks[m.keyframe_feature];
        if (id == invalid_id<LandmarkId>) continue;
        const std::size_t point = map.point(id);
        if (point == MapBundle::npos) continue;
        world.push_back(map.points[point]);
        observed.emplace_back(m.normalized.x(), m.normalized.y());
      }
      if (world.size() < static_cast<std::size_t>(options_.pnp_min_inliers)) continue;
      const PoseRefinementReport posed =
          refine_camera_pose(map.poses[cam] * record.reference_to_frame, world, observed, {}, refine);
      if (!posed.ok || posed.inlier_count < static_cast<std::size_t>(options_.pnp_min_inliers)) continue;
      record.reference_to_frame = map.poses[cam].inverse() * posed.camera_to_world;
      ++stats_.final_reposed_frames;
    }
  }

  /// What a frame between keyframes matched of its reference keyframe's points, for the final
  /// refinement to pose it again (kept only while that refinement is on).
  void remember_frame_track(const FrameRecord& record, const PairEstimate& tracking) {
    if (options_.final_refinement_iterations <= 0 || tracking.points_b.empty()) return;
    if (frame_tracks_.size() <= record.id) frame_tracks_.resize(record.id + 1);
    FrameTrack& track = frame_tracks_[record.id];
    track.reference = record.reference;
    track.matches.clear();
    for (const PairPoint& p : tracking.points_b) {
      const auto fb = static_cast<std::size_t>(p.feature_b);
      if (fb >= current_.normalized.size()) continue;
      const Vector2& uv = current_.normalized[fb];
      track.matches.push_back({static_cast<std::uint32_t>(p.feature_a),
                               Eigen::Vector2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()))});
    }
  }

  // ---------------------------------------------------------------------------------------
  // Loop closures

  struct LoopMatches {
    EdgeId edge;
    KeyframeId target, keyframe;
    std::vector<std::pair<int, int>> features;  ///< (target's feature, keyframe's feature)
  };

  struct LoopEstimate {
    KeyframeId candidate;
    PairEstimate estimate;
  };

  /// Top-k place-recognition hits at least `loop_min_index_gap` keyframes back, verified by the
  /// two-view check with the lax threshold; best (most inliers) first.
  std::vector<LoopEstimate> find_loops(const Keyframe& kf) {
    loops_tried_last_ = 0;
    std::vector<LoopEstimate> loops;
    if (kf.id < options_.loop_min_index_gap) return loops;
    const KeyframeId newest_allowed = kf.id - options_.loop_min_index_gap;
    const auto candidates = place_.query(kf.features, options_.loop_candidates, newest_allowed);
    for (const auto& candidate : candidates) {
      if (candidate.id > newest_allowed || candidate.id >= keyframes_.size()) continue;
      ++loops_tried_last_;
      const Keyframe& target = keyframes_[candidate.id];
      PairEstimate estimate = estimate_pair(target, kf.features, options_.loop_min_inliers,
                                            reference_scale_of(target.id), PairRole::loop);
      if (!estimate.ok) continue;
      if (estimate.low_parallax && !pose_same_place_loop(target, kf, estimate)) continue;
      loops.push_back({candidate.id, std::move(estimate)});
    }
    std::stable_sort(loops.begin(), loops.end(), [](const LoopEstimate& a, const LoopEstimate& b) {
      return a.estimate.inliers > b.estimate.inliers;
    });
    return loops;
  }

  /// A loop pair without parallax is a loop at about the same place, yet the view may have
  /// turned by tens of degrees: it is posed by PnP on the target's points where PnP finds a
  /// pose, else by the turn that explains the matches (rotation only). Without either it is no
  /// loop: an identity pose would pull the two views' orientations together.
  bool pose_same_place_loop(const Keyframe& target, const Keyframe& kf, PairEstimate& estimate) {
    // refine_with_pnp leaves the estimate as it was when it finds no pose.
    if (options_.edge_scale == EdgeScale::propagated &&
        target.point_count() >= static_cast<std::size_t>(options_.pnp_min_inliers) &&
        refine_with_pnp(target, kf.features, estimate))
      return true;
    if (!estimate.turn) return false;
    estimate.relative = SE3(*estimate.turn, Vector3::Zero());
    log_message(LogLevel::debug, "loop ", target.id, " -> ", kf.id, " at the same place: a turn of ",
                estimate.turn->log().norm() * 180.0 / 3.14159265358979323846, " deg explains ",
                estimate.turn_inliers, " matches");
    return true;
  }

  void add_loop_edges(Keyframe& kf, const std::vector<LoopEstimate>& loops) {
    const std::vector<double> drift = options_.edge_scale == EdgeScale::propagated &&
                                              options_.correct_scale_drift
                                          ? correct_scale_drift(kf, loops)
                                          : std::vector<double>();
    for (const LoopEstimate& loop : loops) {
      SE3 measurement = loop.estimate.relative;
      if (!drift.empty())
        measurement.translation() *= drift[keyframes_[loop.candidate].vertex];
      Matrix6 information = edge_information(loop.estimate.inliers, loop.estimate.features);
      if (options_.edge_scale == EdgeScale::propagated) {
        if (!loop.estimate.scale_known) {
          // The target has no points to carry the scale: trust the loop's rotation only.
          information.topLeftCorner<3, 3>() *= 1e-4;
        } else {
          measurement = align_scales(kf, loop, measurement);
        }
      }
      std::lock_guard lock(graph_mutex_);
      const EdgeId edge = graph_.add_edge(EdgeKind::loop, keyframes_[loop.candidate].vertex, kf.vertex, measurement,
                      information, Switch{1.0, options_.switch_prior_information});
      LoopMatches& matches = loop_matches_.emplace_back();
      matches.edge = edge;
      matches.target = loop.candidate;
      matches.keyframe = kf.id;
      if (!loop.estimate.from_pnp && loop.estimate.low_parallax) {
        // A loop posed by its turn carries no points: its matches themselves say which features
        // see the same landmarks.
        matches.features = loop.estimate.turn_matches;
      } else {
        for (const PairPoint& p : loop.estimate.points_b) matches.features.emplace_back(p.feature_a, p.feature_b);
      }
      ++new_edges_;
      ++stats_.loops_accepted;
      if (log_enabled(LogLevel::debug))
        log_message(LogLevel::debug, "loop edge ", loop.candidate, " -> ", kf.id, ": s ", loop.estimate.inliers,
                    loop.estimate.low_parallax ? " low-parallax" : "", loop.estimate.from_pnp ? " pnp" : "",
                    loop.estimate.scale_known ? "" : " rotation only", ", turn ",
                    measurement.so3().log().norm() * 180.0 / 3.14159265358979323846, " deg, submaps ",
                    keyframes_[loop.candidate].submap, " and ", kf.submap);
    }
  }

  /// (point at the target's scale) / (same point at the new keyframe's scale), over the points
  /// the loop pair and the new keyframe share; nothing with fewer than `min_count`.
  std::optional<double> loop_scale_factor(const Keyframe& kf, const LoopEstimate& loop,
                                          std::size_t min_count) {
    ratios_.clear();
    for (const PairPoint& p : loop.estimate.points_b)
      if (kf.has_point(static_cast<std::size_t>(p.feature_b)))
        ratios_.push_back(p.point.norm() / kf.points[static_cast<std::size_t>(p.feature_b)].norm());
    return median_ratio(ratios_, min_count);
  }

  /// Loops of the new keyframe that stay inside its component measure the chain's scale drift.
  /// Where at least two of them, each on twice `min_scale_points` points, agree within
  /// `scale_drift_tolerance` on a drift beyond it, the drift is spread over the chain
  /// (system/scale_drift.hpp). Returns the factor applied per vertex, or nothing.
  std::vector<double> correct_scale_drift(Keyframe& kf, const std::vector<LoopEstimate>& loops) {
    std::lock_guard lock(graph_mutex_);
    const std::vector<std::size_t> components = vertex_components_locked();
    drift_factors_.clear();
    const LoopEstimate* best = nullptr;
    for (const LoopEstimate& loop : loops) {
      if (!loop.estimate.scale_known ||
          components[keyframes_[loop.candidate].vertex] != components[kf.vertex])
        continue;
      if (const auto f = loop_scale_factor(kf, loop, 2 * options_.min_scale_points)) {
        drift_factors_.push_back(*f);
        if (!best) best = &loop;
      }
    }
    if (drift_factors_.size() < 2) return {};
    const auto [low, high] = std::minmax_element(drift_factors_.begin(), drift_factors_.end());
    const double agreement = std::log1p(options_.scale_drift_tolerance);
    if (std::log(*high / *low) > agreement) return {};
    const double log_factor = std::log(*median_ratio(drift_factors_, 2));
    if (std::abs(log_factor) <= agreement) return {};
    ScaleDriftCorrection correction = solve_scale_drift(
        graph_, components, {keyframes_[best->candidate].vertex, kf.vertex, log_factor},
        options_.scale_drift_loop_weight, options_.switch_off_threshold);
    rescale_vertices_locked(correction.factor, graph_.vertex(correction.anchor).pose.translation());
    ++stats_.scale_drift_corrections;
    return std::move(correction.factor);
  }

  /// When a loop joins two components that were never merged, their scales differ: rescale the
  /// smaller one so that both agree, using the points the new keyframe and the loop pair share.
  /// Returns the loop measurement at the scale that holds afterwards.
  SE3 align_scales(Keyframe& kf, const LoopEstimate& loop, const SE3& measurement) {
    std::lock_guard lock(graph_mutex_);
    const std::vector<std::size_t> components = vertex_components_locked();
    const VertexId target_vertex = keyframes_[loop.candidate].vertex;
    if (components[kf.vertex] == components[target_vertex]) return measurement;
    const auto factor = loop_scale_factor(kf, loop, options_.min_scale_points);
    if (!factor) return measurement;
    std::size_t own_size = 0, target_size = 0;
    for (std::size_t c : components) {
      own_size += c == components[kf.vertex] ? 1 : 0;
      target_size += c == components[target_vertex] ? 1 : 0;
    }
    const bool own_rescaled = own_size <= target_size;
    const std::size_t rescaled = own_rescaled ? components[kf.vertex] : components[target_vertex];
    std::vector<double> factors(graph_.vertex_count(), 1.0);
    for (std::size_t v = 0; v < factors.size(); ++v)
      if (components[v] == rescaled) factors[v] = own_rescaled ? *factor : 1.0 / *factor;
    rescale_vertices_locked(factors, Vector3::Zero());
    ++stats_.submap_rescales;
    return own_rescaled ? measurement : SE3(measurement.so3(), measurement.translation() / *factor);
  }

  /// Multiplies the lengths around each vertex v by factors[v] (1 leaves them): positions along
  /// the tracking chains (a chain's root scales about `centre`), edge measurements by the
  /// geometric mean of their ends' factors, keyframe points, frame offsets.
  void rescale_vertices_locked(const std::vector<double>& factors, const Vector3& centre) {
    ++rescale_epoch_;
    old_positions_.clear();
    for (const Vertex& v : graph_.vertices()) old_positions_.push_back(v.pose.translation());
    for (const Vertex& v : graph_.vertices()) {
      const VertexId parent = v.id < parent_of_vertex_.size() ? parent_of_vertex_[v.id]
                                                              : invalid_id<VertexId>;
      SE3 pose = v.pose;
      if (parent != invalid_id<VertexId> && parent < v.id) {
        const double f = std::sqrt(factors[parent] * factors[v.id]);
        pose.translation() = graph_.vertex(parent).pose.translation() +
                             f * (old_positions_[v.id] - old_positions_[parent]);
      } else {
        pose.translation() = centre + factors[v.id] * (old_positions_[v.id] - centre);
      }
      if (pose.translation() != v.pose.translation()) graph_.set_pose(v.id, pose);
    }
    for (const Edge& e : graph_.edges()) {
      const double f = std::sqrt(factors[e.from] * factors[e.to]);
      if (f == 1.0) continue;
      SE3 z = e.measurement;
      z.translation() *= f;
      graph_.set_measurement(e.id, z);
    }
    for (Keyframe& kf : keyframes_) {
      const double f = factors[kf.vertex];
      if (f == 1.0) continue;
      for (Vector3& p : kf.points) p *= f;
      last_edge_scale_[kf.id] *= f;
    }
    for (FrameRecord& record : frames_)
      if (record.reference != invalid_id<KeyframeId>)
        record.reference_to_frame.translation() *= factors[keyframes_[record.reference].vertex];
    if (last_tracked_.valid)
      last_tracked_.estimate.relative.translation() *= factors[keyframes_[reference_].vertex];
    if (motion_.valid) motion_.velocity.translation() *= factors[keyframes_[reference_].vertex];
  }

  /// Union-find over tracking edges and switched-on loop edges, labels indexed by vertex id.
  std::vector<std::size_t> vertex_components_locked() const {
    DisjointSets<std::size_t> sets(graph_.vertex_count());
    for (const Edge& e : graph_.edges())
      if (!(e.kind == EdgeKind::loop && e.switch_ && e.switch_->value < options_.switch_off_threshold))
        sets.unite(e.from, e.to);
    return sets.labels();
  }

  // ---------------------------------------------------------------------------------------
  // Back-end

  SE3 frame_pose_locked(const FrameRecord& record) const {
    const Keyframe& kf = keyframes_[record.reference];
    const SE3& reference_pose = graph_.vertex(kf.vertex).pose;
    if (!record.interpolated) return reference_pose * record.reference_to_frame;
    const KeyframeId next = record.reference + 1;
    if (next >= keyframes_.size() || parent_of_vertex_[keyframes_[next].vertex] != kf.vertex)
      return reference_pose * record.reference_to_frame;
    const Keyframe& after = keyframes_[next];
    const double span = after.timestamp - kf.timestamp;
    const double alpha = span > 0.0 ? (record.timestamp - kf.timestamp) / span : 0.0;
    const SE3 step = reference_pose.between(graph_.vertex(after.vertex).pose);
    // The rotation was measured (the turn, or the two views' rotation): only the length was not.
    const SE3 interpolated = SE3::exp(std::clamp(alpha, 0.0, 1.0) * step.log());
    return reference_pose * SE3(record.reference_to_frame.so3(), interpolated.translation());
  }

  SE3 vertex_pose_unlocked(VertexId id) const {
    std::lock_guard lock(graph_mutex_);
    return graph_.vertex(id).pose;
  }
  SE3 keyframe_pose_unlocked(KeyframeId id) const { return vertex_pose_unlocked(keyframes_[id].vertex); }

  bool regular_due() const {
    std::lock_guard lock(graph_mutex_);
    return new_edges_ >= options_.regular_optimization_edges;
  }

  /// Every T_e new edges: optimize, discard, and feed S_nv to the end-condition.
  void regular_optimization() {
    if (options_.synchronous) {
      std::lock_guard lock(graph_mutex_);
      run_regular_locked();
      return;
    }
    {
      std::lock_guard lock(graph_mutex_);
      regular_requested_ = true;
    }
    work_ready_.notify_one();
  }

  void run_regular_locked() {
    optimize_locked(options_.regular_iterations);
    finish_regular_locked();
  }

  /// After a regular optimization: discard, and feed S_nv to the end-condition.
  void finish_regular_locked() {
    discard_locked();
    std::size_t new_active = 0;
    for (const Vertex& v : graph_.vertices())
      if (v.id >= vertices_at_last_regular_ && v.active) ++new_active;
    end_condition_.record(new_active);
    vertices_at_last_regular_ = graph_.vertex_count();
    new_edges_ = 0;
    ++stats_.regular_optimizations;
  }

  /// The loop edges keep the switchable rule with their own switch prior. The staged default of
  /// SolveOptions classifies a loop by a χ² test of its residual, which needs information that
  /// describes the noise; Ω = information_scale·s/n does not (its residuals are far below any
  /// quantile), so staged accepts every loop here, including the wrong ones the switchable
  /// solve weighs down (docs/solver.md, "Wrong loops inside the System").
  static SolveOptions solve_options_for(int iterations) {
    SolveOptions solve_options;
    solve_options.max_iterations = iterations;
    solve_options.loop_robustness = LoopRobustness::switchable;
    return solve_options;
  }

  void optimize_locked(int iterations) {
    if (graph_.edge_count() == 0) return;
    const auto started = std::chrono::steady_clock::now();
    solver_.solve(graph_, solve_options_for(iterations));
    stats_.optimization_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }

  /// The paper's rule: vertices whose edges are all switched off are discarded, except the
  /// newest keyframe, which may still receive its edges.
  void discard_locked() {
    graph_.discard_inactive(options_.switch_off_threshold);
    if (!keyframes_.empty()) graph_.set_active(keyframes_[reference_].vertex, true);
  }

  // Free-time worker: optimizes a snapshot while the front-end is idle and writes it back.
  void worker_loop() {
    std::unique_lock lock(graph_mutex_);
    while (!stop_) {
      work_ready_.wait_for(lock, std::chrono::milliseconds(20));
      if (stop_) break;
      const bool regular = regular_requested_;
      const bool idle = !busy_.load();
      if (!regular && !(idle && graph_version() != optimized_version_)) continue;
      regular_requested_ = false;
      PoseGraph snapshot = graph_;
      const std::size_t snapshot_version = graph_version();
      const std::size_t snapshot_epoch = rescale_epoch_;
      const int iterations = regular ? options_.regular_iterations : options_.free_time_iterations;
      lock.unlock();
      const auto started = std::chrono::steady_clock::now();
      if (snapshot.edge_count() > 0) solver_.solve(snapshot, solve_options_for(iterations));
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      lock.lock();
      stats_.optimization_seconds += seconds;
      if (rescale_epoch_ != snapshot_epoch) {  // scales changed under us: redo later
        regular_requested_ = regular_requested_ || regular;
        continue;
      }
      write_back_locked(snapshot);
      optimized_version_ = snapshot_version;
      if (regular) {
        finish_regular_locked();
      } else {
        ++stats_.free_time_optimizations;
      }
    }
  }

  std::size_t graph_version() const { return graph_.vertex_count() * 1000003u + graph_.edge_count(); }

  /// Copies optimized poses and switches back; vertices added after the snapshot move with the
  /// correction of their tracking parent.
  void write_back_locked(const PoseGraph& snapshot) {
    const std::size_t known = snapshot.vertex_count();
    std::vector<SE3> correction(graph_.vertex_count());
    for (const Vertex& v : snapshot.vertices()) {
      correction[v.id] = v.pose * graph_.vertex(v.id).pose.inverse();
      graph_.set_pose(v.id, v.pose);
      graph_.set_active(v.id, v.active);
    }
    for (VertexId id = known; id < graph_.vertex_count(); ++id) {
      const VertexId parent = id < parent_of_vertex_.size() ? parent_of_vertex_[id] : invalid_id<VertexId>;
      if (parent == invalid_id<VertexId>) continue;
      correction[id] = correction[parent];
      graph_.set_pose(id, correction[id] * graph_.vertex(id).pose);
    }
    for (const Edge& e : snapshot.edges())
      if (e.switch_) graph_.set_switch_value(e.id, e.switch_->value);
  }

  void stop_worker() {
    {
      std::lock_guard lock(graph_mutex_);
      stop_ = true;
    }
    work_ready_.notify_all();
    if (worker_.joinable()) worker_.join();
  }

  // ---------------------------------------------------------------------------------------

  struct LastTracked {
    bool valid = false;
    std::size_t record_index = 0;
    double timestamp = 0.0;
    Features features;
    PairEstimate estimate;
    cv::Mat image;
  };

  Camera camera_;
  SystemOptions options_;
  PlaceRecognizer place_;
  Detector detector_;
  Matcher matcher_;
  Solver solver_;
  TwoView two_view_;

  std::vector<Keyframe> keyframes_;
  std::vector<FrameRecord> frames_;
  std::vector<double> last_edge_scale_;     ///< per keyframe: length of the edge that made it
  std::vector<VertexId> parent_of_vertex_;  ///< tracking parent per vertex
  std::vector<KeyframeId> tracking_parent_;  ///< per keyframe: the keyframe it was tracked from
  double current_timestamp_ = 0.0;            ///< of the frame being processed
  std::vector<EdgeId> tracking_edge_;        ///< per keyframe: its tracking edge
  LandmarkId next_landmark_ = 0;
  KeyframeId reference_ = 0;
  int reference_best_inliers_ = 0;  ///< best s of a frame tracked from the reference keyframe
  LastTracked last_tracked_;
  SystemStatistics stats_;

  // Reused buffers.
  cv::Mat gray_;
  Features current_;
  std::vector<Match> matches_;
  std::vector<double> ratios_;
  std::vector<double> drift_factors_;   ///< correct_scale_drift's scratch
  std::vector<Vector3> old_positions_;  ///< rescale_vertices_locked's scratch
  std::vector<cv::Point3f> pnp_object_;
  std::vector<cv::Point2f> pnp_image_;
  detail::PnpScratch<cv::Point3f, cv::Point2f> pnp_scratch_;
  std::size_t loops_tried_last_ = 0;
  std::vector<LoopMatches> loop_matches_;
  struct FrameMatch {
    std::uint32_t keyframe_feature;
    Eigen::Vector2f normalized;  ///< the frame's feature
  };
  struct FrameTrack {
    KeyframeId reference = invalid_id<KeyframeId>;
    std::vector<FrameMatch> matches;
  };
  std::vector<FrameTrack> frame_tracks_;  ///< per frame id; empty for keyframes and frames without points
  std::vector<KeyframeId> window_;
  std::unordered_map<LandmarkId, std::size_t> landmark_index_;
  std::vector<Vector3> ba_points_;
  std::vector<SE3> ba_poses_;
  std::vector<char> ba_fixed_;
  std::vector<BundleObservation> ba_observations_;
  std::vector<std::size_t> observation_feature_;  ///< per observation: the feature of its keyframe
  struct MotionModel {
    bool valid = false;
    SE3 velocity;  ///< T_previous_current of the last two frames
  };
  MotionModel motion_;
  double descriptor_ceiling_ = 0.0;  ///< the largest distance of the matcher's last matches
  LocalMap local_map_;
  std::unordered_map<LandmarkId, std::size_t> local_map_index_;
  std::unordered_map<LandmarkId, LandmarkTally> landmark_tally_;
  std::vector<const Keyframe*> local_keyframes_;
  std::vector<SE3> local_poses_;
  FeatureGrid feature_grid_;
  std::vector<Vector2> map_pixels_;
  std::vector<Match> map_matches_;
  std::vector<Vector3> map_world_;
  std::vector<Vector2> map_observed_;
  std::vector<char> found_rows_;
  std::vector<LandmarkId> adopted_;

  // Guarded by graph_mutex_.
  mutable std::mutex graph_mutex_;
  PoseGraph graph_;
  std::size_t new_edges_ = 0;
  std::size_t vertices_at_last_regular_ = 0;
  std::size_t rescale_epoch_ = 0;
  std::size_t optimized_version_ = 0;
  bool regular_requested_ = false;
  bool stop_ = false;
  EndCondition end_condition_;

  std::atomic<bool> busy_{false};
  std::condition_variable work_ready_;
  std::thread worker_;
};

}  // namespace subslam

// A program that uses System<DefaultPolicies> in many translation units can compile it once:
// SUBSLAM_EXTERN_DEFAULT_SYSTEM defined in every unit, `template class
// subslam::System<subslam::DefaultPolicies>;` in one (the project's own binaries do:
// cmake/default_system.cpp, docs/reliability.md "CI time").
#ifdef SUBSLAM_EXTERN_DEFAULT_SYSTEM
extern template class subslam::System<subslam::DefaultPolicies>;
#endif
