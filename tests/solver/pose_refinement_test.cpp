#include "subslam/solver/pose_refinement.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

using namespace subslam;

namespace {

struct Observed {
  std::vector<Vector3> points;
  std::vector<Vector2> normalized;
  std::vector<bool> outlier;
};

// Points in front of `camera_to_world`, observed with pixel noise; a share of them moved by
// 20–60 pixels (wrong matches).
Observed observe(const SE3& camera_to_world, double focal, double noise_px, double outlier_share,
                 std::mt19937& rng) {
  Observed out;
  std::uniform_real_distribution<double> x(-3.0, 3.0), y(-2.0, 2.0), z(3.0, 12.0), unit(0.0, 1.0);
  std::uniform_real_distribution<double> gross(20.0, 60.0);
  std::normal_distribution<double> noise(0.0, noise_px / focal);
  while (out.points.size() < 200) {
    const Vector3 in_camera(x(rng), y(rng), z(rng));
    out.points.push_back(camera_to_world * in_camera);
    Vector2 uv = in_camera.head<2>() / in_camera.z() + Vector2(noise(rng), noise(rng));
    const bool wrong = unit(rng) < outlier_share;
    if (wrong) uv += Vector2(gross(rng), -gross(rng)) / focal;
    out.normalized.push_back(uv);
    out.outlier.push_back(wrong);
  }
  return out;
}

double angle_deg(const SE3& a, const SE3& b) {
  return (a.so3().inverse() * b.so3()).log().norm() * 180.0 / 3.14159265358979323846;
}

}  // namespace

TEST_CASE("refine_camera_pose recovers a perturbed pose and names the wrong matches") {
  std::mt19937 rng(11);
  const double focal = 500.0;
  const SE3 truth(SO3::exp(Vector3(0.1, -0.2, 0.05)), Vector3(0.5, -0.3, 1.0));
  const Observed seen = observe(truth, focal, 1.0, 0.2, rng);
  const SE3 start = truth * SE3::exp((Vector6() << 0.1, -0.05, 0.08, 0.02, -0.03, 0.01).finished());
  PoseRefinementOptions options;
  options.focal = focal;
  const PoseRefinementReport report = refine_camera_pose(start, seen.points, seen.normalized, {}, options);
  REQUIRE(report.ok);
  CHECK((report.camera_to_world.translation() - truth.translation()).norm() < 0.02);
  CHECK(angle_deg(report.camera_to_world, truth) < 0.1);
  CHECK(report.inlier_rmse_px < 1.6);
  std::size_t wrong_kept = 0, right_dropped = 0;
  for (std::size_t i = 0; i < seen.points.size(); ++i) {
    wrong_kept += seen.outlier[i] && report.inlier[i] ? 1 : 0;
    right_dropped += !seen.outlier[i] && !report.inlier[i] ? 1 : 0;
  }
  CHECK(wrong_kept == 0);
  CHECK(right_dropped <= 4);  // a 1-pixel noise passes 3 pixels but for rare tails
}

TEST_CASE("refine_camera_pose weighs each observation by its sigma") {
  std::mt19937 rng(3);
  const double focal = 500.0;
  const SE3 truth(SO3::exp(Vector3(0.0, 0.3, 0.0)), Vector3(0.0, 0.0, -1.0));
  Observed seen = observe(truth, focal, 0.5, 0.0, rng);
  // A coarse pyramid level: 4-pixel noise, which a sigma of 4 keeps inside the 3-sigma gate.
  std::normal_distribution<double> coarse(0.0, 4.0 / focal);
  std::vector<double> sigma(seen.points.size(), 1.0);
  for (std::size_t i = 0; i < seen.points.size(); i += 2) {
    seen.normalized[i] += Vector2(coarse(rng), coarse(rng));
    sigma[i] = 4.0;
  }
  PoseRefinementOptions options;
  options.focal = focal;
  const PoseRefinementReport with_sigma =
      refine_camera_pose(truth, seen.points, seen.normalized, sigma, options);
  const PoseRefinementReport without = refine_camera_pose(truth, seen.points, seen.normalized, {}, options);
  REQUIRE(with_sigma.ok);
  REQUIRE(without.ok);
  CHECK(with_sigma.inlier_count > without.inlier_count + 40);
  CHECK((with_sigma.camera_to_world.translation() - truth.translation()).norm() < 0.02);
}

TEST_CASE("refine_camera_pose refuses bad input with a status or an error, not garbage") {
  PoseRefinementOptions options;
  const std::vector<Vector3> points(10, Vector3(0.0, 0.0, 5.0));
  const std::vector<Vector2> normalized(10, Vector2::Zero());
  SUBCASE("counts differ") {
    const std::vector<Vector2> fewer(9, Vector2::Zero());
    CHECK_THROWS_AS(refine_camera_pose(SE3(), points, fewer, {}, options), Error);
  }
  SUBCASE("a NaN pose prior") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const PoseRefinementReport report =
        refine_camera_pose(SE3(SO3(), Vector3(nan, 0.0, 0.0)), points, normalized, {}, options);
    CHECK_FALSE(report.ok);
    CHECK(report.inlier_count == 0);
  }
  SUBCASE("every point behind the camera") {
    const std::vector<Vector3> behind(10, Vector3(0.1, 0.2, -5.0));
    const PoseRefinementReport report = refine_camera_pose(SE3(), behind, normalized, {}, options);
    CHECK_FALSE(report.ok);
    CHECK(report.camera_to_world.translation().norm() == 0.0);
  }
  SUBCASE("invalid options") {
    options.outlier_px = 0.0;
    CHECK_THROWS_AS(refine_camera_pose(SE3(), points, normalized, {}, options), Error);
  }
}
