#pragma once
// Relocalization of independent images against a fixed map, the "kidnapped" experiment of the
// paper (section VI, "Relocalization"): no tracking, a larger k, loop edges only.
//
// For one image: the top-k′ place-recognition hits among the map's active keyframes; each is
// verified by the two-view check with the lax threshold (SystemOptions::loop_min_inliers); the
// verified pairs become switchable edges from their fixed keyframes to one new vertex, and only
// that vertex (and the switches) is solved. Beyond the paper, when the map's edges carry scale
// (EdgeScale::propagated), the pose is also estimated by PnP against the verified keyframes'
// triangulated points, and the estimate that more of those points agree with is kept. Only the
// hits in the merged component of the best-verified keyframe take part, since separate
// components have separate scales and frames.
//
// Returns the pose with its evidence (edges with inliers and switch values, PnP inliers, the
// number of points that agree), or `RelocalizationStatus::not_localized` when no hit verifies.
// The map is never changed. Not thread-safe (buffers are reused); one Relocalizer per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "subslam/core/error.hpp"
#include "subslam/features/two_view.hpp"
#include "subslam/graph/pose_graph.hpp"
#include "subslam/policies.hpp"
#include "subslam/system/detail/pnp.hpp"
#include "subslam/system/map.hpp"
#include "subslam/system/scale.hpp"

namespace subslam {

struct RelocalizerOptions {
  /// k′: place-recognition hits verified per image (the paper takes k larger than when mapping).
  std::size_t candidates = 8;
  /// Lax threshold on s; 0 takes the map's SystemOptions::loop_min_inliers.
  int min_inliers = 0;
  /// Also estimate the pose by PnP on the keyframes' points (maps with EdgeScale::propagated).
  bool use_pnp = true;
  int solver_iterations = 10;
  std::uint64_t seed = 0x5eed;  ///< PnP RANSAC

  void validate() const {
    if (candidates < 1) throw Error(ErrorKind::invalid_argument, "RelocalizerOptions: candidates must be >= 1");
    if (min_inliers != 0 && min_inliers < 8)
      throw Error(ErrorKind::invalid_argument, "RelocalizerOptions: min_inliers must be 0 (the map's) or >= 8");
    if (solver_iterations < 1)
      throw Error(ErrorKind::invalid_argument, "RelocalizerOptions: solver_iterations must be >= 1");
  }
};

enum class RelocalizationStatus { localized, not_localized };
enum class RelocalizationSource { none, graph, pnp };

constexpr std::string_view to_string(RelocalizationSource source) noexcept {
  switch (source) {
    case RelocalizationSource::none: return "none";
    case RelocalizationSource::graph: return "graph";
    case RelocalizationSource::pnp: return "pnp";
  }
  return "unknown";
}

/// One verified place-recognition hit: an edge from a fixed keyframe to the image.
struct RelocalizationEdge {
  KeyframeId keyframe = invalid_id<KeyframeId>;
  int inliers = 0;            ///< s of the two-view check
  SE3 relative;               ///< T_keyframe_image at the keyframe's scale
  bool scale_known = false;   ///< the translation's length came from the keyframe's points
  double switch_value = 1.0;  ///< after the solve
};

struct Relocalization {
  RelocalizationStatus status = RelocalizationStatus::not_localized;
  SE3 pose;  ///< camera-to-world, in the map's frame
  RelocalizationSource source = RelocalizationSource::none;
  std::vector<RelocalizationEdge> edges;
  std::size_t candidates_tried = 0;
  int pnp_inliers = 0;   ///< inliers of the PnP estimate (0 when there was none)
  int support = 0;       ///< keyframe points that reproject within the threshold at `pose`
  SubmapId submap = invalid_id<SubmapId>;  ///< of the best-verified keyframe

