#include <doctest/doctest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <subslam/solver/cholmod_supernodal.hpp>

using namespace subslam;

namespace {

// The upper triangle of a dense symmetric matrix as SparseSymmetric (exact zeros left out).
SparseSymmetric upper(const Eigen::MatrixXd& m) {
  SparseSymmetric a;
  a.n = static_cast<int>(m.rows());
  a.col_ptr.push_back(0);
  for (int c = 0; c < a.n; ++c) {
    for (int r = 0; r <= c; ++r)
      if (m(r, c) != 0.0) {
        a.row_index.push_back(r);
        a.values.push_back(m(r, c));
      }
    a.col_ptr.push_back(static_cast<int>(a.row_index.size()));
  }
  return a;
}

// A 2-D lattice Laplacian plus identity with random positive edge weights: SPD, surface-like.
Eigen::MatrixXd lattice(int side, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> w(0.5, 2.0);
  const int n = side * side;
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(n, n);
  const auto link = [&](int i, int j) {
    const double x = w(rng);
    m(i, i) += x;
    m(j, j) += x;
    m(i, j) -= x;
    m(j, i) -= x;
  };
  for (int r = 0; r < side; ++r)
    for (int c = 0; c < side; ++c) {
      if (c + 1 < side) link(r * side + c, r * side + c + 1);
      if (r + 1 < side) link(r * side + c, (r + 1) * side + c);
    }
  return m;
}

using Ordering = CholmodSupernodal::Ordering;

CholmodSupernodal::Options forced(bool supernodal, Ordering ordering) {
  CholmodSupernodal::Options o;
  o.simplicial_below_flops_per_nonzero = supernodal ? 0.0 : 1e12;
  o.ordering = ordering;
  return o;
}

}  // namespace

TEST_CASE("CholmodSupernodal: simplicial and supernodal, AMD and nested dissection solve alike") {
  const Eigen::MatrixXd m = lattice(24, 3);
  const SparseSymmetric a = upper(m);
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  Eigen::VectorXd b(m.rows());
  for (Eigen::Index k = 0; k < b.size(); ++k) b[k] = g(rng);
  const Eigen::VectorXd expected = m.llt().solve(b);
  for (const bool supernodal : {false, true})
    for (const Ordering ordering : {Ordering::amd, Ordering::nested_dissection}) {
      CAPTURE(supernodal);
      CAPTURE(static_cast<int>(ordering));
      CholmodSupernodal solver(forced(supernodal, ordering));
      solver.analyze(a);
      CHECK(solver.supernodal() == supernodal);
      CHECK(std::string(solver.ordering()) == (ordering == Ordering::amd ? "amd" : "nesdis"));
      CHECK(solver.factor_flops() > 0.0);
      REQUIRE(solver.factorize(a));
      Eigen::VectorXd x;
      solver.solve(b, x);
      CHECK((x - expected).norm() <= 1e-10 * expected.norm());
      // A refactorization of new values on the same pattern uses the same analysis.
      SparseSymmetric twice = a;
      for (double& v : twice.values) v *= 2.0;
      REQUIRE(solver.factorize(twice));
      solver.solve(b, x);
      CHECK((2.0 * x - expected).norm() <= 1e-10 * expected.norm());
    }
}

TEST_CASE("CholmodSupernodal: automatic keeps nested dissection only when it saves enough flops") {
  const SparseSymmetric a = upper(lattice(30, 1));
  CholmodSupernodal amd(forced(true, Ordering::amd));
  CholmodSupernodal nd(forced(true, Ordering::nested_dissection));
  amd.analyze(a);
  nd.analyze(a);
  for (const double gain : {1.0, 0.5 * nd.factor_flops() / amd.factor_flops()}) {
    CAPTURE(gain);
    CholmodSupernodal::Options o = forced(true, Ordering::automatic);
    o.nested_dissection_above_flops = 0.0;
    o.nested_dissection_gain = std::min(gain, 1.0);
    CholmodSupernodal solver(o);
    solver.analyze(a);
    const bool keep = nd.factor_flops() <= o.nested_dissection_gain * amd.factor_flops();
    CHECK(std::string(solver.ordering()) == (keep ? "nesdis" : "amd"));
    CHECK(solver.factor_flops() == (keep ? nd.factor_flops() : amd.factor_flops()));
    // The next pattern of the same size uses the winner alone, with the same result.
    solver.analyze(a);
    CHECK(std::string(solver.ordering()) == (keep ? "nesdis" : "amd"));
    REQUIRE(solver.factorize(a));
  }
}

