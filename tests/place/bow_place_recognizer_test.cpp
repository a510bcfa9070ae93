// BowPlaceRecognizer: the PlaceRecognizer contract on synthetic data and on real images.
#include <doctest/doctest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <vector>

#include "place/synthetic.hpp"
#include "subslam/place.hpp"
#include "support/data.hpp"

using namespace subslam;

static_assert(PlaceRecognizer<BowPlaceRecognizer>);

namespace {

struct NotARecognizer {
  void add(KeyframeId, const Features&) {}
  std::size_t size() const { return 0; }
};
static_assert(!PlaceRecognizer<NotARecognizer>);

Features features_of(const cv::Mat& descriptors) {
  Features f;
  f.descriptors = descriptors;
  f.keypoints.resize(static_cast<std::size_t>(descriptors.rows));
  return f;
}

}  // namespace

TEST_CASE("each place finds itself first; distance and removal follow the contract") {
  const auto clusters = test::random_clusters(200, 32, 5);
  std::mt19937 rng(9);
  // 20 "places", each drawing on its own 10 clusters; two views per place.
  std::vector<cv::Mat> first, second;
  for (int p = 0; p < 20; ++p) {
    first.push_back(test::sample(clusters, 300, 12, rng, nullptr, p * 10, 10));
    second.push_back(test::sample(clusters, 300, 12, rng, nullptr, p * 10, 10));
  }
  TrainOptions train;
  train.branching = 8;
  train.depth = 3;
  auto vocabulary = std::make_shared<const Vocabulary>(Vocabulary::train(first, train));
  BowPlaceRecognizer recognizer(vocabulary);
  for (int p = 0; p < 20; ++p) recognizer.add(static_cast<KeyframeId>(p), features_of(first[static_cast<std::size_t>(p)]));
  CHECK(recognizer.size() == 20);

  for (int p = 0; p < 20; ++p) {
    const Features f = features_of(second[static_cast<std::size_t>(p)]);
    const auto c = recognizer.query(f, 3, invalid_id<KeyframeId>);
    REQUIRE_FALSE(c.empty());
    CHECK(c[0].id == static_cast<KeyframeId>(p));
    CHECK(c.size() <= 3);
    for (std::size_t i = 1; i < c.size(); ++i) CHECK(c[i - 1].score >= c[i].score);
    const double d_same = recognizer.distance(f, static_cast<KeyframeId>(p));
    const double d_other = recognizer.distance(f, static_cast<KeyframeId>((p + 7) % 20));
    CHECK(d_same >= 0.0);
    CHECK(d_same < d_other);
    CHECK(d_other <= 1.0);
    CHECK(recognizer.distance(features_of(first[static_cast<std::size_t>(p)]),
                              static_cast<KeyframeId>(p)) == doctest::Approx(0.0).epsilon(1e-5));
  }
  // newest_allowed excludes later keyframes.
  for (const auto& c : recognizer.query(features_of(second[15]), 5, 9)) CHECK(c.id <= 9);

  // The direct index of a stored keyframe is there for guided matching.
  const FeatureVector& fv = recognizer.direct_index(4);
  CHECK(fv.node_of_feature.size() == 300);
  CHECK(fv.level == Vocabulary::default_direct_index_level);
  CHECK_FALSE(recognizer.bow_vector(4).empty());

  CHECK(recognizer.remove(4));
  CHECK_FALSE(recognizer.remove(4));
  CHECK_FALSE(recognizer.contains(4));
  CHECK(recognizer.size() == 19);
  for (const auto& c : recognizer.query(features_of(second[4]), 5, invalid_id<KeyframeId>)) CHECK(c.id != 4);
  CHECK_THROWS_AS(recognizer.distance(features_of(second[4]), 4), Error);
  CHECK_THROWS_AS(recognizer.direct_index(4), Error);
  CHECK_THROWS_AS(recognizer.add(5, features_of(first[5])), Error);

  // A frame without features matches nothing and is maximally distant.
  CHECK(recognizer.query(Features{}, 5, invalid_id<KeyframeId>).empty());
  CHECK(recognizer.distance(Features{}, 5) == 1.0);
}

TEST_CASE("the recognizer refuses bad construction") {
  CHECK_THROWS_AS(BowPlaceRecognizer(nullptr), Error);
  CHECK_THROWS_AS(BowPlaceRecognizer(std::make_shared<const Vocabulary>()), Error);
  const auto clusters = test::random_clusters(4, 32, 1);
  std::mt19937 rng(2);
  auto v = std::make_shared<const Vocabulary>(Vocabulary::train({test::sample(clusters, 40, 4, rng)}, {}));
  BowPlaceRecognizer::Options bad;
  bad.direct_index_level = -1;
  CHECK_THROWS_AS(BowPlaceRecognizer(v, bad), Error);
  bad = {};
  bad.min_score = std::nan("");
  CHECK_THROWS_AS(BowPlaceRecognizer(v, bad), Error);
}

TEST_CASE("with the default vocabulary a real image scores itself highest") {
  const auto dir = test::shared_data("sequences/tum_fr3_cabinet_sub58");
  if (!dir) return;
  const auto file = test::repo_data("vocabulary/orb_k10_l5.ssvoc");
  if (!std::filesystem::exists(file)) {
    MESSAGE("skipped: no default vocabulary at " << file.string());
    return;
  }
  auto vocabulary = std::make_shared<const Vocabulary>(Vocabulary::load(file));
  BowPlaceRecognizer recognizer(vocabulary);
  std::ifstream list(*dir / "rgb.txt");
  std::string line;
  std::vector<Features> frames;
  auto orb = cv::ORB::create(500);
  while (std::getline(list, line) && frames.size() < 12) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    double t = 0;
    std::string name;
    in >> t >> name;
    const cv::Mat image = cv::imread((*dir / name).string(), cv::IMREAD_GRAYSCALE);
    REQUIRE_FALSE(image.empty());
    Features f;
    orb->detectAndCompute(image, cv::noArray(), f.keypoints, f.descriptors);
    recognizer.add(frames.size(), f);
    frames.push_back(std::move(f));
  }
  REQUIRE(frames.size() == 12);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto c = recognizer.query(frames[i], 2, invalid_id<KeyframeId>);
    REQUIRE(c.size() == 2);
    CHECK(c[0].id == i);
    CHECK(c[0].score == doctest::Approx(1.0).epsilon(1e-5));
    CHECK(c[1].score < 0.9);
  }
}
