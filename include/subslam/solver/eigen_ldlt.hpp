#pragma once
// Eigen's SimplicialLDLT (AMD ordering) as a `LinearSolver`: no BLAS, no SuiteSparse, slower
// than CHOLMOD's supernodal factorization on large graphs. A fallback and a cross-check.

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>

#include "subslam/solver/linear_solver.hpp"

namespace subslam {

class EigenLDLT {
 public:
  static constexpr const char* name = "eigen_ldlt";

  void analyze(const SparseSymmetric& a) {
    copy(a, true);
    ldlt_.analyzePattern(matrix_);
  }

  bool factorize(const SparseSymmetric& a) {
    copy(a, false);
    ldlt_.factorize(matrix_);
    if (ldlt_.info() != Eigen::Success) return false;
    // LDLᵀ of an indefinite matrix succeeds; a normal matrix must have a positive D.
    return ldlt_.vectorD().size() == 0 || ldlt_.vectorD().minCoeff() > 0.0;
  }

  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) { x = ldlt_.solve(b); }

 private:
  using Matrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

  void copy(const SparseSymmetric& a, bool pattern) {
    if (pattern) {
      matrix_ = Matrix(a.n, a.n);
      matrix_.resizeNonZeros(static_cast<Eigen::Index>(a.nonzeros()));
      std::copy(a.col_ptr.begin(), a.col_ptr.end(), matrix_.outerIndexPtr());
      std::copy(a.row_index.begin(), a.row_index.end(), matrix_.innerIndexPtr());
    }
    std::copy(a.values.begin(), a.values.end(), matrix_.valuePtr());
  }

  Matrix matrix_;
  Eigen::SimplicialLDLT<Matrix, Eigen::Upper, Eigen::AMDOrdering<int>> ldlt_;
};

static_assert(LinearSolver<EigenLDLT>);

}  // namespace subslam
