// Vocabulary training, transform and the direct index.
#include <doctest/doctest.h>

#include <map>
#include <random>
#include <set>
#include <vector>

#include "place/synthetic.hpp"
#include "subslam/place/vocabulary.hpp"

using namespace subslam;

TEST_CASE("k-majority recovers known clusters exactly") {
  const auto clusters = test::random_clusters(8, 32, 7);
  std::mt19937 rng(11);
  std::vector<int> labels;
  std::vector<cv::Mat> images;
  for (int i = 0; i < 20; ++i) images.push_back(test::sample(clusters, 80, 10, rng, &labels));

  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    TrainOptions options;
    options.branching = 8;
    options.depth = 1;
    options.seed = seed;
    const Vocabulary v = Vocabulary::train(images, options);
    REQUIRE(v.num_words() == 8);
    // Every leaf centre is one of the true centres (majority removes the 4 % bit noise) ...
    std::set<int> matched;
    for (WordId w = 0; w < 8; ++w) {
      const std::uint8_t* centre = v.node_descriptor(v.node_of_word(w));
      int found = -1;
      for (int k = 0; k < 8; ++k)
        if (std::equal(centre, centre + 32, clusters.centres[static_cast<std::size_t>(k)].ptr<std::uint8_t>(0))) found = k;
      CHECK(found >= 0);
      matched.insert(found);
    }
    CHECK(matched.size() == 8);
    // ... and every sample is quantized to the word of its own cluster.
    std::map<int, WordId> word_of_cluster;
    std::size_t i = 0;
    bool consistent = true;
    for (const cv::Mat& img : images)
      for (int r = 0; r < img.rows; ++r, ++i) {
        const WordId w = v.quantize(img.ptr<std::uint8_t>(r));
        const auto [it, inserted] = word_of_cluster.emplace(labels[i], w);
        consistent = consistent && it->second == w;
      }
    CHECK(consistent);
    CHECK(word_of_cluster.size() == 8);
  }
}

TEST_CASE("a deeper tree recovers nested clusters and stays deterministic") {
  // 4 clusters of 4 sub-clusters each (sub-centres 24 bits from their centre), 4 bits of noise.
  const auto top = test::random_clusters(4, 32, 3);
  std::mt19937 rng(5);
  test::Clusters sub;
  for (const cv::Mat& c : top.centres)
    for (int j = 0; j < 4; ++j) {
      cv::Mat s(1, 32, CV_8UC1);
      test::noisy_copy(c, 24, rng, s.ptr<std::uint8_t>(0));
      sub.centres.push_back(s);
    }
  std::vector<int> labels;
  std::vector<cv::Mat> images;
  for (int i = 0; i < 10; ++i) images.push_back(test::sample(sub, 160, 4, rng, &labels));
  TrainOptions options;
  options.branching = 4;
  options.depth = 3;
  std::size_t calls = 0;
  options.progress = [&](std::size_t done, std::size_t total) {
    ++calls;
    CHECK(done <= total);
  };
  const Vocabulary a = Vocabulary::train(images, options);
  CHECK(calls == a.child_count(0));
  // Every word holds samples of one sub-cluster only (level 3 may split a sub-cluster further).
  std::map<WordId, int> cluster_of_word;
  std::size_t i = 0;
  bool pure = true;
  for (const cv::Mat& img : images)
    for (int r = 0; r < img.rows; ++r, ++i) {
      const auto [it, inserted] = cluster_of_word.emplace(a.quantize(img.ptr<std::uint8_t>(r)), labels[i]);
      pure = pure && it->second == labels[i];
    }
  CHECK(pure);
  CHECK(a.num_words() >= 16);
  CHECK(a.num_words() <= 64);

  // With depth 2 the tree has exactly one word per sub-cluster.
  options.depth = 2;
  const Vocabulary d2 = Vocabulary::train(images, options);
  CHECK(d2.num_words() == 16);
  std::map<int, WordId> word_of_cluster;
  i = 0;
  bool consistent = true;
  for (const cv::Mat& img : images)
    for (int r = 0; r < img.rows; ++r, ++i) {
      const auto [it, inserted] = word_of_cluster.emplace(labels[i], d2.quantize(img.ptr<std::uint8_t>(r)));
      consistent = consistent && it->second == d2.quantize(img.ptr<std::uint8_t>(r));
    }
  CHECK(consistent);
  CHECK(word_of_cluster.size() == 16);

  options.depth = 3;
  const Vocabulary b = Vocabulary::train(images, options);
  CHECK(a.checksum() == b.checksum());
  options.seed = 2;
  options.progress = nullptr;
  CHECK(Vocabulary::train(images, options).checksum() != a.checksum());
}

