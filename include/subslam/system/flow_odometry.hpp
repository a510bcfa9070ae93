#pragma once
// Monocular visual odometry from corners tracked by optical flow.
//
// Corners (Shi–Tomasi) are followed from frame to frame by pyramidal Lucas–Kanade and kept
// only where the backward flow returns to where they started. A segment starts at the origin;
// once a frame and the segment's first frame share enough tracks with enough parallax, the
// essential matrix between them fixes the first two poses (unit baseline), the tracks are
// triangulated and the frames between are posed by PnP. Every later frame is posed by PnP on
// the tracks that carry a point, new points are triangulated once their rays part by
// `triangulation_min_parallax_deg`, and the newest `window` frames are bundle-adjusted with
// every point they see. A frame that PnP cannot pose is posed from the flow to the previous
// frame (its two-view motion, scaled by the points it sees) when the points agree with it, and
// otherwise starts a new segment.
//
// Why beside the descriptor front-end: where texture is poor and the view moves far between
// frames (the TUM fr3 cabinet at 1.5 Hz, about 6° and 0.145 m a frame), descriptor matches
// chain through three frames for two or three points, optical flow for tens: enough for PnP
// on points that rest on several views, where no single pair of views fixes the pose
// (docs/frontend.md, "Optical-flow odometry").

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/types.hpp"
#include "subslam/solver/bundle_adjustment.hpp"
#include "subslam/system/detail/pnp.hpp"

namespace subslam {

struct FlowOdometryOptions {
  // --- Corners and flow ---
  int max_corners = 2000;            ///< tracks kept alive; new corners fill up to this
  double corner_quality = 0.0003;    ///< Shi–Tomasi quality, relative to the image's best corner
  double corner_min_distance = 10.0; ///< pixels between corners (and from live tracks)
  int flow_window = 41;              ///< Lucas–Kanade window (pixels, odd)
  int flow_levels = 4;               ///< pyramid levels above the image
  double forward_backward_px = 1.0;  ///< a track survives when the backward flow returns this close

  // --- Start of a segment ---
  int min_tracks = 30;                    ///< tracks shared with the segment's first frame
  double init_min_parallax_deg = 3.0;     ///< median parallax of the essential matrix's inliers
  double init_ransac_px = 1.0;            ///< essential-matrix RANSAC threshold

  // --- Tracking ---
  int pnp_min_inliers = 15;
  double reprojection_px = 3.0;           ///< PnP inliers, triangulation and bundle outliers
  double triangulation_min_parallax_deg = 3.0;
  std::size_t window = 10;                ///< newest frames refined by bundle adjustment
  int bundle_iterations = 15;
  /// When PnP fails, pose the frame from the flow to the previous one (the rotation and the
  /// direction of the essential matrix or homography, the length from the points it sees)
  /// before giving the segment up.
  bool two_view_fallback = true;

