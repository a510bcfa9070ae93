#pragma once
// Angular errors of a relative pose against the ground truth, the measures the two-view tests
// bound (rotation and translation direction, in degrees).

#include <algorithm>
#include <cmath>
#include <numbers>

#include "subslam/core/se3.hpp"

namespace subslam::test {

inline constexpr double degrees_per_radian = 180.0 / std::numbers::pi;

inline double rotation_error_deg(const SE3& estimate, const SE3& truth) {
  return (estimate.so3().inverse() * truth.so3()).log().norm() * degrees_per_radian;
}

inline double direction_error_deg(const SE3& estimate, const SE3& truth) {
  const double c = estimate.translation().normalized().dot(truth.translation().normalized());
  return std::acos(std::clamp(c, -1.0, 1.0)) * degrees_per_radian;
}

}  // namespace subslam::test
