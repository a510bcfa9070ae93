#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "features/pose_error.hpp"
#include "subslam/features/two_view.hpp"

using namespace subslam;

namespace {

using test::direction_error_deg;
using test::rotation_error_deg;

struct SyntheticPair {
  Features a, b;
  std::vector<Match> matches;
  SE3 T_ab;
};

// Points seen by camera a (at the origin) and camera b (at T_ab), pixel noise σ, a share of
// outliers. A share `plane` of the points lie on one plane.
SyntheticPair synthetic_pair(const Camera& camera, const SE3& T_ab, int count, double sigma,
                             double outlier_share, double plane, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(2.0, 8.0), unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, sigma);
  SyntheticPair pair;
  pair.T_ab = T_ab;
  const SE3 T_ba = T_ab.inverse();
  auto add = [&](Features& f, const Vector2& pixel) {
    cv::KeyPoint kp;
    kp.pt = cv::Point2f(static_cast<float>(pixel.x()), static_cast<float>(pixel.y()));
    f.keypoints.push_back(kp);
    f.normalized.push_back(camera.pixel_to_normalized(pixel));
    f.undistorted.push_back(camera.normalized_to_pixel(f.normalized.back()));
  };
  while (static_cast<int>(pair.matches.size()) < count) {
    Vector3 pa;
    if (unit(rng) < plane) {
      // The plane z = 5 + 0.3·x in frame a.
      const double x = u(rng) * 4.0, y = u(rng) * 3.0;
      pa = Vector3(x, y, 5.0 + 0.3 * x);
    } else {
      const double z = depth(rng);
      pa = Vector3(u(rng) * z * 0.6, u(rng) * z * 0.45, z);
    }
    const auto ua = camera.project_if_visible(pa, 2.0);
    const auto ub = camera.project_if_visible(T_ba * pa, 2.0);
    if (!ua || !ub) continue;
    Vector2 pixel_b = *ub + Vector2(noise(rng), noise(rng));
    if (unit(rng) < outlier_share)
      pixel_b = Vector2((u(rng) + 1.0) * 0.5 * camera.width(), (u(rng) + 1.0) * 0.5 * camera.height());
    add(pair.a, *ua + Vector2(noise(rng), noise(rng)));
    add(pair.b, pixel_b);
    const int index = static_cast<int>(pair.matches.size());
    pair.matches.push_back({index, index, 10});
  }
  pair.a.descriptors = cv::Mat::zeros(count, 32, CV_8U);
  pair.b.descriptors = cv::Mat::zeros(count, 32, CV_8U);
  return pair;
}

SE3 motion(double rx, double ry, double rz, double tx, double ty, double tz) {
  return SE3(SO3::exp(Vector3(rx, ry, rz) / test::degrees_per_radian), Vector3(tx, ty, tz));
}

// A 9° turn with the translation `t` riding along (a hand-held camera turning about the wrist).
SyntheticPair turn_with_baseline(const Camera& camera, const Vector3& t, unsigned seed) {
  return synthetic_pair(camera, motion(2.0, -9.0, 1.0, t.x(), t.y(), t.z()), 300, 0.7, 0.2, 0.0, seed);
}

TwoViewOptions selecting_rotation() {
  TwoViewOptions options;
  options.select_rotation_model = true;
  return options;
}

}  // namespace

