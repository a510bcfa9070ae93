#pragma once
// Vocabulary tree (Nistér & Stewénius 2006; binary form of Gálvez-López & Tardós 2012): a k-ary
// tree of depth L; its leaves are the words, weighted by their inverse document frequency over
// the training images. Binary descriptors of any width up to 128 bytes (ORB 32, BRISK 64, AKAZE
// 61) are clustered by k-majority (Hamming distance, bitwise-majority centres), real ones
// (CV_32FC1, e.g. SIFT's 128 floats) by k-means (squared L2, mean centres), both seeded by
// k-means++. The vocabulary knows its descriptor type and refuses descriptors of another.
//
// Thread safety: a Vocabulary is immutable after train/load; `transform` is const and may run
// concurrently from several threads on one instance.
//
// File format (little endian), version 1:
//   "SUBSLVOC" | u32 version | u32 branching | u32 depth | u32 descriptor_bytes | u32 num_nodes
//   | u32 num_words | u32 weighting (0 = TF-IDF) | u32 descriptor kind (0 = binary, 1 = real:
//   little-endian f32, descriptor_bytes = 4 × floats; files before real vocabularies wrote 0)
//   | num_nodes × (u32 first_child, u32 child_count)   children of a node are contiguous
//   | num_nodes × descriptor_bytes (node 0, the root, is all zero), zero-padded to 8 bytes
//   | num_words × f32 word weight (words = leaves in node order), zero-padded to 8 bytes
//   | u64 content hash of all preceding bytes (= checksum()).

#include <opencv2/core.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/features/descriptor.hpp"
#include "subslam/io/text.hpp"
#include "subslam/place/bow_vector.hpp"
#include "subslam/place/detail/hamming.hpp"

namespace subslam {

struct TrainOptions {
  /// k: children per node.
  int branching = 10;
  /// L: levels below the root; at most branching^depth words.
  int depth = 5;
  /// Cap on k-majority iterations per node (it usually converges earlier).
  int max_iterations = 20;
  std::uint64_t seed = 1;
  /// Called after each subtree of the root is built with (descriptors clustered, total).
  std::function<void(std::size_t, std::size_t)> progress;

  void validate() const {
    if (branching < 2 || branching > 4096)
      throw Error(ErrorKind::invalid_argument,
                  "TrainOptions::branching must be in [2, 4096], got " + std::to_string(branching));
    if (depth < 1 || depth > 16)
      throw Error(ErrorKind::invalid_argument,
                  "TrainOptions::depth must be in [1, 16], got " + std::to_string(depth));
    if (std::pow(static_cast<double>(branching), depth) > 2.0e9)
      throw Error(ErrorKind::invalid_argument,
                  "TrainOptions: branching^depth exceeds 2e9 words");
    if (max_iterations < 1)
      throw Error(ErrorKind::invalid_argument, "TrainOptions::max_iterations must be at least 1");
  }
};

class Vocabulary {
 public:
  static constexpr std::uint32_t file_version = 1;
  /// Direct-index level (depth below the root) when none is given: with k = 10 it groups an
  /// image's ~500 features into ≤ 100 nodes, a few features each.
  static constexpr int default_direct_index_level = 2;

  /// An empty vocabulary; `transform` refuses it. Obtain real ones from `train` or `load`.
  Vocabulary() = default;

  /// Trains on one descriptor matrix per image (all CV_8UC1 or all CV_32FC1, one row per
  /// feature, equal widths). Deterministic for a given input and seed.
  static Vocabulary train(const std::vector<cv::Mat>& descriptors, const TrainOptions& options = {});

  /// Reads a vocabulary file; throws subslam::Error (io, corrupt_data, version_mismatch) with the
  /// file name when it cannot be used.
  static Vocabulary load(const std::filesystem::path& path);
  /// Writes atomically (detail::write_file_atomically): `path` keeps its old content or gets all
  /// of the new one, also when the process is killed.
  void save(const std::filesystem::path& path) const;

  /// Quantizes each row of `descriptors` into a word; `out` gets the L1-normalized TF-IDF vector
  /// and, when given, `direct_index` the node of every feature at `direct_index_level`
  /// (0 = root; clamped to the depth). Reuses the buffers of `out` and `direct_index`.
  void transform(const cv::Mat& descriptors, BowVector& out, FeatureVector* direct_index = nullptr,
                 int direct_index_level = default_direct_index_level) const;
  BowVector transform(const cv::Mat& descriptors) const {
    BowVector out;
    transform(descriptors, out);
    return out;
  }
  /// The word of one descriptor of `descriptor_bytes()` bytes (floats for a real vocabulary).
  WordId quantize(const std::uint8_t* descriptor) const;

  /// L1 score of DBoW2 in [0, 1], 1 for equal vectors (see l1_score).
  static double score(const BowVector& a, const BowVector& b) { return l1_score(a, b); }

  /// 64-bit value identifying this vocabulary (the hash its file ends with), for map files.
  std::uint64_t checksum() const { return checksum_; }

