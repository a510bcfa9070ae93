#pragma once
// PnP for the system's tracking and the relocalizer: an EPnP consensus by RANSAC, then
// Levenberg–Marquardt on its inliers, kept only where it still explains as many of the
// correspondences (on a near-degenerate inlier set, a few points nearly on a line or at one
// depth, the refinement can leave the consensus for a pose metres off).

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "subslam/core/camera.hpp"
#include "subslam/core/se3.hpp"

namespace subslam::detail {

struct PnpSettings {
  double reprojection_px = 3.0;  ///< inlier threshold (pixels)
  int min_inliers = 15;
  int iterations = 100;          ///< RANSAC iterations
  double confidence = 0.99;
};

/// Reused buffers of `solve_pnp` (cv::Point3f/2f or cv::Point3d/2d, as the caller's points).
template <typename Point3, typename Point2>
struct PnpScratch {
  std::vector<Point3> object;
  std::vector<Point2> image, projected;
  std::vector<int> inliers;
};

/// Indices of the correspondences in front of the camera that (rvec, tvec) reprojects within
/// `reprojection_px`.
template <typename Point3, typename Point2>
void pnp_consistent(const std::vector<Point3>& object, const std::vector<Point2>& image,
                    const cv::Matx33d& k, const cv::Mat& rvec, const cv::Mat& tvec,
                    double reprojection_px, std::vector<Point2>& projected, std::vector<int>& out) {
  out.clear();
  cv::projectPoints(object, rvec, tvec, k, cv::noArray(), projected);
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  const double tz = tvec.at<double>(2);
  for (std::size_t i = 0; i < object.size(); ++i) {
    const Point3& p = object[i];
    const double depth = r(2, 0) * p.x + r(2, 1) * p.y + r(2, 2) * p.z + tz;
    if (depth > 0.0 && cv::norm(projected[i] - image[i]) <= reprojection_px)
      out.push_back(static_cast<int>(i));
  }
}

/// The camera-from-object pose of undistorted pixels `image` of points `object`, or nullopt
/// (too few correspondences or inliers, a degenerate configuration, a non-finite pose).
/// `inlier_count` receives the inliers of the returned pose.
template <typename Point3, typename Point2>
std::optional<SE3> solve_pnp(const std::vector<Point3>& object, const std::vector<Point2>& image,
                             const Camera& camera, const PnpSettings& settings,
                             PnpScratch<Point3, Point2>& scratch, int& inlier_count) {
  inlier_count = 0;
  if (static_cast<int>(object.size()) < settings.min_inliers) return std::nullopt;
  const cv::Matx33d k(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
  cv::Mat rvec, tvec;
  std::vector<int>& inliers = scratch.inliers;
  try {
    if (!cv::solvePnPRansac(object, image, k, cv::noArray(), rvec, tvec, false, settings.iterations,
                            static_cast<float>(settings.reprojection_px), settings.confidence, inliers,
                            cv::SOLVEPNP_EPNP) ||
        static_cast<int>(inliers.size()) < settings.min_inliers)
      return std::nullopt;
    const cv::Mat ransac_rvec = rvec.clone(), ransac_tvec = tvec.clone();
    const std::size_t ransac_inliers = inliers.size();
    scratch.object.clear();
    scratch.image.clear();
    for (int i : inliers) {
      scratch.object.push_back(object[static_cast<std::size_t>(i)]);
      scratch.image.push_back(image[static_cast<std::size_t>(i)]);
    }
    cv::solvePnPRefineLM(scratch.object, scratch.image, k, cv::noArray(), rvec, tvec);
    pnp_consistent(object, image, k, rvec, tvec, settings.reprojection_px, scratch.projected, inliers);
    if (inliers.size() < ransac_inliers) {
      rvec = ransac_rvec;
      tvec = ransac_tvec;
      pnp_consistent(object, image, k, rvec, tvec, settings.reprojection_px, scratch.projected, inliers);
    }
  } catch (const cv::Exception&) {
    return std::nullopt;  // a degenerate configuration
  }
  if (static_cast<int>(inliers.size()) < settings.min_inliers) return std::nullopt;
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  Matrix3 rotation;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rotation(i, j) = r(i, j);
  const SE3 pose(rotation, Vector3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
  if (!pose.is_finite()) return std::nullopt;
  inlier_count = static_cast<int>(inliers.size());
  return pose;
}

}  // namespace subslam::detail
