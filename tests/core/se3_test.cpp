#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "subslam/core/se3.hpp"
#include "subslam/core/so3.hpp"

using namespace subslam;

namespace {

constexpr double pi = std::numbers::pi;

Vector3 random_axis(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector3 a(n(rng), n(rng), n(rng));
  return a.normalized();
}

/// Rotation vectors covering the ordinary range and the two delicate ends: θ < 1e-8 and
/// θ within 1e-6 of π.
Vector3 random_rotation_vector(std::mt19937_64& rng, int index) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double theta;
  switch (index % 4) {
    case 0: theta = 1e-8 * u(rng); break;
    case 1: theta = pi - 1e-6 * u(rng); break;
    default: theta = pi * u(rng); break;
  }
  return theta * random_axis(rng);
}

SE3 random_se3(std::mt19937_64& rng, int index) {
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  return SE3(SO3::exp(random_rotation_vector(rng, index)), Vector3(u(rng), u(rng), u(rng)));
}

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

/// Central-difference derivative of a group-valued function f(δ) at δ = 0, mapped back to the
/// tangent at f(0) by log(f(0)⁻¹·f(δ)): the right-perturbation Jacobian.
template <typename Group, int InDim>
Eigen::Matrix<double, Group::DoF, InDim> numeric_jacobian(
    const std::function<Group(const Eigen::Matrix<double, InDim, 1>&)>& f) {
  constexpr double h = 1e-5;
  const Group f0 = f(Eigen::Matrix<double, InDim, 1>::Zero());
  Eigen::Matrix<double, Group::DoF, InDim> j;
  for (int i = 0; i < InDim; ++i) {
    Eigen::Matrix<double, InDim, 1> d = Eigen::Matrix<double, InDim, 1>::Zero();
    d(i) = h;
    const auto plus = f0.inverse().compose(f(d)).log();
    const auto minus = f0.inverse().compose(f(-d)).log();
    j.col(i) = (plus - minus) / (2.0 * h);
  }
  return j;
}

}  // namespace

TEST_CASE("SO3 exp/log round trip, including theta near 0 and near pi") {
  std::mt19937_64 rng(7);
  double worst = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const SO3 r = SO3::exp(random_rotation_vector(rng, i));
    const SO3 back = SO3::exp(r.log());
    worst = std::max(worst, max_abs(back.matrix() - r.matrix()));
  }
  CHECK(worst < 1e-12);
}

TEST_CASE("SO3 log returns the angle in [0, pi] and the right axis") {
  const Vector3 axis = Vector3(1.0, 2.0, -0.5).normalized();
  for (double theta : {0.0, 1e-12, 1e-9, 1e-4, 0.3, 1.0, 2.5, pi - 1e-7, pi}) {
    const Vector3 w = SO3::exp(theta * axis).log();
    CHECK(w.norm() == doctest::Approx(theta).epsilon(1e-12).scale(1.0));
    if (theta > 1e-6 && theta < pi - 1e-3) CHECK(max_abs(w.normalized() - axis) < 1e-12);
  }
  // Angles just above π wrap to the other side.
  const Vector3 w = SO3::exp((pi + 0.1) * axis).log();
  CHECK(w.norm() == doctest::Approx(pi - 0.1));
  CHECK(max_abs(w.normalized() + axis) < 1e-12);
}

TEST_CASE("SE3 exp(log(X)) == X to 1e-12 for 10^4 random X") {
  std::mt19937_64 rng(11);
  double worst = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const SE3 x = random_se3(rng, i);
    const SE3 back = SE3::exp(x.log());
    worst = std::max(worst, max_abs(back.matrix() - x.matrix()));
  }
  CHECK(worst < 1e-12);
}

TEST_CASE("SE3 log(exp(xi)) == xi away from pi") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    Vector6 xi;
    for (int k = 0; k < 6; ++k) xi(k) = 3.0 * u(rng);
    xi.tail<3>() = (i % 3 == 0 ? 1e-9 : 0.9 * pi) * u(rng) * random_axis(rng);
    CHECK(max_abs(SE3::exp(xi).log() - xi) < 1e-11);
  }
}