  bool empty() const { return links_.empty(); }
  int branching() const { return branching_; }
  int depth() const { return depth_; }
  /// Bytes per descriptor row (4 × floats for a real vocabulary).
  int descriptor_bytes() const { return descriptor_bytes_; }
  /// The descriptors this vocabulary quantizes (what it was trained on).
  DescriptorType descriptor_type() const {
    return {kind_, kind_ == DescriptorKind::binary ? descriptor_bytes_ : descriptor_bytes_ / 4};
  }
  std::size_t num_nodes() const { return links_.size(); }
  std::size_t num_words() const { return node_of_word_.size(); }
  float word_weight(WordId word) const { return word_weight_.at(word); }
  NodeId node_of_word(WordId word) const { return node_of_word_.at(word); }
  /// Children of `node` are first_child(node) .. first_child(node) + child_count(node) - 1.
  NodeId first_child(NodeId node) const { return links_.at(node).first_child; }
  std::uint32_t child_count(NodeId node) const { return links_.at(node).child_count; }
  /// The node's centre, `descriptor_bytes()` bytes.
  const std::uint8_t* node_descriptor(NodeId node) const {
    if (kind_ == DescriptorKind::real)
      return reinterpret_cast<const std::uint8_t*>(
          node_floats_.data() + static_cast<std::size_t>(node) * static_cast<std::size_t>(descriptor_bytes_ / 4));
    return reinterpret_cast<const std::uint8_t*>(node_descriptors_.data() +
                                                 static_cast<std::size_t>(node) * words_);
  }

 private:
  struct Links {
    std::uint32_t first_child = 0;
    std::uint32_t child_count = 0;
  };
  static constexpr char magic_[8] = {'S', 'U', 'B', 'S', 'L', 'V', 'O', 'C'};
  static constexpr std::size_t header_bytes_ = 40;

  template <int Words>
  SUBSLAM_PLACE_ALWAYS_INLINE void descend_rows(const cv::Mat& descriptors, BowEntry* words,
                                                NodeId* level_nodes, int level) const;
  void descend(const cv::Mat& descriptors, BowEntry* words, NodeId* level_nodes, int level) const;
#if SUBSLAM_PLACE_POPCNT_DISPATCH
  SUBSLAM_PLACE_TARGET_POPCNT void descend_popcnt(const cv::Mat& descriptors, BowEntry* words,
                                                  NodeId* level_nodes, int level) const;
#endif
  void descend_generic(const cv::Mat& descriptors, BowEntry* words, NodeId* level_nodes,
                       int level) const;
  void descend_real(const cv::Mat& descriptors, BowEntry* words, NodeId* level_nodes,
                    int level) const;

  std::vector<std::uint8_t> serialize() const;
  void finish();  // derives the words from the leaves
  void check_structure(const std::string& file);  // also derives the words

  int branching_ = 0;
  int depth_ = 0;
  DescriptorKind kind_ = DescriptorKind::binary;
  int descriptor_bytes_ = 0;
  int words_ = 0;  // 64-bit words per packed descriptor (binary)
  std::vector<Links> links_;
  std::vector<std::uint64_t> node_descriptors_;  // binary: num_nodes × words_
  std::vector<float> node_floats_;               // real: num_nodes × floats
  std::vector<WordId> word_of_node_;             // invalid_word for inner nodes
  std::vector<NodeId> node_of_word_;
  std::vector<float> word_weight_;
  std::uint64_t checksum_ = 0;

