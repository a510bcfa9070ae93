#include <doctest/doctest.h>

#include <random>
#include <subslam/solver/eigen_ldlt.hpp>
#include <subslam/solver/gauss_newton_solver.hpp>

using namespace subslam;

namespace {

SE3 noise(std::mt19937& rng, double sigma) {
  std::normal_distribution<double> n(0.0, sigma);
  Vector6 xi;
  for (int k = 0; k < 6; ++k) xi[k] = n(rng);
  return SE3::exp(xi);
}

// A ring of `count` poses with exact odometry and loop measurements, started from perturbed
// poses: the optimum is the truth (up to the fixed first vertex) with χ² = 0.
struct Ring {
  PoseGraph graph;
  std::vector<SE3> truth;
};

Ring make_ring(int count, unsigned seed, bool fix_first = true, double perturbation = 0.05) {
  std::mt19937 rng(seed);
  Ring r;
  const SubmapId s = r.graph.new_submap();
  for (int k = 0; k < count; ++k) {
    const double a = 2.0 * M_PI * k / count;
    r.truth.push_back(SE3(SO3::exp(Vector3(0.1 * std::sin(a), 0.05, a)),
                          Vector3(5 * std::cos(a), 5 * std::sin(a), 0.3 * std::sin(3 * a))));
  }
  for (int k = 0; k < count; ++k)
    r.graph.add_vertex(k == 0 ? r.truth[0] : r.truth[k] * noise(rng, perturbation), s,
                       fix_first && k == 0);
  Matrix6 info = Matrix6::Identity();
  info.bottomRightCorner<3, 3>() *= 100.0;
  for (int k = 0; k < count; ++k) {
    const int j = (k + 1) % count;
    r.graph.add_edge(j == 0 ? EdgeKind::loop : EdgeKind::tracking, k, j,
                     r.truth[k].between(r.truth[j]), info);
  }
  for (int k = 0; k + count / 2 < count; k += 5)
    r.graph.add_edge(EdgeKind::loop, k, k + count / 2, r.truth[k].between(r.truth[k + count / 2]),
                     info);
  return r;
}

/// The graph of `r` with every measurement perturbed by noise of `sigma` (seeded).
PoseGraph with_noisy_measurements(const Ring& r, unsigned seed, double sigma = 0.01) {
  std::mt19937 rng(seed);
  PoseGraph noisy;
  const SubmapId s = noisy.new_submap();
  for (const Vertex& v : r.graph.vertices()) noisy.add_vertex(v.pose, s, v.fixed);
  for (const Edge& e : r.graph.edges())
    noisy.add_edge(e.kind, e.from, e.to, e.measurement * noise(rng, sigma), e.information);
  return noisy;
}

double max_pose_error(const PoseGraph& g, const std::vector<SE3>& truth) {
  double worst = 0.0;
  for (const Vertex& v : g.vertices())
    worst = std::max(worst, truth[v.id].between(v.pose).log().cwiseAbs().maxCoeff());
  return worst;
}

}  // namespace

TEST_CASE("GN reaches the known optimum to 1e-9") {
  Ring r = make_ring(60, 1);
  GaussNewtonSolver<> solver;
  SolveOptions o;
  o.function_tolerance = 0.0;
  o.max_iterations = 20;
  const SolveReport rep = solver.solve(r.graph, o);
  INFO(rep.full_report());
  CHECK(rep.final_chi2 < 1e-18);
  CHECK(rep.initial_chi2 > 1.0);
  CHECK(max_pose_error(r.graph, r.truth) < 1e-9);
  CHECK(rep.converged);
}

TEST_CASE("LM and the Eigen LDLT policy reach the same optimum") {
  Ring a = make_ring(40, 2);
  Ring b = make_ring(40, 2);
  SolveOptions o;
  o.method = SolveMethod::levenberg_marquardt;
  o.function_tolerance = 0.0;
  o.max_iterations = 40;
  GaussNewtonSolver<> lm;
  const SolveReport ra = lm.solve(a.graph, o);
  GaussNewtonSolver<EigenLDLT> ldlt;
  const SolveReport rb = ldlt.solve(b.graph, SolveOptions{});
  INFO(ra.full_report());
  INFO(rb.full_report());
  CHECK(max_pose_error(a.graph, a.truth) < 1e-8);
  CHECK(max_pose_error(b.graph, b.truth) < 1e-6);
  CHECK(std::string(rb.linear_solver) == "eigen_ldlt");
}