  bool localized() const { return status == RelocalizationStatus::localized; }
  explicit operator bool() const { return localized(); }
};

template <SystemPolicies Policies = DefaultPolicies>
class Relocalizer : public PolicyTypes<Policies> {
  using Types = PolicyTypes<Policies>;

 public:
  using typename Types::Detector, typename Types::Matcher, typename Types::PlaceRecognizer,
      typename Types::Solver;

  /// Fills `place_recognizer` with the map's active keyframes. Throws Error(invalid_argument)
  /// for an empty or inconsistent map, Error(version_mismatch) when the recognizer's vocabulary
  /// is not the map's.
  Relocalizer(std::shared_ptr<const Map> map, PlaceRecognizer place_recognizer,
              const RelocalizerOptions& options = {}, Detector detector = Detector(),
              Matcher matcher = Matcher(), Solver solver = Solver(), TwoView two_view = TwoView())
      : map_(std::move(map)),
        options_((options.validate(), options)),
        place_(std::move(place_recognizer)),
        detector_(std::move(detector)),
        matcher_(std::move(matcher)),
        solver_(std::move(solver)),
        two_view_(std::move(two_view)) {
    if (!map_ || map_->empty()) throw Error(ErrorKind::invalid_argument, "Relocalizer: the map is empty");
    if (const std::string why = map_->problem(); !why.empty())
      throw Error(ErrorKind::invalid_argument, "Relocalizer: inconsistent map: " + why);
    check_map_descriptors<Detector>(*map_, "Relocalizer");
    detail::check_vocabulary_descriptors<Detector>(place_, "Relocalizer");
    if constexpr (requires { place_.vocabulary().checksum(); }) {
      if (place_.vocabulary().checksum() != map_->vocabulary_checksum)
        throw Error(ErrorKind::version_mismatch,
                    "Relocalizer: the place recognizer's vocabulary is not the map's");
    }
    min_inliers_ = options_.min_inliers > 0 ? options_.min_inliers : map_->options.loop_min_inliers;
    for (const Keyframe& kf : map_->keyframes)
      if (map_->keyframe_active(kf.id)) place_.add(kf.id, kf.features);
    component_of_submap_ = map_->graph.component_labels(map_->options.switch_off_threshold);
  }

  const Map& map() const { return *map_; }
  const RelocalizerOptions& options() const { return options_; }