  static constexpr WordId invalid_word = std::numeric_limits<WordId>::max();
};

// ---------------------------------------------------------------------------------------------
// Transform

// Descriptors descend in groups of `batch`, level by level: the deep levels of the tree do not
// fit in cache, and while one descriptor waits for its children's centres the others compute.
// The next level's links and first centre line are prefetched as soon as a child is chosen.
template <int Words>
SUBSLAM_PLACE_ALWAYS_INLINE void Vocabulary::descend_rows(const cv::Mat& descriptors,
                                                          BowEntry* words, NodeId* level_nodes,
                                                          int level) const {
  constexpr int batch = 8;
  const int w = Words > 0 ? Words : words_;
  std::uint64_t q[batch][detail::max_descriptor_words];
  NodeId node[batch];
  NodeId at_level[batch];
  const Links* links = links_.data();
  const std::uint64_t* centres = node_descriptors_.data();
  for (int r0 = 0; r0 < descriptors.rows; r0 += batch) {
    const int n = std::min(batch, descriptors.rows - r0);
    for (int b = 0; b < n; ++b) {
      detail::pack_descriptor(descriptors.ptr<std::uint8_t>(r0 + b), descriptor_bytes_, q[b]);
      node[b] = 0;
      at_level[b] = 0;
    }
    for (int depth = 1;; ++depth) {
      bool moved = false;
      for (int b = 0; b < n; ++b) {
        const Links l = links[node[b]];
        if (l.child_count == 0) continue;
        const std::uint64_t* c = centres + static_cast<std::size_t>(l.first_child) * w;
        std::uint32_t best = 0;
        int best_distance = std::numeric_limits<int>::max();
        for (std::uint32_t i = 0; i < l.child_count; ++i, c += w) {
          const int d = detail::hamming<Words>(q[b], c, w);
          if (d < best_distance) {
            best_distance = d;
            best = i;
          }
        }
        node[b] = l.first_child + best;
        if (depth == level) at_level[b] = node[b];
#if defined(__GNUC__)
        __builtin_prefetch(links + node[b]);
#endif
        moved = true;
      }
      if (!moved) break;
    }
    for (int b = 0; b < n; ++b) {
      // A leaf above the direct-index level stands for itself.
      if (level > 0 && at_level[b] == 0) at_level[b] = node[b];
      words[r0 + b].word = word_of_node_[node[b]];
      if (level_nodes != nullptr) level_nodes[r0 + b] = at_level[b];
    }
  }
}

#if SUBSLAM_PLACE_POPCNT_DISPATCH
SUBSLAM_PLACE_TARGET_POPCNT inline void Vocabulary::descend_popcnt(const cv::Mat& descriptors,
                                                                   BowEntry* words,
                                                                   NodeId* level_nodes,
                                                                   int level) const {
  if (words_ == 4) {
    descend_rows<4>(descriptors, words, level_nodes, level);
  } else {
    descend_rows<0>(descriptors, words, level_nodes, level);
  }
}
#endif

inline void Vocabulary::descend_generic(const cv::Mat& descriptors, BowEntry* words,
                                        NodeId* level_nodes, int level) const {
  if (words_ == 4) {
    descend_rows<4>(descriptors, words, level_nodes, level);
  } else {
    descend_rows<0>(descriptors, words, level_nodes, level);
  }
}

// One descriptor at a time: a real centre is a few cache lines, the distance dominates.
inline void Vocabulary::descend_real(const cv::Mat& descriptors, BowEntry* words,
                                     NodeId* level_nodes, int level) const {
  const int n = descriptor_bytes_ / 4;
  const Links* links = links_.data();
  for (int r = 0; r < descriptors.rows; ++r) {
    const float* q = descriptors.ptr<float>(r);
    NodeId node = 0, at_level = 0;
    for (int depth = 1; links[node].child_count != 0; ++depth) {
      const Links l = links[node];
      std::uint32_t best = 0;
      float best_distance = std::numeric_limits<float>::max();
      const float* c = node_floats_.data() + static_cast<std::size_t>(l.first_child) * static_cast<std::size_t>(n);
      for (std::uint32_t i = 0; i < l.child_count; ++i, c += n) {
        const float d = detail::squared_l2(q, c, n);
        if (d < best_distance) {
          best_distance = d;
          best = i;
        }
      }
      node = l.first_child + best;
      if (depth == level) at_level = node;
    }
    if (level > 0 && at_level == 0) at_level = node;
    words[r].word = word_of_node_[node];
    if (level_nodes != nullptr) level_nodes[r] = at_level;
  }
}

inline void Vocabulary::descend(const cv::Mat& descriptors, BowEntry* words, NodeId* level_nodes,
                                int level) const {
  if (kind_ == DescriptorKind::real) {
    descend_real(descriptors, words, level_nodes, level);
    return;
  }
#if SUBSLAM_PLACE_POPCNT_DISPATCH
  if (detail::cpu_has_popcnt() && !detail::force_generic_popcount().load(std::memory_order_relaxed)) {
    descend_popcnt(descriptors, words, level_nodes, level);
    return;
  }
#endif
  descend_generic(descriptors, words, level_nodes, level);
}

inline void Vocabulary::transform(const cv::Mat& descriptors, BowVector& out,
                                  FeatureVector* direct_index, int direct_index_level) const {
  out.clear();
  if (direct_index != nullptr) direct_index->clear();
  if (empty()) throw Error(ErrorKind::invalid_state, "Vocabulary::transform on an empty vocabulary");
  if (direct_index_level < 0)
    throw Error(ErrorKind::invalid_argument, "Vocabulary::transform: negative direct-index level");
  const int level = std::min(direct_index_level, depth_);
  if (direct_index != nullptr) direct_index->level = level;
  if (descriptors.empty()) return;
  if (descriptor_type_of(descriptors) != descriptor_type())
    throw Error(ErrorKind::invalid_argument,
                "Vocabulary::transform: the vocabulary is for " + descriptor_type().to_string() +
                    " descriptors, got " + describe_descriptors(descriptors) +
                    " (train a vocabulary for this detector)");
  const auto rows = static_cast<std::size_t>(descriptors.rows);
  out.entries.resize(rows);
  NodeId* level_nodes = nullptr;
  if (direct_index != nullptr) {
    direct_index->node_of_feature.resize(rows);
    level_nodes = direct_index->node_of_feature.data();
  }
  descend(descriptors, out.entries.data(), level_nodes, level);

  // Term frequency × IDF, then L1 normalization (the 1/n of the term frequency cancels).
  auto& e = out.entries;
  std::sort(e.begin(), e.end(), [](const BowEntry& a, const BowEntry& b) { return a.word < b.word; });
  std::size_t kept = 0;
  double total = 0.0;
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i + 1;
    while (j < e.size() && e[j].word == e[i].word) ++j;
    const double weight = static_cast<double>(j - i) * word_weight_[e[i].word];
    if (weight > 0.0) {
      e[kept].word = e[i].word;
      e[kept].weight = static_cast<float>(weight);
      total += weight;
      ++kept;
    }
    i = j;
  }
  e.resize(kept);
  if (total > 0.0) {
    const double inv = 1.0 / total;
    for (auto& entry : e) entry.weight = static_cast<float>(entry.weight * inv);
  }
  if (direct_index != nullptr) direct_index->group();
}

