#pragma once
// Orientation error of an estimate, with the orientations aligned on their own: a position
// alignment fitted to a shrunken or wrong estimate says nothing about its rotations, so they
// get their own best rotation.
//
// Poses are camera-to-world, so two world frames differ by a rotation on the left: the aligning
// R makes R·R_est,i ≈ R_gt,i. The R minimizing Σ ‖R·R_est,i − R_gt,i‖²_F (the chordal L2
// mean, Hartley et al., "Rotation averaging", IJCV 103, 2013) is the projection onto SO(3) of
// M = Σ R_gt,i·R_est,iᵀ; the error of pose i is the angle of R_gt,iᵀ·R·R_est,i.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/core/so3.hpp"
#include "subslam/eval/associate.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

struct OrientationError {
  SO3 alignment;  ///< R, taking the estimate's world orientations onto the ground truth's
  double rmse_deg = 0.0, mean_deg = 0.0, max_deg = 0.0;
  std::size_t count = 0;  ///< pose pairs
};

/// The rotation R minimizing Σ ‖R·estimate_i − truth_i‖²_F. Error(invalid_argument) for
/// sequences of different or zero length.
inline SO3 align_orientations(std::span<const SO3> estimate, std::span<const SO3> truth) {
  if (estimate.size() != truth.size() || estimate.empty())
    throw Error(ErrorKind::invalid_argument,
                "align_orientations: " + std::to_string(estimate.size()) + " estimated and " +
                    std::to_string(truth.size()) + " ground-truth orientations (need equal, > 0)");
  Matrix3 sum = Matrix3::Zero();
  for (std::size_t i = 0; i < estimate.size(); ++i)
    sum += truth[i].matrix() * estimate[i].matrix().transpose();
  return SO3::from_matrix(sum);
}

/// The orientations of the matched pairs (from `associate`), aligned by align_orientations.
/// Error(invalid_argument) for no match or an orientation that is not finite.
inline OrientationError compute_orientation_error(std::span<const StampedPose> estimate,
                                                  std::span<const StampedPose> ground_truth,
                                                  std::span<const TimestampMatch> matches) {
  std::vector<SO3> est(matches.size()), gt(matches.size());
  for (std::size_t k = 0; k < matches.size(); ++k) {
    est[k] = estimate[matches[k].estimate].pose.so3();
    gt[k] = ground_truth[matches[k].ground_truth].pose.so3();
    if (!est[k].quaternion().coeffs().allFinite() || !gt[k].quaternion().coeffs().allFinite())
      throw Error(ErrorKind::invalid_argument,
                  "compute_orientation_error: an orientation is not finite (estimate pose " +
                      std::to_string(matches[k].estimate) + ")");
  }
  OrientationError result;
  result.alignment = align_orientations(est, gt);
  result.count = matches.size();
  double sum_sq = 0.0;
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const double deg = gt[k].between(result.alignment * est[k]).log().norm() * 180.0 /
                       std::numbers::pi;
    result.mean_deg += deg;
    sum_sq += deg * deg;
    result.max_deg = std::max(result.max_deg, deg);
  }
  const double n = static_cast<double>(result.count);
  result.mean_deg /= n;
  result.rmse_deg = std::sqrt(sum_sq / n);
  return result;
}

}  // namespace subslam
