#include <doctest/doctest.h>

#include <subslam/graph/synthetic.hpp>
#include <subslam/solver/gauss_newton_solver.hpp>
#include <subslam/solver/switch_prior.hpp>
#include <subslam/solver/chordal_initialization.hpp>

using namespace subslam;

TEST_CASE("a planar graph: the 3-unknown solve reaches the 6-unknown optimum") {
  SyntheticOptions o;
  o.shape = SyntheticShape::grid;
  o.vertices = 225;
  SyntheticGraph s = make_synthetic_graph(o);
  // Make it exactly planar: keep x, y, yaw of poses and measurements.
  const auto flatten = [](const SE3& p) {
    const Matrix3 r = p.rotation_matrix();
    return SE3(SO3::exp(Vector3(0, 0, std::atan2(r(1, 0), r(0, 0)))),
               Vector3(p.translation().x(), p.translation().y(), 0));
  };
  PoseGraph flat;
  flat.new_submap();
  for (const Vertex& v : s.graph.vertices()) flat.add_vertex(flatten(v.pose), 0, v.fixed);
  for (const Edge& e : s.graph.edges())
    flat.add_edge(e.kind, e.from, e.to, flatten(e.measurement), e.information);
  PoseGraph full = flat;
  GaussNewtonSolver<> solver;
  SolveOptions planar;
  planar.planar = true;
  const SolveReport rp = solver.solve(flat, planar);
  const SolveReport rf = solver.solve(full);
  CHECK(rp.converged);
  CHECK(rf.converged);
  CHECK(rp.unknowns * 2 == rf.unknowns);
  CHECK(rp.final_chi2 == doctest::Approx(rf.final_chi2).epsilon(1e-8));
  double worst = 0;
  for (const Vertex& v : flat.vertices())
    worst = std::max(worst, v.pose.between(full.vertex(v.id).pose).log().norm());
  CHECK(worst < 1e-6);
}

TEST_CASE("chordal initialization lands near the truth, and GN then converges") {
  SyntheticOptions o;
  o.vertices = 900;
  o.rotation_sigma = 0.02;
  SyntheticGraph s = make_synthetic_graph(o);
  PoseGraph odometry = s.graph;
  chordal_initialization(s.graph);
  const auto error = [&](const PoseGraph& g) {
    double sum = 0;
    for (const Vertex& v : g.vertices()) sum += (v.pose.translation() - s.truth[v.id].translation()).norm();
    return sum / static_cast<double>(g.vertex_count());
  };
  CHECK(error(s.graph) < 0.5 * error(odometry));
  GaussNewtonSolver<> solver;
  const SolveReport r = solver.solve(s.graph);
  CHECK(r.converged);
  CHECK(r.iterations <= 6);
}

TEST_CASE("switch priors from the chi2 quantile") {
  CHECK(chi2_switch_prior(6) == doctest::Approx(22.458));
  CHECK(chi2_switch_prior(3) == doctest::Approx(16.266));
  CHECK_THROWS_AS(chi2_switch_prior(0), Error);
  PoseGraph g;
  g.new_submap();
  g.add_vertex(SE3(), 0, true);
  g.add_vertex(SE3(), 0);
  g.add_edge(EdgeKind::loop, 0, 1, SE3(), Matrix6::Identity(), Switch{0.5, 1.0});
  g.add_edge(EdgeKind::tracking, 0, 1, SE3(), Matrix6::Identity());
  CHECK(set_switch_priors(g, 10.0) == 1);
  CHECK(g.edge(0).switch_->prior_information == 10.0);
  CHECK(g.edge(0).switch_->value == 0.5);
}