inline WordId Vocabulary::quantize(const std::uint8_t* descriptor) const {
  if (empty()) throw Error(ErrorKind::invalid_state, "Vocabulary::quantize on an empty vocabulary");
  const DescriptorType type = descriptor_type();
  const cv::Mat row(1, type.width, type.cv_type(), const_cast<std::uint8_t*>(descriptor));
  BowEntry entry;
  descend(row, &entry, nullptr, 0);
  return entry.word;
}

// ---------------------------------------------------------------------------------------------
// Training

namespace detail {

/// Binary descriptors packed into 64-bit words: Hamming distance, bitwise-majority centres
/// (k-majority).
class BinarySpace {
 public:
  using Element = std::uint64_t;
  using Distance = int;
  explicit BinarySpace(int words) : width(words) {}
  const int width;  ///< elements per row

  Distance distance(const Element* a, const Element* b) const { return hamming<0>(a, b, width); }
  /// k-means++ samples proportionally to the squared distance.
  static double seed_weight(Distance d) { return static_cast<double>(d) * d; }

  /// Each non-empty cluster's centre becomes the bitwise majority of its rows; `size` gets the
  /// cluster sizes.
  template <class RowOf>
  void update(std::size_t n, RowOf row_of, const std::vector<std::uint32_t>& label, std::size_t m,
              std::vector<Element>& centres, std::vector<std::uint32_t>& size) {
    const std::size_t w = static_cast<std::size_t>(width);
    const std::size_t bits = w * 64;
    votes_.assign(m * bits, 0);
    size.assign(m, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const Element* x = row_of(i);
      std::uint32_t* v = votes_.data() + label[i] * bits;
      ++size[label[i]];
      for (std::size_t j = 0; j < w; ++j) {
        std::uint64_t word = x[j];
        std::uint32_t* vj = v + j * 64;
        while (word != 0) {
          ++vj[std::countr_zero(word)];
          word &= word - 1;
        }
      }
    }
    for (std::size_t c = 0; c < m; ++c) {
      if (size[c] == 0) continue;  // an empty cluster keeps its centre and is dropped later
      for (std::size_t j = 0; j < w; ++j) {
        std::uint64_t word = 0;
        for (std::size_t b = 0; b < 64; ++b)
          if (2 * votes_[c * bits + j * 64 + b] > size[c]) word |= std::uint64_t{1} << b;
        centres[c * w + j] = word;
      }
    }
  }

 private:
  std::vector<std::uint32_t> votes_;
};

/// Real descriptors (floats): squared L2 distance, mean centres (k-means).
class RealSpace {
 public:
  using Element = float;
  using Distance = float;  ///< squared L2
  explicit RealSpace(int floats) : width(floats) {}
  const int width;

  Distance distance(const Element* a, const Element* b) const { return squared_l2(a, b, width); }
  static double seed_weight(Distance d) { return d; }

  template <class RowOf>
  void update(std::size_t n, RowOf row_of, const std::vector<std::uint32_t>& label, std::size_t m,
              std::vector<Element>& centres, std::vector<std::uint32_t>& size) {
    const std::size_t w = static_cast<std::size_t>(width);
    sums_.assign(m * w, 0.0);
    size.assign(m, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const Element* x = row_of(i);
      double* sum = sums_.data() + label[i] * w;
      ++size[label[i]];
      for (std::size_t j = 0; j < w; ++j) sum[j] += x[j];
    }
    for (std::size_t c = 0; c < m; ++c) {
      if (size[c] == 0) continue;
      for (std::size_t j = 0; j < w; ++j)
        centres[c * w + j] = static_cast<float>(sums_[c * w + j] / size[c]);
    }
  }

 private:
  std::vector<double> sums_;
};

/// Hierarchical clustering of descriptor rows in `Space` (k-majority for binary rows, k-means
/// for real ones), k-means++ seeding. Each split allocates its children as one contiguous
/// block, so that the descent reads a node's children from adjacent memory.
template <class Space>
class ClusterTree {
 public:
  using Element = typename Space::Element;
  using Distance = typename Space::Distance;

  ClusterTree(const std::vector<Element>& data, Space space, const TrainOptions& options)
      : data_(data), space_(std::move(space)), words_(space_.width), options_(options),
        rng_(options.seed) {}

  struct Result {
    std::vector<std::uint32_t> first_child;
    std::vector<std::uint32_t> child_count;
    std::vector<Element> centres;
  };

