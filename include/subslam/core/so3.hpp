#pragma once
// SO(3), the rotation group, stored as a unit quaternion.
//
// Conventions: tangent vectors ω ∈ R³ are axis·angle; `exp` maps them to rotations and `log`
// back, with θ = |ω| ∈ [0, π]. Perturbations are on the right, X·Exp(δ), and every optional
// Jacobian out-parameter is the derivative of the result's right perturbation with respect to
// the input's. Left and right Jacobians follow Barfoot, "State Estimation for Robotics" (2017),
// eqs. 7.77 and 7.87: Exp(ω + δ) ≈ Exp(ω)·Exp(J_r(ω)·δ) ≈ Exp(J_l(ω)·δ)·Exp(ω).

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

#include "subslam/core/types.hpp"

namespace subslam {

namespace detail {
// Below this angle the closed forms lose digits to cancellation; Taylor series to θ⁴ are exact
// there to ~1e-16 relative.
inline constexpr double small_angle = 0.05;
}  // namespace detail

class SO3 {
 public:
  static constexpr int DoF = 3;
  using Tangent = Vector3;

  SO3() : q_(Eigen::Quaterniond::Identity()) {}
  /// Normalizes `q`; throws nothing, a zero quaternion gives the identity.
  explicit SO3(const Eigen::Quaterniond& q) : q_(q) { normalize(); }

  static SO3 identity() { return SO3(); }

  /// Nearest rotation to `m` (SVD projection), so a slightly non-orthogonal input is repaired.
  static SO3 from_matrix(const Matrix3& m) {
    Eigen::JacobiSVD<Matrix3> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Matrix3 r = svd.matrixU() * svd.matrixV().transpose();
    if (r.determinant() < 0) {
      Matrix3 u = svd.matrixU();
      u.col(2) = -u.col(2);
      r = u * svd.matrixV().transpose();
    }
    return SO3(Eigen::Quaterniond(r));
  }