TEST_CASE("noisy measurements: GN converges and the quaternion error model gives g2o's chi2") {
  Ring r = make_ring(50, 3);
  PoseGraph noisy = with_noisy_measurements(r, 11);
  PoseGraph copy = noisy;
  GaussNewtonSolver<> solver;
  const SolveReport rl = solver.solve(noisy);
  SolveOptions q;
  q.error_model = ErrorModel::quaternion;
  const SolveReport rq = solver.solve(copy, q);
  CHECK(rl.converged);
  CHECK(rq.converged);
  CHECK(rl.final_chi2 > 0.0);
  CHECK(std::abs(rl.final_chi2 - rq.final_chi2) < 0.01 * rl.final_chi2);
  CHECK(rl.rows.size() >= 2);
  for (std::size_t k = 1; k < rl.rows.size(); ++k) CHECK(rl.rows[k].chi2 <= rl.rows[k - 1].chi2);
}

TEST_CASE("predict_stop: the last factor predicts convergence, one factorization fewer, same optimum") {
  Ring r = make_ring(50, 4);
  PoseGraph noisy = with_noisy_measurements(r, 12);
  PoseGraph confirmed = noisy;
  GaussNewtonSolver<> solver;
  SolveOptions o;
  const SolveReport predicted = solver.solve(noisy, o);
  o.predict_stop = false;
  const SolveReport full = solver.solve(confirmed, o);
  INFO(predicted.full_report());
  INFO(full.full_report());
  CHECK(predicted.converged);
  CHECK(full.converged);
  CHECK(predicted.stop_reason == StopReason::function_tolerance);
  // The last row took its step from the previous factor.
  CHECK(predicted.rows.back().trials == 0);
  CHECK(predicted.factorizations() == full.factorizations() - 1);
  CHECK(std::abs(predicted.final_chi2 - full.final_chi2) <= 1e-6 * full.final_chi2);
  std::vector<SE3> confirmed_poses;
  for (const Vertex& v : confirmed.vertices()) confirmed_poses.push_back(v.pose);
  CHECK(max_pose_error(noisy, confirmed_poses) < 1e-5);
}

TEST_CASE("an isolated submap without a fixed vertex does not make the system singular") {
  Ring r = make_ring(30, 4);
  // A second submap, a chain of 5 vertices, not connected to the ring and not fixed.
  const SubmapId s = r.graph.new_submap();
  std::vector<VertexId> chain;
  for (int k = 0; k < 5; ++k) chain.push_back(r.graph.add_vertex(SE3(SO3(), Vector3(k, 20, 0)), s));
  for (int k = 0; k + 1 < 5; ++k)
    r.graph.add_edge(EdgeKind::tracking, chain[k], chain[k + 1],
                     SE3(SO3::exp(Vector3(0, 0, 0.1)), Vector3(1.1, 0, 0)), Matrix6::Identity());
  const SE3 first_before = r.graph.vertex(chain[0]).pose;
  GaussNewtonSolver<> solver;
  const SolveReport rep = solver.solve(r.graph);
  INFO(rep.full_report());
  CHECK(rep.converged);
  CHECK(rep.gauge_priors == 1);
  CHECK(rep.final_chi2 < 1e-12);
  // The weak prior holds the chain's first vertex where it was.
  CHECK(first_before.between(r.graph.vertex(chain[0]).pose).log().norm() < 1e-9);
  // No fixed vertex at all: every component gets its prior.
  Ring loose = make_ring(30, 5, false);
  const SolveReport rl = solver.solve(loose.graph);
  CHECK(rl.converged);
  CHECK(rl.gauge_priors == 1);
}

TEST_CASE("switchable loop: an outlier is switched off, the switch obeys its closed form") {
  Ring r = make_ring(40, 6);
  Matrix6 info = Matrix6::Identity();
  info.bottomRightCorner<3, 3>() *= 100.0;
  const EdgeId good = r.graph.add_edge(EdgeKind::loop, 3, 23, r.truth[3].between(r.truth[23]),
                                       info, Switch{1.0, 1.0});
  const EdgeId bad = r.graph.add_edge(EdgeKind::loop, 5, 30,
                                      SE3(SO3::exp(Vector3(0.5, -1, 2)), Vector3(3, -4, 2)), info,
                                      Switch{1.0, 1.0});
  GaussNewtonSolver<> solver;
  SolveOptions o;
  o.loop_robustness = LoopRobustness::switchable;  // the switch's closed form is what is tested
  const SolveReport rep = solver.solve(r.graph, o);
  INFO(rep.full_report());
  CHECK(rep.switches == 2);
  CHECK(r.graph.edge(good).switch_->value > 0.99);
  CHECK(r.graph.edge(bad).switch_->value < 0.05);
  CHECK(max_pose_error(r.graph, r.truth) < 1e-3);
  // At the optimum, d/ds [s²q + λ(1 − s)²] = 0 gives s = λ/(λ + q) for the edge's own q.
  const Edge& e = r.graph.edge(bad);
  const Vector6 err = edge_error(e.measurement.inverse(), r.graph.vertex(e.from).pose,
                                 r.graph.vertex(e.to).pose, ErrorModel::log);
  const double q = err.dot(e.information * err);
  CHECK(e.switch_->value == doctest::Approx(1.0 / (1.0 + q)).epsilon(1e-6));
}

