#include <doctest/doctest.h>

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "features/warped_pair.hpp"
#include "subslam/features/grid_orb_detector.hpp"
#include "subslam/core/so3.hpp"
#include "subslam/features/hamming_matcher.hpp"

using namespace subslam;

namespace {

/// The warped pair of `test::warped_pair`, described by the default GridOrbDetector.
test::WarpedPair warped_pair(unsigned seed) {
  GridOrbDetector detector;
  return test::warped_pair(seed, [&](const cv::Mat& gray, const Camera& camera, Features& f) {
    detector.detect(gray, camera, f);
  });
}

}  // namespace

TEST_CASE("HammingMatcher matches a warped image correctly") {
  const test::WarpedPair pair = warped_pair(21);
  HammingMatcher matcher;
  std::vector<Match> matches;
  matcher.match(pair.a, pair.b, matches);
  const double share = test::correct_share(pair, matches);
  MESSAGE(matches.size() << " matches, " << share * 100 << "% correct");
  CHECK(matches.size() > 150);
  CHECK(share > 0.95);
  for (const Match& m : matches) {
    CHECK(m.distance >= 0);
    CHECK(m.distance <= matcher.options().max_distance);
  }
}

TEST_CASE("HammingMatcher with no filters equals cv::BFMatcher with cross-check") {
  const test::WarpedPair pair = warped_pair(22);
  HammingMatcher::Options options;
  options.ratio = 1.0;
  options.max_distance = 256;
  options.min_threshold = 256;
  HammingMatcher matcher(options);
  std::vector<Match> ours;
  matcher.match(pair.a, pair.b, ours);
  std::vector<cv::DMatch> theirs;
  cv::BFMatcher(cv::NORM_HAMMING, true).match(pair.a.descriptors, pair.b.descriptors, theirs);
  // Ties may be broken differently; compare distances, which are tie-free.
  REQUIRE(std::abs(static_cast<int>(ours.size()) - static_cast<int>(theirs.size())) < 10);
  std::vector<int> ours_by_query(pair.a.size(), -1), theirs_by_query(pair.a.size(), -1);
  for (const Match& m : ours) ours_by_query[static_cast<std::size_t>(m.query)] = m.distance;
  for (const cv::DMatch& m : theirs)
    theirs_by_query[static_cast<std::size_t>(m.queryIdx)] = static_cast<int>(m.distance);
  int agree = 0, both = 0;
  for (std::size_t i = 0; i < pair.a.size(); ++i) {
    if (ours_by_query[i] < 0 || theirs_by_query[i] < 0) continue;
    ++both;
    agree += ours_by_query[i] == theirs_by_query[i];
  }
  CHECK(both > 0);
  CHECK(agree == both);
}

TEST_CASE("HammingMatcher keeps the paper's p·m_d band") {
  const test::WarpedPair pair = warped_pair(23);
  HammingMatcher::Options options;
  options.p = 1.5;
  options.min_threshold = 0;
  HammingMatcher matcher(options);
  std::vector<Match> matches;
  matcher.match(pair.a, pair.b, matches);
  REQUIRE(!matches.empty());
  int min_distance = 256, max_distance = 0;
  for (const Match& m : matches) {
    min_distance = std::min(min_distance, m.distance);
    max_distance = std::max(max_distance, m.distance);
  }
  CHECK(max_distance <= 1.5 * min_distance);
}

TEST_CASE("HammingMatcher guided mode compares only features of the same node") {
  const test::WarpedPair pair = warped_pair(24);
  HammingMatcher matcher;
  std::vector<Match> dense, guided;
  matcher.match(pair.a, pair.b, dense);

  // One node for everything: same as dense.
  std::vector<std::uint32_t> nodes_a(pair.a.size(), 7), nodes_b(pair.b.size(), 7);
  matcher.match(pair.a, pair.b, nodes_a, nodes_b, guided);
  CHECK(guided == dense);

  // Nodes from the true correspondence's half of the image: matches never cross halves.
  for (std::size_t i = 0; i < pair.a.size(); ++i) nodes_a[i] = pair.a.keypoints[i].pt.x < 320 ? 1 : 2;
  for (std::size_t j = 0; j < pair.b.size(); ++j) nodes_b[j] = (j % 3 == 0) ? 3 : (pair.b.keypoints[j].pt.x < 330 ? 1 : 2);
  matcher.match(pair.a, pair.b, nodes_a, nodes_b, guided);
  CHECK(!guided.empty());
  for (const Match& m : guided)
    CHECK(nodes_a[static_cast<std::size_t>(m.query)] == nodes_b[static_cast<std::size_t>(m.train)]);
  CHECK(test::correct_share(pair, guided) > 0.9);  // a third of b is out of reach: more false ones

  CHECK_THROWS_WITH_AS(matcher.match(pair.a, pair.b, std::span(nodes_a).first(3), nodes_b, guided),
                       doctest::Contains("node ids"), Error);
}