  static Matrix3 hat(const Vector3& w) {
    Matrix3 m;
    m << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
    return m;
  }
  static Vector3 vee(const Matrix3& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

  static SO3 exp(const Vector3& w) {
    const double theta2 = w.squaredNorm();
    const double theta = std::sqrt(theta2);
    double real, imag_factor;  // q = [cos(θ/2), sin(θ/2)/θ · ω]
    if (theta < detail::small_angle) {
      real = 1.0 - theta2 / 8.0 + theta2 * theta2 / 384.0;
      imag_factor = 0.5 - theta2 / 48.0 + theta2 * theta2 / 3840.0;
    } else {
      real = std::cos(0.5 * theta);
      imag_factor = std::sin(0.5 * theta) / theta;
    }
    SO3 r;
    r.q_ = Eigen::Quaterniond(real, imag_factor * w.x(), imag_factor * w.y(), imag_factor * w.z());
    r.q_.normalize();
    return r;
  }

  /// Rotation vector with angle in [0, π]; `jacobian` (optional) receives J_r⁻¹(log X).
  Vector3 log(Matrix3* jacobian = nullptr) const {
    // Work in the hemisphere w ≥ 0 so that θ = 2·atan2(|v|, w) lies in [0, π]; atan2 keeps full
    // precision both near 0 and near π, where acos/asin would not.
    const double sign = q_.w() < 0.0 ? -1.0 : 1.0;
    const double w = sign * q_.w();
    const Vector3 v = sign * q_.vec();
    const double n2 = v.squaredNorm();
    const double n = std::sqrt(n2);
    Vector3 result;
    if (n < 1e-8) {
      // θ ≈ 2n/w; 2·atan(n/w)/n = (2/w)(1 − n²/(3w²)) + O(n⁴)
      result = (2.0 / w) * (1.0 - n2 / (3.0 * w * w)) * v;
    } else {
      result = (2.0 * std::atan2(n, w) / n) * v;
    }
    if (jacobian != nullptr) *jacobian = right_jacobian_inverse(result);
    return result;
  }

  /// `jacobian` (optional) receives d(X⁻¹)/dX = −Ad(X) = −R.
  SO3 inverse(Matrix3* jacobian = nullptr) const {
    if (jacobian != nullptr) *jacobian = -matrix();
    SO3 r;
    r.q_ = q_.conjugate();
    return r;
  }

  /// X·Y; `j_this` = Ad(Y⁻¹) = Rᵧᵀ, `j_other` = I.
  SO3 compose(const SO3& other, Matrix3* j_this = nullptr, Matrix3* j_other = nullptr) const {
    if (j_this != nullptr) *j_this = other.matrix().transpose();
    if (j_other != nullptr) j_other->setIdentity();
    SO3 r;
    r.q_ = q_ * other.q_;
    // Unnormalized products compound: a chain of poses, each composed from the one before,
    // would let the norm (and with it every rotated length) grow geometrically.
    r.normalize();
    return r;
  }

  /// X⁻¹·Y; `j_this` = −Ad(Y⁻¹X), `j_other` = I.
  SO3 between(const SO3& other, Matrix3* j_this = nullptr, Matrix3* j_other = nullptr) const {
    SO3 r;
    r.q_ = q_.conjugate() * other.q_;
    r.normalize();
    if (j_this != nullptr) *j_this = -r.matrix().transpose();
    if (j_other != nullptr) j_other->setIdentity();
    return r;
  }

  SO3 operator*(const SO3& other) const { return compose(other); }
  Vector3 operator*(const Vector3& p) const { return q_ * p; }
  /// Rotates `p`; `j_this` = −R·[p]×, `j_point` = R.
  Vector3 act(const Vector3& p, Matrix3* j_this = nullptr, Matrix3* j_point = nullptr) const {
    const Matrix3 r = matrix();
    if (j_this != nullptr) *j_this = -r * hat(p);
    if (j_point != nullptr) *j_point = r;
    return r * p;
  }

  Matrix3 adjoint() const { return matrix(); }
  Matrix3 matrix() const { return q_.toRotationMatrix(); }
  const Eigen::Quaterniond& quaternion() const { return q_; }

  /// Re-normalizes the quaternion after many compositions.
  void normalize() {
    const double n = q_.norm();
    if (!(n > 0.0) || !std::isfinite(n)) {
      q_ = Eigen::Quaterniond::Identity();
      return;
    }
    q_.coeffs() /= n;
  }

  bool is_finite() const { return q_.coeffs().allFinite(); }

  /// J_l(ω) = I + (1 − cos θ)/θ² [ω]× + (θ − sin θ)/θ³ [ω]×².
  static Matrix3 left_jacobian(const Vector3& w) {
    const double theta2 = w.squaredNorm();
    const double theta = std::sqrt(theta2);
    double a, b;
    if (theta < detail::small_angle) {
      a = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
      b = 1.0 / 6.0 - theta2 / 120.0 + theta2 * theta2 / 5040.0;
    } else {
      a = (1.0 - std::cos(theta)) / theta2;
      b = (theta - std::sin(theta)) / (theta2 * theta);
    }
    const Matrix3 k = hat(w);
    return Matrix3::Identity() + a * k + b * k * k;
  }

  /// J_l⁻¹(ω) = I − ½[ω]× + (1/θ² − cot(θ/2)/(2θ)) [ω]×², finite up to and including θ = π.
  static Matrix3 left_jacobian_inverse(const Vector3& w) {
    const double theta2 = w.squaredNorm();
    const double theta = std::sqrt(theta2);
    double c;
    if (theta < detail::small_angle) {
      c = 1.0 / 12.0 + theta2 / 720.0 + theta2 * theta2 / 30240.0;
    } else {
      const double half = 0.5 * theta;
      c = 1.0 / theta2 - std::cos(half) / (std::sin(half) * 2.0 * theta);
    }
    const Matrix3 k = hat(w);
    return Matrix3::Identity() - 0.5 * k + c * k * k;
  }

  static Matrix3 right_jacobian(const Vector3& w) { return left_jacobian(-w); }
  static Matrix3 right_jacobian_inverse(const Vector3& w) { return left_jacobian_inverse(-w); }

 private:
  Eigen::Quaterniond q_;
};

}  // namespace subslam
