#pragma once
// A keyframe as the system keeps it: its features (for tracking, loop verification and place
// recognition), the points triangulated for it (for carrying the scale), and its graph vertex.

#include <cmath>
#include <cstdint>
#include <cstddef>
#include <opencv2/core.hpp>
#include <vector>

#include "subslam/core/ids.hpp"
#include "subslam/core/types.hpp"
#include "subslam/features/features.hpp"

namespace subslam {

/// A 3D point seen by several keyframes: the same id in each keyframe's `landmarks`.
using LandmarkId = std::uint32_t;

struct Keyframe {
  KeyframeId id = invalid_id<KeyframeId>;
  FrameId frame = invalid_id<FrameId>;
  double timestamp = 0.0;
  VertexId vertex = invalid_id<VertexId>;
  SubmapId submap = invalid_id<SubmapId>;
  Features features;
  /// Per feature: its 3D point in this keyframe's camera frame at the submap's scale, or NaN
  /// where no point was triangulated. Used to carry the scale to the next pair (EdgeScale::propagated).
  std::vector<Vector3> points;
  /// Per feature: the landmark it observes, or invalid_id<LandmarkId>. A feature can observe a
  /// landmark without holding its point (the first keyframe of a pair before refinement).
  std::vector<LandmarkId> landmarks;
  /// s of the tracking estimate that created this keyframe (0 when it had none).
  int tracking_inliers = 0;
  /// The image, when SystemOptions::keep_keyframe_images is set.
  cv::Mat image;

  bool has_point(std::size_t feature) const {
    return feature < points.size() && std::isfinite(points[feature].x());
  }
  std::size_t point_count() const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < points.size(); ++i) n += has_point(i) ? 1 : 0;
    return n;
  }
};

}  // namespace subslam