TEST_CASE("CholmodSupernodal: automatic compares again once a pattern of a compared size turns simplicial") {
  // What a solve that decouples switched-off loops does: the same unknowns, far fewer couplings.
  const SparseSymmetric full = upper(lattice(30, 1));
  const SparseSymmetric sparse = upper(Eigen::MatrixXd::Identity(900, 900) * 2.0);
  CholmodSupernodal amd(forced(true, Ordering::amd));
  CholmodSupernodal nd(forced(true, Ordering::nested_dissection));
  amd.analyze(full);
  nd.analyze(full);
  REQUIRE(amd.factor_flops() < nd.factor_flops());  // on a lattice this small AMD needs fewer
  CholmodSupernodal::Options o;
  o.simplicial_below_flops_per_nonzero = 2.0;  // the lattice supernodal, the diagonal simplicial
  o.nested_dissection_above_flops = 0.5 * amd.factor_flops();  // the diagonal far below
  o.nested_dissection_gain = 1.0;  // NESDIS kept at equal flops, as on the diagonal
  CholmodSupernodal solver(o);
  solver.analyze(full);
  REQUIRE(solver.supernodal());
  REQUIRE(std::string(solver.ordering()) == "amd");
  // The first smaller pattern inherits the winner (the last factor was supernodal, as the one
  // compared); after its simplicial factor the next is compared again although its flops are
  // far below nested_dissection_above_flops, and then inherits that comparison's winner.
  solver.analyze(sparse);
  CHECK(std::string(solver.ordering()) == "amd");
  CHECK_FALSE(solver.supernodal());
  solver.analyze(sparse);
  CHECK(std::string(solver.ordering()) == "nesdis");
  REQUIRE(solver.factorize(sparse));
  solver.analyze(sparse);
  CHECK(std::string(solver.ordering()) == "nesdis");
}

TEST_CASE("CholmodSupernodal: a matrix that is not positive definite fails in both factorizations") {
  Eigen::MatrixXd m = lattice(8, 2);
  m(10, 10) = -1.0;
  const SparseSymmetric a = upper(m);
  for (const bool supernodal : {false, true}) {
    CAPTURE(supernodal);
    CholmodSupernodal solver(forced(supernodal, Ordering::automatic));
    solver.analyze(a);
    CHECK_FALSE(solver.factorize(a));
  }
}

TEST_CASE("CholmodSupernodal: the default picks simplicial on a small graph, supernodal on a dense one") {
  CholmodSupernodal small;
  small.analyze(upper(lattice(10, 4)));
  CHECK_FALSE(small.supernodal());
  CholmodSupernodal dense;
  Eigen::MatrixXd m = Eigen::MatrixXd::Constant(400, 400, 0.001);
  m.diagonal().setConstant(2.0);
  dense.analyze(upper(m));
  CHECK(dense.supernodal());
}

TEST_CASE("CholmodSupernodal::Options::validate names what is wrong") {
  CholmodSupernodal::Options o;
  CHECK_NOTHROW(o.validate());
  o.simplicial_below_flops_per_nonzero = -1.0;
  CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("simplicial_below_flops_per_nonzero"), Error);
  o = {};
  o.nested_dissection_above_flops = std::nan("");
  CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("nested_dissection_above_flops"), Error);
  CHECK_THROWS_AS(CholmodSupernodal{o}, Error);
  o = {};
  o.nested_dissection_gain = 0.0;
  CHECK_THROWS_WITH_AS(o.validate(), doctest::Contains("nested_dissection_gain"), Error);
}
