#pragma once
// Robust relative scale from matched distances: the same points seen at two scales.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

namespace subslam {

/// Median of the finite, positive ratios, or nothing when fewer than `min_count` remain. The
/// median keeps the estimate sane when some triangulated points are outliers. Reorders `ratios`.
inline std::optional<double> median_ratio(std::vector<double>& ratios, std::size_t min_count) {
  ratios.erase(std::remove_if(ratios.begin(), ratios.end(),
                              [](double r) { return !(std::isfinite(r) && r > 0.0); }),
               ratios.end());
  if (ratios.size() < min_count || ratios.empty()) return std::nullopt;
  const auto middle = ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2);
  std::nth_element(ratios.begin(), middle, ratios.end());
  return *middle;
}

}  // namespace subslam
