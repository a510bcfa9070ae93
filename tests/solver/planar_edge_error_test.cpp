#include <doctest/doctest.h>

#include <random>
#include <subslam/solver/gauss_newton_solver.hpp>
#include <subslam/solver/planar_edge_error.hpp>
#include <subslam/solver/switch_prior.hpp>

using namespace subslam;

namespace {

SE3 planar_se3(double x, double y, double theta) {
  return SE3(SO3::exp(Vector3(0.0, 0.0, theta)), Vector3(x, y, 0.0));
}

SE3 random_planar_se3(std::mt19937& rng, double scale, double angle_scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  return planar_se3(scale * n(rng), scale * n(rng), angle_scale * n(rng));
}

// The right perturbation X·Exp(δ) of the planar unknowns, as the solver applies it.
SE3 perturbed(const SE3& x, int k, double h) {
  Vector6 d = Vector6::Zero();
  d[k == 2 ? 5 : k] = h;
  return x * SE3::exp(d);
}

// For edges near and far from their measurement, with angles from tiny (the series branch of
// the log) to beyond π/2: the planar residual ψ·e, its analytic Jacobians ψ·J and ∂/∂s = e
// against central differences, and e, J against the SE(3) ones restricted to [υx, υy, ωz].
void check_planar_edge(ErrorModel model) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 60; ++trial) {
    const double angle_scale = trial % 3 == 0 ? 1e-3 : (trial % 3 == 1 ? 0.3 : 2.0);
    const SE3 xi = random_planar_se3(rng, 2.0, angle_scale);
    const SE3 xj = random_planar_se3(rng, 2.0, angle_scale);
    const SE3 z = trial % 2 == 0 ? xi.between(xj) * random_planar_se3(rng, 0.1, 0.1 * angle_scale)
                                 : random_planar_se3(rng, 2.0, angle_scale);
    const SE3 z_inv = z.inverse();
    const PlanarPose pz(z_inv), pi(xi), pj(xj);
    const double psi = trial % 4 == 0 ? 1.0 : 0.37;  // plain edge, and a switchable one at ψ = 0.37
    Matrix3 ji, jj;
    const Vector3 e = planar_edge_error(pz, pi, pj, model, &ji, &jj);
    const double h = 1e-6;
    Matrix3 ni, nj;
    for (int k = 0; k < 3; ++k) {
      ni.col(k) = psi * (planar_edge_error(pz, PlanarPose(perturbed(xi, k, h)), pj, model) -
                         planar_edge_error(pz, PlanarPose(perturbed(xi, k, -h)), pj, model)) / (2 * h);
      nj.col(k) = psi * (planar_edge_error(pz, pi, PlanarPose(perturbed(xj, k, h)), model) -
                         planar_edge_error(pz, pi, PlanarPose(perturbed(xj, k, -h)), model)) / (2 * h);
    }
    CHECK((psi * ji - ni).cwiseAbs().maxCoeff() < 1e-6);
    CHECK((psi * jj - nj).cwiseAbs().maxCoeff() < 1e-6);
    const Vector3 ns = ((psi + h) * e - (psi - h) * e) / (2 * h);  // ∂(ψ·e)/∂s at s = ψ
    CHECK((ns - e).cwiseAbs().maxCoeff() < 1e-6);

    Matrix6 ji6, jj6;
    const Vector6 e6 = edge_error(z_inv, xi, xj, model, &ji6, &jj6);
    const Vector3 e6_planar(e6[0], e6[1], e6[5]);
    CHECK((e - e6_planar).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((ji - planar_block(ji6)).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((jj - planar_block(jj6)).cwiseAbs().maxCoeff() < 1e-12);
  }
}

// A planar ring of poses with odometry, true loops and wrong switchable loops, information
// without coupling between [x, y, θ] and the out-of-plane rows (as 2D files give it).
PoseGraph planar_ring_with_outliers(bool fix_first) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 0.02);
  const int count = 60;
  std::vector<SE3> truth;
  for (int k = 0; k < count; ++k) {
    const double a = 2.0 * M_PI * k / count;
    truth.push_back(planar_se3(6 * std::cos(a), 6 * std::sin(a), a + M_PI / 2));
  }
  PoseGraph g;
  const SubmapId s = g.new_submap();
  SE3 dead_reckoning = truth[0];
  const auto noisy = [&](const SE3& m) { return m * planar_se3(n(rng), n(rng), n(rng)); };
  Matrix6 info = Matrix6::Identity() * 50.0;
  info(0, 1) = info(1, 0) = 10.0;
  info(5, 5) = 400.0;
  info(0, 5) = info(5, 0) = -20.0;
  g.add_vertex(truth[0], s, fix_first);
  for (int k = 1; k < count; ++k) {
    const SE3 z = noisy(truth[k - 1].between(truth[k]));
    dead_reckoning = dead_reckoning * z;
    g.add_vertex(dead_reckoning, s);
    g.add_edge(EdgeKind::tracking, k - 1, k, z, info);
  }
  const double prior = chi2_switch_prior(3);
  for (int k = 0; k + count / 2 < count; k += 6)
    g.add_edge(EdgeKind::loop, k, k + count / 2, noisy(truth[k].between(truth[k + count / 2])), info,
               Switch{1.0, prior});
  std::uniform_int_distribution<int> vertex(0, count - 1);
  for (int k = 0; k < 6; ++k) {
    const int a = vertex(rng), b = vertex(rng);
    if (std::abs(a - b) < 2) continue;
    g.add_edge(EdgeKind::loop, a, b, planar_se3(3.0 * n(rng) / 0.02, 2.0, 1.0 + k), info,
               Switch{1.0, prior});
  }
  return g;
}

}  // namespace

