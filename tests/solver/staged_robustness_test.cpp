// LoopRobustness::staged, the default rule for wrong loops: a consistent group of wrong loops as
// large as the true loops near it is switched off, and graphs without switched loops are solved
// exactly as before.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <subslam/graph/outliers.hpp>
#include <subslam/graph/synthetic.hpp>
#include <subslam/solver/chordal_initialization.hpp>
#include <subslam/solver/gauss_newton_solver.hpp>
#include <subslam/solver/switch_prior.hpp>

using namespace subslam;

namespace {

double max_gap(const PoseGraph& a, const PoseGraph& b) {
  double worst = 0.0;
  for (const Vertex& v : a.vertices())
    worst = std::max(worst, (v.pose.translation() - b.vertex(v.id).pose.translation()).norm());
  return worst;
}

// A 12 × 12 synthetic sphere (12 poses per ring), a switch with Vertigo's prior 1 on every true
// loop, and wrong loops that agree with each other: from the stretches a … a + K − 1 and the
// same stretch one ring up, to b … b + K − 1, all saying that this stretch sits rigidly moved by
// `offset`. As many wrong loops end on the stretch as true loops touch it. `clean` is the graph
// without them.
struct Grouped {
  PoseGraph graph, clean;
  std::vector<EdgeId> wrong;
  std::size_t true_loops_near = 0;
};

Grouped make_grouped(std::uint64_t seed) {
  SyntheticOptions so;
  so.vertices = 144;
  so.seed = seed;
  SyntheticGraph s = make_synthetic_graph(so);
  Grouped out;
  const VertexId a = 30, b = 100, k = 6;
  for (const Edge& e : s.graph.edges()) {
    if (e.kind != EdgeKind::loop) continue;
    s.graph.set_switch(e.id, Switch{1.0, 1.0});
    const auto in = [&](VertexId v) { return v >= b && v < b + k; };
    out.true_loops_near += in(e.from) || in(e.to);
  }
  out.clean = s.graph;
  const SE3 offset(SO3::exp(Vector3(0.2, -0.1, 0.6)), Vector3(1.5, -1.0, 0.5));
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::normal_distribution<double> noise(0.0, 1.0);
  for (VertexId from : {a, a + 12})
    for (VertexId j = 0; j < k; ++j) {
      const VertexId i = from + j, t = b + j;
      Vector6 n;
      for (int c = 0; c < 6; ++c) n[c] = noise(rng) * (c < 3 ? 0.05 : 0.01);
      const SE3 z = s.truth[i].inverse() * offset * s.truth[t] * SE3::exp(n);
      out.wrong.push_back(
          s.graph.add_edge(EdgeKind::loop, i, t, z, s.graph.edge(0).information, Switch{1.0, 1.0}));
    }
  out.graph = std::move(s.graph);
  return out;
}

}  // namespace

TEST_CASE("staged (default): a consistent group of wrong loops as large as the true loops near it is switched off") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    CAPTURE(seed);
    Grouped g = make_grouped(seed);
    REQUIRE(g.wrong.size() >= g.true_loops_near);
    // The same rule on the graph without the group: which true loops it keeps is the reference
    // (a true loop may fail the χ² test on its own: seed 2 has one whose χ² at the map without
    // it is 65).
    GaussNewtonSolver<> clean_solver;
    REQUIRE(clean_solver.solve(g.clean).converged);

    // The group matters: held on, it bends the map by more than a metre.
    PoseGraph held = g.graph;
    SolveOptions ho;
    ho.optimize_switches = false;
    GaussNewtonSolver<> held_solver;
    held_solver.solve(held, ho);
    CHECK(max_gap(held, g.clean) > 0.5);

    GaussNewtonSolver<> solver;
    const SolveReport r = solver.solve(g.graph);
    INFO(r.full_report());
    CHECK(r.converged);
    CHECK(r.staged_rounds >= 2);
    std::size_t wrong_on = 0, true_off = 0;
    for (const Edge& e : g.graph.edges()) {
      if (!e.switch_) continue;
      const bool wrong = std::find(g.wrong.begin(), g.wrong.end(), e.id) != g.wrong.end();
      CHECK((e.switch_->value == 0.0 || e.switch_->value == 1.0));
      if (wrong && e.is_on()) ++wrong_on;
      if (!wrong && e.is_on() != g.clean.edge(e.id).is_on()) ++true_off;
    }
    CHECK(wrong_on == 0);
    CHECK(true_off == 0);  // true loops judged as without the group
    CHECK(max_gap(g.graph, g.clean) < 1e-6);
  }
}

