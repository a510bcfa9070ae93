// Vocabulary files: round trip, and clear errors for missing, corrupt, truncated and
// wrong-version files.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

#include "place/synthetic.hpp"
#include "subslam/place/vocabulary.hpp"
#include "support/data.hpp"

using namespace subslam;
namespace fs = std::filesystem;

namespace {

void write_all(const fs::path& p, const std::vector<char>& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

Vocabulary small_vocabulary(std::vector<cv::Mat>& images) {
  const auto clusters = test::random_clusters(20, 32, 21);
  std::mt19937 rng(4);
  for (int i = 0; i < 12; ++i) images.push_back(test::sample(clusters, 150, 15, rng, nullptr, i, 8));
  TrainOptions options;
  options.branching = 5;
  options.depth = 3;
  return Vocabulary::train(images, options);
}

ErrorKind load_error(const fs::path& p, std::string* message = nullptr) {
  try {
    (void)Vocabulary::load(p);
  } catch (const Error& e) {
    if (message != nullptr) *message = e.what();
    return e.kind();
  }
  FAIL("load accepted a bad file");
  return ErrorKind::io;
}

}  // namespace

TEST_CASE("save then load gives bit-identical transforms and checksum") {
  std::vector<cv::Mat> images;
  const Vocabulary v = small_vocabulary(images);
  const fs::path dir = test::scratch_dir("vocabulary_roundtrip");
  const fs::path file = dir / "v.ssvoc";
  v.save(file);
  CHECK_FALSE(fs::exists(dir / "v.ssvoc.tmp"));
  const Vocabulary w = Vocabulary::load(file);
  CHECK(w.checksum() == v.checksum());
  CHECK(w.num_nodes() == v.num_nodes());
  CHECK(w.num_words() == v.num_words());
  CHECK(w.branching() == 5);
  CHECK(w.depth() == 3);
  for (const cv::Mat& img : images) {
    BowVector a, b;
    FeatureVector fa, fb;
    v.transform(img, a, &fa);
    w.transform(img, b, &fb);
    CHECK(a == b);
    CHECK(fa == fb);
  }
  // The baseline-target descent (CPUs without popcnt) gives the same vectors.
  detail::force_generic_popcount() = true;
  for (const cv::Mat& img : images) {
    BowVector a, b;
    FeatureVector fa, fb;
    w.transform(img, b, &fb);
    detail::force_generic_popcount() = false;
    v.transform(img, a, &fa);
    detail::force_generic_popcount() = true;
    CHECK(a == b);
    CHECK(fa == fb);
  }
  detail::force_generic_popcount() = false;
  // Saving the loaded copy reproduces the file byte for byte.
  w.save(dir / "w.ssvoc");
  CHECK(test::read_bytes(file) == test::read_bytes(dir / "w.ssvoc"));
  // Overwriting an existing file works (rename over it).
  v.save(file);
  CHECK(Vocabulary::load(file).checksum() == v.checksum());
}

TEST_CASE("bad vocabulary files are refused with a clear error naming the file") {
  std::vector<cv::Mat> images;
  const Vocabulary v = small_vocabulary(images);
  const fs::path dir = test::scratch_dir("vocabulary_bad");
  const fs::path good = dir / "good.ssvoc";
  v.save(good);
  const std::vector<char> bytes = test::read_bytes(good);
  std::string message;

  CHECK(load_error(dir / "missing.ssvoc", &message) == ErrorKind::io);
  CHECK(message.find("missing.ssvoc") != std::string::npos);

  write_all(dir / "empty.ssvoc", {});
  CHECK(load_error(dir / "empty.ssvoc") == ErrorKind::corrupt_data);

  write_all(dir / "text.ssvoc", {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '\n'});
  CHECK(load_error(dir / "text.ssvoc", &message) == ErrorKind::corrupt_data);
  CHECK(message.find("SUBSLVOC") != std::string::npos);

  for (const std::size_t keep : {std::size_t{12}, std::size_t{40}, bytes.size() / 2, bytes.size() - 1}) {
    write_all(dir / "truncated.ssvoc", {bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(keep)});
    CHECK(load_error(dir / "truncated.ssvoc", &message) == ErrorKind::corrupt_data);
    CHECK(message.find("truncated") != std::string::npos);
  }
  std::vector<char> longer = bytes;
  longer.push_back(0);
  write_all(dir / "longer.ssvoc", longer);
  CHECK(load_error(dir / "longer.ssvoc") == ErrorKind::corrupt_data);

  std::vector<char> version = bytes;
  version[8] = 2;
  write_all(dir / "version.ssvoc", version);
  CHECK(load_error(dir / "version.ssvoc", &message) == ErrorKind::version_mismatch);
  CHECK(message.find("version 2") != std::string::npos);
  CHECK(message.find("version.ssvoc") != std::string::npos);

  for (const std::size_t at : {std::size_t{44}, bytes.size() / 2, bytes.size() - 12, bytes.size() - 3}) {
    std::vector<char> corrupt = bytes;
    corrupt[at] = static_cast<char>(corrupt[at] ^ 0x10);
    write_all(dir / "corrupt.ssvoc", corrupt);
    CHECK(load_error(dir / "corrupt.ssvoc", &message) == ErrorKind::corrupt_data);
    CHECK(message.find("checksum") != std::string::npos);
  }

  std::vector<char> params = bytes;
  params[12] = 1;  // branching 1
  write_all(dir / "params.ssvoc", params);
  CHECK(load_error(dir / "params.ssvoc") == ErrorKind::corrupt_data);

  // A well-formed checksum over a broken tree (a faulty writer): the structure check catches it.
  std::vector<char> loop = bytes;
  loop[40] = 0;  // the root's first child := the root itself
  loop[41] = loop[42] = loop[43] = 0;
  const std::uint64_t hash = detail::content_hash(reinterpret_cast<const std::uint8_t*>(loop.data()),
                                                  loop.size() - 8);
  for (int i = 0; i < 8; ++i)
    loop[loop.size() - 8 + static_cast<std::size_t>(i)] = static_cast<char>(hash >> (8 * i));
  write_all(dir / "loop.ssvoc", loop);
  CHECK(load_error(dir / "loop.ssvoc", &message) == ErrorKind::corrupt_data);
  CHECK(message.find("inconsistent tree") != std::string::npos);

  CHECK_THROWS_AS(Vocabulary().save(dir / "empty_vocabulary.ssvoc"), Error);
  CHECK_THROWS_AS(v.save(dir / "no_such_dir" / "v.ssvoc"), Error);
}

TEST_CASE("the shipped default vocabulary loads") {
  const fs::path file = test::repo_data("vocabulary/orb_k10_l5.ssvoc");
  if (!fs::exists(file)) {
    MESSAGE("skipped: no default vocabulary at " << file.string());
    return;
  }
  const Vocabulary v = Vocabulary::load(file);
  CHECK(v.descriptor_bytes() == 32);
  CHECK(v.branching() == 10);
  CHECK(v.num_words() > 1000);
}
