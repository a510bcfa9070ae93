#pragma once
// L2Matcher: brute-force matching of real-valued descriptors (CV_32FC1 rows, e.g. SIFT's 128
// floats) by Euclidean distance, under the rules of HammingMatcher: an absolute ceiling, Lowe's
// ratio test, the mutual check and the paper's p · m_d band (section IV), raised to
// `min_threshold` when lower. Match::distance is the L2 distance rounded to an integer.
//
// The default thresholds are for cv::SIFT, whose descriptors have an L2 norm of about 512 and
// unrelated pairs a distance of about 550: they stand to that as HammingMatcher's (50 and 80
// bits) stand to the 128 bits of two unrelated ORB descriptors. Rescale them for descriptors of
// another norm (for unit vectors, divide by 512).
//
// All squared distances come from one matrix product, |a|² + |b|² − 2·a·bᵀ (Eigen's blocked
// GEMM), into buffers reused across calls.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "subslam/core/error.hpp"
#include "subslam/features/descriptor.hpp"
#include "subslam/features/descriptor_matcher.hpp"
#include "subslam/features/detail/match_input.hpp"
#include "subslam/features/detail/match_rule.hpp"
#include "subslam/features/features.hpp"
#include "subslam/features/match.hpp"

namespace subslam {

struct L2MatcherOptions {
  double p = 3.0;                ///< keep matches with distance ≤ p · m_d (the paper's rule)
  double min_threshold = 215.0;  ///< the p · m_d bound is never lower than this
  double max_distance = 345.0;   ///< absolute ceiling on a match's L2 distance
  /// Lowe's ratio test: keep a match only if best < ratio · second best; 1 switches it off.
  double ratio = 0.8;
  bool mutual = true;  ///< keep a match only if it is also the best from b's side

  void validate() const {
    auto fail = [](const std::string& what) {
      throw Error(ErrorKind::invalid_argument, "L2Matcher::Options: " + what);
    };
    if (!(p >= 1.0) || !std::isfinite(p)) fail("p must be finite and at least 1");
    if (!(min_threshold >= 0.0) || !std::isfinite(min_threshold))
      fail("min_threshold must be finite and not negative");
    if (!(max_distance >= 0.0) || !std::isfinite(max_distance))
      fail("max_distance must be finite and not negative");
    if (!(ratio > 0.0 && ratio <= 1.0)) fail("ratio must be in (0, 1]");
  }
};

class L2Matcher {
 public:
  using Options = L2MatcherOptions;
  static constexpr DescriptorKind descriptor_kind = DescriptorKind::real;

  explicit L2Matcher(Options options = {})
      : options_((options.validate(), options)),
        rule_{options_.p, options_.min_threshold, options_.max_distance, options_.ratio,
              options_.mutual} {}

  const Options& options() const { return options_; }

  /// All features of a against all features of b.
  void match(const Features& a, const Features& b, std::vector<Match>& out) {
    check(a, b);
    out.clear();
    const int count_a = a.descriptors.rows, count_b = b.descriptors.rows;
    if (count_a == 0 || count_b == 0) return;
    using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const Eigen::Map<const RowMajor, 0, Eigen::OuterStride<>> da(
        a.descriptors.ptr<float>(), count_a, a.descriptors.cols,
        Eigen::OuterStride<>(static_cast<Eigen::Index>(a.descriptors.step1())));
    const Eigen::Map<const RowMajor, 0, Eigen::OuterStride<>> db(
        b.descriptors.ptr<float>(), count_b, b.descriptors.cols,
        Eigen::OuterStride<>(static_cast<Eigen::Index>(b.descriptors.step1())));
    norm_a_.resize(static_cast<std::size_t>(count_a));
    norm_b_.resize(static_cast<std::size_t>(count_b));
    Eigen::Map<Eigen::VectorXf>(norm_a_.data(), count_a) = da.rowwise().squaredNorm();
    Eigen::Map<Eigen::VectorXf>(norm_b_.data(), count_b) = db.rowwise().squaredNorm();
    // A NaN or infinity anywhere in a row makes its squared norm non-finite.
    auto finite = [](const std::vector<float>& v) {
      return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
    };
    if (!finite(norm_a_) || !finite(norm_b_))
      throw Error(ErrorKind::invalid_argument, "L2Matcher::match: a descriptor is not finite");
    products_.resize(static_cast<std::size_t>(count_a) * static_cast<std::size_t>(count_b));
    Eigen::Map<RowMajor> products(products_.data(), count_a, count_b);
    products.noalias() = da * db.transpose();

    constexpr float far = std::numeric_limits<float>::max();
    column_best_.assign(static_cast<std::size_t>(count_b), far);
    column_arg_.assign(static_cast<std::size_t>(count_b), -1);
    best_.resize(static_cast<std::size_t>(count_a));
    for (int i = 0; i < count_a; ++i) {
      const float* row = products_.data() + static_cast<std::ptrdiff_t>(i) * count_b;
      const float na = norm_a_[static_cast<std::size_t>(i)];
      float best = far, second = far;
      int arg = -1;
      for (int j = 0; j < count_b; ++j) {
        const float d2 = std::max(0.0F, na + norm_b_[static_cast<std::size_t>(j)] - 2.0F * row[j]);
        if (d2 < best) {
          second = best;
          best = d2;
          arg = j;
        } else if (d2 < second) {
          second = d2;
        }
        if (d2 < column_best_[static_cast<std::size_t>(j)]) {
          column_best_[static_cast<std::size_t>(j)] = d2;
          column_arg_[static_cast<std::size_t>(j)] = i;
        }
      }
      // The filters compare distances, not their squares (the ratio test is on distances).
      best = best == far ? far : std::sqrt(best);
      second = second == far ? far : std::sqrt(second);
      best_[static_cast<std::size_t>(i)] = {i, rule_.passes(arg, best, second) ? arg : -1, best};
    }
    b_index_.resize(static_cast<std::size_t>(count_b));
    std::iota(b_index_.begin(), b_index_.end(), 0);
    rule_.select(std::span<Candidate>(best_), column_arg_, b_index_, out,
                 [](float d) { return static_cast<int>(std::lround(d)); });
  }

 private:
  using Candidate = detail::NearestCandidate<float>;

  static void check(const Features& a, const Features& b) {
    detail::check_match_input({"L2Matcher", CV_32FC1, "real (CV_32FC1)", "floats", CV_8U,
                               " (match binary descriptors with HammingMatcher)"},
                              a, b);
  }

  Options options_;
  detail::MatchRule rule_;
  // Scratch, reused across calls.
  std::vector<float> norm_a_, norm_b_, products_, column_best_;
  std::vector<int> column_arg_, b_index_;
  std::vector<Candidate> best_;
};

static_assert(DescriptorMatcher<L2Matcher>);

}  // namespace subslam
