#pragma once
// HammingMatcher: brute-force matching of binary descriptors of any width (the default
// DescriptorMatcher); 32-byte rows (ORB) take an unrolled path. Real-valued descriptors (SIFT)
// are matched by L2Matcher (features/l2_matcher.hpp) under the same rules.
//
// Each feature of a gets its nearest feature of b by Hamming distance. A match survives an
// absolute ceiling, optionally Lowe's ratio test (best < ratio · second best) and a mutual
// check (a's feature is also the nearest of b's), and then the paper's rule (section IV,
// "Relative pose calculation implementation"): with m_d the smallest distance among the
// surviving correspondences, only those within p · m_d are kept. Since m_d can be 0 (an exact
// repeat), the p · m_d bound is raised to `min_threshold` when it is lower.
//
// Guided mode compares only features that share a node id (e.g. a vocabulary node from the
// place recognizer), which is faster and rejects matches across unrelated words. Epipolar mode
// compares only features near the epipolar line of a predicted relative pose (e.g. the motion
// model's), so that the ratio test and the mutual check are among a few candidates on the line
// instead of the whole image: with an exact pose it finds twice as many geometrically
// consistent matches on the TUM cabinet, with a pose 1° off no more than the plain mode
// (docs/frontend.md).

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "subslam/core/error.hpp"
#include "subslam/core/types.hpp"
#include "subslam/features/descriptor.hpp"
#include "subslam/features/descriptor_matcher.hpp"
#include "subslam/features/detail/match_input.hpp"
#include "subslam/features/detail/match_rule.hpp"
#include "subslam/features/features.hpp"
#include "subslam/features/match.hpp"

namespace subslam {

struct HammingMatcherOptions {
  double p = 3.0;          ///< keep matches with distance ≤ p · m_d (the paper's rule)
  int min_threshold = 50;  ///< the p · m_d bound is never lower than this
  int max_distance = 80;   ///< absolute ceiling on a match's distance, in bits
  /// Lowe's ratio test: keep a match only if best < ratio · second best; 1 switches it off.
  double ratio = 0.9;
  bool mutual = true;      ///< keep a match only if it is also the best from b's side

  void validate() const {
    auto fail = [](const std::string& what) {
      throw Error(ErrorKind::invalid_argument, "HammingMatcher::Options: " + what);
    };
    if (!(p >= 1.0) || !std::isfinite(p)) fail("p must be finite and at least 1");
    if (min_threshold < 0) fail("min_threshold must not be negative");
    if (max_distance < 0) fail("max_distance must not be negative");
    if (!(ratio > 0.0 && ratio <= 1.0)) fail("ratio must be in (0, 1]");
  }
};

namespace detail {

// Query `query_index`'s distance d to b row j: its best and second best so far, and b row j's
// nearest query (for the mutual check).
[[gnu::always_inline]] inline void record_distance(int d, int j, int query_index, int* column_best,
                                                   int* column_arg, int& best, int& second,
                                                   int& best_arg) {
  if (d < best) {
    second = best;
    best = d;
    best_arg = j;
  } else if (d < second) {
    second = d;
  }
  if (d < column_best[j]) {
    column_best[j] = d;
    column_arg[j] = query_index;
  }
}

// Distances to the b rows [begin, end): best and second best, their arg, and the running best
// per b row (for the mutual check). Inlined into the two entry points below so that the one
// built for CPUs with POPCNT gets the instruction.
template <int Words>
[[gnu::always_inline]] inline void hamming_scan(const std::uint64_t* query, const std::uint64_t* rows,
                                               int words, int begin, int end, int query_index,
                                               int* column_best, int* column_arg, int& best,
                                               int& second, int& best_arg) {
  const int w = Words > 0 ? Words : words;
  for (int j = begin; j < end; ++j) {
    const std::uint64_t* row = rows + static_cast<std::ptrdiff_t>(j) * w;
    int d = 0;
    for (int k = 0; k < w; ++k) d += std::popcount(query[k] ^ row[k]);
    record_distance(d, j, query_index, column_best, column_arg, best, second, best_arg);
  }
}

struct HammingScanArgs {
  const std::uint64_t* query;
  const std::uint64_t* rows;
  int words, begin, end, query_index;
  int* column_best;
  int* column_arg;
  int* best;
  int* second;
  int* best_arg;
};

// 32-byte rows (ORB) unrolled, any other width looped; inlined into each build below.
[[gnu::always_inline]] inline void hamming_scan_rows(const HammingScanArgs& a) {
  if (a.words == 4)
    hamming_scan<4>(a.query, a.rows, 4, a.begin, a.end, a.query_index, a.column_best,
                    a.column_arg, *a.best, *a.second, *a.best_arg);
  else
    hamming_scan<0>(a.query, a.rows, a.words, a.begin, a.end, a.query_index, a.column_best,
                    a.column_arg, *a.best, *a.second, *a.best_arg);
}

inline void hamming_scan_portable(const HammingScanArgs& a) { hamming_scan_rows(a); }

#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
[[gnu::target("popcnt")]] inline void hamming_scan_popcnt(const HammingScanArgs& a) { hamming_scan_rows(a); }
inline void hamming_scan_dispatch(const HammingScanArgs& a) {
  static const bool has_popcnt = __builtin_cpu_supports("popcnt");
  if (has_popcnt) hamming_scan_popcnt(a); else hamming_scan_portable(a);
}
#else
inline void hamming_scan_dispatch(const HammingScanArgs& a) { hamming_scan_portable(a); }
#endif

}  // namespace detail

class HammingMatcher {
 public:
  using Options = HammingMatcherOptions;