TEST_CASE("SO3 and SE3 left/right Jacobians match central differences") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    const Vector3 w = random_rotation_vector(rng, i) * 0.999;  // stay off the π wrap
    // Exp(ω + δ) = Exp(ω)·Exp(J_r δ)  and  Exp(ω + δ) = Exp(J_l δ)·Exp(ω)
    const Matrix3 jr = numeric_jacobian<SO3, 3>([&](const Vector3& d) { return SO3::exp(w + d); });
    worst = std::max(worst, max_abs(jr - SO3::right_jacobian(w)));
    constexpr double h3 = 1e-5;
    Matrix3 jl;
    for (int k = 0; k < 3; ++k) {
      Vector3 d = Vector3::Zero();
      d(k) = h3;
      jl.col(k) = ((SO3::exp(w + d) * SO3::exp(w).inverse()).log() -
                   (SO3::exp(w - d) * SO3::exp(w).inverse()).log()) / (2.0 * h3);
    }
    worst = std::max(worst, max_abs(jl - SO3::left_jacobian(w)));
    worst = std::max(worst, max_abs(SO3::right_jacobian(w) * SO3::right_jacobian_inverse(w) -
                                    Matrix3::Identity()));

    Vector6 xi;
    xi.head<3>() = Vector3(u(rng), u(rng), u(rng));
    xi.tail<3>() = w;
    const Matrix6 jr6 =
        numeric_jacobian<SE3, 6>([&](const Vector6& d) { return SE3::exp(xi + d); });
    worst = std::max(worst, max_abs(jr6 - SE3::right_jacobian(xi)));
    // Left Jacobian: Exp(ξ + δ)·Exp(ξ)⁻¹ = Exp(J_l δ), differentiated at the identity.
    constexpr double h = 1e-5;
    Matrix6 jl6;
    for (int k = 0; k < 6; ++k) {
      Vector6 d = Vector6::Zero();
      d(k) = h;
      jl6.col(k) = ((SE3::exp(xi + d) * SE3::exp(xi).inverse()).log() -
                    (SE3::exp(xi - d) * SE3::exp(xi).inverse()).log()) / (2.0 * h);
    }
    worst = std::max(worst, max_abs(jl6 - SE3::left_jacobian(xi)));
    worst = std::max(worst, max_abs(SE3::left_jacobian(xi) * SE3::left_jacobian_inverse(xi) -
                                    Matrix6::Identity()));
    worst = std::max(worst, max_abs(SE3::right_jacobian(xi) * SE3::right_jacobian_inverse(xi) -
                                    Matrix6::Identity()));
  }
  CHECK(worst < 1e-6);
}

TEST_CASE("SE3 Jacobians of log, inverse, compose, between and act match central differences") {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    const SE3 x = SE3(SO3::exp(0.99 * random_rotation_vector(rng, i + 2)), Vector3(u(rng), u(rng), u(rng)));
    const SE3 y = SE3(SO3::exp(random_rotation_vector(rng, i + 3)), Vector3(u(rng), u(rng), u(rng)));

    Matrix6 j_log;
    x.log(&j_log);
    constexpr double h = 1e-5;
    Matrix6 numeric;
    for (int k = 0; k < 6; ++k) {
      Vector6 d = Vector6::Zero();
      d(k) = h;
      numeric.col(k) = ((x * SE3::exp(d)).log() - (x * SE3::exp(-d)).log()) / (2.0 * h);
    }
    worst = std::max(worst, max_abs(numeric - j_log));

    Matrix6 j_inv;
    x.inverse(&j_inv);
    worst = std::max(worst, max_abs(numeric_jacobian<SE3, 6>([&](const Vector6& d) {
                                      return (x * SE3::exp(d)).inverse();
                                    }) - j_inv));

    Matrix6 j_a, j_b;
    x.compose(y, &j_a, &j_b);
    worst = std::max(worst, max_abs(numeric_jacobian<SE3, 6>([&](const Vector6& d) {
                                      return (x * SE3::exp(d)) * y;
                                    }) - j_a));
    worst = std::max(worst, max_abs(numeric_jacobian<SE3, 6>([&](const Vector6& d) {
                                      return x * (y * SE3::exp(d));
                                    }) - j_b));

    x.between(y, &j_a, &j_b);
    worst = std::max(worst, max_abs(numeric_jacobian<SE3, 6>([&](const Vector6& d) {
                                      return (x * SE3::exp(d)).between(y);
                                    }) - j_a));
    worst = std::max(worst, max_abs(numeric_jacobian<SE3, 6>([&](const Vector6& d) {
                                      return x.between(y * SE3::exp(d));
                                    }) - j_b));

    const Vector3 p(u(rng), u(rng), u(rng));
    Eigen::Matrix<double, 3, 6> j_act;
    Matrix3 j_point;
    x.act(p, &j_act, &j_point);
    for (int k = 0; k < 6; ++k) {
      Vector6 d = Vector6::Zero();
      d(k) = h;
      const Vector3 col = ((x * SE3::exp(d)) * p - (x * SE3::exp(-d)) * p) / (2.0 * h);
      worst = std::max(worst, max_abs(col - j_act.col(k)));
    }
    for (int k = 0; k < 3; ++k) {
      Vector3 d = Vector3::Zero();
      d(k) = h;
      worst = std::max(worst, max_abs((x * (p + d) - x * (p - d)) / (2.0 * h) - j_point.col(k)));
    }

    Matrix3 j_so3_log;
    x.so3().log(&j_so3_log);
    worst = std::max(worst, max_abs(j_so3_log - SO3::right_jacobian_inverse(x.so3().log())));
  }
  CHECK(worst < 1e-6);
}