// σ = 0.3 px on both views (FAST corners are about that precise). The errors left are the
// noise's: the estimate's Sampson cost is below the ground truth's.
TEST_CASE("TwoView recovers a general motion with ≥ 10° parallax") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  TwoView two_view;
  const SE3 motions[] = {motion(2.0, -8.0, 1.0, 1.5, 0.1, 0.2), motion(-5.0, 3.0, 4.0, -1.2, 0.4, 0.3),
                         motion(1.0, 10.0, -2.0, 1.6, -0.2, 0.8)};
  unsigned seed = 1;
  for (const SE3& T_ab : motions) {
    const SyntheticPair pair = synthetic_pair(camera, T_ab, 400, 0.3, 0.2, 0.0, seed++);
    const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
    REQUIRE(result.ok);
    const RelativePose& rel = result.relative;
    const double r_err = rotation_error_deg(rel.pose, T_ab);
    const double t_err = direction_error_deg(rel.pose, T_ab);
    MESSAGE("model " << to_string(rel.model) << ", s " << rel.inlier_count << ", parallax "
                     << rel.median_parallax_deg << "°, rotation error " << r_err
                     << "°, direction error " << t_err << "°");
    CHECK(rel.model == TwoViewModel::fundamental);
    CHECK(rel.median_parallax_deg >= 10.0);
    CHECK(r_err < 0.1);
    CHECK(t_err < 1.0);
    CHECK(std::abs(rel.pose.translation().norm() - 1.0) < 1e-9);
    // 20% outliers: about 320 inliers, most of them found.
    CHECK(rel.inlier_count > 270);
    CHECK(rel.inlier_count < 340);
    CHECK(rel.feature_count == 400);
    REQUIRE(rel.points.size() == rel.point_match.size());
    CHECK(rel.points.size() > 250);
    // Points at the unit-translation scale: true depth / |t| within a few percent.
    const double scale = T_ab.translation().norm();
    int close = 0;
    for (std::size_t k = 0; k < rel.points.size(); ++k) {
      const int m = rel.point_match[k];
      const Vector2 xa = pair.a.normalized[static_cast<std::size_t>(pair.matches[static_cast<std::size_t>(m)].query)];
      CHECK((rel.points[k].hnormalized() - xa).norm() < 0.02);
      close += rel.points[k].z() * scale > 1.5 && rel.points[k].z() * scale < 9.0;
    }
    CHECK(close > 0.95 * rel.points.size());
  }
}

TEST_CASE("TwoView works with a distorted camera through Features::normalized") {
  const Camera camera(458.0, 457.0, 367.0, 248.0, 752, 480, Distortion{-0.28, 0.07, 0.0002, 0.00002, 0.0});
  const SE3 T_ab = motion(3.0, -6.0, 2.0, 1.0, 0.2, 0.3);
  const SyntheticPair pair = synthetic_pair(camera, T_ab, 300, 0.3, 0.1, 0.0, 7);
  TwoView two_view;
  const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
  REQUIRE(result.ok);
  CHECK(rotation_error_deg(result.relative.pose, T_ab) < 0.1);
  CHECK(direction_error_deg(result.relative.pose, T_ab) < 1.0);
}

TEST_CASE("TwoView picks the homography for a pure rotation and returns the rotation") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  const SE3 T_ab = motion(3.0, -7.0, 2.0, 0.0, 0.0, 0.0);
  const SyntheticPair pair = synthetic_pair(camera, T_ab, 300, 0.7, 0.2, 0.0, 3);
  TwoView two_view;
  const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
  MESSAGE("R_H " << result.homography_ratio << ", reason " << to_string(result.reason));
  REQUIRE(result.ok);
  CHECK(result.relative.model == TwoViewModel::homography);
  CHECK(result.relative.rotation_only);
  CHECK(result.relative.pose.translation().norm() == 0.0);
  CHECK(rotation_error_deg(result.relative.pose, T_ab) < 0.1);
  CHECK(result.relative.inlier_count > 200);
}

// A hand-held camera turns about the wrist: a rotation with a little translation, too little
// for parallax. When F wins the model race there, the pair used to fail as no_parallax; GRIC
// picks the rotation instead, fitted to the bearings (the race is tilted towards F here).
TEST_CASE("TwoView: a rotation with a tiny baseline that F wins is a rotation by GRIC") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  const SyntheticPair pair = turn_with_baseline(camera, Vector3(0.01, 0.002, 0.003), 11);
  const SE3& T_ab = pair.T_ab;
  TwoViewOptions f_wins = selecting_rotation();
  f_wins.homography_ratio = 1.0;
  f_wins.homography_inlier_share = 1.0;
  TwoView with_selection(f_wins);
  const TwoViewResult result = with_selection.estimate(pair.a, pair.b, pair.matches, camera);
  MESSAGE("F inliers " << result.fundamental_inliers << ", H inliers " << result.homography_inliers
                       << ", reason " << to_string(result.reason));
  REQUIRE(result.relative.model == TwoViewModel::fundamental);
  REQUIRE(result.ok);
  CHECK(result.relative.rotation_only);
  CHECK(result.relative.pose.translation().norm() == 0.0);
  // The rotation absorbs the baseline's apparent turn, |t| / depth ≈ 0.15° at the median depth.
  CHECK(rotation_error_deg(result.relative.pose, T_ab) < 0.25);

  f_wins.select_rotation_model = false;
  TwoView without_selection(f_wins);
  const TwoViewResult plain = without_selection.estimate(pair.a, pair.b, pair.matches, camera);
  CHECK_FALSE(plain.ok);
  CHECK(plain.reason == TwoViewFailure::no_parallax);
  // Failing for want of parallax, the pair still tells how far the view turned (an identity
  // would say it did not turn at all), and how many inliers that turn explains.
  CHECK(plain.relative.pose.translation().norm() == 0.0);
  CHECK(rotation_error_deg(plain.relative.pose, T_ab) < 0.25);
  CHECK(plain.relative.rotation_inliers >= 0.9 * plain.relative.inlier_count);
}

