// Descriptors other than ORB's through the matchers: BRISK (64 bytes) and AKAZE-sized (61
// bytes) rows through HammingMatcher, SIFT (128 floats) through L2Matcher, under the same rules.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "features/warped_pair.hpp"
#include "subslam/features/feature_detector.hpp"
#include "subslam/features/hamming_matcher.hpp"
#include "subslam/features/l2_matcher.hpp"

using namespace subslam;

namespace {

/// The warped pair of `test::warped_pair`, described by `feature2d` (its best 500 keypoints).
test::WarpedPair warped_pair(const cv::Ptr<cv::Feature2D>& feature2d, unsigned seed) {
  return test::warped_pair(seed, [&](const cv::Mat& gray, const Camera& camera, Features& f) {
    feature2d->detectAndCompute(gray, cv::noArray(), f.keypoints, f.descriptors);
    cv::KeyPointsFilter::retainBest(f.keypoints, 500);
    feature2d->compute(gray, f.keypoints, f.descriptors);
    set_feature_geometry(camera, gray.cols, gray.rows, f);
  });
}

/// `rows` random descriptors and a shuffled copy with a little noise: the truth is `order`.
template <class Fill>
std::pair<Features, Features> shuffled(int rows, int cols, int type, std::vector<int>& order, Fill noise) {
  Features a, b;
  a.descriptors.create(rows, cols, type);
  cv::RNG rng(3);
  rng.fill(a.descriptors, cv::RNG::UNIFORM, 0, type == CV_8UC1 ? 256 : 1);
  order.resize(static_cast<std::size_t>(rows));
  std::iota(order.begin(), order.end(), 0);
  std::reverse(order.begin(), order.end());
  b.descriptors.create(rows, cols, type);
  for (int r = 0; r < rows; ++r) a.descriptors.row(order[static_cast<std::size_t>(r)]).copyTo(b.descriptors.row(r));
  noise(b.descriptors, rng);
  for (Features* f : {&a, &b}) f->keypoints.assign(static_cast<std::size_t>(rows), cv::KeyPoint(1.0F, 1.0F, 1.0F));
  return {a, b};
}

}  // namespace

TEST_CASE("HammingMatcher matches BRISK (64-byte) descriptors of a warped image") {
  const test::WarpedPair pair = warped_pair(cv::BRISK::create(), 21);
  REQUIRE(pair.a.descriptors.cols == 64);
  HammingMatcher::Options options;  // thresholds scaled from 256 to 512 bits
  options.min_threshold *= 2;
  options.max_distance *= 2;
  HammingMatcher matcher(options);
  std::vector<Match> matches;
  matcher.match(pair.a, pair.b, matches);
  MESSAGE(matches.size() << " BRISK matches, " << test::correct_share(pair, matches) * 100 << "% correct");
  CHECK(matches.size() > 100);
  CHECK(test::correct_share(pair, matches) > 0.95);
}

TEST_CASE("HammingMatcher recovers a shuffle of 61-byte (AKAZE-sized) descriptors") {
  std::vector<int> order;
  auto [a, b] = shuffled(200, 61, CV_8UC1, order, [](cv::Mat& d, cv::RNG& rng) {
    for (int r = 0; r < d.rows; ++r) d.at<std::uint8_t>(r, rng.uniform(0, d.cols)) ^= 0x11;  // 2 bits
  });
  HammingMatcher matcher;
  std::vector<Match> matches;
  matcher.match(a, b, matches);
  REQUIRE(matches.size() == 200);
  for (const Match& m : matches) {
    CHECK(order[static_cast<std::size_t>(m.train)] == m.query);
    CHECK(m.distance == 2);
  }
}

TEST_CASE("L2Matcher matches SIFT descriptors of a warped image") {
  const test::WarpedPair pair = warped_pair(cv::SIFT::create(), 21);
  REQUIRE(pair.a.descriptors.type() == CV_32FC1);
  REQUIRE(pair.a.descriptors.cols == 128);
  L2Matcher matcher;
  std::vector<Match> matches;
  matcher.match(pair.a, pair.b, matches);
  MESSAGE(matches.size() << " SIFT matches, " << test::correct_share(pair, matches) * 100 << "% correct");
  CHECK(matches.size() > 100);
  CHECK(test::correct_share(pair, matches) > 0.95);
  for (const Match& m : matches) CHECK(m.distance <= matcher.options().max_distance + 0.5);
}

