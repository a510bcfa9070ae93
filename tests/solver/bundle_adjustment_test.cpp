#include "subslam/solver/bundle_adjustment.hpp"

#include <doctest/doctest.h>

#include <random>
#include <vector>

using namespace subslam;

namespace {

struct Scene {
  std::vector<SE3> poses;
  std::vector<Vector3> points;
  std::vector<BundleObservation> observations;
};

// Cameras moving forward with a slow turn, points in a slab in front of them (a road scene).
Scene make_scene(std::mt19937& rng, double noise_normalized, double outlier_share, int cameras = 7,
                 int point_count = 300) {
  Scene scene;
  for (int c = 0; c < cameras; ++c) {
    const Vector3 t(0.3 * c, 0.02 * c, 1.0 * c);
    scene.poses.push_back(SE3(SO3::exp(Vector3(0.0, 0.03 * c, 0.0)), t));
  }
  std::uniform_real_distribution<double> x(-8.0, 8.0), y(-2.0, 2.0), z(6.0, 30.0 + (cameras - 7));
  std::normal_distribution<double> noise(0.0, noise_normalized);
  std::uniform_real_distribution<double> unit(0.0, 1.0), gross(-0.05, 0.05);
  for (int p = 0; p < point_count; ++p) scene.points.emplace_back(x(rng), y(rng), z(rng));
  for (std::uint32_t p = 0; p < scene.points.size(); ++p)
    for (std::uint32_t c = 0; c < scene.poses.size(); ++c) {
      const Vector3 pc = scene.poses[c].inverse() * scene.points[p];
      if (pc.z() < 1.0) continue;
      Vector2 uv(pc.x() / pc.z() + noise(rng), pc.y() / pc.z() + noise(rng));
      if (unit(rng) < outlier_share) uv += Vector2(gross(rng), gross(rng));
      scene.observations.push_back({c, p, uv});
    }
  return scene;
}

// Every camera but the first two moved by a random right perturbation (σ per translation and
// rotation component), every point scaled about the origin by 1 + σ_scale·N(0, 1).
void perturb(std::mt19937& rng, std::vector<SE3>& poses, std::vector<Vector3>& points, double translation,
             double rotation, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (std::size_t c = 2; c < poses.size(); ++c)
    poses[c] = poses[c] * SE3::exp((Vector6() << translation * n(rng), translation * n(rng),
                                    translation * n(rng), rotation * n(rng), rotation * n(rng),
                                    rotation * n(rng)).finished());
  for (Vector3& p : points) p *= 1.0 + scale * n(rng);
}

double max_position_error(const std::vector<SE3>& a, const std::vector<SE3>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, (a[i].translation() - b[i].translation()).norm());
  return worst;
}

}  // namespace

TEST_CASE("bundle_adjust recovers perturbed cameras and points, scale held by two fixed cameras") {
  std::mt19937 rng(7);
  const double focal = 700.0;
  const Scene truth = make_scene(rng, 0.5 / focal, 0.0);
  std::vector<SE3> poses = truth.poses;
  std::vector<Vector3> points = truth.points;
  perturb(rng, poses, points, 0.1, 0.01, 0.05);
  const std::vector<char> fixed = {1, 1, 0, 0, 0, 0, 0};
  REQUIRE(max_position_error(poses, truth.poses) > 0.1);

  BundleOptions options;
  options.focal = focal;
  options.max_iterations = 20;
  const BundleReport report = bundle_adjust(poses, fixed, points, truth.observations, options);
  CHECK(report.final_cost < 0.01 * report.initial_cost);
  CHECK(max_position_error(poses, truth.poses) < 0.02);
  CHECK(report.outliers == 0);
  for (std::size_t c = 0; c < 2; ++c)
    CHECK((poses[c].translation() - truth.poses[c].translation()).norm() == 0.0);
  // Reprojection RMSE close to the noise: cost / observations ≈ 2·σ² = 0.5 px².
  CHECK(report.final_cost / static_cast<double>(truth.observations.size()) < 1.0);
}

// 58 free cameras: past the dense window, the reduced system is solved sparse.
TEST_CASE("bundle_adjust refines a whole map of 60 cameras (the sparse reduced system) to the noise") {
  std::mt19937 rng(5);
  const double focal = 700.0;
  const Scene truth = make_scene(rng, 0.5 / focal, 0.0, 60, 3000);
  std::vector<SE3> poses = truth.poses;
  std::vector<Vector3> points = truth.points;
  perturb(rng, poses, points, 0.05, 0.005, 0.02);
  std::vector<char> fixed(poses.size(), 0);
  fixed[0] = fixed[1] = 1;
  REQUIRE(max_position_error(poses, truth.poses) > 0.05);
  BundleOptions options;
  options.focal = focal;
  options.max_iterations = 20;
  const BundleReport report = bundle_adjust(poses, fixed, points, truth.observations, options);
  MESSAGE("60 cameras: cost " << report.initial_cost << " -> " << report.final_cost << " in "
                              << report.iterations << " iterations, worst position error "
                              << max_position_error(poses, truth.poses));
  CHECK(report.outliers == 0);
  CHECK(report.final_cost / static_cast<double>(truth.observations.size()) < 1.0);
  // Two fixed cameras 1 m apart hold the scale of a 60 m path only loosely: the cost is flat
  // along a slow scale drift, where the solve stops 0.12 off the truth at the cost of the
  // optimum reached from the truth (0.015 off).
  std::vector<SE3> from_truth = truth.poses;
  std::vector<Vector3> points_from_truth = truth.points;
  const BundleReport optimum = bundle_adjust(from_truth, fixed, points_from_truth, truth.observations, options);
  CHECK(report.final_cost == doctest::Approx(optimum.final_cost).epsilon(1e-4));
  CHECK(max_position_error(poses, truth.poses) < 0.005 * 60.0);
}

