#pragma once
// The linear-solver policy of the pose-graph solvers: factorizes the symmetric positive definite
// normal matrix H (sparse, fixed pattern) and solves H·x = b.
//
// ```cpp
// template <class L> concept LinearSolver = requires(L l, const SparseSymmetric& a,
//                                                    const Eigen::VectorXd& b, Eigen::VectorXd& x) {
//   l.analyze(a);                 // new pattern: symbolic analysis (ordering, elimination tree)
//   { l.factorize(a) } -> bool;   // same pattern, new values: numeric factorization;
//                                 // false when `a` is not positive definite
//   l.solve(b, x);                // after a successful factorize
//   { L::name } -> const char*;   // for reports
// };
// ```
// `analyze` is called once per topology, `factorize` once per iteration (or per damping trial),
// so a policy keeps its symbolic factor between calls. Defaults: `CholmodSupernodal`
// (solver/cholmod_supernodal.hpp); fallback `EigenLDLT` (solver/eigen_ldlt.hpp).

#include <Eigen/Core>
#include <concepts>
#include <cstddef>
#include <vector>

namespace subslam {

/// A symmetric matrix in compressed sparse columns, upper part significant: every column holds
/// its rows in ascending order; entries below the diagonal may be present (the solvers store
/// whole diagonal blocks) and are ignored.
struct SparseSymmetric {
  int n = 0;
  std::vector<int> col_ptr;  // n + 1 entries
  std::vector<int> row_index;
  std::vector<double> values;

  std::size_t nonzeros() const { return row_index.size(); }
};

template <class L>
concept LinearSolver = requires(L l, const SparseSymmetric& a, const Eigen::VectorXd& b,
                                Eigen::VectorXd& x) {
  l.analyze(a);
  { l.factorize(a) } -> std::same_as<bool>;
  l.solve(b, x);
  { L::name } -> std::convertible_to<const char*>;
};

}  // namespace subslam