  /// The kind of descriptors it compares (the System checks it against the detector's).
  static constexpr DescriptorKind descriptor_kind = DescriptorKind::binary;

  explicit HammingMatcher(Options options = {})
      : options_((options.validate(), options)),
        rule_{options_.p, static_cast<double>(options_.min_threshold),
              static_cast<double>(options_.max_distance), options_.ratio, options_.mutual} {}

  const Options& options() const { return options_; }

  /// All features of a against all features of b.
  void match(const Features& a, const Features& b, std::vector<Match>& out) {
    check(a, b);
    load_in_order(a, b);
    run(a.descriptors.rows,
        [&](int i, int& best, int& second, int& arg) { scan(i, 0, b.descriptors.rows, best, second, arg); },
        out);
  }

  /// Epipolar: a's feature i is compared only with b's features j whose undistorted pixel lies
  /// within `band_px` of the epipolar line Fᵀ·x_a (x_aᵀ·F·x_b = 0, F in undistorted pixels,
  /// e.g. K⁻ᵀ·[t]×·R·K⁻¹ for a predicted T_ab = (R, t)) and whose pyramid level differs by at
  /// most `max_octave_difference`. The ratio test and the mutual check are among those.
  void match(const Features& a, const Features& b, const Matrix3& fundamental, double band_px,
             std::vector<Match>& out, int max_octave_difference = 1) {
    check(a, b);
    if (!fundamental.allFinite() || !(band_px > 0.0) || max_octave_difference < 0)
      throw Error(ErrorKind::invalid_argument,
                  "HammingMatcher::match: the epipolar mode needs a finite F, band_px > 0 and "
                  "max_octave_difference >= 0");
    if (a.undistorted.size() != a.size() || b.undistorted.size() != b.size())
      throw Error(ErrorKind::invalid_argument,
                  "HammingMatcher::match: the epipolar mode needs undistorted coordinates");
    load_in_order(a, b);
    const int count_b = b.descriptors.rows;
    run(a.descriptors.rows,
        [&](int i, int& best, int& second, int& arg) {
          const Vector2& xa = a.undistorted[static_cast<std::size_t>(i)];
          const Vector3 line = fundamental.transpose() * Vector3(xa.x(), xa.y(), 1.0);
          const double norm = line.head<2>().norm();
          if (!(norm > 0.0)) return;
          const double limit = band_px * norm;
          const int octave = a.keypoints[static_cast<std::size_t>(i)].octave;
          const std::uint64_t* query = words_a_.data() + static_cast<std::ptrdiff_t>(i) * words_;
          for (int j = 0; j < count_b; ++j) {
            const Vector2& x = b.undistorted[static_cast<std::size_t>(j)];
            if (std::abs(line.x() * x.x() + line.y() * x.y() + line.z()) > limit) continue;
            if (std::abs(b.keypoints[static_cast<std::size_t>(j)].octave - octave) > max_octave_difference) continue;
            const std::uint64_t* row = words_b_.data() + static_cast<std::ptrdiff_t>(j) * words_;
            int d = 0;
            for (int k = 0; k < words_; ++k) d += std::popcount(query[k] ^ row[k]);
            detail::record_distance(d, j, i, column_best_.data(), column_arg_.data(), best, second, arg);
          }
        },
        out);
  }

