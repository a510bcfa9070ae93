#pragma once
// The FeatureDetector policy: turns one gray image into Features.
//
//     struct MyDetector {
//       // Fills out.keypoints, out.descriptors (one row per keypoint), out.undistorted,
//       // out.normalized (through `camera`), out.image_width/height. Reuses out's buffers.
//       // Throws subslam::Error(invalid_argument) for an empty image, a type other than
//       // CV_8UC1, or an image whose size differs from the camera's.
//       void detect(const cv::Mat& gray, const subslam::Camera& camera, subslam::Features& out);
//     };
//
// Optionally it declares the descriptors it makes, checked by the System against its matcher,
// vocabulary and maps before the first frame:
//       static constexpr subslam::DescriptorType descriptor_type{subslam::DescriptorKind::binary, 32};
// `set_feature_geometry` fills everything but the keypoints and descriptors.
//
// A detector may keep scratch buffers: one object per thread. The default is GridOrbDetector.

#include <concepts>
#include <string>

#include <opencv2/core.hpp>

#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/features/descriptor.hpp"
#include "subslam/features/features.hpp"

namespace subslam {

template <class D>
concept FeatureDetector = requires(D& d, const cv::Mat& gray, const Camera& camera, Features& out) {
  { d.detect(gray, camera, out) };
};

/// The input checks every detector owes its caller; `who` names the detector in the message.
inline void check_detector_input(const cv::Mat& gray, const Camera& camera, const char* who) {
  if (gray.empty())
    throw Error(ErrorKind::invalid_argument, std::string(who) + ": the image is empty");
  if (gray.type() != CV_8UC1)
    throw Error(ErrorKind::invalid_argument,
                std::string(who) + ": expects an 8-bit single-channel (CV_8UC1) image, got " +
                    cv::typeToString(gray.type()) + " (convert color or 16-bit images first)");
  if (gray.cols != camera.width() || gray.rows != camera.height())
    throw Error(ErrorKind::invalid_argument,
                std::string(who) + ": image is " + std::to_string(gray.cols) + "x" +
                    std::to_string(gray.rows) + " but the camera is " +
                    std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
}

/// Sets `out`'s image size and the undistorted and normalized coordinates of its keypoints
/// (through `camera`): what a detector owes besides keypoints and descriptors.
inline void set_feature_geometry(const Camera& camera, int image_width, int image_height,
                                 Features& out) {
  out.image_width = image_width;
  out.image_height = image_height;
  out.undistorted.resize(out.keypoints.size());
  out.normalized.resize(out.keypoints.size());
  for (std::size_t i = 0; i < out.keypoints.size(); ++i) {
    const Vector2 pixel(out.keypoints[i].pt.x, out.keypoints[i].pt.y);
    out.normalized[i] = camera.pixel_to_normalized(pixel);
    out.undistorted[i] = camera.normalized_to_pixel(out.normalized[i]);
  }
}

}  // namespace subslam
