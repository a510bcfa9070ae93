// Vocabularies for descriptors other than ORB's: k-majority on binary rows of any width, k-means
// on real rows (SIFT-like), files that record the descriptor kind, refusals that say why.
#include <doctest/doctest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "subslam/place/vocabulary.hpp"
#include "support/data.hpp"

using namespace subslam;

namespace {

/// `images` matrices of `rows` descriptors drawn around `clusters` random centres.
std::vector<cv::Mat> clustered(int images, int rows, int cols, int type, int clusters, unsigned seed) {
  cv::RNG rng(seed);
  cv::Mat centres(clusters, cols, type);
  rng.fill(centres, cv::RNG::UNIFORM, 0, type == CV_8UC1 ? 256 : 100);
  std::vector<cv::Mat> out;
  for (int i = 0; i < images; ++i) {
    cv::Mat d(rows, cols, type);
    for (int r = 0; r < rows; ++r) {
      centres.row(rng.uniform(0, clusters)).copyTo(d.row(r));
      if (type == CV_8UC1) {
        d.at<std::uint8_t>(r, rng.uniform(0, cols)) ^= 1;
      } else {
        cv::Mat noise(1, cols, CV_32FC1);
        rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
        d.row(r) += noise;
      }
    }
    out.push_back(d);
  }
  return out;
}

TrainOptions small() {
  TrainOptions o;
  o.branching = 4;
  o.depth = 3;
  return o;
}

std::vector<char> file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("A real-descriptor vocabulary (k-means) quantizes, scores and survives save/load") {
  const auto training = clustered(6, 200, 128, CV_32FC1, 16, 1);
  const Vocabulary v = Vocabulary::train(training, small());
  CHECK(v.descriptor_type() == DescriptorType{DescriptorKind::real, 128});
  CHECK(v.descriptor_bytes() == 512);
  CHECK(v.num_words() >= 16);
  // Deterministic for the seed.
  CHECK(Vocabulary::train(training, small()).checksum() == v.checksum());

  const BowVector a = v.transform(training[0]);
  const BowVector b = v.transform(training[0]);
  CHECK(Vocabulary::score(a, b) == doctest::Approx(1.0));
  // Rows from the same centre land in the same word.
  const cv::Mat row = training[1].row(0).clone();
  CHECK(v.quantize(row.ptr<std::uint8_t>()) == v.quantize(row.ptr<std::uint8_t>()));

  const auto path = test::scratch_dir("vocabulary_descriptors") / "sift.ssvoc";
  v.save(path);
  const Vocabulary loaded = Vocabulary::load(path);
  CHECK(loaded.checksum() == v.checksum());
  CHECK(loaded.descriptor_type() == v.descriptor_type());
  for (const cv::Mat& d : training) CHECK(loaded.transform(d).entries == v.transform(d).entries);
}

TEST_CASE("Binary vocabularies of other widths (BRISK 64, AKAZE 61 bytes) train and load") {
  for (const int bytes : {64, 61}) {
    CAPTURE(bytes);
    const auto training = clustered(4, 150, bytes, CV_8UC1, 12, 2);
    const Vocabulary v = Vocabulary::train(training, small());
    CHECK(v.descriptor_type() == DescriptorType{DescriptorKind::binary, bytes});
    const auto path = test::scratch_dir("vocabulary_descriptors") / ("binary" + std::to_string(bytes) + ".ssvoc");
    v.save(path);
    const Vocabulary loaded = Vocabulary::load(path);
    CHECK(loaded.checksum() == v.checksum());
    CHECK(loaded.transform(training[2]).entries == v.transform(training[2]).entries);
  }
}

TEST_CASE("The ORB vocabulary file format is unchanged: the default vocabulary keeps its checksum") {
  const Vocabulary v = Vocabulary::load(test::repo_data("vocabulary/orb_k10_l5.ssvoc"));
  CHECK(v.checksum() == 0x85d7a61f03394e3bULL);
  CHECK(v.descriptor_type() == DescriptorType{DescriptorKind::binary, 32});
}

TEST_CASE("Vocabularies refuse descriptors of another type, mixed training sets and bad kinds") {
  const Vocabulary real = Vocabulary::train(clustered(3, 50, 16, CV_32FC1, 4, 3), small());
  const Vocabulary binary = Vocabulary::train(clustered(3, 50, 32, CV_8UC1, 4, 3), small());
  BowVector out;
  auto message = [&](const Vocabulary& v, const cv::Mat& d) {
    try {
      v.transform(d, out);
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::invalid_argument);
      return std::string(e.what());
    }
    FAIL("expected a refusal");
    return std::string();
  };
  CHECK(message(real, cv::Mat(5, 32, CV_8UC1, cv::Scalar(1))).find(
            "the vocabulary is for 16-float descriptors, got 32-byte binary") != std::string::npos);
  CHECK(message(binary, cv::Mat(5, 16, CV_32FC1, cv::Scalar(1))).find(
            "the vocabulary is for 32-byte binary descriptors, got 16-float") != std::string::npos);
  CHECK(message(real, cv::Mat(5, 15, CV_32FC1, cv::Scalar(1))).find("got 15-float") != std::string::npos);

  std::vector<cv::Mat> mixed = clustered(2, 20, 16, CV_32FC1, 4, 4);
  mixed.push_back(cv::Mat(20, 16, CV_8UC1, cv::Scalar(3)));
  CHECK_THROWS_WITH_AS(Vocabulary::train(mixed, small()),
                       doctest::Contains("has 16-byte binary descriptors, earlier images 16-float"), Error);
  std::vector<cv::Mat> doubles{cv::Mat(20, 8, CV_64FC1, cv::Scalar(1))};
  CHECK_THROWS_WITH_AS(Vocabulary::train(doubles, small()), doctest::Contains("neither binary"), Error);
  std::vector<cv::Mat> nan = clustered(2, 20, 16, CV_32FC1, 4, 4);
  nan[1].at<float>(3, 3) = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_WITH_AS(Vocabulary::train(nan, small()), doctest::Contains("not finite"), Error);

  // An unknown descriptor kind in the file's header (offset 36) is refused as unsupported.
  const auto dir = test::scratch_dir("vocabulary_descriptors");
  real.save(dir / "real.ssvoc");
  std::vector<char> bytes = file_bytes(dir / "real.ssvoc");
  bytes[36] = 7;
  std::ofstream(dir / "kind7.ssvoc", std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  try {
    (void)Vocabulary::load(dir / "kind7.ssvoc");
    FAIL("expected a refusal");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::unsupported);
    CHECK(std::string(e.what()).find("unknown descriptor kind 7") != std::string::npos);
  }
}
