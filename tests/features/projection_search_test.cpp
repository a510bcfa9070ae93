#include "subslam/features/projection_search.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

using namespace subslam;

namespace {

// `count` features at random positions of a 640×480 image with random descriptors of `type`
// (CV_8UC1 32 bytes or CV_32FC1 128 floats).
Features random_features(std::size_t count, int type, std::mt19937& rng) {
  Features f;
  f.image_width = 640;
  f.image_height = 480;
  std::uniform_real_distribution<double> x(0.0, 640.0), y(0.0, 480.0);
  const int cols = type == CV_8UC1 ? 32 : 128;
  f.descriptors.create(static_cast<int>(count), cols, type);
  if (type == CV_8UC1)
    cv::randu(f.descriptors, cv::Scalar(0), cv::Scalar(256));
  else
    cv::randu(f.descriptors, cv::Scalar(0.0), cv::Scalar(40.0));
  for (std::size_t i = 0; i < count; ++i) {
    const Vector2 p(x(rng), y(rng));
    f.keypoints.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 7.0f);
    f.undistorted.push_back(p);
    f.normalized.push_back((p - Vector2(320.0, 240.0)) / 500.0);
  }
  return f;
}

// Copies of `frame`'s descriptors for the features in `picked`, each changed a little (a few
// bits, or a little noise).
cv::Mat near_copies(const Features& frame, const std::vector<int>& picked, std::mt19937& rng) {
  cv::Mat out(static_cast<int>(picked.size()), frame.descriptors.cols, frame.descriptors.type());
  std::uniform_int_distribution<int> byte(0, frame.descriptors.cols - 1);
  for (std::size_t k = 0; k < picked.size(); ++k) {
    frame.descriptors.row(picked[k]).copyTo(out.row(static_cast<int>(k)));
    if (out.type() == CV_8UC1) {
      for (int flip = 0; flip < 6; ++flip) out.at<std::uint8_t>(static_cast<int>(k), byte(rng)) ^= 1;
    } else {
      for (int c = 0; c < out.cols; ++c) out.at<float>(static_cast<int>(k), c) += 0.5f;
    }
  }
  return out;
}

}  // namespace

TEST_CASE("FeatureGrid finds exactly the features within the radius") {
  std::mt19937 rng(5);
  const Features frame = random_features(2000, CV_8UC1, rng);
  FeatureGrid grid;
  grid.build(frame, 32.0);
  std::uniform_real_distribution<double> x(-20.0, 660.0), y(-20.0, 500.0), r(1.0, 60.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector2 centre(x(rng), y(rng));
    const double radius = r(rng);
    std::set<int> found, expected;
    grid.for_each_near(centre, radius, [&](int f) { found.insert(f); });
    for (std::size_t i = 0; i < frame.size(); ++i)
      if ((frame.undistorted[i] - centre).norm() <= radius) expected.insert(static_cast<int>(i));
    CHECK(found == expected);
  }
}

TEST_CASE("search_by_projection matches points to the feature near their prediction") {
  for (const int type : {CV_8UC1, CV_32FC1}) {
    CAPTURE(type);
    std::mt19937 rng(9);
    const Features frame = random_features(1500, type, rng);
    FeatureGrid grid;
    grid.build(frame);
    std::vector<int> picked;
    for (int i = 0; i < 1500; i += 7) picked.push_back(i);
    const cv::Mat descriptors = near_copies(frame, picked, rng);
    std::vector<Vector2> predicted;
    std::uniform_real_distribution<double> shift(-8.0, 8.0);
    for (int f : picked) predicted.push_back(frame.undistorted[static_cast<std::size_t>(f)] + Vector2(shift(rng), shift(rng)));
    ProjectionSearchOptions options;
    options.radius_px = 15.0;
    options.max_distance = type == CV_8UC1 ? 50.0 : 100.0;
    std::vector<Match> matches;
    auto right_matches = [&] {
      std::size_t right = 0;
      for (const Match& m : matches) right += picked[static_cast<std::size_t>(m.query)] == m.train ? 1 : 0;
      return right;
    };
    search_by_projection(predicted, descriptors, {}, frame, grid, options, matches);
    CHECK(right_matches() == matches.size());
    CHECK(matches.size() >= picked.size() * 95 / 100);

    // Predicted 40 pixels off, beyond the radius: nothing (the right feature is out of reach).
    for (Vector2& p : predicted) p += Vector2(40.0, 0.0);
    search_by_projection(predicted, descriptors, {}, frame, grid, options, matches);
    CHECK(right_matches() == 0);
    // A radius scale of 4 for every point reaches them again.
    const std::vector<double> wide(predicted.size(), 4.0);
    search_by_projection(predicted, descriptors, wide, frame, grid, options, matches);
    CHECK(right_matches() >= picked.size() * 9 / 10);
  }
}

TEST_CASE("search_by_projection: a feature takes one point, an ambiguous point takes none") {
  std::mt19937 rng(2);
  Features frame = random_features(2, CV_8UC1, rng);
  frame.undistorted[0] = Vector2(100.0, 100.0);
  frame.undistorted[1] = Vector2(105.0, 100.0);
  frame.descriptors.row(0).copyTo(frame.descriptors.row(1));  // two identical candidates
  FeatureGrid grid;
  grid.build(frame);
  cv::Mat one = frame.descriptors.row(0).clone();
  std::vector<Vector2> predicted{Vector2(102.0, 100.0)};
  std::vector<Match> matches;
  search_by_projection(predicted, one, {}, frame, grid, {}, matches);
  CHECK(matches.empty());  // fails the ratio test

  frame.descriptors.row(1).setTo(cv::Scalar(0));
  frame.descriptors.row(0).setTo(cv::Scalar(255));
  grid.build(frame);
  cv::Mat two(2, 32, CV_8UC1, cv::Scalar(255));
  two.at<std::uint8_t>(1, 0) = 0;  // 8 bits from feature 0, worse than point 0
  predicted = {Vector2(100.0, 100.0), Vector2(101.0, 100.0)};
  search_by_projection(predicted, two, {}, frame, grid, {}, matches);
  REQUIRE(matches.size() == 1);
  CHECK(matches[0].query == 0);
  CHECK(matches[0].train == 0);
  CHECK(matches[0].distance == 0);
}

TEST_CASE("search_by_projection refuses descriptors of another type and mismatched counts") {
  std::mt19937 rng(4);
  const Features frame = random_features(50, CV_8UC1, rng);
  FeatureGrid grid;
  grid.build(frame);
  std::vector<Match> matches;
  const std::vector<Vector2> predicted(3, Vector2(10.0, 10.0));
  const cv::Mat real(3, 128, CV_32FC1, cv::Scalar(0.0));
  CHECK_THROWS_AS(search_by_projection(predicted, real, {}, frame, grid, {}, matches), Error);
  const cv::Mat binary(2, 32, CV_8UC1, cv::Scalar(0));
  CHECK_THROWS_AS(search_by_projection(predicted, binary, {}, frame, grid, {}, matches), Error);
  ProjectionSearchOptions bad;
  bad.ratio = 0.0;
  const cv::Mat three(3, 32, CV_8UC1, cv::Scalar(0));
  CHECK_THROWS_AS(search_by_projection(predicted, three, {}, frame, grid, bad, matches), Error);
  // A non-finite prediction is skipped, not looked up.
  const std::vector<Vector2> nan_predicted(3, Vector2(std::nan(""), 1.0));
  search_by_projection(nan_predicted, three, {}, frame, grid, {}, matches);
  CHECK(matches.empty());
}
