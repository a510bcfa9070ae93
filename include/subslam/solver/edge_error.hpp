#pragma once
// The error of a pose-graph edge and its Jacobians with respect to right perturbations of the two
// poses, X·Exp(δ).
//
// E = Z⁻¹·Xi⁻¹·Xj. Perturbing Xj gives E·Exp(δ); perturbing Xi gives E·Exp(−Ad(T⁻¹)·δ) with
// T = Xi⁻¹·Xj, because Exp(−δ)·T = T·Exp(−Ad(T⁻¹)·δ). So with D = ∂e/∂(right perturbation of E):
//   ∂e/∂δj = D,   ∂e/∂δi = −D·Ad(T⁻¹).
// Two error models:
// - `log` (the library's): e = Log(E), D = J_r⁻¹(e), exact (no identity approximation);
// - `quaternion` (g2o's EDGE_SE3:QUAT): e = [t_E; q_E.vec] with q_E.w ≥ 0, so that χ² agrees
//   with g2o's. D = [[R_E, 0], [0, ½·(w·I + [v]×)]]. Its information is the graph's (Log units)
//   converted with S = diag(1, 1, 1, 2, 2, 2): ω ≈ 2·q.vec, so eᵀ·S·Ω·S·e ≈ Log(E)ᵀ·Ω·Log(E).

#include "subslam/core/se3.hpp"
#include "subslam/core/so3.hpp"
#include "subslam/core/types.hpp"

namespace subslam {

enum class ErrorModel { log, quaternion };

/// Information in the error model's units from information in Log units (the graph's).
inline Matrix6 model_information(const Matrix6& log_information, ErrorModel model) {
  if (model == ErrorModel::log) return log_information;
  Matrix6 w = log_information;
  w.topRightCorner<3, 3>() *= 2.0;
  w.bottomLeftCorner<3, 3>() *= 2.0;
  w.bottomRightCorner<3, 3>() *= 4.0;
  return w;
}

/// e of the edge with inverse measurement `z_inv` between poses `xi`, `xj`; the Jacobians are
/// filled when non-null.
inline Vector6 edge_error(const SE3& z_inv, const SE3& xi, const SE3& xj, ErrorModel model,
                          Matrix6* j_i = nullptr, Matrix6* j_j = nullptr) {
  const SE3 t = xi.between(xj);
  const SE3 e_pose = z_inv * t;
  Vector6 e;
  Matrix6 d;
  const bool jacobians = j_i != nullptr || j_j != nullptr;
  if (model == ErrorModel::log) {
    e = e_pose.log();
    if (jacobians) d = SE3::right_jacobian_inverse(e);
  } else {
    const Eigen::Quaterniond& q = e_pose.quaternion();
    const double sign = q.w() < 0.0 ? -1.0 : 1.0;
    e.head<3>() = e_pose.translation();
    e.tail<3>() = sign * q.vec();
    if (jacobians) {
      d.setZero();
      d.topLeftCorner<3, 3>() = e_pose.rotation_matrix();
      d.bottomRightCorner<3, 3>() =
          (0.5 * sign) * (q.w() * Matrix3::Identity() + SO3::hat(q.vec()));
    }
  }
  if (j_j != nullptr) *j_j = d;
  if (j_i != nullptr) *j_i = -d * t.inverse().adjoint();
  return e;
}

}  // namespace subslam
