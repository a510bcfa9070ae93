#pragma once
// Run statistics of the paper's evaluation: the share of frames the system tracked, the number
// of submaps, and the share of frames in the largest merged component (how much of the run ended
// up in one consistent map).

#include <algorithm>
#include <concepts>
#include <ranges>
#include <map>
#include <span>

namespace subslam {

/// 100·tracked/total, in percent; 0 for an empty run.
inline double tracking_percentage(std::size_t tracked, std::size_t total) {
  return total == 0 ? 0.0 : 100.0 * static_cast<double>(tracked) / static_cast<double>(total);
}

/// Percentage of `frames` for which `is_tracked(frame)` holds.
template <std::ranges::input_range Range, typename Predicate>
  requires std::predicate<Predicate&, std::ranges::range_reference_t<const Range>>
double tracking_percentage(const Range& frames, Predicate is_tracked) {
  std::size_t tracked = 0, total = 0;
  for (const auto& frame : frames) {
    ++total;
    if (is_tracked(frame)) ++tracked;
  }
  return tracking_percentage(tracked, total);
}

/// Number of distinct non-negative ids (submaps, components); negative ids mean "none".
inline std::size_t distinct_count(std::span<const int> ids) {
  std::map<int, std::size_t> seen;
  for (const int id : ids)
    if (id >= 0) ++seen[id];
  return seen.size();
}

/// Fraction (0..1) of all entries whose id is the most frequent non-negative id; entries with a
/// negative id (frames in no component) count in the denominator only. 0 when empty.
inline double largest_group_fraction(std::span<const int> ids) {
  if (ids.empty()) return 0.0;
  std::map<int, std::size_t> counts;
  for (const int id : ids)
    if (id >= 0) ++counts[id];
  std::size_t largest = 0;
  for (const auto& [id, count] : counts) largest = std::max(largest, count);
  return static_cast<double>(largest) / static_cast<double>(ids.size());
}

}  // namespace subslam
