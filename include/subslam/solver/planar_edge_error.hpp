#pragma once
// The edge error of solver/edge_error.hpp for planar poses (rotation about z only, z = 0), in
// the 3 planar unknowns [υx, υy, ω] of a right perturbation X·Exp(δ): the same e and Jacobians
// as the SE(3) ones restricted to those rows and columns (their other rows vanish on planar
// poses), computed with 2×2 rotations instead of quaternion products and 6×6 adjoints.
//
// E = Z⁻¹·Xi⁻¹·Xj, T = Xi⁻¹·Xj; ∂e/∂δj = D, ∂e/∂δi = −D·Ad(T⁻¹) with the SE(2) adjoint
// Ad(R, t) = [[R, (t_y, −t_x)ᵀ], [0, 1]].
// - `log`: e = Log(E) of SE(2) = [V(θ)⁻¹·t; θ], V(θ)⁻¹ = [[a, θ/2], [−θ/2, a]] with
//   a = (θ/2)·cot(θ/2); D = J_r⁻¹(e) = [[a, −θ/2, υy/2 + g·υx], [θ/2, a, −υx/2 + g·υy], [0, 0, 1]]
//   with g = (1 − a)/θ (the planar rows and columns of SE3::right_jacobian_inverse).
// - `quaternion`: e = [t_E; sign·q_E.z] with q_E.w·sign ≥ 0; D = [[R_E, 0], [0, ½·sign·q_E.w]].

#include <cmath>

#include "subslam/core/se3.hpp"
#include "subslam/core/types.hpp"
#include "subslam/solver/edge_error.hpp"

namespace subslam {

/// What a planar solve reads of an SE3: the rotation about z as its quaternion's (w, z) =
/// (cos θ/2, sin θ/2) and the translation's (x, y). Composition keeps the half-angle form, so
/// results agree with the SE(3) products on planar poses.
struct PlanarPose {
  double w = 1.0, z = 0.0;  // half-angle quaternion of the rotation about z
  double x = 0.0, y = 0.0;

  PlanarPose() = default;
  PlanarPose(double w_, double z_, double x_, double y_) : w(w_), z(z_), x(x_), y(y_) {}
  explicit PlanarPose(const SE3& p)
      : w(p.quaternion().w()), z(p.quaternion().z()), x(p.translation().x()), y(p.translation().y()) {}

  /// cos θ and sin θ, as in the quaternion's rotation matrix.
  double cos() const { return 1.0 - 2.0 * z * z; }
  double sin() const { return 2.0 * w * z; }

  /// This·other.
  PlanarPose compose(const PlanarPose& o) const {
    const double c = cos(), s = sin();
    return {w * o.w - z * o.z, w * o.z + z * o.w, c * o.x - s * o.y + x, s * o.x + c * o.y + y};
  }

  /// This⁻¹·other.
  PlanarPose between(const PlanarPose& o) const {
    const double c = cos(), s = sin();
    const double dx = o.x - x, dy = o.y - y;
    return {w * o.w + z * o.z, w * o.z - z * o.w, c * dx + s * dy, -s * dx + c * dy};
  }

  /// [υx, υy, θ] = Log of SE(2), θ ∈ [−π, π]; `jacobian` (optional) receives J_r⁻¹ of it.
  Vector3 log(Matrix3* jacobian = nullptr) const {
    const double sign = w < 0.0 ? -1.0 : 1.0;
    const double theta = 2.0 * std::atan2(sign * z, sign * w);
    // g = (1 − a)/θ with a = (θ/2)·cot(θ/2); its series below the small angle, where 1 − a
    // cancels (terms to θ⁵, exact to ~1e-17 there).
    double g;
    if (std::abs(theta) < detail::small_angle) {
      const double t2 = theta * theta;
      g = theta * (1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0);
    } else {
      const double half = 0.5 * theta;
      g = (1.0 - half * std::cos(half) / std::sin(half)) / theta;
    }
    const double a = 1.0 - g * theta;
    const double h = 0.5 * theta;
    const Vector3 xi(a * x + h * y, -h * x + a * y, theta);
    if (jacobian != nullptr)
      *jacobian << a, -h, 0.5 * xi.y() + g * xi.x(), h, a, -0.5 * xi.x() + g * xi.y(), 0.0, 0.0, 1.0;
    return xi;
  }
};

/// e of the planar edge with inverse measurement `z_inv` between `xi` and `xj`, in [υx, υy, ω];
/// the 3×3 Jacobians are filled when non-null.
inline Vector3 planar_edge_error(const PlanarPose& z_inv, const PlanarPose& xi, const PlanarPose& xj,
                                 ErrorModel model, Matrix3* j_i = nullptr, Matrix3* j_j = nullptr) {
  const PlanarPose t = xi.between(xj);
  const PlanarPose e_pose = z_inv.compose(t);
  const bool jacobians = j_i != nullptr || j_j != nullptr;
  Vector3 e;
  Matrix3 d;
  if (model == ErrorModel::log) {
    e = e_pose.log(jacobians ? &d : nullptr);
  } else {
    const double sign = e_pose.w < 0.0 ? -1.0 : 1.0;
    e << e_pose.x, e_pose.y, sign * e_pose.z;
    if (jacobians) {
      const double c = e_pose.cos(), s = e_pose.sin();
      d << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 0.5 * sign * e_pose.w;
    }
  }
  if (j_j != nullptr) *j_j = d;
  if (j_i != nullptr) {
    // Ad(T⁻¹): T⁻¹ = (R_Tᵀ, −u) with u = R_Tᵀ·t_T.
    const double c = t.cos(), s = t.sin();
    const double ux = c * t.x + s * t.y, uy = -s * t.x + c * t.y;
    Matrix3 ad;
    ad << c, s, -uy, -s, c, ux, 0.0, 0.0, 1.0;
    *j_i = -d * ad;
  }
  return e;
}

/// The rows and columns [υx, υy, ωz] of a 6×6 information (or any matrix in the SE(3) order).
inline Matrix3 planar_block(const Matrix6& m) {
  constexpr int index[3] = {0, 1, 5};
  Matrix3 r;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) r(a, b) = m(index[a], index[b]);
  return r;
}

}  // namespace subslam
