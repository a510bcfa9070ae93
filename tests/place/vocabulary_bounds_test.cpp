// Vocabulary files are untrusted input: a header claiming billions of nodes is refused from
// the file's length before anything is allocated, and SIGKILL during `save` never leaves a
// partial file.
#include <doctest/doctest.h>

#include <fstream>
#include <iterator>
#include <vector>

#include "io/kill_test.hpp"
#include "subslam/place/vocabulary.hpp"
#include "support/data.hpp"

using namespace subslam;
namespace fs = std::filesystem;

namespace {

void put_u32(std::vector<char>& bytes, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes[at + static_cast<std::size_t>(i)] = static_cast<char>(v >> (8 * i));
}

}  // namespace

TEST_CASE("a vocabulary header claiming 4 billion nodes is refused from the file length") {
  const fs::path shipped = test::repo_data("vocabulary/orb_k10_l5.ssvoc");
  std::vector<char> bytes = test::read_bytes(shipped);
  REQUIRE(bytes.size() > 40);
  bytes.resize(4096);  // a short file with a valid header
  put_u32(bytes, 24, 0xFFFFFFFFU);  // nodes: 2^32 - 1 (the u32 field's largest; 34 GB of links)
  put_u32(bytes, 28, 0xFFFFFFF0U);  // words
  const fs::path dir = test::scratch_dir("vocabulary_bounds");
  std::ofstream(dir / "huge.ssvoc", std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  try {
    (void)Vocabulary::load(dir / "huge.ssvoc");
    FAIL("loaded");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::corrupt_data);
    CHECK(e.message().find("truncated") != std::string::npos);
    CHECK(e.message().find("4294967295 nodes") != std::string::npos);
  }
}

TEST_CASE("SIGKILL while saving a vocabulary: 100 of 100 trials leave a loadable file") {
  // Two versions: the shipped vocabulary (2.5 MB) and a small one trained here.
  const Vocabulary shipped = Vocabulary::load(test::repo_data("vocabulary/orb_k10_l5.ssvoc"));
  std::vector<cv::Mat> images;
  for (int i = 0; i < 4; ++i) {
    cv::Mat d(200, 32, CV_8UC1);
    cv::randu(d, 0, 256);
    images.push_back(d);
  }
  TrainOptions options;
  options.branching = 4;
  options.depth = 3;
  const Vocabulary small = Vocabulary::train(images, options);
  const Vocabulary* which[2] = {&shipped, &small};
  const fs::path dir = test::scratch_dir("vocabulary_kill");
  const fs::path file = dir / "v.ssvoc";
  const auto figures = test::kill_while_saving(
      file, 100, [&](int k) { which[k % 2]->save(file); },
      [&]() -> int {
        try {
          const std::uint64_t c = Vocabulary::load(file).checksum();
          return c == which[0]->checksum() ? 0 : c == which[1]->checksum() ? 1 : -1;
        } catch (const Error&) {
          return -1;
        }
      });
  MESSAGE("vocabulary kill test: " << figures.loadable << "/" << figures.trials << " loadable (version A/B "
                                   << figures.found_a << "/" << figures.found_b << "), "
                                   << figures.temporaries_left << " trials left a temporary, one save "
                                   << figures.save_ms << " ms");
  CHECK(figures.loadable == 100);
}