TEST_CASE("L2Matcher recovers a shuffle and keeps the paper's p·m_d band, ratio and mutual rules") {
  std::vector<int> order;
  auto [a, b] = shuffled(150, 128, CV_32FC1, order, [](cv::Mat& d, cv::RNG& rng) {
    cv::Mat noise(d.size(), CV_32FC1);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.001);
    d += noise;
    d *= 512.0 / std::sqrt(128.0 / 3.0);  // about SIFT's norm
  });
  a.descriptors *= 512.0 / std::sqrt(128.0 / 3.0);
  L2Matcher matcher;
  std::vector<Match> matches;
  matcher.match(a, b, matches);
  REQUIRE(matches.size() == 150);
  for (const Match& m : matches) CHECK(order[static_cast<std::size_t>(m.train)] == m.query);

  // The band: with p = 1 and no floor only the matches at the smallest distance survive.
  L2Matcher::Options tight;
  tight.p = 1.0;
  tight.min_threshold = 0.0;
  L2Matcher strict(tight);
  std::vector<Match> few;
  strict.match(a, b, few);
  CHECK(few.size() < matches.size());
  CHECK_FALSE(few.empty());

  // A ceiling below every distance leaves nothing.
  L2Matcher::Options low;
  low.max_distance = 0.0;
  L2Matcher none(low);
  none.match(a, b, few);
  CHECK(few.empty());

  // The ratio test: a duplicate of b's best row makes every query ambiguous.
  Features twice = b;
  cv::vconcat(b.descriptors, b.descriptors, twice.descriptors);
  twice.keypoints.insert(twice.keypoints.end(), b.keypoints.begin(), b.keypoints.end());
  matcher.match(a, twice, few);
  CHECK(few.empty());
  L2Matcher::Options no_ratio;
  no_ratio.ratio = 1.0;
  no_ratio.mutual = false;
  L2Matcher lax(no_ratio);
  lax.match(a, twice, few);
  CHECK(few.size() == 150);
}

TEST_CASE("Matchers refuse descriptors of the other kind, of other widths and non-finite ones by name") {
  std::vector<int> order;
  auto [a, b] = shuffled(10, 128, CV_32FC1, order, [](cv::Mat&, cv::RNG&) {});
  auto [c, d] = shuffled(10, 32, CV_8UC1, order, [](cv::Mat&, cv::RNG&) {});
  std::vector<Match> out;
  auto message = [&](auto& matcher, const Features& x, const Features& y) {
    try {
      matcher.match(x, y, out);
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::invalid_argument);
      return std::string(e.what());
    }
    FAIL("expected a refusal");
    return std::string();
  };
  HammingMatcher hamming;
  L2Matcher l2;
  CHECK(message(hamming, a, b).find("match float descriptors with L2Matcher") != std::string::npos);
  CHECK(message(l2, c, d).find("match binary descriptors with HammingMatcher") != std::string::npos);
  Features narrow = b;
  narrow.descriptors = b.descriptors.colRange(0, 64).clone();
  CHECK(message(l2, a, narrow).find("widths differ (128 and 64 floats)") != std::string::npos);
  Features bad = b;
  bad.descriptors.at<float>(3, 7) = std::numeric_limits<float>::quiet_NaN();
  CHECK(message(l2, a, bad).find("not finite") != std::string::npos);
  Features short_rows = b;
  short_rows.keypoints.pop_back();
  CHECK(message(l2, a, short_rows).find("9 keypoints") != std::string::npos);
  CHECK_THROWS_AS(L2Matcher(L2Matcher::Options{.ratio = 0.0}), Error);

  Features empty;
  l2.match(a, empty, out);
  CHECK(out.empty());
}
