#pragma once
// CHOLMOD's supernodal Cholesky factorization as a `LinearSolver` (the default policy): AMD
// ordering and symbolic analysis once per pattern, numeric refactorization per call, solves with
// reused workspace. Owns its cholmod_common; movable, not copyable.

#include <cholmod.h>

#include <Eigen/Core>
#include <cstddef>
#include <memory>

#include "subslam/solver/linear_solver.hpp"

namespace subslam {

class CholmodSupernodal {
 public:
  static constexpr const char* name = "cholmod_supernodal";

  CholmodSupernodal() : state_(std::make_unique<State>()) {}

  void analyze(const SparseSymmetric& a) {
    state_->free_factor();
    cholmod_sparse view = state_->view(a);
    state_->factor = cholmod_analyze(&view, &state_->common);
  }

  bool factorize(const SparseSymmetric& a) {
    if (state_->factor == nullptr) return false;
    cholmod_sparse view = state_->view(a);
    const int ok = cholmod_factorize(&view, state_->factor, &state_->common);
    return ok != 0 && state_->common.status == CHOLMOD_OK &&
           state_->factor->minor == state_->factor->n;
  }

  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
    State& s = *state_;
    cholmod_dense rhs{};
    rhs.nrow = static_cast<std::size_t>(b.size());
    rhs.ncol = 1;
    rhs.nzmax = rhs.nrow;
    rhs.d = rhs.nrow;
    rhs.x = const_cast<double*>(b.data());  // read only: cholmod_solve2 does not write B
    rhs.xtype = CHOLMOD_REAL;
    rhs.dtype = CHOLMOD_DOUBLE;
    cholmod_solve2(CHOLMOD_A, s.factor, &rhs, nullptr, &s.x, nullptr, &s.y, &s.e, &s.common);
    x = Eigen::Map<const Eigen::VectorXd>(static_cast<const double*>(s.x->x), b.size());
  }

  /// Nonzeros of the factor L after the last analyze (0 before).
  std::size_t factor_nonzeros() const {
    const cholmod_factor* f = state_->factor;
    if (f == nullptr) return 0;
    if (f->is_super) return f->xsize;
    return f->nzmax;
  }

 private:
  struct State {
    cholmod_common common{};
    cholmod_factor* factor = nullptr;
    cholmod_dense* x = nullptr;
    cholmod_dense* y = nullptr;
    cholmod_dense* e = nullptr;

    State() {
      cholmod_start(&common);
      common.supernodal = CHOLMOD_SUPERNODAL;
      // AMD alone: METIS and trying several orderings changed nnz(L) by a few percent on pose
      // graphs but cost several analyses.
      common.nmethods = 1;
      common.method[0].ordering = CHOLMOD_AMD;
      common.postorder = 1;
      common.quick_return_if_not_posdef = 1;
      common.print = 0;  // failures are reported through factorize()'s result
    }
    ~State() {
      free_factor();
      cholmod_free_dense(&x, &common);
      cholmod_free_dense(&y, &common);
      cholmod_free_dense(&e, &common);
      cholmod_finish(&common);
    }
    State(const State&) = delete;
    State& operator=(const State&) = delete;

    void free_factor() {
      if (factor != nullptr) cholmod_free_factor(&factor, &common);
    }

    static cholmod_sparse view(const SparseSymmetric& a) {
      cholmod_sparse v{};
      v.nrow = v.ncol = static_cast<std::size_t>(a.n);
      v.nzmax = a.nonzeros();
      v.p = const_cast<int*>(a.col_ptr.data());  // CHOLMOD reads A, never writes it
      v.i = const_cast<int*>(a.row_index.data());
      v.x = const_cast<double*>(a.values.data());
      v.stype = 1;  // upper triangle significant, lower ignored
      v.itype = CHOLMOD_INT;
      v.xtype = CHOLMOD_REAL;
      v.dtype = CHOLMOD_DOUBLE;
      v.sorted = 1;
      v.packed = 1;
      return v;
    }
  };

  std::unique_ptr<State> state_;
};

static_assert(LinearSolver<CholmodSupernodal>);

}  // namespace subslam