TEST_CASE("planar log error: analytic 3×3 Jacobians match numeric ones and the SE(3) ones") {
  check_planar_edge(ErrorModel::log);
}

TEST_CASE("planar quaternion (g2o) error: analytic 3×3 Jacobians match numeric ones and the SE(3) ones") {
  check_planar_edge(ErrorModel::quaternion);
}

TEST_CASE("planar Log is SE(3)'s Log and right Jacobian inverse on planar poses, also near ±π") {
  for (const double theta : {0.0, 1e-9, -0.03, 0.049, 0.051, 1.0, -2.5, 3.1, -3.14159})
    for (const bool flipped : {false, true}) {
      SE3 p = planar_se3(0.7, -1.3, theta);
      if (flipped) p = SE3(Eigen::Quaterniond(-p.quaternion().coeffs()), p.translation());  // −q: same rotation
      Matrix3 j;
      const Vector3 e = PlanarPose(p).log(&j);
      Matrix6 j6;
      const Vector6 e6 = p.log(&j6);
      CHECK((e - Vector3(e6[0], e6[1], e6[5])).cwiseAbs().maxCoeff() < 1e-12);
      CHECK((j - planar_block(j6)).cwiseAbs().maxCoeff() < 1e-12);
    }
}

TEST_CASE("planar graph with switches: the 3-unknown solve equals the SE(3) solve to 1e-9") {
  for (const LoopRobustness robustness : {LoopRobustness::switchable, LoopRobustness::dcs})
  for (const ErrorModel model : {ErrorModel::log, ErrorModel::quaternion})
    for (const bool fix_first : {true, false}) {  // no fixed vertex: a gauge prior
      CAPTURE(static_cast<int>(robustness));
      CAPTURE(static_cast<int>(model));
      CAPTURE(fix_first);
      PoseGraph planar_graph = planar_ring_with_outliers(fix_first);
      PoseGraph full_graph = planar_graph;
      SolveOptions o;
      o.loop_robustness = robustness;
      o.dcs_phi = 5.0;  // off beyond χ² = 15, far above a true 3-dof loop's
      o.error_model = model;
      o.monotone = false;
      o.decouple_switch_below = 0.01;
      o.max_iterations = 50;
      GaussNewtonSolver<> planar_solver, full_solver;
      SolveOptions planar = o;
      planar.planar = true;
      const SolveReport rp = planar_solver.solve(planar_graph, planar);
      const SolveReport rf = full_solver.solve(full_graph, o);
      CHECK(rp.converged);
      CHECK(rp.unknowns + 3 * rp.vertices == rf.unknowns);
      CHECK(rp.iterations == rf.iterations);
      CHECK(rp.initial_chi2 == doctest::Approx(rf.initial_chi2).epsilon(1e-12));
      CHECK(rp.final_chi2 == doctest::Approx(rf.final_chi2).epsilon(1e-9));
      double pose_difference = 0.0, switch_difference = 0.0;
      int off = 0;
      // Poses relative to vertex 0: without a fixed vertex, only the weak gauge prior holds the
      // map, and rounding moves it along that direction by ~1e-16 × cond(H) in either solve.
      const SE3 origin_p = planar_graph.vertex(0).pose, origin_f = full_graph.vertex(0).pose;
      for (const Vertex& v : planar_graph.vertices()) {
        const SE3 relative_p = origin_p.between(v.pose), relative_f = origin_f.between(full_graph.vertex(v.id).pose);
        pose_difference = std::max(pose_difference, relative_p.between(relative_f).log().norm());
      }
      for (const Edge& e : planar_graph.edges()) {
        if (!e.switch_) continue;
        switch_difference = std::max(switch_difference, std::abs(e.switch_->value - full_graph.edge(e.id).switch_->value));
        off += e.is_on(0.5) ? 0 : 1;
      }
      CHECK(pose_difference < 1e-9);
      CHECK(switch_difference < 1e-9);
      CHECK(off >= 3);  // the wrong loops are found, so the switches were exercised
    }
}