  /// Guided: a's feature i is compared only with b's features j where nodes_b[j] == nodes_a[i].
  void match(const Features& a, const Features& b, std::span<const std::uint32_t> nodes_a,
             std::span<const std::uint32_t> nodes_b, std::vector<Match>& out) {
    check(a, b);
    if (nodes_a.size() != a.size() || nodes_b.size() != b.size())
      throw Error(ErrorKind::invalid_argument,
                  "HammingMatcher::match: " + std::to_string(nodes_a.size()) + " and " +
                      std::to_string(nodes_b.size()) + " node ids for " +
                      std::to_string(a.size()) + " and " + std::to_string(b.size()) + " features");
    load(a.descriptors, words_a_);
    // b's rows in node order, so that each node is one contiguous range.
    b_index_.resize(b.size());
    std::iota(b_index_.begin(), b_index_.end(), 0);
    std::stable_sort(b_index_.begin(), b_index_.end(),
                     [&](int x, int y) { return nodes_b[static_cast<std::size_t>(x)] < nodes_b[static_cast<std::size_t>(y)]; });
    load(b.descriptors, words_b_, b_index_);
    sorted_nodes_.resize(b.size());
    for (std::size_t j = 0; j < b.size(); ++j)
      sorted_nodes_[j] = nodes_b[static_cast<std::size_t>(b_index_[j])];
    run(a.descriptors.rows,
        [&](int i, int& best, int& second, int& arg) {
          const auto range = std::equal_range(sorted_nodes_.begin(), sorted_nodes_.end(),
                                              nodes_a[static_cast<std::size_t>(i)]);
          scan(i, static_cast<int>(range.first - sorted_nodes_.begin()),
               static_cast<int>(range.second - sorted_nodes_.begin()), best, second, arg);
        },
        out);
  }

 private:
  static void check(const Features& a, const Features& b) {
    detail::check_match_input({"HammingMatcher", CV_8UC1, "binary (CV_8UC1)", "bytes", CV_32F,
                               " (match float descriptors with L2Matcher)"},
                              a, b);
  }

  // Rows of `descriptors` (in `order` when given) as zero-padded 64-bit words.
  void load(const cv::Mat& descriptors, std::vector<std::uint64_t>& words,
            std::span<const int> order = {}) {
    words_ = (descriptors.cols + 7) / 8;
    words.assign(static_cast<std::size_t>(descriptors.rows) * static_cast<std::size_t>(words_), 0);
    for (int r = 0; r < descriptors.rows; ++r) {
      const int source = order.empty() ? r : order[static_cast<std::size_t>(r)];
      std::memcpy(words.data() + static_cast<std::ptrdiff_t>(r) * words_, descriptors.ptr(source),
                  static_cast<std::size_t>(descriptors.cols));
    }
  }

  // Both sides' rows as they are (b_index_ the identity).
  void load_in_order(const Features& a, const Features& b) {
    load(a.descriptors, words_a_);
    load(b.descriptors, words_b_);
    b_index_.resize(b.size());
    std::iota(b_index_.begin(), b_index_.end(), 0);
  }

  // Query i against the b rows [begin, end), by the POPCNT build when the CPU has the
  // instruction.
  void scan(int i, int begin, int end, int& best, int& second, int& arg) {
    detail::hamming_scan_dispatch({words_a_.data() + static_cast<std::ptrdiff_t>(i) * words_,
                                   words_b_.data(), words_, begin, end, i, column_best_.data(),
                                   column_arg_.data(), &best, &second, &arg});
  }

  // Every query i of a: `scan_query(i, best, second, arg)` records its candidates in b with
  // detail::record_distance; then the rule's per-query filters and its selection.
  template <class ScanQuery>
  void run(int count_a, ScanQuery scan_query, std::vector<Match>& out) {
    out.clear();
    const int count_b = static_cast<int>(b_index_.size());
    if (count_a == 0 || count_b == 0) return;
    constexpr int kFar = std::numeric_limits<int>::max();
    column_best_.assign(static_cast<std::size_t>(count_b), kFar);
    column_arg_.assign(static_cast<std::size_t>(count_b), -1);
    best_.resize(static_cast<std::size_t>(count_a));
    for (int i = 0; i < count_a; ++i) {
      int best = kFar, second = kFar, arg = -1;
      scan_query(i, best, second, arg);
      best_[static_cast<std::size_t>(i)] = {i, arg, best};
      if (!passes(arg, best, second)) best_[static_cast<std::size_t>(i)].train = -1;
    }
    select(out);
  }

  bool passes(int arg, int best, int second) const { return rule_.passes(arg, best, second); }

  void select(std::vector<Match>& out) {
    rule_.select(std::span<Match>(best_), column_arg_, b_index_, out, [](int d) { return d; });
  }

  Options options_;
  detail::MatchRule rule_;
  int words_ = 4;
  // Scratch, reused across calls.
  std::vector<std::uint64_t> words_a_, words_b_;
  std::vector<int> b_index_, column_best_, column_arg_;
  std::vector<std::uint32_t> sorted_nodes_;
  std::vector<Match> best_;
};

static_assert(DescriptorMatcher<HammingMatcher>);

}  // namespace subslam