TEST_CASE("switches by Schur complement: LM's damped trials and GN reach the same optimum") {
  // LM changes the damping between trials and iterations, which re-weights the eliminated
  // switches' updates of H; both must end at the optimum of the full system, where the gradient
  // (switches included) vanishes.
  const auto make = [] {
    Ring r = make_ring(40, 9);
    Matrix6 info = Matrix6::Identity();
    info.bottomRightCorner<3, 3>() *= 100.0;
    for (int k = 2; k + 20 < 40; k += 6)
      r.graph.add_edge(EdgeKind::loop, k, k + 20, r.truth[k].between(r.truth[k + 20]), info,
                       Switch{1.0, 22.46});
    r.graph.add_edge(EdgeKind::loop, 7, 31, SE3(SO3::exp(Vector3(0.3, -1, 1.5)), Vector3(2, -3, 1)),
                     info, Switch{1.0, 22.46});
    return r;
  };
  Ring gn = make(), lm = make();
  GaussNewtonSolver<> solver;
  SolveOptions o;
  o.function_tolerance = 1e-12;
  o.max_iterations = 200;
  const SolveReport rg = solver.solve(gn.graph, o);
  o.method = SolveMethod::levenberg_marquardt;
  o.initial_lambda = 1e-2;  // large enough that the damping matters in the first iterations
  const SolveReport rl = solver.solve(lm.graph, o);
  INFO(rg.full_report());
  INFO(rl.full_report());
  CHECK(rg.converged);
  CHECK(rl.converged);
  CHECK(rl.final_chi2 == doctest::Approx(rg.final_chi2).epsilon(1e-8));
  std::vector<SE3> gn_poses;
  for (const Vertex& v : gn.graph.vertices()) gn_poses.push_back(v.pose);
  CHECK(max_pose_error(lm.graph, gn_poses) < 1e-6);
  for (const Edge& e : gn.graph.edges())
    if (e.switch_) CHECK(lm.graph.edge(e.id).switch_->value == doctest::Approx(e.switch_->value).epsilon(1e-6));
  CHECK(gn.graph.edges().back().switch_->value < 0.05);
}

TEST_CASE("same input, same output; the symbolic analysis is reused until the topology changes") {
  Ring a = make_ring(40, 8);
  Ring b = make_ring(40, 8);
  GaussNewtonSolver<> sa, sb;
  const SolveReport r1 = sa.solve(a.graph);
  sb.solve(b.graph);
  for (std::size_t k = 0; k < a.graph.vertex_count(); ++k)
    CHECK(a.graph.vertex(k).pose.matrix() == b.graph.vertex(k).pose.matrix());
  CHECK_FALSE(r1.symbolic_reused);
  const SolveReport r2 = sa.solve(a.graph);
  CHECK(r2.symbolic_reused);
  // Grow the graph: a new vertex and edge; the solver notices and rebuilds.
  const VertexId v = a.graph.add_vertex(a.truth[0], 0);
  a.graph.add_edge(EdgeKind::tracking, 39, v, a.truth[39].between(a.truth[0]), Matrix6::Identity());
  const SolveReport r3 = sa.solve(a.graph);
  CHECK_FALSE(r3.symbolic_reused);
  CHECK(r3.vertices == 40);
  CHECK(r3.converged);
}

TEST_CASE("options are validated; the callback can stop the solve") {
  SolveOptions o;
  o.max_iterations = -1;
  CHECK_THROWS_AS(o.validate(), Error);
  o = SolveOptions{};
  o.initial_lambda = 0.0;
  CHECK_THROWS_AS(o.validate(), Error);
  Ring r = make_ring(30, 9);
  o = SolveOptions{};
  o.function_tolerance = 0.0;
  int calls = 0;
  o.callback = [&](const IterationRow&) { return ++calls < 2; };
  GaussNewtonSolver<> solver;
  const SolveReport rep = solver.solve(r.graph, o);
  CHECK(calls == 2);
  CHECK(rep.stop_reason == StopReason::callback);
  CHECK(rep.iterations == 2);
  CHECK_FALSE(rep.brief_report().empty());
}

TEST_CASE("inactive and fixed vertices leave the system") {
  Ring r = make_ring(20, 10);
  r.graph.set_active(7, false);
  r.graph.set_fixed(3, true);
  const SE3 before = r.graph.vertex(7).pose;
  GaussNewtonSolver<> solver;
  const SolveReport rep = solver.solve(r.graph);
  CHECK(rep.vertices == 17);
  CHECK(r.graph.vertex(7).pose.matrix() == before.matrix());
}