TEST_CASE("SE3 adjoint and small adjoint") {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const SE3 x = random_se3(rng, i + 2);
    Vector6 xi;
    for (int k = 0; k < 6; ++k) xi(k) = u(rng);
    CHECK(max_abs((x * SE3::exp(xi) * x.inverse()).matrix() - SE3::exp(x.adjoint() * xi).matrix()) < 1e-10);
    // J_l(ξ) = J_r(ξ)·... relation through the adjoint: J_l(ξ) = Ad(Exp(ξ))·J_r(ξ)
    CHECK(max_abs(SE3::left_jacobian(xi) - SE3::exp(xi).adjoint() * SE3::right_jacobian(xi)) < 1e-10);
    // First order: J_r⁻¹(ξ) ≈ I + ½ ad(ξ) for small ξ.
    const Vector6 small = 1e-4 * xi;
    CHECK(max_abs(SE3::right_jacobian_inverse(small) -
                  (Matrix6::Identity() + 0.5 * SE3::small_adjoint(small))) < 1e-8);
  }
}

TEST_CASE("SE3 conversions: quaternion, rotation matrix, 4x4, normalization") {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Vector3(0.0, 0.6, 0.8)));
  const Vector3 t(1.0, -2.0, 3.0);
  const SE3 x(q, t);
  CHECK(max_abs(SE3::from_matrix(x.matrix()).matrix() - x.matrix()) < 1e-15);
  CHECK(max_abs(SE3(x.rotation_matrix(), t).matrix() - x.matrix()) < 1e-15);
  CHECK(std::abs(x.quaternion().angularDistance(q)) < 1e-15);

  // A non-orthogonal rotation block is projected onto SO(3).
  Matrix3 noisy = x.rotation_matrix();
  noisy(0, 1) += 1e-3;
  const SE3 repaired(noisy, t);
  CHECK(max_abs(repaired.rotation_matrix() * repaired.rotation_matrix().transpose() - Matrix3::Identity()) < 1e-14);
  CHECK(repaired.rotation_matrix().determinant() == doctest::Approx(1.0));

  // An unnormalized quaternion is normalized on construction; many compositions stay unit.
  const SE3 scaled(Eigen::Quaterniond(2.0 * q.w(), 2.0 * q.x(), 2.0 * q.y(), 2.0 * q.z()), t);
  CHECK(scaled.quaternion().norm() == doctest::Approx(1.0).epsilon(1e-15));
  SE3 chain;
  for (int i = 0; i < 100000; ++i) chain = chain * x;
  chain.normalize();
  CHECK(chain.quaternion().norm() == doctest::Approx(1.0).epsilon(1e-15));
  CHECK(chain.is_finite());

  const SE3 bad(Eigen::Quaterniond(1.0, 0.0, 0.0, 0.0), Vector3(std::nan(""), 0.0, 0.0));
  CHECK_FALSE(bad.is_finite());
}

TEST_CASE("SE3 group laws") {
  std::mt19937_64 rng(23);
  for (int i = 0; i < 100; ++i) {
    const SE3 a = random_se3(rng, i), b = random_se3(rng, i + 1), c = random_se3(rng, i + 2);
    CHECK(max_abs(((a * b) * c).matrix() - (a * (b * c)).matrix()) < 1e-12);
    CHECK(max_abs((a * a.inverse()).matrix() - Matrix4::Identity()) < 1e-12);
    CHECK(max_abs(a.between(b).matrix() - (a.inverse() * b).matrix()) < 1e-12);
    const Vector3 p(1.0, 2.0, 3.0);
    CHECK(max_abs((a.matrix() * p.homogeneous()).head<3>() - a * p) < 1e-12);
  }
}