  /// Localizes one image (8-bit gray or BGR of the map camera's size).
  Relocalization localize(const cv::Mat& image) {
    const Camera& camera = map_->camera;
    if (image.empty() || image.cols != camera.width() || image.rows != camera.height() ||
        image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
      throw Error(ErrorKind::invalid_argument,
                  "Relocalizer::localize: the image must be 8-bit gray or BGR of the camera's size");
    if (image.channels() == 3) {
      cv::cvtColor(image, gray_, cv::COLOR_BGR2GRAY);
    } else {
      gray_ = image;
    }
    detector_.detect(gray_, camera, features_);
    return localize(features_);
  }

  /// Localizes an image from its features (detected with the map's camera).
  Relocalization localize(const Features& query) {
    Relocalization result;
    verify_candidates(query, result);
    if (verified_.empty()) return result;
    const Verified& best = verified_.front();
    const Map& map = *map_;
    result.submap = map.keyframes[best.keyframe].submap;
    const SubmapId component = component_of_submap_[result.submap];
    std::erase_if(verified_, [&](const Verified& v) {
      return component_of_submap_[map.keyframes[v.keyframe].submap] != component;
    });

    const SE3 graph_pose = solve_graph(result);
    result.status = RelocalizationStatus::localized;
    result.pose = graph_pose;
    result.source = RelocalizationSource::graph;
    if (map.options.edge_scale != EdgeScale::propagated || !options_.use_pnp) return result;

    pool_points(query);
    result.support = support(graph_pose);
    if (const std::optional<SE3> pnp_pose = solve_pnp(result.pnp_inliers)) {
      const int pnp_support = support(*pnp_pose);
      if (pnp_support > result.support) {
        result.pose = *pnp_pose;
        result.source = RelocalizationSource::pnp;
        result.support = pnp_support;
      }
    }
    return result;
  }

 private:
  struct Verified {
    KeyframeId keyframe;
    int inliers;
    int features;
    SE3 relative;
    bool scale_known;
    std::vector<Match> matches;
  };

  void verify_candidates(const Features& query, Relocalization& result) {
    const Map& map = *map_;
    verified_.clear();
    const auto candidates = place_.query(query, options_.candidates, map.keyframes.size() - 1);
    for (const PlaceCandidate& candidate : candidates) {
      if (candidate.id >= map.keyframes.size()) continue;
      const Keyframe& kf = map.keyframes[candidate.id];
      ++result.candidates_tried;
      matcher_.match(kf.features, query, matches_);
      if (static_cast<int>(matches_.size()) < min_inliers_) continue;
      const TwoViewResult two = two_view_.estimate(kf.features, query, matches_, map.camera);
      Verified v{kf.id, 0, std::max(1, static_cast<int>(std::min(kf.features.size(), query.size()))),
                 SE3(), true, {}};
      if (!two.ok) {
        // About the same viewpoint (no parallax): the keyframe's position, turned by the turn
        // that explains the matches (the view may have turned far); without one, no estimate.
        if (two.reason != TwoViewFailure::no_parallax || two.relative.rotation_inliers < min_inliers_)
          continue;
        v.inliers = two.relative.rotation_inliers;
        v.relative = two.relative.pose;
      } else {
        const RelativePose& rel = two.relative;
        if (rel.inlier_count < min_inliers_) continue;
        v.inliers = rel.inlier_count;
        v.features = std::max(1, rel.feature_count);
        double scale = 1.0;
        if (map.options.edge_scale == EdgeScale::propagated) {
          ratios_.clear();
          for (std::size_t i = 0; i < rel.points.size(); ++i) {
            const auto feature = static_cast<std::size_t>(matches_[static_cast<std::size_t>(rel.point_match[i])].query);
            if (kf.has_point(feature)) ratios_.push_back(kf.points[feature].norm() / rel.points[i].norm());
          }
          const auto measured = median_ratio(ratios_, map.options.min_scale_points);
          v.scale_known = measured.has_value();
          scale = measured ? *measured : map.edge_scales[kf.id];
        }
        if (rel.rotation_only) scale = 0.0;
        v.relative = SE3(rel.pose.so3(), rel.pose.translation() * scale);
      }
      v.matches = matches_;
      verified_.push_back(std::move(v));
    }
    std::stable_sort(verified_.begin(), verified_.end(),
                     [](const Verified& a, const Verified& b) { return a.inliers > b.inliers; });
  }

  /// The new vertex against the fixed verified keyframes, switches on every edge.
  SE3 solve_graph(Relocalization& result) {
    const Map& map = *map_;
    const SystemOptions& o = map.options;
    PoseGraph graph;
    const SubmapId submap = graph.new_submap();
    const Verified& best = verified_.front();
    std::vector<VertexId> fixed;
    for (const Verified& v : verified_) fixed.push_back(graph.add_vertex(map.keyframe_pose(v.keyframe), submap, true));
    const VertexId image = graph.add_vertex(map.keyframe_pose(best.keyframe) * best.relative, submap, false);
    for (std::size_t i = 0; i < verified_.size(); ++i) {
      const Verified& v = verified_[i];
      Matrix6 information = Matrix6::Identity();
      information.bottomRightCorner<3, 3>() *=
          o.information_scale * static_cast<double>(v.inliers) / static_cast<double>(v.features);
      // Without points to carry the scale the translation's length is a guess: trust the rotation.
      if (!v.scale_known) information.topLeftCorner<3, 3>() *= 1e-4;
      graph.add_edge(EdgeKind::loop, fixed[i], image, v.relative, information,
                     Switch{1.0, o.switch_prior_information});
    }
    if (verified_.size() > 1) {
      SolveOptions solve;
      solve.max_iterations = options_.solver_iterations;
      // The system's rule for its loop edges (System::solve_options_for): the staged default's
      // χ² test needs information that describes the noise, which Ω = 100·s/n does not.
      solve.loop_robustness = LoopRobustness::switchable;
      solver_.solve(graph, solve);
    }
    for (std::size_t i = 0; i < verified_.size(); ++i) {
      const Verified& v = verified_[i];
      result.edges.push_back({v.keyframe, v.inliers, v.relative, v.scale_known,
                              graph.edge(i).switch_ ? graph.edge(i).switch_->value : 1.0});
    }
    return graph.vertex(image).pose;
  }

  /// World points of the verified keyframes matched to the image's features (each image
  /// feature once, from the keyframe with most inliers).
  void pool_points(const Features& query) {
    const Map& map = *map_;
    object_.clear();
    pixels_.clear();
    taken_.assign(query.size(), 0);
    for (const Verified& v : verified_) {
      const Keyframe& kf = map.keyframes[v.keyframe];
      const SE3 pose = map.keyframe_pose(v.keyframe);
      for (const Match& m : v.matches) {
        const auto a = static_cast<std::size_t>(m.query), b = static_cast<std::size_t>(m.train);
        if (!kf.has_point(a) || taken_[b]) continue;
        taken_[b] = 1;
        const Vector3 world = pose * kf.points[a];
        object_.emplace_back(world.x(), world.y(), world.z());
        pixels_.emplace_back(query.undistorted[b].x(), query.undistorted[b].y());
      }
    }
  }

  /// Pooled points that reproject within the map's PnP threshold at camera-to-world `pose`.
  int support(const SE3& pose) const {
    const SE3 cam_from_world = pose.inverse();
    const Camera& camera = map_->camera;
    const double limit = map_->options.pnp_reprojection_px;
    int n = 0;
    for (std::size_t i = 0; i < object_.size(); ++i) {
      const Vector3 p = cam_from_world * Vector3(object_[i].x, object_[i].y, object_[i].z);
      if (!(p.z() > 0.0)) continue;
      const double u = camera.fx() * p.x() / p.z() + camera.cx() - pixels_[i].x;
      const double w = camera.fy() * p.y() / p.z() + camera.cy() - pixels_[i].y;
      n += u * u + w * w <= limit * limit ? 1 : 0;
    }
    return n;
  }

  std::optional<SE3> solve_pnp(int& inlier_count) {
    const SystemOptions& o = map_->options;
    detail::PnpSettings settings;
    settings.reprojection_px = o.pnp_reprojection_px;
    settings.min_inliers = o.pnp_min_inliers;
    settings.iterations = 200;
    settings.confidence = 0.999;
    cv::theRNG().state = options_.seed;
    const std::optional<SE3> cam_from_world =
        detail::solve_pnp(object_, pixels_, map_->camera, settings, pnp_scratch_, inlier_count);
    if (!cam_from_world) return std::nullopt;
    return cam_from_world->inverse();
  }

  std::shared_ptr<const Map> map_;
  RelocalizerOptions options_;
  PlaceRecognizer place_;
  Detector detector_;
  Matcher matcher_;
  Solver solver_;
  TwoView two_view_;
  int min_inliers_ = 0;
  std::vector<SubmapId> component_of_submap_;

  // Reused buffers.
  cv::Mat gray_;
  Features features_;
  std::vector<Match> matches_;
  std::vector<double> ratios_;
  std::vector<Verified> verified_;
  std::vector<cv::Point3d> object_;
  std::vector<cv::Point2d> pixels_;
  detail::PnpScratch<cv::Point3d, cv::Point2d> pnp_scratch_;
  std::vector<char> taken_;
};

}  // namespace subslam
