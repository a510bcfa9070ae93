#pragma once
// Motion-only refinement: the pose of one camera from known world points and their
// observations, by Gauss–Newton on the reprojection error under a Huber kernel.
//
// The system poses every frame against its local map with it: the points are the landmarks
// (fixed), the prediction comes from the motion model or from PnP. Outliers are decided in
// rounds: after each round an observation counts as an outlier when its error (in its own
// sigma) is above `outlier_px`, and the next round solves on the inliers only, so that a
// wrong match decided early can come back once the pose has moved (as ORB-SLAM's
// PoseOptimization does, Mur-Artal et al., T-RO 2015). Poses are camera-to-world, as in
// bundle_adjustment.hpp; the update is a left perturbation of the world-to-camera pose.

#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/small_cholesky.hpp"
#include "subslam/core/types.hpp"
#include "subslam/solver/bundle_adjustment.hpp"

namespace subslam {

struct PoseRefinementOptions {
  double focal = 500.0;     ///< pixels per normalized unit: turns residuals into pixels
  double huber_px = 2.0;    ///< Huber threshold, in sigmas of the observation
  double outlier_px = 3.0;  ///< error (in sigmas of the observation) above which it is an outlier
  int rounds = 4;           ///< outlier decisions
  int iterations = 10;      ///< Gauss–Newton steps per round

  void validate() const {
    auto require = [](bool ok, const char* what) {
      if (!ok) throw Error(ErrorKind::invalid_argument, std::string("PoseRefinementOptions: ") + what);
    };
    require(focal > 0.0 && std::isfinite(focal), "focal must be positive");
    require(huber_px > 0.0 && std::isfinite(huber_px), "huber_px must be positive");
    require(outlier_px > 0.0 && std::isfinite(outlier_px), "outlier_px must be positive");
    require(rounds >= 1, "rounds must be >= 1");
    require(iterations >= 1, "iterations must be >= 1");
  }
};

struct PoseRefinementReport {
  bool ok = false;            ///< a finite pose with at least 6 inliers
  SE3 camera_to_world;        ///< the refined pose (the initial one when not ok)
  std::size_t inlier_count = 0;
  std::vector<char> inlier;   ///< per observation: in front of the camera and within outlier_px
  double inlier_rmse_px = 0.0;
};

/// Refines `camera_to_world` from `points` (world frame) seen at `normalized` (undistorted
/// normalized coordinates); `sigma` (same length, or empty for 1) is each observation's noise in
/// units of a pixel, e.g. the pyramid scale of its keypoint.
inline PoseRefinementReport refine_camera_pose(const SE3& camera_to_world,
                                               std::span<const Vector3> points,
                                               std::span<const Vector2> normalized,
                                               std::span<const double> sigma,
                                               const PoseRefinementOptions& options) {
  options.validate();
  if (points.size() != normalized.size() || (!sigma.empty() && sigma.size() != points.size()))
    throw Error(ErrorKind::invalid_argument,
                "refine_camera_pose: points, observations and sigmas differ in count");
  PoseRefinementReport report;
  report.camera_to_world = camera_to_world;
  report.inlier.assign(points.size(), 1);
  if (!camera_to_world.is_finite() || points.size() < 6) {
    report.inlier.assign(points.size(), 0);
    return report;
  }
  SE3 world_to_camera = camera_to_world.inverse();
  const double huber = options.huber_px;
  const double outlier2 = options.outlier_px * options.outlier_px;
  auto sigma_of = [&](std::size_t i) { return sigma.empty() ? 1.0 : sigma[i]; };

  for (int round = 0; round < options.rounds; ++round) {
    for (int iteration = 0; iteration < options.iterations; ++iteration) {
      Matrix6 h = Matrix6::Zero();
      Vector6 g = Vector6::Zero();
      std::size_t used = 0;
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (!report.inlier[i]) continue;
        const Vector3 p = world_to_camera * points[i];
        if (!(p.z() > 1e-9)) continue;
        const double scale = options.focal / sigma_of(i);
        const double inv_z = 1.0 / p.z();
        const Vector2 r = scale * (p.head<2>() * inv_z - normalized[i]);
        Eigen::Matrix<double, 2, 3> d_projection;
        d_projection << inv_z, 0.0, -p.x() * inv_z * inv_z, 0.0, inv_z, -p.y() * inv_z * inv_z;
        d_projection *= scale;
        Eigen::Matrix<double, 3, 6> d_point;
        d_point.leftCols<3>().setIdentity();
        d_point.rightCols<3>() << 0.0, p.z(), -p.y(), -p.z(), 0.0, p.x(), p.y(), -p.x(), 0.0;
        const Eigen::Matrix<double, 2, 6> j = d_projection * d_point;
        double weight = 1.0, cost = 0.0;
        detail::huber(r.squaredNorm(), huber, weight, cost);
        h.noalias() += weight * j.transpose() * j;
        g.noalias() += weight * j.transpose() * r;
        ++used;
      }
      if (used < 6) break;
      const SmallCholesky<6> cholesky(h);
      if (!cholesky.positive_definite()) break;
      const Vector6 step = -cholesky.solve(g);
      if (!step.allFinite()) break;
      world_to_camera = SE3::exp(step).compose(world_to_camera);
      if (step.squaredNorm() < 1e-16) break;
    }
    // Decide outliers anew from the current pose: every observation may come back.
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Vector3 p = world_to_camera * points[i];
      const double scale = options.focal / sigma_of(i);
      report.inlier[i] =
          p.z() > 1e-9 && (scale * (p.head<2>() / p.z() - normalized[i])).squaredNorm() <= outlier2;
    }
  }
  double squared = 0.0;
  report.inlier_count = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!report.inlier[i]) continue;
    const Vector3 p = world_to_camera * points[i];
    squared += (options.focal * (p.head<2>() / p.z() - normalized[i])).squaredNorm();
    ++report.inlier_count;
  }
  const SE3 refined = world_to_camera.inverse();
  if (!refined.is_finite() || report.inlier_count < 6) return report;
  report.ok = true;
  report.camera_to_world = refined;
  report.inlier_rmse_px = std::sqrt(squared / static_cast<double>(report.inlier_count));
  return report;
}

}  // namespace subslam
