// FramePrefetcher: order, content, error position, early stop.
#include <doctest/doctest.h>

#include "io/test_files.hpp"
#include "subslam/io/prefetch.hpp"
#include "support/data.hpp"

using namespace subslam;

namespace {

Sequence folder_sequence(const std::string& name, int frames) {
  const auto dir = test::scratch_dir(name);
  for (int i = 0; i < frames; ++i) {
    char file[32];
    std::snprintf(file, sizeof(file), "%03d.png", i);
    test::write_image(dir / file, 32, 24, i);
  }
  return Sequence::open(DatasetKind::folder, dir, std::nullopt, 10.0);
}

}  // namespace

TEST_CASE("Prefetched frames equal load_gray, in order") {
  const Sequence seq = folder_sequence("io_prefetch", 12);
  for (const std::size_t depth : {std::size_t{1}, std::size_t{3}, std::size_t{50}}) {
    FramePrefetcher frames(seq, depth);
    std::size_t expected = 0;
    while (auto frame = frames.next()) {
      REQUIRE(frame->index == expected);
      CHECK(frame->timestamp == seq.frames()[expected].timestamp);
      CHECK(cv::norm(frame->image, seq.load_gray(expected), cv::NORM_INF) == 0.0);
      ++expected;
    }
    CHECK(expected == 12);
    CHECK_FALSE(frames.next());
  }
  FramePrefetcher range(seq, 2, 5, 8);
  CHECK(range.next()->index == 5);
  CHECK(range.next()->index == 6);
  CHECK(range.next()->index == 7);
  CHECK_FALSE(range.next());
  CHECK_THROWS_AS(FramePrefetcher(seq, 0), Error);
}

TEST_CASE("A broken frame throws at its position; stopping early does not hang") {
  const Sequence seq = folder_sequence("io_prefetch_bad", 6);
  test::write_text(seq.frames()[3].image, "truncated");
  FramePrefetcher frames(seq, 2);
  for (std::size_t i = 0; i < 3; ++i) CHECK(frames.next()->index == i);
  CHECK_THROWS_WITH_AS((void)frames.next(), doctest::Contains("003.png"), Error);
  CHECK_FALSE(frames.next());
  {
    FramePrefetcher early(seq, 1);
    CHECK(early.next()->index == 0);
  }  // destroyed with frames pending
}