  Result build() {
    const std::size_t n = data_.size() / static_cast<std::size_t>(words_);
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), 0U);
    add_node(nullptr);
    split(0, 0, n, 0);
    return std::move(result_);
  }

 private:
  const Element* row(std::uint32_t i) const {
    return data_.data() + static_cast<std::size_t>(i) * words_;
  }
  std::uint32_t add_node(const Element* centre) {
    result_.first_child.push_back(0);
    result_.child_count.push_back(0);
    const auto old = result_.centres.size();
    result_.centres.resize(old + static_cast<std::size_t>(words_), Element{});
    if (centre != nullptr) std::copy(centre, centre + words_, result_.centres.begin() + static_cast<std::ptrdiff_t>(old));
    return static_cast<std::uint32_t>(result_.first_child.size() - 1);
  }

  // Clusters order_[begin, end) into at most k groups; on return the range is permuted so that
  // the groups are contiguous, `bounds` holds their ends and `centres` their centres.
  void cluster(std::size_t begin, std::size_t end, std::vector<std::size_t>& bounds,
               std::vector<Element>& centres) {
    const std::size_t n = end - begin;
    const std::size_t w = static_cast<std::size_t>(words_);
    const auto k = static_cast<std::size_t>(options_.branching);

    // k-means++ seeding (Arthur & Vassilvitskii 2007).
    centres.clear();
    std::vector<double>& d2 = d2_;
    d2.assign(n, std::numeric_limits<double>::max());
    std::size_t pick = begin + rng_.below(n);
    for (;;) {
      const Element* c = row(order_[pick]);
      centres.insert(centres.end(), c, c + w);
      if (centres.size() / w == k) break;
      double total = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        d2[i] = std::min(d2[i], Space::seed_weight(space_.distance(row(order_[begin + i]), c)));
        total += d2[i];
      }
      if (total <= 0.0) break;  // fewer distinct descriptors than k: each is a centre already
      double target = rng_.uniform() * total;
      std::size_t i = 0;
      for (; i + 1 < n; ++i) {
        target -= d2[i];
        if (target < 0.0) break;
      }
      while (d2[i] <= 0.0 && i > 0) --i;  // rounding at the end must not pick a centre twice
      pick = begin + i;
    }
    const std::size_t m = centres.size() / w;

    // Lloyd iterations.
    std::vector<std::uint32_t>& label = label_;
    label.assign(n, std::numeric_limits<std::uint32_t>::max());
    auto assign = [&] {
      bool changed = false;
      for (std::size_t i = 0; i < n; ++i) {
        const Element* x = row(order_[begin + i]);
        std::uint32_t best = 0;
        Distance best_d = std::numeric_limits<Distance>::max();
        for (std::size_t c = 0; c < m; ++c) {
          const Distance d = space_.distance(x, centres.data() + c * w);
          if (d < best_d) {
            best_d = d;
            best = static_cast<std::uint32_t>(c);
          }
        }
        changed = changed || best != label[i];
        label[i] = best;
      }
      return changed;
    };
    assign();
    std::vector<std::uint32_t>& size = size_;
    for (int it = 0; it < options_.max_iterations && m > 1; ++it) {
      space_.update(n, [&](std::size_t i) { return row(order_[begin + i]); }, label, m, centres, size);
      if (!assign()) break;
    }

    // Group the range by label (stable), dropping empty clusters.
    size.assign(m, 0);
    for (std::size_t i = 0; i < n; ++i) ++size[label[i]];
    std::vector<std::size_t> start(m + 1, 0);
    for (std::size_t c = 0; c < m; ++c) start[c + 1] = start[c] + size[c];
    std::vector<std::uint32_t>& sorted = sorted_;
    sorted.resize(n);
    std::vector<std::size_t> cursor(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) sorted[cursor[label[i]]++] = order_[begin + i];
    std::copy(sorted.begin(), sorted.end(), order_.begin() + static_cast<std::ptrdiff_t>(begin));
    bounds.clear();
    std::vector<Element> kept;
    for (std::size_t c = 0; c < m; ++c) {
      if (size[c] == 0) continue;
      bounds.push_back(begin + start[c + 1]);
      kept.insert(kept.end(), centres.begin() + static_cast<std::ptrdiff_t>(c * w),
                  centres.begin() + static_cast<std::ptrdiff_t>((c + 1) * w));
    }
    centres.swap(kept);
  }

  bool all_equal(std::size_t begin, std::size_t end) const {
    const Element* first = row(order_[begin]);
    for (std::size_t i = begin + 1; i < end; ++i)
      if (!std::equal(first, first + words_, row(order_[i]))) return false;
    return true;
  }

  void split(std::uint32_t node, std::size_t begin, std::size_t end, int level) {
    if (level >= options_.depth || end - begin < 2 || all_equal(begin, end)) return;
    std::vector<std::size_t> bounds;
    std::vector<Element> centres;
    cluster(begin, end, bounds, centres);
    if (bounds.size() < 2) return;  // no split found: the node stays a leaf
    const std::uint32_t first = add_node(centres.data());
    for (std::size_t c = 1; c < bounds.size(); ++c)
      add_node(centres.data() + c * static_cast<std::size_t>(words_));
    result_.first_child[node] = first;
    result_.child_count[node] = static_cast<std::uint32_t>(bounds.size());
    std::size_t b = begin;
    for (std::size_t c = 0; c < bounds.size(); ++c) {
      split(first + static_cast<std::uint32_t>(c), b, bounds[c], level + 1);
      b = bounds[c];
      if (level == 0 && options_.progress) options_.progress(b, order_.size());
    }
  }

  const std::vector<Element>& data_;
  Space space_;
  int words_;
  const TrainOptions& options_;
  SplitMix64 rng_;
  std::vector<std::uint32_t> order_;
  Result result_;
  std::vector<double> d2_;
  std::vector<std::uint32_t> label_, size_, sorted_;
};

