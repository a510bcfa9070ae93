#pragma once
// Fixed-size Eigen aliases shared by every module.
//
// Tangent vectors of SE(3) are ordered [translation part; rotation part] (υ, ω), the order the
// information matrix of the pose graph uses: diag(1, 1, 1, Ω, Ω, Ω) weighs translation first.

#include <Eigen/Core>

namespace subslam {

using Vector2 = Eigen::Vector2d;
using Vector3 = Eigen::Vector3d;
using Vector4 = Eigen::Vector4d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix3 = Eigen::Matrix3d;
using Matrix4 = Eigen::Matrix4d;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

}  // namespace subslam
