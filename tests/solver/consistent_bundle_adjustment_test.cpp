#include "subslam/solver/consistent_bundle_adjustment.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <limits>
#include <random>
#include <vector>

using namespace subslam;

namespace {

struct CorridorScene {
  std::vector<SE3> poses;
  std::vector<Vector3> points;
  std::vector<BundleObservation> observations;
};

constexpr double corridor_focal = 700.0;

// Twelve cameras walking a corridor with a slow turn, each point seen by every camera in front
// of which it lies, half a pixel of noise.
CorridorScene corridor_scene(std::mt19937& rng) {
  CorridorScene scene;
  for (int c = 0; c < 12; ++c)
    scene.poses.push_back(SE3(SO3::exp(Vector3(0.0, 0.02 * c, 0.0)), Vector3(0.2 * c, 0.0, 0.6 * c)));
  std::uniform_real_distribution<double> x(-6.0, 6.0), y(-2.0, 2.0), z(8.0, 30.0);
  std::normal_distribution<double> noise(0.0, 0.5 / corridor_focal);
  for (int p = 0; p < 400; ++p) scene.points.emplace_back(x(rng), y(rng), z(rng));
  for (std::uint32_t p = 0; p < scene.points.size(); ++p)
    for (std::uint32_t c = 0; c < scene.poses.size(); ++c) {
      const Vector3 pc = scene.poses[c].inverse() * scene.points[p];
      if (pc.z() < 1.0) continue;
      scene.observations.push_back({c, p, Vector2(pc.x() / pc.z() + noise(rng), pc.y() / pc.z() + noise(rng))});
    }
  return scene;
}

// A share of the camera's observations swapped among themselves: features matched to the
// wrong landmarks, which no pose of that camera explains.
void mismatch(std::mt19937& rng, CorridorScene& scene, std::uint32_t camera, double share) {
  std::vector<std::size_t> own;
  for (std::size_t k = 0; k < scene.observations.size(); ++k)
    if (scene.observations[k].camera == camera) own.push_back(k);
  // Pairs drawn at random per camera: the same pairing in every camera would only rename points.
  std::shuffle(own.begin(), own.end(), rng);
  const auto n = static_cast<std::size_t>(share * static_cast<double>(own.size()));
  for (std::size_t i = 0; i + 1 < n; i += 2)
    std::swap(scene.observations[own[i]].normalized, scene.observations[own[i + 1]].normalized);
}

// Every camera but the two oldest (the fixed gauge) moved by a few centimetres and a few tenths
// of a degree, the points by 2 %.
void jitter(std::mt19937& rng, std::vector<SE3>& poses, std::vector<Vector3>& points) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (std::size_t c = 2; c < poses.size(); ++c)
    poses[c] = poses[c] * SE3::exp((Vector6() << 0.03 * n(rng), 0.03 * n(rng), 0.03 * n(rng), 0.004 * n(rng),
                            0.004 * n(rng), 0.004 * n(rng)).finished());
  for (Vector3& p : points) p *= 1.0 + 0.02 * n(rng);
}

BundleOptions corridor_options() {
  BundleOptions options;
  options.focal = corridor_focal;
  options.max_iterations = 15;
  options.huber_px = 3.0;
  options.outlier_px = 6.0;
  return options;
}

// The two oldest cameras are fixed at the truth, so the gauge and scale are the truth's.
double worst_relative_error(const std::vector<SE3>& estimate, const std::vector<SE3>& truth,
                            const std::vector<char>& skip) {
  double worst = 0.0;
  for (std::size_t c = 1; c < truth.size(); ++c) {
    if (skip[c]) continue;
    const double length = truth[0].between(truth[c]).translation().norm();
    const double error = (estimate[0].between(estimate[c]).translation() - truth[0].between(truth[c]).translation()).norm();
    worst = std::max(worst, error / length);
  }
  return worst;
}

}  // namespace

