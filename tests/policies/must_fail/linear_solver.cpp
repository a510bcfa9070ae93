// expect: LinearSolver
// A linear solver without a name for reports is not a LinearSolver.
#include "subslam/solver/linear_solver.hpp"

struct NotALinearSolver {
  void analyze(const subslam::SparseSymmetric&) {}
  bool factorize(const subslam::SparseSymmetric&) { return true; }
  void solve(const Eigen::VectorXd&, Eigen::VectorXd&) {}
};
template <subslam::LinearSolver L>
void use(L&) {}

int main() {
  NotALinearSolver l;
  use(l);
}