inline void put_u32(std::uint8_t* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}
inline std::uint64_t get_u64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(get_u32(p)) | static_cast<std::uint64_t>(get_u32(p + 4)) << 32;
}
inline std::size_t pad8(std::size_t bytes) { return (bytes + 7) / 8 * 8; }

}  // namespace detail

inline Vocabulary Vocabulary::train(const std::vector<cv::Mat>& descriptors,
                                    const TrainOptions& options) {
  options.validate();
  std::optional<DescriptorType> type;
  std::size_t total = 0;
  for (std::size_t i = 0; i < descriptors.size(); ++i) {
    const cv::Mat& d = descriptors[i];
    if (d.empty()) continue;
    const std::optional<DescriptorType> t = descriptor_type_of(d);
    if (!t)
      throw Error(ErrorKind::invalid_argument,
                  "Vocabulary::train: descriptors of image " + std::to_string(i) + " are " +
                      describe_descriptors(d) + ", neither binary (CV_8UC1) nor real (CV_32FC1)");
    if (!type) type = t;
    if (*t != *type)
      throw Error(ErrorKind::invalid_argument,
                  "Vocabulary::train: image " + std::to_string(i) + " has " + t->to_string() +
                      " descriptors, earlier images " + type->to_string());
    if (t->kind == DescriptorKind::real && !cv::checkRange(d))
      throw Error(ErrorKind::invalid_argument,
                  "Vocabulary::train: a descriptor of image " + std::to_string(i) + " is not finite");
    total += static_cast<std::size_t>(d.rows);
  }
  if (total == 0) throw Error(ErrorKind::invalid_argument, "Vocabulary::train: no descriptors");
  const int limit = type->kind == DescriptorKind::binary ? detail::max_descriptor_bytes
                                                         : detail::max_real_descriptor_bytes;
  if (type->row_bytes() > limit)
    throw Error(ErrorKind::invalid_argument,
                "Vocabulary::train: descriptors of " + std::to_string(type->row_bytes()) +
                    " bytes exceed the supported " + std::to_string(limit));
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw Error(ErrorKind::invalid_argument, "Vocabulary::train: more than 2^32 descriptors");

  Vocabulary v;
  v.branching_ = options.branching;
  v.depth_ = options.depth;
  v.kind_ = type->kind;
  v.descriptor_bytes_ = type->row_bytes();
  auto take_tree = [&v](auto&& tree) {
    v.links_.resize(tree.first_child.size());
    for (std::size_t i = 0; i < v.links_.size(); ++i)
      v.links_[i] = {tree.first_child[i], tree.child_count[i]};
    return std::move(tree.centres);
  };
  if (type->kind == DescriptorKind::binary) {
    const int bytes = type->width;
    v.words_ = detail::descriptor_words(bytes);
    const auto w = static_cast<std::size_t>(v.words_);
    std::vector<std::uint64_t> data(total * w);
    std::size_t r = 0;
    for (const cv::Mat& d : descriptors)
      for (int i = 0; i < d.rows; ++i, ++r) detail::pack_descriptor(d.ptr<std::uint8_t>(i), bytes, data.data() + r * w);
    v.node_descriptors_ =
        take_tree(detail::ClusterTree(data, detail::BinarySpace(v.words_), options).build());
  } else {
    const auto w = static_cast<std::size_t>(type->width);
    std::vector<float> data(total * w);
    std::size_t r = 0;
    for (const cv::Mat& d : descriptors)
      for (int i = 0; i < d.rows; ++i, ++r) std::memcpy(data.data() + r * w, d.ptr<float>(i), w * 4);
    v.node_floats_ =
        take_tree(detail::ClusterTree(data, detail::RealSpace(type->width), options).build());
  }
  v.word_weight_.clear();
  v.finish();  // words from leaves, provisional weights

  // IDF over the training images: log(N / n_i), n_i = images in which word i occurs (at least
  // one, so that a word no training image reaches gets the largest weight, not infinity).
  std::vector<std::uint32_t> images_with(v.num_words(), 0);
  std::vector<std::uint32_t> last_image(v.num_words(), std::numeric_limits<std::uint32_t>::max());
  std::uint32_t images = 0;
  std::vector<BowEntry> words;
  for (const cv::Mat& d : descriptors) {
    if (d.empty()) continue;
    words.resize(static_cast<std::size_t>(d.rows));
    v.descend(d, words.data(), nullptr, 0);
    for (const BowEntry& e : words) {
      if (last_image[e.word] == images) continue;
      last_image[e.word] = images;
      ++images_with[e.word];
    }
    ++images;
  }
  v.word_weight_.resize(v.num_words());
  for (std::size_t i = 0; i < v.num_words(); ++i)
    v.word_weight_[i] = static_cast<float>(
        std::log(static_cast<double>(images) / std::max<std::uint32_t>(1, images_with[i])));
  const std::vector<std::uint8_t> file = v.serialize();
  v.checksum_ = detail::get_u64(file.data() + file.size() - 8);
  return v;
}

inline void Vocabulary::finish() {
  word_of_node_.assign(links_.size(), invalid_word);
  node_of_word_.clear();
  for (std::size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].child_count != 0) continue;
    word_of_node_[i] = static_cast<WordId>(node_of_word_.size());
    node_of_word_.push_back(static_cast<NodeId>(i));
  }
  if (word_weight_.size() != node_of_word_.size()) word_weight_.assign(node_of_word_.size(), 1.0F);
}

