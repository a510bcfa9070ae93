#include <doctest/doctest.h>

#include <random>
#include <subslam/solver/gauss_newton_solver.hpp>

using namespace subslam;

// The switchable residual's derivatives, checked through the solver: GN stops where its analytic
// gradient vanishes; if ∂(ψ·e)/∂s = e and ∂(ψ·e)/∂δ = ψ·J were wrong, the numeric gradient of the
// objective at that point would not vanish.
TEST_CASE("switchable objective: numeric gradient is zero where GN converged") {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.05);
  PoseGraph g;
  g.new_submap();
  std::vector<SE3> truth;
  for (int k = 0; k < 12; ++k) truth.push_back(SE3(SO3::exp(Vector3(0, 0, 0.4 * k)), Vector3(k, 0.3 * k, 0)));
  for (int k = 0; k < 12; ++k) g.add_vertex(truth[k], 0, k == 0);
  const auto noisy = [&](const SE3& z) {
    Vector6 xi;
    for (int c = 0; c < 6; ++c) xi[c] = n(rng);
    return z * SE3::exp(xi);
  };
  Matrix6 info = Matrix6::Identity() * 4.0;
  for (int k = 0; k + 1 < 12; ++k) g.add_edge(EdgeKind::tracking, k, k + 1, noisy(truth[k].between(truth[k + 1])), info);
  // Loops with mild and strong disagreement, so that switches settle strictly inside (0, 1).
  const int loops[][2] = {{0, 5}, {2, 9}, {3, 11}, {1, 7}};
  double scale = 0.05;
  for (const auto& l : loops) {
    Vector6 wrong = Vector6::Constant(scale);
    g.add_edge(EdgeKind::loop, l[0], l[1], truth[l[0]].between(truth[l[1]]) * SE3::exp(wrong), info,
               Switch{1.0, 2.0});
    scale *= 3.0;
  }
  GaussNewtonSolver<> solver;
  SolveOptions o;
  o.loop_robustness = LoopRobustness::switchable;  // the switchable objective's own optimum
  o.function_tolerance = 0.0;
  o.max_iterations = 100;
  const SolveReport r = solver.solve(g, o);
  INFO(r.full_report());
  const auto chi2 = [](const PoseGraph& p) {
    double total = 0.0;
    for (const Edge& e : p.edges()) {
      const Vector6 err = edge_error(e.measurement.inverse(), p.vertex(e.from).pose, p.vertex(e.to).pose,
                                     ErrorModel::log);
      const double psi = e.weight();
      total += psi * psi * err.dot(e.information * err);
      if (e.switch_) total += e.switch_->prior_information * (1.0 - psi) * (1.0 - psi);
    }
    return total;
  };
  const double h = 1e-6;
  const double base = chi2(g);
  CHECK(base == doctest::Approx(r.final_chi2).epsilon(1e-9));
  double worst = 0.0;
  for (VertexId v = 1; v < g.vertex_count(); ++v) {
    for (int c = 0; c < 6; ++c) {
      Vector6 d = Vector6::Zero();
      d[c] = h;
      PoseGraph plus = g, minus = g;
      plus.set_pose(v, g.vertex(v).pose * SE3::exp(d));
      minus.set_pose(v, g.vertex(v).pose * SE3::exp(-d));
      worst = std::max(worst, std::abs(chi2(plus) - chi2(minus)) / (2 * h));
    }
  }
  int inside = 0;
  for (const Edge& e : g.edges()) {
    if (!e.switch_) continue;
    const double s = e.switch_->value;
    if (s <= 1e-3 || s >= 1.0 - 1e-3) continue;  // on the clamp bound the gradient need not vanish
    ++inside;
    PoseGraph plus = g, minus = g;
    plus.set_switch_value(e.id, s + h);
    minus.set_switch_value(e.id, s - h);
    worst = std::max(worst, std::abs(chi2(plus) - chi2(minus)) / (2 * h));
  }
  CHECK(inside >= 2);
  CHECK(worst < 1e-6);
}
