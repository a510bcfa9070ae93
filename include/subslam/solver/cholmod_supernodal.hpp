#pragma once
// CHOLMOD's Cholesky factorization as a `LinearSolver` (the default policy): ordering and symbolic
// analysis once per pattern, numeric refactorization per call, solves with reused workspace.
// Owns its cholmod_common; movable, not copyable.
//
// Supernodal or simplicial is CHOLMOD's own choice (CHOLMOD_AUTO: simplicial when the flops per
// nonzero of L are below `Options::simplicial_below_flops_per_nonzero`), with the threshold moved
// from CHOLMOD's 40 to where the two met on this project's graphs with OpenBLAS (the BLAS
// tools/install-deps.sh installs): the supernodal path calls BLAS per supernode, which pays on
// smallGrid3D (100 flops per nonzero, 744 unknowns: whole solve 0.67-0.77x at 80), while the
// staged rule's decoupled 2D patterns of manhattan with 1000 wrong loops run 1.4x slower at 40
// and the same at 60-90. (On ATLAS, whose calls copy each block, the two met at 150.)
// docs/benchmarks.md, "OpenBLAS's threaded build with one thread", has the figures.
// Ordering (`Options::ordering`, automatic by default): AMD; on large factorizations CHOLMOD's
// nested dissection (NESDIS) is tried as well and kept when it needs clearly fewer flops, then
// used alone for later patterns of the same size while their factors stay of the same kind
// (supernodal or simplicial; at a change of kind both are compared again). On surface-like
// graphs it needs 45% fewer
// flops at 10k vertices (synthetic sphere); on sphere2500 14% fewer but no less time, and on
// small graphs its analysis costs more than it saves.

#include <cholmod.h>

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <memory>

#include "subslam/core/error.hpp"
#include "subslam/solver/linear_solver.hpp"

namespace subslam {

class CholmodSupernodal {
 public:
  static constexpr const char* name = "cholmod_supernodal";

  enum class Ordering { automatic, amd, nested_dissection };

  struct Options {
    /// Simplicial factorization below this many flops per nonzero of L, supernodal above;
    /// 0: always supernodal.
    double simplicial_below_flops_per_nonzero = 80.0;
    /// `automatic`: AMD, and nested dissection (NESDIS) tried as well when AMD's factorization
    /// needs at least `nested_dissection_above_flops`; it is kept when it needs at most
    /// `nested_dissection_gain` times AMD's flops (its supernodes are smaller, so a few percent
    /// fewer flops did not make it faster). `amd`, `nested_dissection`: that ordering alone.
    Ordering ordering = Ordering::automatic;
    double nested_dissection_above_flops = 5e8;
    double nested_dissection_gain = 0.8;

    void validate() const {
      if (!(simplicial_below_flops_per_nonzero >= 0.0) || !std::isfinite(simplicial_below_flops_per_nonzero))
        throw Error(ErrorKind::invalid_argument,
                    "CholmodSupernodal::Options: simplicial_below_flops_per_nonzero must be finite and >= 0");
      if (!(nested_dissection_above_flops >= 0.0))
        throw Error(ErrorKind::invalid_argument,
                    "CholmodSupernodal::Options: nested_dissection_above_flops must be >= 0");
      if (!(nested_dissection_gain > 0.0 && nested_dissection_gain <= 1.0))
        throw Error(ErrorKind::invalid_argument,
                    "CholmodSupernodal::Options: nested_dissection_gain must be in (0, 1]");
    }
  };

  CholmodSupernodal() : CholmodSupernodal(Options{}) {}
  explicit CholmodSupernodal(const Options& options) : state_(std::make_unique<State>()) {
    options.validate();
    cholmod_common& c = state_->common;
    if (options.simplicial_below_flops_per_nonzero > 0.0) {
      c.supernodal = CHOLMOD_AUTO;
      c.supernodal_switch = options.simplicial_below_flops_per_nonzero;
    }
    state_->options = options;
  }

