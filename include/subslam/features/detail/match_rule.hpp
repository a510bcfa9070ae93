#pragma once
// The match filters that HammingMatcher and L2Matcher share: the absolute ceiling, Lowe's ratio
// test, the mutual check and the paper's p·m_d band (section IV), on whatever distance type the
// matcher computes (Hamming bits, L2 distances).

#include <algorithm>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include "subslam/features/match.hpp"

namespace subslam::detail {

/// One query's nearest neighbour; train < 0 when it has none or it was filtered out.
template <class Distance>
struct NearestCandidate {
  int query = -1;
  int train = -1;
  Distance distance{};
};

struct MatchRule {
  double p;
  double min_threshold;
  double max_distance;
  double ratio;
  bool mutual;

  template <class Distance>
  static constexpr Distance far() {
    return std::numeric_limits<Distance>::max();
  }

  /// The ceiling and the ratio test on one query's best and second-best distances.
  template <class Distance>
  bool passes(int arg, Distance best, Distance second) const {
    return arg >= 0 && best <= max_distance &&
           (ratio >= 1.0 || second == far<Distance>() || best < ratio * second);
  }

  /// The mutual check (`column_arg[j]`: the query nearest to train row j) and the p·m_d band
  /// over `best`, appended to `out` with train rows mapped through `train_index`. `to_match`
  /// turns a distance into Match::distance.
  template <class Candidate, class ToMatch>
  void select(std::span<Candidate> best, std::span<const int> column_arg,
              std::span<const int> train_index, std::vector<Match>& out, ToMatch to_match) const {
    using Distance = decltype(best[0].distance);
    Distance min_distance = far<Distance>();
    for (Candidate& m : best) {
      if (m.train < 0) continue;
      if (mutual && column_arg[static_cast<std::size_t>(m.train)] != m.query) {
        m.train = -1;
        continue;
      }
      min_distance = std::min(min_distance, m.distance);
    }
    if (min_distance == far<Distance>()) return;
    const double bound = std::max<double>(p * min_distance, min_threshold);
    for (const Candidate& m : best)
      if (m.train >= 0 && m.distance <= bound)
        out.push_back({m.query, train_index[static_cast<std::size_t>(m.train)], to_match(m.distance)});
  }
};

}  // namespace subslam::detail