TEST_CASE("bundle_adjust_consistent_part leaves out the cameras a first pass finds mostly wrong") {
  std::mt19937 rng(11);
  CorridorScene scene = corridor_scene(rng);
  mismatch(rng, scene, 6, 0.8);
  mismatch(rng, scene, 9, 0.9);
  mismatch(rng, scene, 3, 0.2);  // a minority: its outliers go, the camera stays
  const std::vector<BundleObservation> input = scene.observations;
  std::vector<SE3> poses = scene.poses;
  std::vector<Vector3> points = scene.points;
  jitter(rng, poses, points);
  const std::vector<SE3> start = poses;

  // The whole map in one robust solve is not consistent at the kernel's own tolerance.
  {
    std::vector<SE3> plain_poses = start;
    std::vector<Vector3> plain_points = points;
    const auto fixed = fix_oldest_of_each_part(poses.size(), points.size(), input);
    const BundleReport plain = bundle_adjust(plain_poses, fixed, plain_points, input, corridor_options());
    CHECK(plain.final_cost > 9.0 * static_cast<double>(input.size()));
  }

  std::vector<BundleObservation> observations = input;
  const ConsistentBundleReport report =
      bundle_adjust_consistent_part(poses, points, observations, corridor_options(), 100);
  REQUIRE(report.ok);
  std::vector<char> expected_left_out(12, 0);
  expected_left_out[6] = expected_left_out[9] = 1;
  CHECK(report.left_out == expected_left_out);
  CHECK(report.last.final_cost <= 9.0 * static_cast<double>(observations.size()));
  // Left-out cameras keep their pose; the others land at the noise level of the truth.
  CHECK(poses[6].translation() == start[6].translation());
  CHECK(poses[9].translation() == start[9].translation());
  CHECK(worst_relative_error(start, scene.poses, expected_left_out) > 0.02);
  CHECK(worst_relative_error(poses, scene.poses, expected_left_out) < 0.01);
  // Each observation of the last pass is the input one named by kept.
  REQUIRE(report.kept.size() == observations.size());
  for (std::size_t k = 0; k < observations.size(); ++k) {
    CHECK(observations[k].camera == input[report.kept[k]].camera);
    CHECK(observations[k].point == input[report.kept[k]].point);
    CHECK(observations[k].camera != 6);
  }
}

TEST_CASE("bundle_adjust_consistent_part: a consistent map is refined whole, a hopeless one left as it was") {
  std::mt19937 rng(12);
  CorridorScene scene = corridor_scene(rng);
  std::vector<SE3> poses = scene.poses;
  std::vector<Vector3> points = scene.points;
  jitter(rng, poses, points);
  std::vector<BundleObservation> observations = scene.observations;
  const ConsistentBundleReport whole =
      bundle_adjust_consistent_part(poses, points, observations, corridor_options(), 100);
  REQUIRE(whole.ok);
  CHECK(whole.left_out == std::vector<char>(12, 0));
  CHECK(observations.size() >= scene.observations.size() * 98 / 100);
  CHECK(worst_relative_error(poses, scene.poses, std::vector<char>(12, 0)) < 0.01);

  // Every camera's observations mismatched: no part agrees with itself, nothing moves.
  CorridorScene hopeless = corridor_scene(rng);
  for (std::uint32_t c = 0; c < 12; ++c) mismatch(rng, hopeless, c, 1.0);
  std::vector<SE3> hopeless_poses = hopeless.poses;
  std::vector<Vector3> hopeless_points = hopeless.points;
  jitter(rng, hopeless_poses, hopeless_points);
  const std::vector<SE3> before = hopeless_poses;
  std::vector<BundleObservation> all = hopeless.observations;
  const ConsistentBundleReport refused =
      bundle_adjust_consistent_part(hopeless_poses, hopeless_points, all, corridor_options(), 100);
  CHECK_FALSE(refused.ok);
  for (std::size_t c = 0; c < before.size(); ++c) CHECK(hopeless_poses[c].translation() == before[c].translation());

  // Too few observations: refused before any solve.
  std::vector<BundleObservation> few(scene.observations.begin(), scene.observations.begin() + 50);
  std::vector<SE3> few_poses = scene.poses;
  std::vector<Vector3> few_points = scene.points;
  CHECK_FALSE(bundle_adjust_consistent_part(few_poses, few_points, few, corridor_options(), 100).ok);
}

TEST_CASE("bundle_adjust_consistent_part refuses observations naming no camera or point, or not finite") {
  std::mt19937 rng(13);
  const CorridorScene scene = corridor_scene(rng);
  const auto refused = [&](const auto& spoil) {
    std::vector<SE3> poses = scene.poses;
    std::vector<Vector3> points = scene.points;
    std::vector<BundleObservation> observations = scene.observations;
    spoil(observations.back());
    CHECK_THROWS_AS(bundle_adjust_consistent_part(poses, points, observations, corridor_options(), 100), Error);
    CHECK_THROWS_AS(fix_oldest_of_each_part(poses.size(), points.size(), observations), Error);
    CHECK(poses.front().translation() == scene.poses.front().translation());
  };
  refused([](BundleObservation& o) { o.camera = 12; });
  refused([](BundleObservation& o) { o.point = 400; });
  refused([](BundleObservation& o) { o.normalized.x() = std::numeric_limits<double>::quiet_NaN(); });
}
