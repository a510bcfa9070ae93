// SolveOptions for switchable problems: non-monotone Gauss–Newton, decoupling switched-off
// loops from the pattern of H, Dynamic Covariance Scaling, and the retraction.
#include <doctest/doctest.h>

#include <random>
#include <subslam/graph/synthetic.hpp>
#include <subslam/solver/dynamic_covariance_scaling.hpp>
#include <subslam/solver/gauss_newton_solver.hpp>
#include <subslam/solver/switch_prior.hpp>

using namespace subslam;

namespace {

// A synthetic sphere with a switch (prior λ) on every loop, plus `outliers` wrong loops between
// random far-apart vertices, also switched. `clean` is the same graph without the wrong loops.
struct Spoiled {
  PoseGraph graph;
  PoseGraph clean;
  std::vector<EdgeId> wrong;
};

Spoiled make_spoiled(int outliers, double lambda, std::uint64_t seed) {
  SyntheticOptions so;
  so.vertices = 144;
  so.seed = seed;
  SyntheticGraph s = make_synthetic_graph(so);
  Spoiled out;
  out.clean = s.graph;
  for (const Edge& e : s.graph.edges())
    if (e.kind == EdgeKind::loop) s.graph.set_switch(e.id, Switch{1.0, lambda});
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::uniform_int_distribution<VertexId> pick(0, s.graph.vertex_count() - 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  while (static_cast<int>(out.wrong.size()) < outliers) {
    const VertexId a = pick(rng), b = pick(rng);
    if (a + 20 > b) continue;  // far apart along the trajectory
    const SE3 z(SO3::exp(Vector3(u(rng), u(rng), 3.0 * u(rng))), Vector3(3 * u(rng), 3 * u(rng), u(rng)));
    out.wrong.push_back(s.graph.add_edge(EdgeKind::loop, a, b, z, s.graph.edge(0).information,
                                         Switch{1.0, lambda}));
  }
  out.graph = std::move(s.graph);
  return out;
}

double max_translation_gap(const PoseGraph& a, const PoseGraph& b) {
  double worst = 0.0;
  for (const Vertex& v : a.vertices())
    worst = std::max(worst, (v.pose.translation() - b.vertex(v.id).pose.translation()).norm());
  return worst;
}

}  // namespace

TEST_CASE("non-monotone GN and decoupled switched-off loops: wrong loops off, same optimum") {
  Spoiled sp = make_spoiled(12, chi2_switch_prior(6), 3);
  GaussNewtonSolver<> clean_solver;
  SolveOptions co;
  co.max_iterations = 100;
  REQUIRE(clean_solver.solve(sp.clean, co).converged);

  SolveOptions o;
  o.loop_robustness = LoopRobustness::switchable;  // the options of the switchable solve itself
  o.monotone = false;
  o.function_tolerance = 0.0;
  o.max_iterations = 200;
  o.step_tolerance = 1e-10;
  PoseGraph full = sp.graph;
  GaussNewtonSolver<> a;
  const SolveReport ra = a.solve(full, o);
  INFO(ra.full_report());
  CHECK(ra.converged);
  CHECK(ra.pattern_rebuilds == 0);

  o.decouple_switch_below = 0.01;
  PoseGraph decoupled = sp.graph;
  GaussNewtonSolver<> b;
  const SolveReport rb = b.solve(decoupled, o);
  INFO(rb.full_report());
  CHECK(rb.converged);
  CHECK(rb.pattern_rebuilds > 0);
  // The gradient is exact, so the decoupled (approximate) steps reach the same fixed point.
  CHECK(rb.final_chi2 == doctest::Approx(ra.final_chi2).epsilon(1e-9));
  CHECK(max_translation_gap(full, decoupled) < 1e-6);

  for (const PoseGraph* g : {&full, &decoupled}) {
    std::size_t wrong_off = 0, true_off = 0;
    for (const Edge& e : g->edges()) {
      if (!e.switch_) continue;
      const bool wrong = std::find(sp.wrong.begin(), sp.wrong.end(), e.id) != sp.wrong.end();
      if (e.switch_->value < 0.5) (wrong ? wrong_off : true_off) += 1;
    }
    CHECK(wrong_off == sp.wrong.size());
    CHECK(true_off <= 2);  // of 132 true loops; λ is the 99.9% quantile
    // True loops keep s = λ/(λ + q) slightly below 1, so the map stays close to, not at, the
    // outlier-free optimum.
    CHECK(max_translation_gap(*g, sp.clean) < 0.05);
  }
}

TEST_CASE("held switches at 0 leave the pattern: the solve equals the outlier-free graph's") {
  Spoiled sp = make_spoiled(12, chi2_switch_prior(6), 4);
  for (const Edge& e : sp.graph.edges())
    if (e.switch_) sp.graph.set_switch_value(e.id, 0.9);
  for (EdgeId w : sp.wrong) sp.graph.set_switch_value(w, 0.2);
  CHECK(binarize_switches(sp.graph) == sp.wrong.size());
  SolveOptions o;
  o.function_tolerance = 0.0;
  o.max_iterations = 30;
  GaussNewtonSolver<> clean_solver;
  const SolveReport clean = clean_solver.solve(sp.clean, o);
  REQUIRE(clean.converged);
  o.optimize_switches = false;
  o.decouple_switch_below = 0.01;
  GaussNewtonSolver<> solver;
  const SolveReport r = solver.solve(sp.graph, o);
  INFO(r.full_report());
  CHECK(r.converged);
  CHECK(r.switches == 0);
  // The loops held at 0 are out of the first pattern already: no rebuild, the clean pattern.
  CHECK(r.pattern_rebuilds == 0);
  CHECK(r.hessian_nonzeros == clean.hessian_nonzeros);
  CHECK(max_translation_gap(sp.graph, sp.clean) < 1e-8);
}

TEST_CASE("DCS kernel: its derivative is the squared scale, off exactly beyond 3 phi") {
  for (double phi : {0.5, 1.0, 7.5}) {
    for (double q : {0.0, 0.3, 1.0, 2.9, 7.4, 7.6, 22.0, 300.0}) {
      const double lo = std::max(q - 1e-6 * (1.0 + q), 0.0), hi = q + 1e-6 * (1.0 + q);
      const double derivative = (dcs_cost(hi, phi) - dcs_cost(lo, phi)) / (hi - lo);
      const double s = dcs_scale(q, phi);
      CHECK(derivative == doctest::Approx(s * s).epsilon(1e-5));
      CHECK(dcs_cost(q, phi) <= 3.0 * phi);
      CHECK(s <= 1.0);
    }
    CHECK(dcs_scale(3.0 * phi * 0.999, phi) > 0.5);
    CHECK(dcs_scale(3.0 * phi * 1.001, phi) < 0.5);
  }
}

TEST_CASE("DCS down-weights injected wrong loops without switch unknowns") {
  // Φ = 7.5: off beyond χ² = 22.5, the 99.9% quantile of a 6-dof loop's χ².
  Spoiled sp = make_spoiled(12, 1.0, 3);
  SolveOptions co;
  co.max_iterations = 100;
  GaussNewtonSolver<> clean_solver;
  REQUIRE(clean_solver.solve(sp.clean, co).converged);
  for (const bool tool_steps : {false, true}) {
    CAPTURE(tool_steps);
    SolveOptions o;
    o.loop_robustness = LoopRobustness::dcs;
    o.dcs_phi = 7.5;
    o.max_iterations = 100;
    if (tool_steps) {  // what subslam_optimize does on a graph with switches
      o.monotone = false;
      o.decouple_switch_below = 0.01;
    }
    PoseGraph g = sp.graph;
    GaussNewtonSolver<> solver;
    const SolveReport r = solver.solve(g, o);
    INFO(r.full_report());
    CHECK(r.converged);
    CHECK(r.switches == 0);
    std::size_t wrong_off = 0, true_off = 0;
    for (const Edge& e : g.edges()) {
      if (!e.switch_) continue;
      const bool wrong = std::find(sp.wrong.begin(), sp.wrong.end(), e.id) != sp.wrong.end();
      if (e.switch_->value < 0.5) (wrong ? wrong_off : true_off) += 1;
      // The written switch value is DCS's scale at the final poses.
      const Vector6 err = edge_error(e.measurement.inverse(), g.vertex(e.from).pose,
                                     g.vertex(e.to).pose, ErrorModel::log);
      CHECK(e.switch_->value == doctest::Approx(dcs_scale(err.dot(e.information * err), o.dcs_phi)));
    }
    CHECK(wrong_off == sp.wrong.size());
    // Of the 132 true loops one ends beyond χ² = 22.5 on this seed; it still weighs s² > 0.
    CHECK(true_off <= 1);
    CHECK(max_translation_gap(g, sp.clean) < 0.05);
  }
}

TEST_CASE("DCS under Levenberg–Marquardt reaches Gauss–Newton's optimum") {
  // LM damps the same IRLS system (loops weighted s² from the linearization point) and accepts
  // its steps on the same DCS χ², so both methods must end at one minimum with one off-set.
  Spoiled sp = make_spoiled(12, 1.0, 3);
  SolveOptions o;
  o.loop_robustness = LoopRobustness::dcs;
  o.dcs_phi = 7.5;
  // IRLS converges linearly here (about 430 iterations to |Δx| < 1e-10 for either method):
  // stopping on the step, not on χ², puts both within 1e-7 of the minimum.
  o.max_iterations = 1000;
  o.function_tolerance = 0.0;
  PoseGraph gn = sp.graph;
  GaussNewtonSolver<> gn_solver;
  const SolveReport rg = gn_solver.solve(gn, o);
  o.method = SolveMethod::levenberg_marquardt;
  PoseGraph lm = sp.graph;
  GaussNewtonSolver<> lm_solver;
  const SolveReport rl = lm_solver.solve(lm, o);
  INFO(rg.full_report());
  INFO(rl.full_report());
  CHECK(rg.converged);
  // Within a few 1e-9 of the minimum, LM may find no damped step that lowers χ² beyond rounding
  // (the renormalized rotations round a little differently) and stop there: same minimum.
  CHECK((rl.converged || rl.stop_reason == StopReason::no_progress));
  CHECK(rl.final_chi2 == doctest::Approx(rg.final_chi2).epsilon(1e-12));
  CHECK(max_translation_gap(gn, lm) < 1e-6);
  std::size_t wrong_off = 0;
  for (const Edge& e : gn.edges()) {
    if (!e.switch_) continue;
    const double s_lm = lm.edge(e.id).switch_->value;
    CHECK((e.switch_->value < 0.5) == (s_lm < 0.5));
    CHECK(s_lm == doctest::Approx(e.switch_->value).epsilon(1e-5));
    const bool wrong = std::find(sp.wrong.begin(), sp.wrong.end(), e.id) != sp.wrong.end();
    if (wrong && s_lm < 0.5) ++wrong_off;
  }
  CHECK(wrong_off == sp.wrong.size());
}

TEST_CASE("DCS leaves a clean graph's optimum unchanged") {
  // Every loop switched, none wrong: with Φ above every loop's χ² the kernel is χ² itself.
  Spoiled sp = make_spoiled(0, 1.0, 6);
  SolveOptions o;
  o.function_tolerance = 0.0;
  o.max_iterations = 30;
  GaussNewtonSolver<> plain;
  REQUIRE(plain.solve(sp.clean, o).converged);
  o.loop_robustness = LoopRobustness::dcs;
  o.dcs_phi = 100.0;
  GaussNewtonSolver<> dcs;
  const SolveReport r = dcs.solve(sp.graph, o);
  INFO(r.full_report());
  CHECK(r.converged);
  CHECK(max_translation_gap(sp.graph, sp.clean) < 1e-8);
  for (const Edge& e : sp.graph.edges())
    if (e.switch_) CHECK(e.switch_->value == 1.0);
}

TEST_CASE("robustness options are validated") {
  SolveOptions o;
  o.monotone = false;
  CHECK_NOTHROW(o.validate());
  o.method = SolveMethod::levenberg_marquardt;
  CHECK_THROWS_AS(o.validate(), Error);
  o = SolveOptions{};
  o.decouple_switch_below = 1.0;
  CHECK_THROWS_AS(o.validate(), Error);
  o.decouple_switch_below = -0.1;
  CHECK_THROWS_AS(o.validate(), Error);
  o = SolveOptions{};
  o.dcs_phi = 0.0;
  CHECK_THROWS_AS(o.validate(), Error);
}

TEST_CASE("product and exp retractions reach the same optimum") {
  SyntheticOptions so;
  so.vertices = 100;
  so.seed = 5;
  SyntheticGraph s = make_synthetic_graph(so);
  PoseGraph a = s.graph, b = s.graph;
  SolveOptions o;
  o.function_tolerance = 0.0;
  o.max_iterations = 30;
  o.retraction = Retraction::product;
  GaussNewtonSolver<> sa, sb;
  const SolveReport ra = sa.solve(a, o);
  o.retraction = Retraction::exp;
  const SolveReport rb = sb.solve(b, o);
  INFO(ra.full_report());
  INFO(rb.full_report());
  CHECK(ra.converged);
  CHECK(rb.converged);
  // Both have the derivative of X·Exp(δ) at 0, so both converge quadratically to one optimum.
  CHECK(ra.iterations <= 10);
  CHECK(ra.final_chi2 == doctest::Approx(rb.final_chi2).epsilon(1e-10));
  CHECK(max_translation_gap(a, b) < 1e-8);
}