  void validate() const {
    auto require = [](bool ok, const char* what) {
      if (!ok) throw Error(ErrorKind::invalid_argument, std::string("FlowOdometryOptions: ") + what);
    };
    require(max_corners >= 8, "max_corners must be >= 8");
    require(corner_quality > 0.0 && corner_quality < 1.0, "corner_quality must be in (0, 1)");
    require(corner_min_distance >= 1.0, "corner_min_distance must be >= 1 pixel");
    require(flow_window >= 5 && flow_window % 2 == 1, "flow_window must be odd and >= 5");
    require(flow_levels >= 0 && flow_levels <= 8, "flow_levels must be in [0, 8]");
    require(forward_backward_px > 0.0, "forward_backward_px must be positive");
    require(min_tracks >= 8, "min_tracks must be >= 8 (the essential matrix needs 5, RANSAC more)");
    require(init_min_parallax_deg > 0.0, "init_min_parallax_deg must be positive");
    require(init_ransac_px > 0.0, "init_ransac_px must be positive");
    require(pnp_min_inliers >= 6, "pnp_min_inliers must be >= 6");
    require(reprojection_px > 0.0, "reprojection_px must be positive");
    require(triangulation_min_parallax_deg > 0.0, "triangulation_min_parallax_deg must be positive");
    require(window >= 2, "window must be >= 2 frames");
    require(bundle_iterations >= 0, "bundle_iterations must be >= 0");
  }
};

enum class FlowFrameStatus : std::uint8_t {
  first_frame,   ///< the origin of a new segment (the first frame, or the one after a loss)
  initializing,  ///< not posed yet: too little parallax to the segment's first frame
  initialized,   ///< the essential matrix to the first frame posed the segment's frames
  tracked,       ///< posed by PnP on the tracks' points
  recovered,     ///< too few points for PnP: posed by the flow to the previous frame and the points
  lost,          ///< neither PnP nor the two-view fallback posed it: the origin of a new segment
};

constexpr std::string_view to_string(FlowFrameStatus status) noexcept {
  switch (status) {
    case FlowFrameStatus::first_frame: return "first_frame";
    case FlowFrameStatus::initializing: return "initializing";
    case FlowFrameStatus::initialized: return "initialized";
    case FlowFrameStatus::tracked: return "tracked";
    case FlowFrameStatus::recovered: return "recovered";
    case FlowFrameStatus::lost: return "lost";
  }
  return "unknown";
}

struct FlowFrameResult {
  FlowFrameStatus status = FlowFrameStatus::first_frame;
  std::size_t segment = 0;
  int tracks = 0;   ///< tracks alive after the frame
  int inliers = 0;  ///< PnP inliers (tracked), essential-matrix inliers (initialized), agreeing points (recovered)
  bool posed = false;
  SE3 pose;  ///< T_segment_cam as estimated now (later bundle adjustments may move it)
};

/// The posed frames of one segment, in order; their poses share the segment's frame and scale.
struct FlowSegment {
  std::size_t id = 0;
  std::vector<std::size_t> frames;
};

class FlowOdometry {
 public:
  explicit FlowOdometry(const Camera& camera, const FlowOdometryOptions& options = {})
      : camera_(camera), options_(options) {
    options_.validate();
  }

