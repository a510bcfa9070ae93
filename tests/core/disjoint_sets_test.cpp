// DisjointSets: sets named by their smallest member, whatever the order of the unions.
#include <doctest/doctest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "subslam/core/disjoint_sets.hpp"

using namespace subslam;

TEST_CASE("DisjointSets names every set by its smallest member") {
  DisjointSets<std::uint32_t> sets(8);
  CHECK(sets.size() == 8);
  CHECK(sets.unite(5, 3));
  CHECK(sets.unite(7, 5));
  CHECK_FALSE(sets.unite(3, 7));  // already one set
  CHECK(sets.unite(6, 1));
  CHECK(sets.find(7) == 3);
  CHECK(sets.find(6) == 1);
  CHECK(sets.labels() == std::vector<std::uint32_t>{0, 1, 2, 3, 4, 3, 1, 3});
}

TEST_CASE("DisjointSets agrees with a flood fill on random unions") {
  std::mt19937 rng(7);
  constexpr std::size_t n = 200;
  DisjointSets<std::size_t> sets(n);
  std::vector<std::vector<std::size_t>> adjacent(n);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  for (int k = 0; k < 150; ++k) {
    const std::size_t a = pick(rng), b = pick(rng);
    sets.unite(a, b);
    adjacent[a].push_back(b);
    adjacent[b].push_back(a);
  }
  // Flood fill from each vertex in ascending order: its label is the first vertex reached.
  std::vector<std::size_t> expected(n, n);
  for (std::size_t start = 0; start < n; ++start) {
    if (expected[start] != n) continue;
    std::vector<std::size_t> stack{start};
    expected[start] = start;
    while (!stack.empty()) {
      const std::size_t v = stack.back();
      stack.pop_back();
      for (std::size_t w : adjacent[v])
        if (expected[w] == n) {
          expected[w] = start;
          stack.push_back(w);
        }
    }
  }
  CHECK(sets.labels() == expected);
}