// ---------------------------------------------------------------------------------------------
// Files

inline std::vector<std::uint8_t> Vocabulary::serialize() const {
  if (std::endian::native != std::endian::little)
    throw Error(ErrorKind::unsupported, "vocabulary files are written on little-endian hosts only");
  const auto nodes = links_.size();
  const auto bytes = static_cast<std::size_t>(descriptor_bytes_);
  const std::size_t centres_at = header_bytes_ + nodes * 8;
  const std::size_t weights_at = centres_at + detail::pad8(nodes * bytes);
  const std::size_t hash_at = weights_at + detail::pad8(num_words() * 4);
  // Sized once and filled by offset (also keeps GCC 12's -Wstringop-overflow quiet).
  std::vector<std::uint8_t> out(hash_at + 8, 0);
  std::memcpy(out.data(), magic_, sizeof(magic_));
  std::size_t at = sizeof(magic_);
  for (const std::uint32_t v :
       {file_version, static_cast<std::uint32_t>(branching_), static_cast<std::uint32_t>(depth_),
        static_cast<std::uint32_t>(descriptor_bytes_), static_cast<std::uint32_t>(nodes),
        static_cast<std::uint32_t>(num_words()), 0U, static_cast<std::uint32_t>(kind_)}) {
    detail::put_u32(out.data() + at, v);
    at += 4;
  }
  for (const Links& l : links_) {
    detail::put_u32(out.data() + at, l.first_child);
    detail::put_u32(out.data() + at + 4, l.child_count);
    at += 8;
  }
  for (std::size_t i = 0; i < nodes; ++i)
    std::memcpy(out.data() + centres_at + i * bytes, node_descriptor(static_cast<NodeId>(i)), bytes);
  std::memcpy(out.data() + weights_at, word_weight_.data(), word_weight_.size() * 4);
  const std::uint64_t hash = detail::content_hash(out.data(), hash_at);
  detail::put_u32(out.data() + hash_at, static_cast<std::uint32_t>(hash));
  detail::put_u32(out.data() + hash_at + 4, static_cast<std::uint32_t>(hash >> 32));
  return out;
}

