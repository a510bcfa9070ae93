#include <doctest/doctest.h>

#include <random>
#include <subslam/solver/edge_error.hpp>

using namespace subslam;

namespace {

SE3 random_pose(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  Vector6 xi;
  for (int k = 0; k < 6; ++k) xi[k] = n(rng);
  return SE3::exp(xi);
}

void check_jacobians(ErrorModel model, double rotation_scale) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const SE3 xi = random_pose(rng, 1.0);
    const SE3 xj = random_pose(rng, 1.0);
    // A measurement near the truth and one far from it (large residuals).
    const SE3 z = trial % 2 == 0 ? xi.between(xj) * random_pose(rng, rotation_scale)
                                 : random_pose(rng, 1.0);
    const SE3 z_inv = z.inverse();
    Matrix6 ji, jj;
    edge_error(z_inv, xi, xj, model, &ji, &jj);
    const double h = 1e-6;
    Matrix6 ni, nj;
    for (int k = 0; k < 6; ++k) {
      Vector6 d = Vector6::Zero();
      d[k] = h;
      ni.col(k) = (edge_error(z_inv, xi * SE3::exp(d), xj, model) -
                   edge_error(z_inv, xi * SE3::exp(-d), xj, model)) / (2 * h);
      nj.col(k) = (edge_error(z_inv, xi, xj * SE3::exp(d), model) -
                   edge_error(z_inv, xi, xj * SE3::exp(-d), model)) / (2 * h);
    }
    CHECK((ji - ni).cwiseAbs().maxCoeff() < 1e-6);
    CHECK((jj - nj).cwiseAbs().maxCoeff() < 1e-6);
  }
}

}  // namespace

TEST_CASE("log error: analytic Jacobians match numeric ones to 1e-6") {
  check_jacobians(ErrorModel::log, 0.1);
}

TEST_CASE("quaternion (g2o) error: analytic Jacobians match numeric ones to 1e-6") {
  check_jacobians(ErrorModel::quaternion, 0.1);
}

TEST_CASE("the two error models agree to second order near zero, with converted information") {
  const SE3 xi = SE3::exp((Vector6() << 1, 2, 3, 0.1, 0.2, 0.3).finished());
  const Vector6 small = (Vector6() << 1e-4, -2e-4, 3e-4, 2e-4, 1e-4, -3e-4).finished();
  const SE3 xj = xi * SE3::exp(small);
  const SE3 z_inv = SE3::identity();
  Matrix6 info = Matrix6::Identity();
  info(3, 4) = info(4, 3) = 0.2;
  const Vector6 el = edge_error(z_inv, xi, xj, ErrorModel::log);
  const Vector6 eq = edge_error(z_inv, xi, xj, ErrorModel::quaternion);
  const double cl = el.dot(info * el);
  const double cq = eq.dot(model_information(info, ErrorModel::quaternion) * eq);
  CHECK(std::abs(cl - cq) < 1e-3 * cl);
}
