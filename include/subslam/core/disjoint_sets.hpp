#pragma once
// Disjoint sets over the integers [0, n) (union-find with path halving). Every set is named by
// its smallest member, so labels are reproducible and a component's root is the first of its
// members met in ascending order (the pose graph's gauge and submap labels rely on that).

#include <cstddef>
#include <numeric>
#include <vector>

namespace subslam {

template <typename Index = std::size_t>
class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), Index{0}); }

  std::size_t size() const { return parent_.size(); }

  /// The smallest member of x's set.
  Index find(Index x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }

  /// Joins the sets of a and b; true when they were apart.
  bool unite(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    if (a < b) parent_[b] = a;
    else parent_[a] = b;
    return true;
  }

  /// find() of every member, in order.
  std::vector<Index> labels() {
    std::vector<Index> out(parent_.size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = find(static_cast<Index>(i));
    return out;
  }

 private:
  std::vector<Index> parent_;
};

}  // namespace subslam
