// expect: PoseGraphSolver
// A solver whose solve() returns a bool instead of a SolveReport is not a PoseGraphSolver.
#include "subslam/solver/pose_graph_solver.hpp"

struct NotASolver {
  bool solve(subslam::PoseGraph&, const subslam::SolveOptions&) { return true; }
};
template <subslam::PoseGraphSolver S>
void use(S&) {}

int main() {
  NotASolver s;
  use(s);
}
