#pragma once
// The two outputs of Vocabulary::transform: a sparse bag-of-words vector (TF-IDF weights of the
// words an image's descriptors fall into, L1-normalized) and a direct index (for every feature,
// the vocabulary node it passes through at a chosen level, grouped by node so that a matcher
// compares only features under the same node).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace subslam {

/// Index of a leaf (word) of a vocabulary, 0 .. num_words - 1.
using WordId = std::uint32_t;
/// Index of a node of a vocabulary tree, 0 (root) .. num_nodes - 1.
using NodeId = std::uint32_t;

struct BowEntry {
  WordId word = 0;
  float weight = 0.0F;  // > 0: words with zero weight are not stored
  friend bool operator==(const BowEntry&, const BowEntry&) = default;
};

/// Sparse vector sorted by word, weights summing to 1 (empty for an image without descriptors).
struct BowVector {
  std::vector<BowEntry> entries;

  std::size_t size() const { return entries.size(); }
  bool empty() const { return entries.empty(); }
  void clear() { entries.clear(); }
  friend bool operator==(const BowVector&, const BowVector&) = default;
};

/// L1 similarity of DBoW2 (Gálvez-López & Tardós 2012), s = 1 - |v - w|_1 / 2 for L1-normalized
/// v, w, in [0, 1] (1 = same distribution over words). For non-negative vectors of unit L1 norm it
/// equals the sum over shared words of min(v_i, w_i), which is how it is computed (one merge pass).
inline double l1_score(const BowVector& a, const BowVector& b) {
  double sum = 0.0;
  auto ia = a.entries.begin();
  auto ib = b.entries.begin();
  while (ia != a.entries.end() && ib != b.entries.end()) {
    if (ia->word < ib->word) {
      ++ia;
    } else if (ib->word < ia->word) {
      ++ib;
    } else {
      sum += std::min(ia->weight, ib->weight);
      ++ia;
      ++ib;
    }
  }
  return std::clamp(sum, 0.0, 1.0);
}

/// Direct index: per feature the node at `level` (depth below the root; a leaf above that depth
/// stands for itself), and the features grouped by node in CSR form (`nodes` ascending, the
/// features of nodes[i] are features[offsets[i] .. offsets[i+1]), ascending).
struct FeatureVector {
  int level = 0;
  std::vector<NodeId> node_of_feature;
  std::vector<NodeId> nodes;
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> features;

  std::size_t num_nodes() const { return nodes.size(); }
  std::span<const std::uint32_t> features_at(std::size_t i) const {
    return {features.data() + offsets[i], features.data() + offsets[i + 1]};
  }
  /// The features under `node` (empty when none).
  std::span<const std::uint32_t> features_of(NodeId node) const {
    const auto it = std::lower_bound(nodes.begin(), nodes.end(), node);
    if (it == nodes.end() || *it != node) return {};
    return features_at(static_cast<std::size_t>(it - nodes.begin()));
  }
  void clear() {
    node_of_feature.clear();
    nodes.clear();
    offsets.clear();
    features.clear();
  }
  /// Builds the grouping from `node_of_feature` (one sort of (node, feature) keys; buffers are
  /// reused).
  void group() {
    scratch_.resize(node_of_feature.size());
    for (std::size_t f = 0; f < node_of_feature.size(); ++f)
      scratch_[f] = static_cast<std::uint64_t>(node_of_feature[f]) << 32 | f;
    std::sort(scratch_.begin(), scratch_.end());
    nodes.clear();
    offsets.clear();
    features.resize(scratch_.size());
    for (std::size_t i = 0; i < scratch_.size(); ++i) {
      const auto node = static_cast<NodeId>(scratch_[i] >> 32);
      if (nodes.empty() || nodes.back() != node) {
        nodes.push_back(node);
        offsets.push_back(static_cast<std::uint32_t>(i));
      }
      features[i] = static_cast<std::uint32_t>(scratch_[i] & 0xFFFFFFFFU);
    }
    offsets.push_back(static_cast<std::uint32_t>(scratch_.size()));
  }

  friend bool operator==(const FeatureVector& a, const FeatureVector& b) {
    return a.level == b.level && a.node_of_feature == b.node_of_feature && a.nodes == b.nodes &&
           a.offsets == b.offsets && a.features == b.features;
  }

 private:
  std::vector<std::uint64_t> scratch_;
};

}  // namespace subslam