inline void Vocabulary::save(const std::filesystem::path& path) const {
  if (empty()) throw Error(ErrorKind::invalid_state, path.string(), "cannot save an empty vocabulary");
  const std::vector<std::uint8_t> bytes = serialize();
  detail::write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

inline Vocabulary Vocabulary::load(const std::filesystem::path& path) {
  const std::string name = path.string();
  if (std::endian::native != std::endian::little)
    throw Error(ErrorKind::unsupported, name, "vocabulary files are read on little-endian hosts only");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::io, name, "cannot open the vocabulary file");
  in.seekg(0, std::ios::end);
  const auto end = in.tellg();
  if (end < 0) throw Error(ErrorKind::io, name, "cannot read the vocabulary file");
  const auto size = static_cast<std::size_t>(end);
  in.seekg(0, std::ios::beg);
  // Sections are read straight into their arrays: no second copy of the file in memory (the
  // page faults of fresh memory dominate the load time).
  detail::ContentHash hash;
  auto read = [&](void* into, std::size_t bytes) {
    if (!in.read(static_cast<char*>(into), static_cast<std::streamsize>(bytes)))
      throw Error(ErrorKind::io, name, "cannot read the vocabulary file");
    hash.update(static_cast<const std::uint8_t*>(into), bytes);
  };

  std::uint8_t header[header_bytes_] = {};
  const std::size_t head = std::min(size, header_bytes_);
  read(header, head);
  if (size < sizeof(magic_) || !std::equal(std::begin(magic_), std::end(magic_), header))
    throw Error(ErrorKind::corrupt_data, name, "not a subslam vocabulary (no SUBSLVOC signature)");
  if (size < header_bytes_)
    throw Error(ErrorKind::corrupt_data, name,
                "truncated: " + std::to_string(size) + " bytes, the header alone has " +
                    std::to_string(header_bytes_));
  const std::uint32_t version = detail::get_u32(header + 8);
  if (version != file_version)
    throw Error(ErrorKind::version_mismatch, name,
                "vocabulary format version " + std::to_string(version) + ", this build reads " +
                    std::to_string(file_version));
  const std::uint32_t k = detail::get_u32(header + 12);
  const std::uint32_t depth = detail::get_u32(header + 16);
  const std::uint32_t bytes = detail::get_u32(header + 20);
  const std::uint32_t nodes = detail::get_u32(header + 24);
  const std::uint32_t words = detail::get_u32(header + 28);
  const std::uint32_t weighting = detail::get_u32(header + 32);
  const std::uint32_t kind = detail::get_u32(header + 36);
  if (kind > static_cast<std::uint32_t>(DescriptorKind::real))
    throw Error(ErrorKind::unsupported, name, "unknown descriptor kind " + std::to_string(kind));
  const bool real = kind == static_cast<std::uint32_t>(DescriptorKind::real);
  const auto byte_limit = static_cast<std::uint32_t>(real ? detail::max_real_descriptor_bytes
                                                          : detail::max_descriptor_bytes);
  if (k < 2 || k > 4096 || depth < 1 || depth > 16 || bytes < 1 || bytes > byte_limit ||
      (real && bytes % 4 != 0) || nodes < 1 || words < 1 || words > nodes)
    throw Error(ErrorKind::corrupt_data, name,
                "implausible parameters: branching " + std::to_string(k) + ", depth " +
                    std::to_string(depth) + ", descriptor bytes " + std::to_string(bytes) +
                    ", nodes " + std::to_string(nodes) + ", words " + std::to_string(words));
  if (weighting != 0)
    throw Error(ErrorKind::unsupported, name, "unknown word weighting " + std::to_string(weighting));
  const std::size_t centre_bytes = std::size_t{nodes} * bytes;
  const std::size_t weight_bytes = std::size_t{words} * 4;
  const std::size_t expected = header_bytes_ + std::size_t{nodes} * 8 + detail::pad8(centre_bytes) +
                               detail::pad8(weight_bytes) + 8;
  if (size != expected)
    throw Error(ErrorKind::corrupt_data, name,
                (size < expected ? "truncated: " : "trailing data: ") + std::to_string(size) +
                    " bytes, expected " + std::to_string(expected) + " for " +
                    std::to_string(nodes) + " nodes");

  Vocabulary v;
  v.branching_ = static_cast<int>(k);
  v.depth_ = static_cast<int>(depth);
  v.kind_ = static_cast<DescriptorKind>(kind);
  v.descriptor_bytes_ = static_cast<int>(bytes);
  v.words_ = real ? 0 : detail::descriptor_words(v.descriptor_bytes_);
  v.links_.resize(nodes);
  read(v.links_.data(), std::size_t{nodes} * 8);
  std::uint8_t padding[8] = {};
  if (real) {
    v.node_floats_.resize(centre_bytes / 4);
    read(v.node_floats_.data(), centre_bytes);
    read(padding, detail::pad8(centre_bytes) - centre_bytes);
  } else if (bytes % 8 == 0) {
    v.node_descriptors_.resize(std::size_t{nodes} * static_cast<std::size_t>(v.words_));
    read(v.node_descriptors_.data(), centre_bytes);
  } else {
    std::vector<std::uint8_t> packed(centre_bytes);
    read(packed.data(), centre_bytes);
    read(padding, detail::pad8(centre_bytes) - centre_bytes);
    v.node_descriptors_.assign(std::size_t{nodes} * static_cast<std::size_t>(v.words_), 0);
    for (std::size_t i = 0; i < nodes; ++i)
      detail::pack_descriptor(packed.data() + i * bytes, v.descriptor_bytes_,
                              v.node_descriptors_.data() + i * static_cast<std::size_t>(v.words_));
  }
  v.word_weight_.resize(words);
  read(v.word_weight_.data(), weight_bytes);
  read(padding, detail::pad8(weight_bytes) - weight_bytes);
  const std::uint64_t actual = hash.value();
  std::uint8_t stored_bytes[8];
  read(stored_bytes, 8);
  if (detail::get_u64(stored_bytes) != actual)
    throw Error(ErrorKind::corrupt_data, name, "checksum mismatch: the file is corrupt");
  v.check_structure(name);
  if (!std::all_of(v.node_floats_.begin(), v.node_floats_.end(), [](float x) { return std::isfinite(x); }))
    throw Error(ErrorKind::corrupt_data, name, "a node centre is not finite");
  v.checksum_ = actual;
  return v;
}

// A file that passed its checksum can still be one written by a faulty tool; these checks make
// sure the descent cannot leave the arrays or loop.
inline void Vocabulary::check_structure(const std::string& file) {
  const auto nodes = links_.size();
  std::size_t leaves = 0;
  std::vector<std::uint8_t> level(nodes, 0);
  std::vector<std::uint8_t> seen(nodes, 0);
  seen[0] = 1;
  for (std::size_t i = 0; i < nodes; ++i) {
    const Links l = links_[i];
    if (l.child_count == 0) {
      ++leaves;
      continue;
    }
    if (l.child_count > static_cast<std::uint32_t>(branching_) || l.first_child <= i ||
        l.first_child > nodes || l.child_count > nodes - l.first_child ||
        level[i] >= static_cast<std::uint32_t>(depth_))
      throw Error(ErrorKind::corrupt_data, file,
                  "inconsistent tree at node " + std::to_string(i));
    for (std::size_t c = l.first_child; c < l.first_child + l.child_count; ++c) {
      if (seen[c]) throw Error(ErrorKind::corrupt_data, file, "node " + std::to_string(c) + " has two parents");
      seen[c] = 1;
      level[c] = static_cast<std::uint8_t>(level[i] + 1);
    }
  }
  if (std::find(seen.begin(), seen.end(), 0) != seen.end())
    throw Error(ErrorKind::corrupt_data, file, "tree has unreachable nodes");
  if (leaves != word_weight_.size())
    throw Error(ErrorKind::corrupt_data, file,
                "tree has " + std::to_string(leaves) + " leaves but the header says " +
                    std::to_string(word_weight_.size()) + " words");
  for (const float w : word_weight_)
    if (!std::isfinite(w) || w < 0.0F)
      throw Error(ErrorKind::corrupt_data, file, "a word weight is negative or not finite");
  finish();
}

}  // namespace subslam