TEST_CASE("HammingMatcher epipolar mode compares only features near the epipolar line") {
  // A sideways camera motion: epipolar lines are the image rows (y_b = y_a). Every feature of
  // a appears twice in b with the same descriptor: on its row, and 30 px lower (off the line).
  const Camera camera(500.0, 500.0, 320.0, 240.0, 640, 480);
  cv::RNG rng(5);
  Features a, b;
  const int n = 120;
  a.descriptors.create(n, 32, CV_8U);
  rng.fill(a.descriptors, cv::RNG::UNIFORM, 0, 256);
  b.descriptors.create(2 * n, 32, CV_8U);
  auto add = [&](Features& f, double x, double y) {
    cv::KeyPoint kp(static_cast<float>(x), static_cast<float>(y), 31.0f);
    kp.octave = 0;
    f.keypoints.push_back(kp);
    f.undistorted.push_back(Vector2(x, y));
    f.normalized.push_back(camera.pixel_to_normalized(Vector2(x, y)));
  };
  for (int i = 0; i < n; ++i) {
    const double x = rng.uniform(60.0, 580.0), y = rng.uniform(20.0, 420.0);
    add(a, x, y);
    add(b, x - 25.0, y);
    add(b, x - 25.0, y + 30.0);
    a.descriptors.row(i).copyTo(b.descriptors.row(2 * i));
    a.descriptors.row(i).copyTo(b.descriptors.row(2 * i + 1));
  }
  HammingMatcher matcher;
  std::vector<Match> plain, epipolar;
  matcher.match(a, b, plain);
  CHECK(plain.empty());  // every best has an equal second best: the ratio test refuses all
  const Matrix3 k_inv = camera.K().inverse();
  const Matrix3 f = k_inv.transpose() * SO3::hat(Vector3(1.0, 0.0, 0.0)) * k_inv;
  matcher.match(a, b, f, 2.0, epipolar);
  CHECK(epipolar.size() == static_cast<std::size_t>(n));
  for (const Match& m : epipolar) CHECK(m.train == 2 * m.query);
  CHECK_THROWS_WITH_AS(matcher.match(a, b, f, 0.0, epipolar), doctest::Contains("band_px"), Error);
  Features no_coordinates = a;
  no_coordinates.undistorted.clear();
  CHECK_THROWS_WITH_AS(matcher.match(no_coordinates, b, f, 2.0, epipolar), doctest::Contains("undistorted"), Error);
}

TEST_CASE("HammingMatcher handles empty features and rejects mismatched descriptors") {
  const test::WarpedPair pair = warped_pair(25);
  HammingMatcher matcher;
  std::vector<Match> matches{{1, 2, 3}};
  Features empty;
  matcher.match(empty, pair.b, matches);
  CHECK(matches.empty());
  matcher.match(pair.a, empty, matches);
  CHECK(matches.empty());

  Features floats = pair.a;
  floats.descriptors.convertTo(floats.descriptors, CV_32F);
  CHECK_THROWS_WITH_AS(matcher.match(floats, pair.b, matches), doctest::Contains("CV_32FC1"), Error);

  Features narrow = pair.a;
  narrow.descriptors = pair.a.descriptors.colRange(0, 16).clone();
  CHECK_THROWS_WITH_AS(matcher.match(narrow, pair.b, matches), doctest::Contains("widths differ"), Error);

  Features short_rows = pair.a;
  short_rows.descriptors = pair.a.descriptors.rowRange(0, 10).clone();
  CHECK_THROWS_WITH_AS(matcher.match(short_rows, pair.b, matches), doctest::Contains("descriptor rows"), Error);

  HammingMatcher::Options bad;
  bad.ratio = 0.0;
  CHECK_THROWS_AS(HammingMatcher{bad}, Error);
  bad = {};
  bad.p = 0.5;
  CHECK_THROWS_WITH_AS(HammingMatcher{bad}, doctest::Contains("p must"), Error);
}