// The split over threads sums everything in the order of one thread: the same bits, not only
// the same optimum, whatever the thread count (and gross outliers under the Huber kernel too).
TEST_CASE("bundle_adjust on many threads gives the bits of one thread") {
  std::mt19937 rng(11);
  const double focal = 600.0;
  const Scene truth = make_scene(rng, 0.5 / focal, 0.05, 40, 2500);
  REQUIRE(truth.observations.size() >= detail::parallel_min_observations);
  std::vector<SE3> start = truth.poses;
  std::vector<Vector3> start_points = truth.points;
  perturb(rng, start, start_points, 0.05, 0.005, 0.02);
  std::vector<char> fixed(start.size(), 0);
  fixed[0] = fixed[1] = 1;
  BundleOptions options;
  options.focal = focal;
  options.max_iterations = 8;
  const auto solve = [&](int threads, std::vector<SE3>& poses, std::vector<Vector3>& points) {
    poses = start;
    points = start_points;
    BundleOptions o = options;
    o.threads = threads;
    return bundle_adjust(poses, fixed, points, truth.observations, o);
  };
  std::vector<SE3> one_poses, many_poses;
  std::vector<Vector3> one_points, many_points;
  const BundleReport one = solve(1, one_poses, one_points);
  CHECK(one.final_cost < 0.1 * one.initial_cost);
  for (int threads : {2, 3, 7}) {
    const BundleReport many = solve(threads, many_poses, many_points);
    CAPTURE(threads);
    CHECK(many.final_cost == one.final_cost);
    CHECK(many.iterations == one.iterations);
    CHECK(many.inlier == one.inlier);
    bool same = true;
    for (std::size_t c = 0; c < one_poses.size(); ++c)
      same = same && one_poses[c].translation() == many_poses[c].translation() &&
             one_poses[c].quaternion().coeffs() == many_poses[c].quaternion().coeffs();
    for (std::size_t p = 0; p < one_points.size(); ++p) same = same && one_points[p] == many_points[p];
    CHECK(same);
  }
}

TEST_CASE("bundle_adjust keeps gross outliers from pulling the cameras and reports them") {
  std::mt19937 rng(11);
  const double focal = 700.0;
  const Scene truth = make_scene(rng, 0.5 / focal, 0.05);
  std::vector<SE3> poses = truth.poses;
  std::vector<Vector3> points = truth.points;
  for (std::size_t c = 2; c < poses.size(); ++c)
    poses[c].translation() += Vector3(0.05, -0.03, 0.08);
  const std::vector<char> fixed = {1, 1, 0, 0, 0, 0, 0};
  BundleOptions options;
  options.focal = focal;
  options.max_iterations = 20;
  const BundleReport report = bundle_adjust(poses, fixed, points, truth.observations, options);
  CHECK(max_position_error(poses, truth.poses) < 0.05);
  // About 5% of the observations were moved by up to 35 px: most of them are flagged.
  const double share = static_cast<double>(report.outliers) / truth.observations.size();
  CHECK(share > 0.03);
  CHECK(share < 0.07);
}

TEST_CASE("bundle_adjust refuses inconsistent input") {
  std::vector<SE3> poses(2);
  std::vector<Vector3> points = {Vector3(0, 0, 5)};
  const std::vector<char> fixed = {1, 0};
  const std::vector<char> wrong_fixed = {1};
  std::vector<BundleObservation> observations = {{0, 0, Vector2(0, 0)}, {1, 3, Vector2(0, 0)}};
  CHECK_THROWS_AS(bundle_adjust(poses, fixed, points, observations), Error);
  observations[1].point = 0;
  CHECK_THROWS_AS(bundle_adjust(poses, wrong_fixed, points, observations), Error);
  observations[1].normalized.x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(bundle_adjust(poses, fixed, points, observations), Error);
  BundleOptions bad;
  bad.focal = -1.0;
  observations[1].normalized.x() = 0.0;
  CHECK_THROWS_AS(bundle_adjust(poses, fixed, points, observations, bad), Error);
  BundleOptions bad_threads;
  bad_threads.threads = -1;
  CHECK_THROWS_AS(bundle_adjust(poses, fixed, points, observations, bad_threads), Error);
}
