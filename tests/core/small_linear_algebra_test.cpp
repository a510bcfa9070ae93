// symmetric_eigen and SmallCholesky against Eigen's own decompositions, on random,
// ill-conditioned, semidefinite and non-finite matrices. The references are instantiated for
// dynamic sizes only (one instantiation for every size: fixed sizes cost seconds of compile time
// each, the reason the two helpers exist).
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "subslam/core/small_cholesky.hpp"
#include "subslam/core/symmetric_eigen.hpp"

using namespace subslam;

namespace {

// Q·diag(values)·Qᵀ with a random orthogonal Q.
template <int N>
Eigen::Matrix<double, N, N> with_spectrum(const Eigen::Matrix<double, N, 1>& values, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, N, N> g;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) g(i, j) = normal(rng);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Eigen::MatrixXd{g});
  const Eigen::Matrix<double, N, N> q = Eigen::MatrixXd(qr.householderQ());
  return q * values.asDiagonal() * q.transpose();
}

template <int N>
void check_against_eigen(std::mt19937_64& rng, double condition) {
  std::uniform_real_distribution<double> exponent(0.0, std::log10(condition));
  Eigen::Matrix<double, N, 1> values;
  for (int i = 0; i < N; ++i) values(i) = std::pow(10.0, exponent(rng)) * (i % 3 == 1 ? -1.0 : 1.0);
  const Eigen::Matrix<double, N, N> m = with_spectrum<N>(values, rng);
  const SymmetricEigen<N> mine = symmetric_eigen<N>(m);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> reference(Eigen::MatrixXd{m});
  const double scale = values.cwiseAbs().maxCoeff();
  CHECK((mine.values - reference.eigenvalues()).cwiseAbs().maxCoeff() < 1e-12 * scale);
  // Columns are orthonormal and diagonalize m; a column matches Eigen's up to sign wherever its
  // eigenvalue is well separated.
  CHECK((mine.vectors.transpose() * mine.vectors - Eigen::Matrix<double, N, N>::Identity()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((m * mine.vectors - mine.vectors * mine.values.asDiagonal()).cwiseAbs().maxCoeff() < 1e-12 * scale);
  for (int i = 0; i < N; ++i) {
    double gap = std::numeric_limits<double>::infinity();
    for (int j = 0; j < N; ++j)
      if (j != i) gap = std::min(gap, std::abs(mine.values(i) - mine.values(j)));
    if (gap > 1e-3 * scale)
      CHECK(std::abs(std::abs(mine.vectors.col(i).dot(reference.eigenvectors().col(i))) - 1.0) < 1e-9);
  }
}

}  // namespace

TEST_CASE("symmetric_eigen: values and vectors agree with Eigen's solver on sizes 2, 3, 5, 6, 9") {
  std::mt19937_64 rng(41);
  for (int trial = 0; trial < 50; ++trial) {
    const double condition = trial < 25 ? 1e3 : 1e10;
    check_against_eigen<2>(rng, condition);
    check_against_eigen<3>(rng, condition);
    check_against_eigen<5>(rng, condition);
    check_against_eigen<6>(rng, condition);
    check_against_eigen<9>(rng, condition);
  }
}

TEST_CASE("symmetric_eigen: the null vector of a rank-deficient AᵀA, repeated values, diagonal input, NaN") {
  std::mt19937_64 rng(43);
  std::normal_distribution<double> normal;
  // The eight-point case: A is 8×9, AᵀA has a one-dimensional null space.
  Eigen::Matrix<double, 8, 9> a;
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 9; ++j) a(i, j) = normal(rng);
  const Eigen::Matrix<double, 9, 9> ata = a.transpose() * a;
  const SymmetricEigen<9> eig = symmetric_eigen<9>(ata);
  CHECK(std::abs(eig.values(0)) < 1e-12 * eig.values(8));
  CHECK((a * eig.vectors.col(0)).norm() < 1e-10);
  CHECK(eig.vectors.col(0).norm() == doctest::Approx(1.0).epsilon(1e-12));

  const Eigen::Matrix3d repeated = with_spectrum<3>(Eigen::Vector3d(2.0, 2.0, 5.0), rng);
  const SymmetricEigen<3> r = symmetric_eigen<3>(repeated);
  CHECK(r.values(0) == doctest::Approx(2.0).epsilon(1e-12));
  CHECK(r.values(1) == doctest::Approx(2.0).epsilon(1e-12));
  CHECK(r.values(2) == doctest::Approx(5.0).epsilon(1e-12));
  CHECK((repeated * r.vectors - r.vectors * r.values.asDiagonal()).norm() < 1e-12);

  const SymmetricEigen<3> d = symmetric_eigen<3>(Eigen::Vector3d(3.0, -1.0, 0.0).asDiagonal().toDenseMatrix());
  CHECK(d.values == Eigen::Vector3d(-1.0, 0.0, 3.0));

  Eigen::Matrix3d bad = Eigen::Matrix3d::Identity();
  bad(1, 0) = bad(0, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(symmetric_eigen<3>(bad).values.allFinite());
}

TEST_CASE("SmallCholesky: solve and inverse agree with Eigen's LLT; indefinite, singular and NaN input are reported") {
  std::mt19937_64 rng(47);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix<double, 6, 6> g;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) g(i, j) = normal(rng);
    const Eigen::Matrix<double, 6, 6> spd = g * g.transpose() + 1e-3 * Eigen::Matrix<double, 6, 6>::Identity();
    Eigen::Matrix<double, 6, 1> b;
    for (int i = 0; i < 6; ++i) b(i) = normal(rng);
    const SmallCholesky<6> mine(spd);
    REQUIRE(mine.positive_definite());
    const Eigen::LLT<Eigen::MatrixXd> reference(Eigen::MatrixXd{spd});
    const Eigen::Matrix<double, 6, 1> x = mine.solve(b);
    CHECK((x - reference.solve(Eigen::VectorXd{b})).norm() < 1e-9 * x.norm());
    CHECK((spd * x - b).norm() < 1e-9 * b.norm() * spd.norm());
    CHECK((mine.inverse() * spd - Eigen::Matrix<double, 6, 6>::Identity()).cwiseAbs().maxCoeff() < 1e-8);
  }
  Eigen::Matrix2d indefinite;
  indefinite << 1.0, 2.0, 2.0, 1.0;
  CHECK_FALSE(SmallCholesky<2>(indefinite).positive_definite());
  CHECK_FALSE(SmallCholesky<2>(indefinite).solve(Eigen::Vector2d(1.0, 0.0)).allFinite());
  CHECK_FALSE(SmallCholesky<3>(Eigen::Matrix3d::Zero()).positive_definite());
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(2, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(SmallCholesky<3>(nan).positive_definite());
  Eigen::Matrix3d inf = Eigen::Matrix3d::Identity();
  inf(1, 0) = std::numeric_limits<double>::infinity();
  CHECK_FALSE(SmallCholesky<3>(inf).positive_definite());
}