// A fast turn with a 1 cm baseline and 1 px of noise: F is found, but none of its poses puts most
// inliers in front of both views (any epipole fits a turn). The pair fails as degenerate and
// still tells the turn and how many inliers it explains, as for want of parallax.
TEST_CASE("TwoView: a degenerate F on a fast turn still reports the turn") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  const SyntheticPair pair =
      synthetic_pair(camera, motion(2.0, -9.0, 1.0, 0.01, 0.002, 0.003), 300, 1.0, 0.2, 0.0, 17);
  TwoViewOptions f_wins;
  f_wins.homography_ratio = 1.0;
  f_wins.homography_inlier_share = 1.0;
  TwoView two_view(f_wins);
  const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
  MESSAGE("F inliers " << result.fundamental_inliers << ", reason " << to_string(result.reason) << ", turn explains "
                       << result.relative.rotation_inliers << " of " << result.relative.inlier_count);
  CHECK_FALSE(result.ok);
  REQUIRE(result.reason == TwoViewFailure::degenerate);
  CHECK(result.relative.pose.translation().norm() == 0.0);
  CHECK(rotation_error_deg(result.relative.pose, pair.T_ab) < 0.3);
  CHECK(result.relative.rotation_inliers >= 0.8 * result.relative.inlier_count);
  CHECK(result.relative.points.empty());
}

// With parallax the general motion must keep winning even where a rotation is the larger part.
TEST_CASE("TwoView: GRIC keeps the general motion when the baseline is visible") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  const SyntheticPair pair = turn_with_baseline(camera, Vector3(0.25, 0.02, 0.05), 12);
  const SE3& T_ab = pair.T_ab;
  TwoView two_view(selecting_rotation());
  const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
  REQUIRE(result.ok);
  CHECK_FALSE(result.relative.rotation_only);
  CHECK(rotation_error_deg(result.relative.pose, T_ab) < 0.2);
  CHECK(direction_error_deg(result.relative.pose, T_ab) < 5.0);
}

TEST_CASE("TwoView picks the homography for a single plane and gets the motion right") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  const SE3 T_ab = motion(2.0, -6.0, 1.0, 1.2, 0.2, 0.3);
  TwoView two_view;
  for (const double plane_share : {1.0, 0.85}) {
    const SyntheticPair pair = synthetic_pair(camera, T_ab, 300, 0.3, 0.2, plane_share, 4);
    const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
    MESSAGE("plane share " << plane_share << ": R_H " << result.homography_ratio << ", F inliers "
                           << result.fundamental_inliers << ", H inliers " << result.homography_inliers
                           << ", reason " << to_string(result.reason));
    REQUIRE(result.ok);
    if (plane_share == 1.0) CHECK(result.relative.model == TwoViewModel::homography);
    CHECK_FALSE(result.relative.rotation_only);
    const double r_err = rotation_error_deg(result.relative.pose, T_ab);
    const double t_err = direction_error_deg(result.relative.pose, T_ab);
    MESSAGE("model " << to_string(result.relative.model) << ", rotation error " << r_err
                     << "°, direction error " << t_err << "°");
    CHECK(r_err < 0.15);
    CHECK(t_err < 1.5);
  }
}

