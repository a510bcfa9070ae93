#pragma once
// The features of one image, as every front-end policy hands them on: keypoints in the image,
// one descriptor row per keypoint, and the keypoints' undistorted coordinates.

#include <opencv2/core.hpp>
#include <vector>

#include "subslam/core/types.hpp"

namespace subslam {

struct Features {
  /// Pixel positions in the (distorted) input image; `octave` is the pyramid level, `angle` the
  /// orientation in degrees, `response` the detector score.
  std::vector<cv::KeyPoint> keypoints;
  /// One row per keypoint: binary descriptors CV_8UC1 (ORB 32 bytes, BRISK 64, AKAZE 61),
  /// real ones CV_32FC1 (SIFT 128 floats); see features/descriptor.hpp.
  cv::Mat descriptors;
  /// Undistorted pixel coordinates (same K, no distortion), one per keypoint.
  std::vector<Vector2> undistorted;
  /// Undistorted normalized coordinates (z = 1 plane of the camera), one per keypoint.
  std::vector<Vector2> normalized;
  int image_width = 0;
  int image_height = 0;

  std::size_t size() const { return keypoints.size(); }
  bool empty() const { return keypoints.empty(); }
  void clear() {
    keypoints.clear();
    descriptors.release();
    undistorted.clear();
    normalized.clear();
    image_width = image_height = 0;
  }
};

}  // namespace subslam