  /// Tracks `image` (8-bit gray or BGR, the camera's size) from the previous frame and poses it.
  FlowFrameResult process(const cv::Mat& image) {
    if (image.empty()) throw Error(ErrorKind::invalid_argument, "FlowOdometry: empty image");
    if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
      throw Error(ErrorKind::invalid_argument, "FlowOdometry: image must be 8-bit gray or BGR");
    if (image.cols != camera_.width() || image.rows != camera_.height())
      throw Error(ErrorKind::invalid_argument,
                  "FlowOdometry: image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                      ", the camera " + std::to_string(camera_.width()) + "x" + std::to_string(camera_.height()));
    if (image.channels() == 3) {
      cv::cvtColor(image, current_, cv::COLOR_BGR2GRAY);
    } else {
      image.copyTo(current_);
    }
    const int k = static_cast<int>(frames_.size());
    frames_.push_back({});
    // One pyramid per frame, for both flow passes and, as the previous frame, the next frame's.
    cv::buildOpticalFlowPyramid(current_, current_pyramid_, cv::Size(options_.flow_window, options_.flow_window),
                                options_.flow_levels, /*withDerivatives=*/true, cv::BORDER_REFLECT_101,
                                cv::BORDER_CONSTANT, /*tryReuseInputImage=*/false);
    if (k > 0) follow_tracks(k);
    add_corners(k);

    FlowFrameResult result;
    if (k == 0) {
      result = start_segment(k, FlowFrameStatus::first_frame);
    } else if (!initialized_) {
      result = try_initialize(k);
    } else {
      result = track(k);
    }
    forget_old_tracks(k);
    std::swap(previous_, current_);
    std::swap(previous_pyramid_, current_pyramid_);
    result.tracks = alive_tracks(k);
    frames_[static_cast<std::size_t>(k)].status = result.status;
    return result;
  }

  std::size_t frame_count() const { return frames_.size(); }
  /// Whether frame `k` has a pose (the frames of a segment that never started have none).
  bool posed(std::size_t k) const { return frames_.at(k).posed; }
  /// T_segment_cam of frame `k`, refined by every bundle adjustment since.
  const SE3& pose(std::size_t k) const { return frames_.at(k).pose; }
  std::size_t segment(std::size_t k) const { return frames_.at(k).segment; }
  FlowFrameStatus status(std::size_t k) const { return frames_.at(k).status; }
  const FlowOdometryOptions& options() const { return options_; }
  /// Every segment that has a posed frame, in order of id.
  std::vector<FlowSegment> segments() const {
    std::vector<FlowSegment> out;
    for (std::size_t k = 0; k < frames_.size(); ++k) {
      if (!frames_[k].posed) continue;
      if (out.empty() || out.back().id != frames_[k].segment) out.push_back({frames_[k].segment, {}});
      out.back().frames.push_back(k);
    }
    return out;
  }

 private:
  struct Observation {
    int frame;
    cv::Point2f pixel;  ///< as tracked in the image (distorted)
    Vector2 normalized;
  };
  struct Track {
    std::vector<Observation> seen;
    std::optional<Vector3> point;  ///< in the segment's frame
    bool alive = true;
  };
  struct Frame {
    SE3 pose;
    std::size_t segment = 0;
    bool posed = false;
    FlowFrameStatus status = FlowFrameStatus::first_frame;
  };

  Observation observe(int frame, cv::Point2f pixel) const {
    return {frame, pixel, camera_.pixel_to_normalized(Vector2(pixel.x, pixel.y))};
  }

  static double degrees(double radians) { return radians * 180.0 / 3.14159265358979323846; }
  static double ray_angle_deg(const Vector3& a, const Vector3& b) {
    return degrees(std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)));
  }
  /// The upper median of a non-empty vector, reordering it.
  static double median_in_place(std::vector<double>& values) {
    const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
    std::nth_element(values.begin(), middle, values.end());
    return *middle;
  }
  static Vector3 ray(const Vector2& normalized) { return Vector3(normalized.x(), normalized.y(), 1.0); }

  /// The track's observation in frame f, if any (observations are in frame order).
  static const Observation* observation_in(const Track& t, int f) {
    const auto o = std::lower_bound(t.seen.begin(), t.seen.end(), f,
                                    [](const Observation& seen, int frame) { return seen.frame < frame; });
    return o != t.seen.end() && o->frame == f ? &*o : nullptr;
  }

  int alive_tracks(int k) const {
    int n = 0;
    for (const Track& t : tracks_) n += t.alive && t.seen.back().frame == k;
    return n;
  }

  void follow_tracks(int k) {
    flow_from_.clear();
    flow_track_.clear();
    for (std::size_t i = 0; i < tracks_.size(); ++i)
      if (tracks_[i].alive && tracks_[i].seen.back().frame == k - 1) {
        flow_from_.push_back(tracks_[i].seen.back().pixel);
        flow_track_.push_back(i);
      }
    if (flow_from_.empty()) return;
    const cv::Size window(options_.flow_window, options_.flow_window);
    cv::calcOpticalFlowPyrLK(previous_pyramid_, current_pyramid_, flow_from_, flow_to_, flow_status_, flow_error_, window,
                             options_.flow_levels);
    // The backward pass only for the tracks the forward one kept inside the image.
    flow_kept_.clear();
    flow_kept_to_.clear();
    for (std::size_t j = 0; j < flow_from_.size(); ++j) {
      const cv::Point2f p = flow_to_[j];
      const bool inside = p.x >= 0.0f && p.y >= 0.0f && p.x <= static_cast<float>(current_.cols - 1) &&
                          p.y <= static_cast<float>(current_.rows - 1);
      if (flow_status_[j] && inside) {
        flow_kept_.push_back(j);
        flow_kept_to_.push_back(p);
      } else {
        tracks_[flow_track_[j]].alive = false;
      }
    }
    if (flow_kept_.empty()) return;
    cv::calcOpticalFlowPyrLK(current_pyramid_, previous_pyramid_, flow_kept_to_, flow_back_, flow_back_status_, flow_error_,
                             window, options_.flow_levels);
    const double limit2 = options_.forward_backward_px * options_.forward_backward_px;
    for (std::size_t i = 0; i < flow_kept_.size(); ++i) {
      const std::size_t j = flow_kept_[i];
      Track& t = tracks_[flow_track_[j]];
      const cv::Point2f back = flow_back_[i] - flow_from_[j];
      if (flow_back_status_[i] && back.dot(back) <= limit2) {
        t.seen.push_back(observe(k, flow_to_[j]));
      } else {
        t.alive = false;
      }
    }
  }

