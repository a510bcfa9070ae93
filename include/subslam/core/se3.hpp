#pragma once
// SE(3), rigid motions, as a rotation (SO3) and a translation.
//
// Tangent order: ξ = [υ; ω] — translation part first, rotation part last (see core/types.hpp).
// exp(ξ) = (Exp(ω), J_l(ω)·υ). Perturbations are on the right, X·Exp(δ); the optional Jacobians
// are derivatives of the result's right perturbation with respect to the inputs'. SE(3)
// Jacobians follow Barfoot, "State Estimation for Robotics" (2017), eqs. 7.83–7.86 (the Q block)
// and 7.95 (the inverse).

#include <Eigen/Geometry>
#include <cmath>

#include "subslam/core/so3.hpp"
#include "subslam/core/types.hpp"

namespace subslam {

class SE3 {
 public:
  static constexpr int DoF = 6;
  using Tangent = Vector6;

  SE3() : t_(Vector3::Zero()) {}
  SE3(const SO3& rotation, const Vector3& translation) : r_(rotation), t_(translation) {}
  SE3(const Eigen::Quaterniond& q, const Vector3& translation) : r_(q), t_(translation) {}
  /// Rotation part is projected onto SO(3).
  SE3(const Matrix3& rotation, const Vector3& translation)
      : r_(SO3::from_matrix(rotation)), t_(translation) {}

  static SE3 identity() { return SE3(); }
  /// From a homogeneous 4×4 matrix (the last row is ignored; the rotation block is projected).
  static SE3 from_matrix(const Matrix4& m) {
    return SE3(Matrix3(m.topLeftCorner<3, 3>()), Vector3(m.topRightCorner<3, 1>()));
  }

  static SE3 exp(const Vector6& xi) {
    const Vector3 upsilon = xi.head<3>();
    const Vector3 omega = xi.tail<3>();
    return SE3(SO3::exp(omega), SO3::left_jacobian(omega) * upsilon);
  }

  /// ξ = [J_l⁻¹(ω)·t; ω] with ω = log(R); `jacobian` (optional) receives J_r⁻¹(ξ).
  Vector6 log(Matrix6* jacobian = nullptr) const {
    const Vector3 omega = r_.log();
    Vector6 xi;
    xi.head<3>() = SO3::left_jacobian_inverse(omega) * t_;
    xi.tail<3>() = omega;
    if (jacobian != nullptr) *jacobian = right_jacobian_inverse(xi);
    return xi;
  }

  /// `jacobian` (optional) receives −Ad(X).
  SE3 inverse(Matrix6* jacobian = nullptr) const {
    if (jacobian != nullptr) *jacobian = -adjoint();
    const SO3 r_inv = r_.inverse();
    return SE3(r_inv, -(r_inv * t_));
  }

  /// X·Y; `j_this` = Ad(Y⁻¹), `j_other` = I.
  SE3 compose(const SE3& other, Matrix6* j_this = nullptr, Matrix6* j_other = nullptr) const {
    if (j_this != nullptr) *j_this = other.inverse().adjoint();
    if (j_other != nullptr) j_other->setIdentity();
    return SE3(r_ * other.r_, r_ * other.t_ + t_);
  }

  /// X⁻¹·Y; `j_this` = −Ad(Y⁻¹X), `j_other` = I.
  SE3 between(const SE3& other, Matrix6* j_this = nullptr, Matrix6* j_other = nullptr) const {
    const SO3 r_inv = r_.inverse();
    const SE3 result(r_inv * other.r_, r_inv * (other.t_ - t_));
    if (j_this != nullptr) *j_this = -result.inverse().adjoint();
    if (j_other != nullptr) j_other->setIdentity();
    return result;
  }

  SE3 operator*(const SE3& other) const { return compose(other); }
  Vector3 operator*(const Vector3& p) const { return r_ * p + t_; }

  /// X·p; `j_this` (3×6) = [R, −R[p]×], `j_point` = R.
  Vector3 act(const Vector3& p, Eigen::Matrix<double, 3, 6>* j_this = nullptr,
              Matrix3* j_point = nullptr) const {
    const Matrix3 r = r_.matrix();
    if (j_this != nullptr) {
      j_this->leftCols<3>() = r;
      j_this->rightCols<3>() = -r * SO3::hat(p);
    }
    if (j_point != nullptr) *j_point = r;
    return r * p + t_;
  }

  /// Ad(X) = [[R, [t]×R], [0, R]] in the [υ; ω] order: X·Exp(ξ)·X⁻¹ = Exp(Ad(X)·ξ).
  Matrix6 adjoint() const {
    const Matrix3 r = r_.matrix();
    Matrix6 ad;
    ad.topLeftCorner<3, 3>() = r;
    ad.topRightCorner<3, 3>() = SO3::hat(t_) * r;
    ad.bottomLeftCorner<3, 3>().setZero();
    ad.bottomRightCorner<3, 3>() = r;
    return ad;
  }