TEST_CASE("TwoView fails with a reason and never makes up a pose") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  TwoView two_view;

  SUBCASE("no motion") {
    const SyntheticPair pair = synthetic_pair(camera, SE3(), 300, 0.5, 0.1, 0.0, 5);
    const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
    CHECK_FALSE(result.ok);
    CHECK(result.reason == TwoViewFailure::no_parallax);
    CHECK(rotation_error_deg(result.relative.pose, SE3()) < 0.1);
    CHECK(result.relative.rotation_inliers > 200);
  }
  SUBCASE("too few matches (no texture)") {
    const SyntheticPair pair = synthetic_pair(camera, motion(1, 2, 3, 1, 0, 0), 10, 0.5, 0.0, 0.0, 6);
    const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
    CHECK_FALSE(result.ok);
    CHECK(result.reason == TwoViewFailure::too_few_matches);
    Features empty;
    const TwoViewResult none = two_view.estimate(empty, empty, {}, camera);
    CHECK(none.reason == TwoViewFailure::too_few_matches);
  }
  SUBCASE("random matches") {
    SyntheticPair pair = synthetic_pair(camera, motion(1, 2, 3, 1, 0, 0), 300, 0.5, 1.0, 0.0, 8);
    const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
    MESSAGE("random matches: " << to_string(result.reason) << ", F inliers " << result.fundamental_inliers
                               << ", turn explains " << result.relative.rotation_inliers);
    CHECK_FALSE(result.ok);
    // No turn explains random matches either.
    CHECK(result.relative.rotation_inliers < 15);
  }
  SUBCASE("tiny translation, tiny rotation") {
    const SyntheticPair pair = synthetic_pair(camera, motion(0.05, 0.0, 0.0, 0.002, 0.0, 0.0), 300, 0.5, 0.1, 0.0, 9);
    const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
    CHECK_FALSE(result.ok);
    CHECK(result.reason == TwoViewFailure::no_parallax);
  }
}

TEST_CASE("TwoView is deterministic for a seed") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  const SyntheticPair pair = synthetic_pair(camera, motion(2, -8, 1, 1.5, 0.1, 0.2), 300, 1.0, 0.3, 0.0, 10);
  TwoView first, second;
  const TwoViewResult x = first.estimate(pair.a, pair.b, pair.matches, camera);
  first.estimate(pair.b, pair.a, pair.matches, camera);
  const TwoViewResult y = first.estimate(pair.a, pair.b, pair.matches, camera);
  const TwoViewResult z = second.estimate(pair.a, pair.b, pair.matches, camera);
  REQUIRE(x.ok);
  CHECK(x.relative.inliers == y.relative.inliers);
  CHECK(x.relative.inliers == z.relative.inliers);
  CHECK((x.relative.pose.matrix() - z.relative.pose.matrix()).norm() == 0.0);
}

TEST_CASE("TwoView rejects bad input") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  SyntheticPair pair = synthetic_pair(camera, motion(2, -8, 1, 1.5, 0.1, 0.2), 50, 0.5, 0.0, 0.0, 11);
  TwoView two_view;
  std::vector<Match> bad = pair.matches;
  bad[3].train = 50;
  CHECK_THROWS_WITH_AS(two_view.estimate(pair.a, pair.b, bad, camera), doctest::Contains("out of range"), Error);
  bad[3].train = -1;
  CHECK_THROWS_AS(two_view.estimate(pair.a, pair.b, bad, camera), Error);
  Features no_coordinates = pair.a;
  no_coordinates.normalized.clear();
  CHECK_THROWS_WITH_AS(two_view.estimate(no_coordinates, pair.b, pair.matches, camera),
                       doctest::Contains("undistorted/normalized"), Error);
  Features nan = pair.a;
  nan.undistorted[0].x() = std::nan("");
  CHECK_THROWS_WITH_AS(two_view.estimate(nan, pair.b, pair.matches, camera), doctest::Contains("non-finite"), Error);
  TwoView::Options options;
  options.min_matches = 3;
  CHECK_THROWS_AS(TwoView{options}, Error);
  options = {};
  options.confidence = 1.0;
  CHECK_THROWS_WITH_AS(TwoView{options}, doctest::Contains("confidence"), Error);
  options = {};
  options.min_inlier_ratio = 1.5;
  CHECK_THROWS_WITH_AS(TwoView{options}, doctest::Contains("min_inlier_ratio"), Error);
  options = {};
  options.max_direction_sigma_deg = 0.0;
  CHECK_THROWS_WITH_AS(TwoView{options}, doctest::Contains("max_direction_sigma_deg"), Error);
}