TEST_CASE("staged (default): random wrong loops from the outlier generator are switched off, planar too") {
  for (const bool planar : {false, true}) {
    CAPTURE(planar);
    SyntheticOptions so;
    so.shape = planar ? SyntheticShape::grid : SyntheticShape::sphere;
    so.vertices = 196;
    so.seed = 5;
    SyntheticGraph s = make_synthetic_graph(so);
    for (const Edge& e : s.graph.edges())
      if (e.kind == EdgeKind::loop) s.graph.set_switch(e.id, Switch{1.0, 1.0});
    PoseGraph clean = s.graph;
    const std::size_t original = s.graph.edge_count();
    OutlierOptions oo;
    oo.count = 60;
    oo.seed = 7;
    oo.planar = planar;
    for (EdgeId id : add_outlier_loops(s.graph, oo)) s.graph.set_switch(id, Switch{1.0, 1.0});
    SolveOptions o;
    o.planar = planar;
    GaussNewtonSolver<> clean_solver, solver;
    clean_solver.solve(clean, o);
    const SolveReport r = solver.solve(s.graph, o);
    INFO(r.full_report());
    for (const Edge& e : s.graph.edges())
      if (e.switch_) CHECK(e.is_on() == (e.id < original));
    CHECK(max_gap(s.graph, clean) < 1e-6);
  }
}

TEST_CASE("staged (default): graphs without switched loops solve exactly as the switchable rule") {
  SyntheticOptions so;
  so.vertices = 100;
  so.seed = 4;
  const SyntheticGraph s = make_synthetic_graph(so);
  // Odometry only (no loop closure at all), and the full graph with unswitched loops.
  PoseGraph chain;
  chain.new_submap();
  for (const Vertex& v : s.graph.vertices()) chain.add_vertex(v.pose, 0, v.fixed);
  for (const Edge& e : s.graph.edges())
    if (e.kind == EdgeKind::tracking) chain.add_edge(e.kind, e.from, e.to, e.measurement, e.information);
  const PoseGraph* const bases[] = {&chain, &s.graph};
  for (const PoseGraph* base : bases) {
    PoseGraph a = *base, b = *base;
    SolveOptions old;
    old.loop_robustness = LoopRobustness::switchable;
    GaussNewtonSolver<> sa, sb;
    const SolveReport ra = sa.solve(a);
    const SolveReport rb = sb.solve(b, old);
    CHECK(ra.converged);
    CHECK(ra.iterations == rb.iterations);
    CHECK(ra.final_chi2 == rb.final_chi2);
    CHECK(ra.staged_rounds == 0);
    for (const Vertex& v : a.vertices()) CHECK(v.pose.matrix() == b.vertex(v.id).pose.matrix());
  }
}

TEST_CASE("chi2_survival and chi2_quantile_upper agree with the tabulated quantiles") {
  for (int dof = 1; dof <= 6; ++dof) {
    CHECK(chi2_quantile_upper(dof, 0.001) == doctest::Approx(chi2_switch_prior(dof)).epsilon(1e-4));
    CHECK(chi2_survival(dof, chi2_switch_prior(dof)) == doctest::Approx(0.001).epsilon(1e-3));
  }
  CHECK(chi2_quantile_upper(2, 0.5) == doctest::Approx(2.0 * std::log(2.0)));
  CHECK(chi2_survival(6, 0.0) == 1.0);
  CHECK_THROWS_AS(chi2_quantile_upper(3, 0.0), Error);
}