  void add_corners(int k) {
    corner_mask_.create(current_.size(), CV_8U);
    corner_mask_.setTo(cv::Scalar(255));
    int alive = 0;
    const int radius = static_cast<int>(std::lround(options_.corner_min_distance));
    for (const Track& t : tracks_)
      if (t.alive && t.seen.back().frame == k) {
        cv::circle(corner_mask_, t.seen.back().pixel, radius, cv::Scalar(0), -1);
        ++alive;
      }
    if (alive >= options_.max_corners) return;
    cv::goodFeaturesToTrack(current_, corners_, options_.max_corners - alive, options_.corner_quality,
                            options_.corner_min_distance, corner_mask_);
    for (const cv::Point2f& c : corners_) {
      Track t;
      t.seen.push_back(observe(k, c));
      tracks_.push_back(std::move(t));
    }
  }

  FlowFrameResult start_segment(int k, FlowFrameStatus status) {
    if (k > 0) ++segment_;
    first_ = k;
    initialized_ = false;
    Frame& f = frames_[static_cast<std::size_t>(k)];
    f.segment = segment_;
    f.pose = SE3();
    f.posed = true;
    for (Track& t : tracks_) {
      t.point.reset();
      // A track of the old segment continues only from this frame on.
      if (t.alive && t.seen.back().frame == k) {
        const Observation here = t.seen.back();
        t.seen.assign(1, here);
      } else {
        t.alive = false;
      }
    }
    return posed_result(status, 0, f.pose);
  }

  FlowFrameResult try_initialize(int k) {
    Frame& frame = frames_[static_cast<std::size_t>(k)];
    frame.segment = segment_;
    gather_pairs(first_, k);
    if (static_cast<int>(from_first_.size()) < options_.min_tracks)
      return start_segment(k, FlowFrameStatus::lost);  // the first frame's view is gone

    FlowFrameResult waiting;
    waiting.status = FlowFrameStatus::initializing;
    waiting.segment = segment_;
    const std::optional<EssentialMotion> motion = essential_motion();
    if (!motion || motion->median_parallax_deg < options_.init_min_parallax_deg) return waiting;

    frame.pose = motion->current_from_earlier.inverse();
    frame.posed = true;
    triangulate(k);
    for (int f = first_ + 1; f < k; ++f) {
      int pnp_inliers = 0;
      if (const auto pose = pose_by_pnp(f, pnp_inliers)) {
        frames_[static_cast<std::size_t>(f)].pose = *pose;
        frames_[static_cast<std::size_t>(f)].posed = true;
      }
    }
    initialized_ = true;
    init_frame_ = k;
    // All of the segment so far, not only the newest `window` frames: where the start needs
    // many frames (forward motion), the frames between would otherwise keep their PnP poses
    // on the pair's few points for good.
    adjust_frames(first_, k);
    return posed_result(FlowFrameStatus::initialized, motion->inliers, frame.pose);
  }