TEST_CASE("TwoView with the calibrated (essential) RANSAC recovers general motions") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  TwoView::Options options;
  options.essential = true;
  TwoView two_view(options);
  const SE3 motions[] = {motion(2.0, -8.0, 1.0, 1.5, 0.1, 0.2), motion(-5.0, 3.0, 4.0, -1.2, 0.4, 0.3)};
  unsigned seed = 21;
  for (const SE3& T_ab : motions) {
    // 30% outliers, a third of the points on one plane.
    const SyntheticPair pair = synthetic_pair(camera, T_ab, 300, 0.5, 0.3, 0.3, seed++);
    const TwoViewResult result = two_view.estimate(pair.a, pair.b, pair.matches, camera);
    MESSAGE("reason " << to_string(result.reason) << ", model " << to_string(result.relative.model)
                      << ", F " << result.fundamental_inliers << ", H " << result.homography_inliers);
    REQUIRE(result.ok);
    CHECK(rotation_error_deg(result.relative.pose, T_ab) < 0.2);
    CHECK(direction_error_deg(result.relative.pose, T_ab) < 2.0);
    CHECK(result.relative.inlier_count > 170);
  }
}

TEST_CASE("TwoView reports the pose's first-order uncertainty and can refuse on it") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  const SE3 T_ab = motion(2.0, -8.0, 1.0, 1.5, 0.1, 0.2);
  const SyntheticPair many = synthetic_pair(camera, T_ab, 400, 0.3, 0.1, 0.0, 31);
  const SyntheticPair few = synthetic_pair(camera, T_ab, 30, 0.3, 0.0, 0.0, 32);
  TwoView two_view;
  const TwoViewResult a = two_view.estimate(many.a, many.b, many.matches, camera);
  const TwoViewResult b = two_view.estimate(few.a, few.b, few.matches, camera);
  REQUIRE(a.ok);
  REQUIRE(b.ok);
  MESSAGE("σ rotation " << a.relative.rotation_sigma_deg << "° / " << b.relative.rotation_sigma_deg
                        << "°, σ direction " << a.relative.direction_sigma_deg << "° / "
                        << b.relative.direction_sigma_deg << "° (400 / 30 matches)");
  CHECK(a.relative.rotation_sigma_deg > 0.0);
  CHECK(a.relative.rotation_sigma_deg < 0.2);
  CHECK(a.relative.direction_sigma_deg < 1.0);
  // Fewer points, a looser pose.
  CHECK(b.relative.rotation_sigma_deg > a.relative.rotation_sigma_deg);
  CHECK(b.relative.direction_sigma_deg > a.relative.direction_sigma_deg);
  TwoView::Options strict;
  strict.max_direction_sigma_deg = 0.5 * (a.relative.direction_sigma_deg + b.relative.direction_sigma_deg);
  TwoView picky(strict);
  CHECK(picky.estimate(many.a, many.b, many.matches, camera).ok);
  const TwoViewResult refused = picky.estimate(few.a, few.b, few.matches, camera);
  CHECK_FALSE(refused.ok);
  CHECK(refused.reason == TwoViewFailure::ambiguous);
}

TEST_CASE("TwoView refuses a model that explains too small a share of the matches") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  const SyntheticPair pair = synthetic_pair(camera, motion(2, -8, 1, 1.5, 0.1, 0.2), 200, 0.5, 0.6, 0.0, 41);
  TwoView::Options options;
  CHECK(TwoView(options).estimate(pair.a, pair.b, pair.matches, camera).ok);
  options.min_inlier_ratio = 0.6;
  const TwoViewResult refused = TwoView(options).estimate(pair.a, pair.b, pair.matches, camera);
  CHECK_FALSE(refused.ok);
  CHECK(refused.reason == TwoViewFailure::ambiguous);
}
