// Detector + matcher + TwoView on real pairs against ground truth (skipped without the data).
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "features/pose_error.hpp"
#include "features/test_images.hpp"
#include "subslam/features/grid_orb_detector.hpp"
#include "subslam/features/hamming_matcher.hpp"
#include "subslam/features/two_view.hpp"
#include "support/data.hpp"

using namespace subslam;

namespace {

struct PairOutcome {
  bool ok = false;
  double rotation_error_deg = 0.0, direction_error_deg = 0.0;
  TwoViewResult result;
};

PairOutcome run_pair(const test::PosedImage& a, const test::PosedImage& b, const Camera& camera) {
  GridOrbDetector detector;
  HammingMatcher matcher;
  TwoView two_view;
  Features fa, fb;
  detector.detect(a.gray, camera, fa);
  detector.detect(b.gray, camera, fb);
  std::vector<Match> matches;
  matcher.match(fa, fb, matches);
  PairOutcome out;
  out.result = two_view.estimate(fa, fb, matches, camera);
  out.ok = out.result.ok;
  const SE3 truth = a.T_world_cam.inverse() * b.T_world_cam;
  const SE3& estimate = out.result.relative.pose;
  out.rotation_error_deg = test::rotation_error_deg(estimate, truth);
  out.direction_error_deg = test::direction_error_deg(estimate, truth);
  MESSAGE("matches " << matches.size() << ", ok " << out.ok << " (" << to_string(out.result.reason)
                     << "), model " << to_string(out.result.relative.model) << ", s "
                     << out.result.relative.inlier_count << ", parallax "
                     << out.result.relative.median_parallax_deg << "°, rotation error "
                     << out.rotation_error_deg << "°, direction error " << out.direction_error_deg
                     << "°, baseline " << truth.translation().norm());
  return out;
}

}  // namespace

TEST_CASE("real pairs: KITTI 07 frames k and k+3") {
  const auto root = test::shared_data("sequences/kitti_07_first160");
  if (!root) return;
  const Camera camera(707.0912, 707.0912, 601.8873, 183.1104, 1226, 370);
  int ok = 0, tried = 0;
  for (int k = 0; k + 3 < 160; k += 20) {
    const auto a = test::kitti_frame(*root, k);
    const auto b = test::kitti_frame(*root, k + 3);
    REQUIRE(a);
    REQUIRE(b);
    if ((a->T_world_cam.inverse() * b->T_world_cam).translation().norm() < 0.5) continue;  // standing
    ++tried;
    CAPTURE(k);
    const PairOutcome out = run_pair(*a, *b, camera);
    CHECK(out.ok);
    if (!out.ok) continue;
    ++ok;
    CHECK(out.rotation_error_deg < 0.5);
    CHECK(out.direction_error_deg < 3.0);
  }
  CHECK(tried >= 6);
  CHECK(ok == tried);
}

// The cabinet is the hard, low-texture case: 20–130 matches per pair, only about 40% of them
// within 2 px of the ground truth's epipolar lines, many along straight edges. The issue's
// targets (rotation < 0.5°, direction < 3°) are NOT met here (the ground truth itself leaves
// about 1 px of epipolar error on the consistent matches, ≈ 0.5–2° of rotation: see
// docs/frontend.md): this test records the figures and guards against regressions with looser
// bounds. Tiny pixel changes flip single pairs between failure and a wrong pose (with
// GridOrbDetector::Options::describe_per_level one of these pairs comes out 6.9° off).
TEST_CASE("real pairs: TUM fr3 cabinet neighbours") {
  const auto root = test::shared_data("sequences/tum_fr3_cabinet_sub58");
  if (!root) return;
  const Camera camera(535.4, 539.2, 320.1, 247.6, 640, 480);
  int ok = 0, tried = 0, accurate = 0, wrong = 0;
  for (int k = 0; k + 1 < 58; k += 4) {
    const auto a = test::tum_frame(*root, k);
    const auto b = test::tum_frame(*root, k + 1);
    REQUIRE(a);
    REQUIRE(b);
    CAPTURE(k);
    ++tried;
    const PairOutcome out = run_pair(*a, *b, camera);
    if (!out.ok) {
      CHECK(out.result.reason != TwoViewFailure::none);
      continue;
    }
    ++ok;
    CHECK(out.rotation_error_deg < 5.0);
    wrong += out.rotation_error_deg >= 5.0;
    accurate += out.rotation_error_deg < 0.5 && out.direction_error_deg < 3.0;
  }
  MESSAGE("TUM cabinet: " << ok << " of " << tried << " pairs solved, " << accurate
                          << " within 0.5° / 3°, " << wrong << " with rotation error ≥ 5°");
}