  /// Normalized image points of the tracks seen in both `earlier` and `k`, in from_first_ and
  /// to_current_; pair_track_ holds their tracks.
  void gather_pairs(int earlier, int k) {
    from_first_.clear();
    to_current_.clear();
    pair_track_.clear();
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      const Track& t = tracks_[i];
      if (!t.alive || t.seen.back().frame != k) continue;
      const Observation* there = observation_in(t, earlier);
      if (there == nullptr) continue;
      from_first_.push_back(cv::Point2d(there->normalized.x(), there->normalized.y()));
      to_current_.push_back(cv::Point2d(t.seen.back().normalized.x(), t.seen.back().normalized.y()));
      pair_track_.push_back(i);
    }
  }

  /// A 3×3 rotation and a 3-vector translation, both CV_64F, as OpenCV's pose functions give them.
  static SE3 se3_from_cv(const cv::Mat& r, const cv::Mat& t) {
    Matrix3 rotation;
    Vector3 translation;
    for (int i = 0; i < 3; ++i) {
      translation(i) = t.at<double>(i);
      for (int j = 0; j < 3; ++j) rotation(i, j) = r.at<double>(i, j);
    }
    return SE3(rotation, translation);
  }

  struct EssentialMotion {
    SE3 current_from_earlier;  ///< unit translation
    int inliers = 0;
    double median_parallax_deg = 0.0;
  };

  /// The essential matrix of the gathered pairs, decomposed; its inliers stay in pair_inlier_.
  std::optional<EssentialMotion> essential_motion() {
    const double focal = std::max(camera_.fx(), camera_.fy());
    cv::Mat e = cv::findEssentialMat(from_first_, to_current_, 1.0, cv::Point2d(0.0, 0.0), cv::RANSAC, 0.999,
                                     options_.init_ransac_px / focal, pair_inlier_);
    if (e.rows != 3 || e.cols != 3) return std::nullopt;  // several solutions stacked: ambiguous
    cv::Mat r, t;
    EssentialMotion motion;
    motion.inliers = cv::recoverPose(e, from_first_, to_current_, r, t, 1.0, cv::Point2d(0.0, 0.0), pair_inlier_);
    if (motion.inliers < options_.min_tracks) return std::nullopt;
    motion.current_from_earlier = se3_from_cv(r, t);
    parallax_.clear();
    for (std::size_t i = 0; i < from_first_.size(); ++i) {
      if (!pair_inlier_.at<unsigned char>(static_cast<int>(i))) continue;
      const Vector3 a(from_first_[i].x, from_first_[i].y, 1.0);
      const Vector3 b(to_current_[i].x, to_current_[i].y, 1.0);
      parallax_.push_back(ray_angle_deg(a, motion.current_from_earlier.so3().inverse() * b));
    }
    motion.median_parallax_deg = median_in_place(parallax_);
    return motion;
  }

  /// T_segment_cam of frame k when PnP has too few points. The flow to the previous frame gives
  /// the rotation and the direction of travel (the essential matrix, and the homography's
  /// decompositions: where the scene is nearly a plane, two motions fit the flow), the points
  /// the length: each point's new ray fixes one, and the candidate whose median length
  /// reprojects the most points within `reprojection_px` wins.
  std::optional<SE3> pose_by_two_view(int k, int& inliers) {
    const int previous = k - 1;
    if (previous < first_ || !frames_[static_cast<std::size_t>(previous)].posed) return std::nullopt;
    gather_pairs(previous, k);
    if (static_cast<int>(from_first_.size()) < options_.min_tracks) return std::nullopt;
    candidates_.clear();
    if (const std::optional<EssentialMotion> motion = essential_motion()) candidates_.push_back(motion->current_from_earlier);
    const double focal = std::max(camera_.fx(), camera_.fy());
    const cv::Mat h = cv::findHomography(from_first_, to_current_, cv::RANSAC, options_.init_ransac_px / focal);
    if (!h.empty()) {
      std::vector<cv::Mat> rotations, translations, normals;
      cv::decomposeHomographyMat(h, cv::Mat::eye(3, 3, CV_64F), rotations, translations, normals);
      for (std::size_t c = 0; c < rotations.size(); ++c) {
        const SE3 motion = se3_from_cv(rotations[c], translations[c]);
        if (motion.translation().norm() > 1e-9)
          candidates_.push_back(SE3(motion.so3(), motion.translation().normalized()));
      }
    }
    const SE3& segment_from_previous = frames_[static_cast<std::size_t>(previous)].pose;
    const SE3 previous_from_segment = segment_from_previous.inverse();
    point_in_previous_.clear();
    point_ray_.clear();
    for (std::size_t i = 0; i < pair_track_.size(); ++i)
      if (const Track& t = tracks_[pair_track_[i]]; t.point) {
        point_in_previous_.push_back(previous_from_segment * *t.point);
        point_ray_.emplace_back(to_current_[i].x, to_current_[i].y, 1.0);
      }
    const double max_error = options_.reprojection_px / focal;
    std::optional<SE3> best;
    int best_agree = 0;
    for (const SE3& candidate : candidates_) {
      const Matrix3 rotation = candidate.so3().matrix();
      const Vector3& direction = candidate.translation();
      lengths_.clear();
      for (std::size_t i = 0; i < point_in_previous_.size(); ++i) {
        // b × (R X + s t) = 0 for the ray b of the point X seen from the new frame.
        const Vector3 rotated = point_ray_[i].cross(rotation * point_in_previous_[i]);
        const Vector3 along = point_ray_[i].cross(direction);
        const double weight = along.squaredNorm();
        if (!(weight > 1e-12)) continue;
        const double length = -along.dot(rotated) / weight;
        if (length > 0.0 && std::isfinite(length)) lengths_.push_back(length);
      }
      if (lengths_.size() < 3) continue;
      const SE3 current_from_previous(candidate.so3(), direction * median_in_place(lengths_));
      int agree = 0;
      for (std::size_t i = 0; i < point_in_previous_.size(); ++i) {
        const Vector3 c = current_from_previous * point_in_previous_[i];
        agree += c.z() > 0.0 && (Vector2(c.x() / c.z(), c.y() / c.z()) - point_ray_[i].head<2>()).norm() <= max_error;
      }
      if (agree > best_agree) {
        best_agree = agree;
        best = segment_from_previous * current_from_previous.inverse();
      }
    }
    // Half the points the frame sees must agree: fewer, and the motion is a guess.
    if (!best || best_agree < 3 || 2 * static_cast<std::size_t>(best_agree) < point_in_previous_.size()) return std::nullopt;
    inliers = best_agree;
    return best;
  }

  FlowFrameResult posed_result(FlowFrameStatus status, int inliers, const SE3& pose) const {
    FlowFrameResult result;
    result.status = status;
    result.segment = segment_;
    result.inliers = inliers;
    result.posed = true;
    result.pose = pose;
    return result;
  }

  /// T_segment_cam of frame f from the tracks it sees that carry a point.
  std::optional<SE3> pose_by_pnp(int f, int& inliers) {
    pnp_object_.clear();
    pnp_image_.clear();
    for (const Track& t : tracks_) {
      if (!t.point) continue;
      if (const Observation* o = observation_in(t, f)) {
        pnp_object_.emplace_back(t.point->x(), t.point->y(), t.point->z());
        const Vector2 uv = camera_.undistort_pixel(Vector2(o->pixel.x, o->pixel.y));
        pnp_image_.emplace_back(uv.x(), uv.y());
      }
    }
    detail::PnpSettings settings;
    settings.reprojection_px = options_.reprojection_px;
    settings.min_inliers = options_.pnp_min_inliers;
    settings.iterations = 300;
    settings.confidence = 0.999;
    const std::optional<SE3> camera_from_segment =
        detail::solve_pnp(pnp_object_, pnp_image_, camera_, settings, pnp_scratch_, inliers);
    if (!camera_from_segment) return std::nullopt;
    return camera_from_segment->inverse();
  }

  FlowFrameResult track(int k) {
    Frame& frame = frames_[static_cast<std::size_t>(k)];
    frame.segment = segment_;
    int inliers = 0;
    FlowFrameStatus status = FlowFrameStatus::tracked;
    std::optional<SE3> pose = pose_by_pnp(k, inliers);
    if (!pose && options_.two_view_fallback) {
      pose = pose_by_two_view(k, inliers);
      status = FlowFrameStatus::recovered;
    }
    if (!pose) return start_segment(k, FlowFrameStatus::lost);
    frame.pose = *pose;
    frame.posed = true;
    triangulate(k);
    adjust_frames(std::max(first_, k - static_cast<int>(options_.window) + 1), k);
    return posed_result(status, inliers, frame.pose);
  }

  /// Midpoint triangulation of the tracks seen in frame k that have no point yet, between their
  /// first posed view and k, where the rays part enough and every posed view agrees.
  void triangulate(int k) {
    const double focal = std::max(camera_.fx(), camera_.fy());
    const double max_error = options_.reprojection_px / focal;
    const SE3& b = frames_[static_cast<std::size_t>(k)].pose;
    for (Track& t : tracks_) {
      if (t.point || !t.alive || t.seen.back().frame != k || t.seen.size() < 2) continue;
      const Observation* first = nullptr;
      for (const Observation& o : t.seen)
        if (o.frame != k && frames_[static_cast<std::size_t>(o.frame)].posed) {
          first = &o;
          break;
        }
      if (first == nullptr) continue;
      const SE3& a = frames_[static_cast<std::size_t>(first->frame)].pose;
      const Vector3 da = a.so3() * ray(first->normalized).normalized();
      const Vector3 db = b.so3() * ray(t.seen.back().normalized).normalized();
      if (ray_angle_deg(da, db) < options_.triangulation_min_parallax_deg) continue;
      Eigen::Matrix<double, 3, 2> m;
      m.col(0) = da;
      m.col(1) = -db;
      const Eigen::Vector2d s = (m.transpose() * m).ldlt().solve(m.transpose() * (b.translation() - a.translation()));
      if (!(s(0) > 0.0) || !(s(1) > 0.0)) continue;
      const Vector3 point = 0.5 * (a.translation() + s(0) * da + b.translation() + s(1) * db);
      bool agrees = true;
      for (const Observation& o : t.seen) {
        const Frame& f = frames_[static_cast<std::size_t>(o.frame)];
        if (!f.posed) continue;
        const Vector3 c = f.pose.inverse() * point;
        if (!(c.z() > 0.0) || (Vector2(c.x() / c.z(), c.y() / c.z()) - o.normalized).norm() > max_error) {
          agrees = false;
          break;
        }
      }
      if (agrees) t.point = point;
    }
  }

  /// Bundle adjustment of the posed frames free_from..k of the segment and the points they see;
  /// older frames that see those points join fixed, as does the segment's first frame (its
  /// origin). A track an adjustment rejects loses its point and ends.
  void adjust_frames(int free_from, int k) {
    camera_of_.assign(frames_.size(), -1);
    ba_poses_.clear();
    ba_fixed_.clear();
    ba_points_.clear();
    ba_observations_.clear();
    ba_track_.clear();
    ba_point_track_.clear();
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      const Track& t = tracks_[i];
      if (!t.point || t.seen.back().frame < free_from) continue;
      const auto point = static_cast<std::uint32_t>(ba_points_.size());
      ba_points_.push_back(*t.point);
      ba_point_track_.push_back(i);
      for (const Observation& o : t.seen) {
        const Frame& f = frames_[static_cast<std::size_t>(o.frame)];
        if (!f.posed || o.frame < first_) continue;
        int& camera = camera_of_[static_cast<std::size_t>(o.frame)];
        if (camera < 0) {
          camera = static_cast<int>(ba_poses_.size());
          ba_poses_.push_back(f.pose);
          ba_fixed_.push_back(o.frame < free_from || o.frame == first_);
        }
        ba_observations_.push_back({static_cast<std::uint32_t>(camera), point, o.normalized});
        ba_track_.push_back(i);
      }
    }
    if (ba_observations_.empty()) return;
    BundleOptions bundle;
    bundle.focal = std::max(camera_.fx(), camera_.fy());
    bundle.max_iterations = options_.bundle_iterations;
    bundle.huber_px = options_.reprojection_px;
    bundle.outlier_px = options_.reprojection_px;
    const BundleReport report = bundle_adjust(ba_poses_, ba_fixed_, ba_points_, ba_observations_, bundle);
    for (const SE3& pose : ba_poses_)
      if (!pose.is_finite()) return;  // keep the unrefined state rather than a broken one
    for (std::size_t f = 0; f < frames_.size(); ++f)
      if (camera_of_[f] >= 0) frames_[f].pose = ba_poses_[static_cast<std::size_t>(camera_of_[f])];
    for (std::size_t p = 0; p < ba_points_.size(); ++p) tracks_[ba_point_track_[p]].point = ba_points_[p];
    if (init_frame_ >= free_from) keep_unit_baseline(k);
    for (std::size_t o = 0; o < ba_observations_.size(); ++o)
      if (!report.inlier[o]) {
        Track& t = tracks_[ba_track_[o]];
        t.point.reset();
        t.alive = false;
      }
  }

  /// While no fixed frame but the first holds the segment's scale, the adjustment may change
  /// it: scale the segment back so that the first frame and the one that started it stay a
  /// unit apart (the gauge of a monocular segment is a similarity, not only a pose).
  void keep_unit_baseline(int k) {
    const double baseline = frames_[static_cast<std::size_t>(init_frame_)].pose.translation().norm();
    if (!(baseline > 0.0) || !std::isfinite(baseline)) return;
    const double scale = 1.0 / baseline;
    for (int f = first_; f <= k; ++f) {
      Frame& frame = frames_[static_cast<std::size_t>(f)];
      frame.pose = SE3(frame.pose.so3(), frame.pose.translation() * scale);
    }
    for (Track& t : tracks_)
      if (t.point) *t.point *= scale;
  }

  /// Ended tracks that no bundle adjustment can reach any more.
  void forget_old_tracks(int k) {
    const int oldest_needed = k - static_cast<int>(options_.window) + 1;
    std::erase_if(tracks_, [&](const Track& t) { return !t.alive && t.seen.back().frame < oldest_needed; });
  }

  Camera camera_;
  FlowOdometryOptions options_;
  std::vector<Frame> frames_;
  std::vector<Track> tracks_;
  cv::Mat previous_, current_;
  std::vector<cv::Mat> previous_pyramid_, current_pyramid_;
  std::size_t segment_ = 0;
  int first_ = 0;       ///< the current segment's first frame
  int init_frame_ = 0;  ///< the frame whose essential matrix started the current segment
  bool initialized_ = false;

  // Reused buffers.
  std::vector<cv::Point2f> flow_from_, flow_to_, flow_back_, corners_;
  std::vector<unsigned char> flow_status_, flow_back_status_;
  std::vector<float> flow_error_;
  std::vector<std::size_t> flow_track_, flow_kept_;
  std::vector<cv::Point2f> flow_kept_to_;
  cv::Mat corner_mask_;
  std::vector<cv::Point2d> from_first_, to_current_;
  std::vector<std::size_t> pair_track_;
  cv::Mat pair_inlier_;
  std::vector<SE3> candidates_;
  std::vector<Vector3> point_in_previous_, point_ray_;
  std::vector<double> parallax_, lengths_;
  std::vector<cv::Point3d> pnp_object_;
  std::vector<cv::Point2d> pnp_image_;
  detail::PnpScratch<cv::Point3d, cv::Point2d> pnp_scratch_;
  std::vector<int> camera_of_;
  std::vector<SE3> ba_poses_;
  std::vector<char> ba_fixed_;
  std::vector<Vector3> ba_points_;
  std::vector<BundleObservation> ba_observations_;
  std::vector<std::size_t> ba_track_, ba_point_track_;
};

}  // namespace subslam