  void analyze(const SparseSymmetric& a) {
    State& s = *state_;
    const bool last_supernodal = s.factor != nullptr && s.factor->is_super != 0;
    s.free_factor();
    cholmod_sparse view = s.view(a);
    const Options& o = s.options;
    if (o.ordering == Ordering::nested_dissection && s.analyze(view, CHOLMOD_NESDIS)) return;
    // A new pattern of the size compared last (a solve that decouples loops) is close to the
    // last one: it keeps the ordering that won there instead of paying for both again, as long
    // as the last factor was of the kind (supernodal or simplicial) the comparison was made on.
    // Once decoupling has shrunk the pattern to a simplicial factor, the two are compared again
    // on it, whatever its flops: there AMD won on manhattan random1000 (5.8e6 against 6.6e6
    // flops, at half NESDIS's analysis time per rebuild) and NESDIS on city10000 random1000
    // (6.5e7 against 8.5e7).
    const bool same_size = o.ordering == Ordering::automatic && a.n == s.compared_n;
    const bool inherit = same_size && last_supernodal == s.compared_supernodal;
    if (inherit && s.winner == CHOLMOD_NESDIS && s.analyze(view, CHOLMOD_NESDIS)) return;
    if (!s.analyze(view, CHOLMOD_AMD)) return;
    if (o.ordering != Ordering::automatic || (inherit && s.winner == CHOLMOD_AMD) ||
        (!same_size && !(s.flops >= o.nested_dissection_above_flops)))
      return;
    cholmod_factor* amd = s.factor;
    const double amd_flops = s.flops;
    s.factor = nullptr;
    // A CHOLMOD built without its partition module fails here: AMD's analysis stands.
    if (s.analyze(view, CHOLMOD_NESDIS) && s.flops <= o.nested_dissection_gain * amd_flops) {
      cholmod_free_factor(&amd, &s.common);
    } else {
      s.free_factor();
      s.factor = amd;
      s.flops = amd_flops;
    }
    s.compared_n = a.n;
    s.winner = s.factor->ordering == CHOLMOD_NESDIS ? CHOLMOD_NESDIS : CHOLMOD_AMD;
    s.compared_supernodal = s.factor->is_super != 0;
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
  /// Flops of one factorization (CHOLMOD's count for a simplicial LL') after the last analyze.
  double factor_flops() const { return state_->factor == nullptr ? 0.0 : state_->flops; }
  /// Whether the last analyze chose the supernodal factorization (false: simplicial).
  bool supernodal() const { return state_->factor != nullptr && state_->factor->is_super != 0; }
  /// "amd" or "nesdis" after the last analyze ("" before).
  const char* ordering() const {
    if (state_->factor == nullptr) return "";
    return state_->factor->ordering == CHOLMOD_NESDIS ? "nesdis" : "amd";
  }

 private:
  struct State {
    cholmod_common common{};
    cholmod_factor* factor = nullptr;
    cholmod_dense* x = nullptr;
    cholmod_dense* y = nullptr;
    cholmod_dense* e = nullptr;
    double flops = 0.0;
    Options options;
    int compared_n = -1;  // size of the last pattern on which both orderings were compared
    int winner = 0;       // the ordering that won there (0: none compared yet)
    bool compared_supernodal = false;  // the kind of factor the winner was chosen on

    State() {
      cholmod_start(&common);
      common.supernodal = CHOLMOD_SUPERNODAL;
      // One ordering per cholmod_analyze call; analyze() picks which and compares them itself.
      common.nmethods = 1;
      common.method[0].ordering = CHOLMOD_AMD;
      common.postorder = 1;
      // A simplicial factorization is LL', so that a matrix that is not positive definite fails
      // (minor < n) as the supernodal one does, instead of an indefinite LDL'.
      common.final_ll = 1;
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

    // One symbolic analysis with `ordering` into `factor`; false (and `factor` null) on failure.
    bool analyze(cholmod_sparse& view, int ordering) {
      common.method[0].ordering = ordering;
      factor = cholmod_analyze(&view, &common);
      flops = common.fl;
      if (factor != nullptr) return true;
      common.status = CHOLMOD_OK;
      return false;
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