  /// ad(ξ) = [[[ω]×, [υ]×], [0, [ω]×]], the Lie bracket as a matrix.
  static Matrix6 small_adjoint(const Vector6& xi) {
    Matrix6 ad;
    const Matrix3 w = SO3::hat(xi.tail<3>());
    ad.topLeftCorner<3, 3>() = w;
    ad.topRightCorner<3, 3>() = SO3::hat(xi.head<3>());
    ad.bottomLeftCorner<3, 3>().setZero();
    ad.bottomRightCorner<3, 3>() = w;
    return ad;
  }

  /// J_l(ξ) = [[J_l(ω), Q(υ, ω)], [0, J_l(ω)]].
  static Matrix6 left_jacobian(const Vector6& xi) {
    const Vector3 omega = xi.tail<3>();
    const Matrix3 jl = SO3::left_jacobian(omega);
    Matrix6 j;
    j.topLeftCorner<3, 3>() = jl;
    j.topRightCorner<3, 3>() = q_block(xi.head<3>(), omega);
    j.bottomLeftCorner<3, 3>().setZero();
    j.bottomRightCorner<3, 3>() = jl;
    return j;
  }

  /// J_l⁻¹(ξ) = [[J_l⁻¹, −J_l⁻¹·Q·J_l⁻¹], [0, J_l⁻¹]].
  static Matrix6 left_jacobian_inverse(const Vector6& xi) {
    const Vector3 omega = xi.tail<3>();
    const Matrix3 jl_inv = SO3::left_jacobian_inverse(omega);
    Matrix6 j;
    j.topLeftCorner<3, 3>() = jl_inv;
    j.topRightCorner<3, 3>() = -jl_inv * q_block(xi.head<3>(), omega) * jl_inv;
    j.bottomLeftCorner<3, 3>().setZero();
    j.bottomRightCorner<3, 3>() = jl_inv;
    return j;
  }

  static Matrix6 right_jacobian(const Vector6& xi) { return left_jacobian(-xi); }
  static Matrix6 right_jacobian_inverse(const Vector6& xi) { return left_jacobian_inverse(-xi); }

  const SO3& so3() const { return r_; }
  SO3& so3() { return r_; }
  const Vector3& translation() const { return t_; }
  Vector3& translation() { return t_; }
  Matrix3 rotation_matrix() const { return r_.matrix(); }
  const Eigen::Quaterniond& quaternion() const { return r_.quaternion(); }

  Matrix4 matrix() const {
    Matrix4 m = Matrix4::Identity();
    m.topLeftCorner<3, 3>() = r_.matrix();
    m.topRightCorner<3, 1>() = t_;
    return m;
  }

  void normalize() { r_.normalize(); }
  bool is_finite() const { return r_.is_finite() && t_.allFinite(); }

 private:
  // Q(υ, ω) of Barfoot eq. 7.86: the coupling block of the SE(3) left Jacobian.
  static Matrix3 q_block(const Vector3& upsilon, const Vector3& omega) {
    const double theta2 = omega.squaredNorm();
    const double theta = std::sqrt(theta2);
    double c1, c2, c3;
    if (theta < detail::small_angle) {
      const double theta4 = theta2 * theta2;
      c1 = 1.0 / 6.0 - theta2 / 120.0 + theta4 / 5040.0;
      c2 = 1.0 / 24.0 - theta2 / 720.0 + theta4 / 40320.0;
      c3 = 1.0 / 120.0 - theta2 / 2520.0 + theta4 / 120960.0;
    } else {
      const double s = std::sin(theta);
      const double c = std::cos(theta);
      const double theta3 = theta2 * theta;
      const double theta4 = theta2 * theta2;
      c1 = (theta - s) / theta3;
      c2 = (theta2 / 2.0 + c - 1.0) / theta4;
      c3 = (2.0 * theta - 3.0 * s + theta * c) / (2.0 * theta4 * theta);
    }
    const Matrix3 v = SO3::hat(upsilon);
    const Matrix3 w = SO3::hat(omega);
    const Matrix3 wv = w * v;
    const Matrix3 vw = v * w;
    const Matrix3 wvw = wv * w;
    return 0.5 * v + c1 * (wv + vw + wvw) + c2 * (w * wv + vw * w - 3.0 * wvw) +
           c3 * (wvw * w + w * wvw);
  }

  SO3 r_;
  Vector3 t_;
};

}  // namespace subslam
