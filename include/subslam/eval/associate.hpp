#pragma once
// Timestamp association of two trajectories (an estimate and a ground truth at other rates):
// every pair closer than `max_dt` in time is a candidate, and the closest pairs are taken first,
// each pose used at most once — the rule of the TUM RGB-D benchmark's tools (Sturm et al.,
// IROS 2012), here in O(n log n) on sorted input.

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

struct TimestampMatch {
  std::size_t estimate = 0;      ///< index into the first sequence
  std::size_t ground_truth = 0;  ///< index into the second sequence
  double dt = 0.0;               ///< |t_estimate − t_ground_truth|, seconds
};

namespace detail {

inline void require_increasing(std::span<const double> times, const char* what) {
  for (std::size_t i = 1; i < times.size(); ++i)
    if (!(times[i] > times[i - 1]) || !std::isfinite(times[i]))
      throw Error(ErrorKind::invalid_argument,
                  std::string(what) + " timestamps must be finite and increasing (index " +
                      std::to_string(i) + ")");
  if (!times.empty() && !std::isfinite(times.front()))
    throw Error(ErrorKind::invalid_argument, std::string(what) + " timestamps must be finite");
}

}  // namespace detail

/// Matches of `a` to `b` (both strictly increasing), sorted by index into `a`.
inline std::vector<TimestampMatch> associate_timestamps(std::span<const double> a,
                                                        std::span<const double> b, double max_dt) {
  if (!(max_dt >= 0.0) || !std::isfinite(max_dt))
    throw Error(ErrorKind::invalid_argument, "associate: max_dt must be finite and >= 0");
  detail::require_increasing(a, "estimate");
  detail::require_increasing(b, "ground truth");
  std::vector<TimestampMatch> candidates;
  for (std::size_t i = 0; i < a.size(); ++i) {
    auto j = static_cast<std::size_t>(std::lower_bound(b.begin(), b.end(), a[i] - max_dt) - b.begin());
    for (; j < b.size() && b[j] <= a[i] + max_dt; ++j)
      candidates.push_back({i, j, std::abs(a[i] - b[j])});
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const TimestampMatch& x, const TimestampMatch& y) { return x.dt < y.dt; });
  std::vector<char> used_a(a.size(), 0), used_b(b.size(), 0);
  std::vector<TimestampMatch> matches;
  for (const TimestampMatch& c : candidates) {
    if (used_a[c.estimate] || used_b[c.ground_truth]) continue;
    used_a[c.estimate] = used_b[c.ground_truth] = 1;
    matches.push_back(c);
  }
  std::sort(matches.begin(), matches.end(),
            [](const TimestampMatch& x, const TimestampMatch& y) { return x.estimate < y.estimate; });
  return matches;
}

inline std::vector<TimestampMatch> associate(std::span<const StampedPose> estimate,
                                             std::span<const StampedPose> ground_truth, double max_dt) {
  std::vector<double> a(estimate.size()), b(ground_truth.size());
  std::transform(estimate.begin(), estimate.end(), a.begin(), [](const StampedPose& p) { return p.timestamp; });
  std::transform(ground_truth.begin(), ground_truth.end(), b.begin(), [](const StampedPose& p) { return p.timestamp; });
  return associate_timestamps(a, b, max_dt);
}

}  // namespace subslam