TEST_CASE("staged (default): two submaps joined only by loops that disagree stay solvable") {
  // Two odometry chains, the second without a fixed vertex (a System submap before its merge),
  // joined by three loops of which no two agree: all are rejected, and the chordal step and the
  // held solves see two components (a loop at 0 joins nothing), each held by its own anchor.
  PoseGraph g;
  const SubmapId a = g.new_submap(), b = g.new_submap();
  Matrix6 info = Matrix6::Identity() * 100.0;
  const SE3 step(SO3::exp(Vector3(0, 0, 0.1)), Vector3(1, 0, 0));
  SE3 x;
  for (int k = 0; k < 20; ++k, x = x * step) g.add_vertex(x, a, k == 0);
  SE3 y(SO3(), Vector3(0, 5, 0));
  for (int k = 0; k < 20; ++k, y = y * step) g.add_vertex(y, b, false);
  for (VertexId k = 0; k + 1 < 20; ++k) {
    g.add_edge(EdgeKind::tracking, k, k + 1, step, info);
    g.add_edge(EdgeKind::tracking, 20 + k, 21 + k, step, info);
  }
  const SE3 offsets[] = {SE3(SO3::exp(Vector3(0, 0, 2.0)), Vector3(3, 1, 0)),
                         SE3(SO3::exp(Vector3(0, 0, -2.0)), Vector3(-4, 2, 0)),
                         SE3(SO3::exp(Vector3(0, 0, 0.5)), Vector3(0, -6, 0))};
  for (int k = 0; k < 3; ++k)
    g.add_edge(EdgeKind::loop, static_cast<VertexId>(5 + 5 * k), static_cast<VertexId>(25 + 5 * k), offsets[k],
               info, Switch{1.0, 1.0});
  const PoseGraph before = g;
  GaussNewtonSolver<> solver;
  SolveReport r;
  REQUIRE_NOTHROW(r = solver.solve(g));
  INFO(r.full_report());
  CHECK(r.converged);
  std::size_t off = 0;
  for (const Edge& e : g.edges()) off += e.switch_ && !e.is_on();
  CHECK(off >= 2);
  for (const Vertex& v : g.vertices()) CHECK(v.pose.is_finite());
  if (off == 3) CHECK(max_gap(g, before) < 1e-6);  // nothing pulls either chain then
}

TEST_CASE("chordal initialization: a loop switched to 0 joins no components") {
  // Without that, the second chain would share the first one's anchor through a loop that weighs
  // nothing, and its rotations would have no equation tying them down (singular system).
  PoseGraph g;
  const SubmapId a = g.new_submap(), b = g.new_submap();
  const SE3 step(SO3::exp(Vector3(0, 0, 0.1)), Vector3(1, 0, 0));
  for (int k = 0; k < 6; ++k) g.add_vertex(SE3(), a, k == 0);
  for (int k = 0; k < 6; ++k) g.add_vertex(SE3(SO3(), Vector3(0, 3, 0)), b, false);
  for (VertexId k = 0; k + 1 < 6; ++k) {
    g.add_edge(EdgeKind::tracking, k, k + 1, step, Matrix6::Identity());
    g.add_edge(EdgeKind::tracking, 6 + k, 7 + k, step, Matrix6::Identity());
  }
  g.add_edge(EdgeKind::loop, 2, 8, SE3(), Matrix6::Identity(), Switch{0.0, 1.0});
  REQUIRE_NOTHROW(chordal_initialization(g));
  CHECK((g.vertex(6).pose.translation() - Vector3(0, 3, 0)).norm() < 1e-12);  // its own anchor
  CHECK((g.vertex(0).pose.inverse() * g.vertex(5).pose).translation().norm() > 4.0);
}