TEST_CASE("transform gives an L1-normalized TF-IDF vector and a consistent direct index") {
  const auto clusters = test::random_clusters(30, 32, 9);
  std::mt19937 rng(1);
  std::vector<cv::Mat> images;
  for (int i = 0; i < 30; ++i)
    images.push_back(test::sample(clusters, 200, 12, rng, nullptr, (i * 3) % 20, 10));
  TrainOptions options;
  options.branching = 4;
  options.depth = 4;
  const Vocabulary v = Vocabulary::train(images, options);

  BowVector bow;
  FeatureVector fv;
  v.transform(images[3], bow, &fv, 2);
  REQUIRE_FALSE(bow.empty());
  double sum = 0.0;
  for (std::size_t i = 0; i < bow.size(); ++i) {
    CHECK(bow.entries[i].weight > 0.0F);
    if (i > 0) CHECK(bow.entries[i - 1].word < bow.entries[i].word);
    sum += bow.entries[i].weight;
  }
  CHECK(sum == doctest::Approx(1.0).epsilon(1e-5));
  CHECK(Vocabulary::score(bow, bow) == doctest::Approx(1.0).epsilon(1e-5));

  // Direct index: the node of each feature is the level-2 ancestor of its word's leaf.
  REQUIRE(fv.node_of_feature.size() == static_cast<std::size_t>(images[3].rows));
  CHECK(fv.level == 2);
  std::size_t grouped = 0;
  for (std::size_t i = 0; i < fv.num_nodes(); ++i) {
    for (const std::uint32_t f : fv.features_at(i)) CHECK(fv.node_of_feature[f] == fv.nodes[i]);
    grouped += fv.features_at(i).size();
  }
  CHECK(grouped == fv.node_of_feature.size());
  for (int r = 0; r < images[3].rows; ++r) {
    const NodeId leaf = v.node_of_word(v.quantize(images[3].ptr<std::uint8_t>(r)));
    // Walk down from the feature's level-2 node: the leaf must be in its subtree.
    std::vector<NodeId> stack{fv.node_of_feature[static_cast<std::size_t>(r)]};
    bool found = false;
    while (!stack.empty() && !found) {
      const NodeId n = stack.back();
      stack.pop_back();
      found = n == leaf;
      for (std::uint32_t c = 0; c < v.child_count(n); ++c) stack.push_back(v.first_child(n) + c);
    }
    CHECK(found);
  }
  CHECK(fv.features_of(fv.nodes[0]).size() == fv.features_at(0).size());
  CHECK(fv.features_of(static_cast<NodeId>(v.num_nodes() + 5)).empty());

  // Level 0 puts everything under the root; a level past the depth is clamped to the leaves.
  v.transform(images[3], bow, &fv, 0);
  CHECK(fv.num_nodes() == 1);
  v.transform(images[3], bow, &fv, 99);
  CHECK(fv.level == 4);

  // Images of other clusters score lower than the image itself.
  const BowVector self = v.transform(images[3]);
  const BowVector other = v.transform(images[5]);  // clusters 15..24 vs 9..18: partial overlap
  CHECK(Vocabulary::score(self, other) < 0.9);
  CHECK(Vocabulary::score(self, other) >= 0.0);
}

TEST_CASE("transform and train refuse bad input with clear errors") {
  const auto clusters = test::random_clusters(4, 32, 2);
  std::mt19937 rng(3);
  std::vector<cv::Mat> images{test::sample(clusters, 50, 5, rng)};
  TrainOptions options;
  options.branching = 2;
  options.depth = 2;
  const Vocabulary v = Vocabulary::train(images, options);

  BowVector bow;
  CHECK_THROWS_AS(v.transform(cv::Mat(3, 16, CV_8UC1, cv::Scalar(0)), bow), Error);
  CHECK_THROWS_AS(v.transform(cv::Mat(3, 32, CV_32FC1, cv::Scalar(0)), bow), Error);
  v.transform(cv::Mat(), bow);
  CHECK(bow.empty());
  CHECK_THROWS_AS(Vocabulary().transform(images[0], bow), Error);

  CHECK_THROWS_AS(Vocabulary::train({}, options), Error);
  // Real descriptors train a k-means vocabulary (vocabulary_descriptors_test); others are refused.
  CHECK_THROWS_AS(Vocabulary::train({cv::Mat(4, 32, CV_64FC1, cv::Scalar(0))}, options), Error);
  CHECK_THROWS_AS(Vocabulary::train({images[0], cv::Mat(4, 32, CV_32FC1, cv::Scalar(0))}, options), Error);
  CHECK_THROWS_AS(Vocabulary::train({images[0], cv::Mat(4, 16, CV_8UC1, cv::Scalar(0))}, options),
                  Error);
  TrainOptions bad = options;
  bad.branching = 1;
  CHECK_THROWS_WITH_AS(Vocabulary::train(images, bad),
                       doctest::Contains("branching"), Error);
  bad = options;
  bad.depth = 0;
  CHECK_THROWS_AS(Vocabulary::train(images, bad), Error);
  bad = options;
  bad.max_iterations = 0;
  CHECK_THROWS_AS(Vocabulary::train(images, bad), Error);
}

TEST_CASE("identical or tiny training sets give a valid tree") {
  TrainOptions options;
  options.branching = 4;
  options.depth = 3;
  const cv::Mat same(20, 32, CV_8UC1, cv::Scalar(0x5A));
  const Vocabulary v = Vocabulary::train({same}, options);
  CHECK(v.num_words() == 1);  // nothing to split: the root is the only word
  const BowVector bow = v.transform(same);
  CHECK(bow.empty());  // a word in every training image has zero IDF weight

  cv::Mat two(2, 32, CV_8UC1, cv::Scalar(0));
  two.row(1).setTo(cv::Scalar(0xFF));
  const Vocabulary w = Vocabulary::train({two.row(0).clone(), two.row(1).clone()}, options);
  CHECK(w.num_words() == 2);
  CHECK(w.quantize(two.ptr<std::uint8_t>(0)) != w.quantize(two.ptr<std::uint8_t>(1)));
}

TEST_CASE("descriptors of a width that is not a multiple of 8 bytes work") {
  const auto clusters = test::random_clusters(6, 61, 4);  // AKAZE's 486 bits
  std::mt19937 rng(8);
  std::vector<cv::Mat> images;
  for (int i = 0; i < 6; ++i) images.push_back(test::sample(clusters, 60, 8, rng));
  TrainOptions options;
  options.branching = 6;
  options.depth = 1;
  const Vocabulary v = Vocabulary::train(images, options);
  CHECK(v.descriptor_bytes() == 61);
  CHECK(v.num_words() == 6);
}
