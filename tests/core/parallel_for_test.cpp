#include "subslam/core/parallel_for.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <vector>

using namespace subslam;

TEST_CASE("parallel_for covers every index exactly once, in contiguous ranges") {
  for (std::size_t count : {0u, 1u, 5u, 1000u})
    for (int threads : {1, 2, 3, 16}) {
      CAPTURE(count);
      CAPTURE(threads);
      std::vector<int> hits(count, 0);
      std::atomic<int> ranges{0};
      parallel_for(count, threads, [&](std::size_t begin, std::size_t end) {
        REQUIRE(begin < end);
        ++ranges;
        for (std::size_t i = begin; i < end; ++i) ++hits[i];
      });
      for (int h : hits) CHECK(h == 1);
      CHECK(ranges.load() <= threads);
      CHECK(ranges.load() == static_cast<int>(std::min<std::size_t>(count, static_cast<std::size_t>(threads))));
    }
}

TEST_CASE("parallel_for places its ranges at equal shares of the weights") {
  // Index 0 costs as much as the other 99 together: two threads split after it.
  std::vector<std::size_t> prefix(101, 0);
  prefix[1] = 99;
  for (std::size_t i = 2; i <= 100; ++i) prefix[i] = prefix[i - 1] + 1;
  std::vector<std::pair<std::size_t, std::size_t>> seen(2);
  std::atomic<int> next{0};
  parallel_for(
      100, 2, [&](std::size_t begin, std::size_t end) { seen[static_cast<std::size_t>(next++)] = {begin, end}; },
      prefix);
  std::sort(seen.begin(), seen.end());
  CHECK(seen[0] == std::pair<std::size_t, std::size_t>(0, 1));
  CHECK(seen[1] == std::pair<std::size_t, std::size_t>(1, 100));
  // Weights of the wrong length fall back to equal lengths.
  std::vector<int> hits(100, 0);
  parallel_for(100, 2, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) ++hits[i];
  }, std::vector<std::size_t>{1, 2});
  for (int h : hits) CHECK(h == 1);
}

TEST_CASE("parallel_for rethrows a range's exception after every range ended") {
  std::atomic<int> finished{0};
  CHECK_THROWS_AS(parallel_for(4, 4,
                               [&](std::size_t begin, std::size_t) {
                                 if (begin == 2) throw std::runtime_error("range failed");
                                 ++finished;
                               }),
                  std::runtime_error);
  CHECK(finished.load() == 3);
  CHECK(resolve_thread_count(3) == 3);
  CHECK(resolve_thread_count(0) >= 1);
}
