#pragma once
// Absolute trajectory error (Sturm et al., IROS 2012): associate estimate and ground truth by
// timestamp, align the estimate's positions onto the ground truth's (Umeyama Sim(3) for a
// monocular estimate, whose scale is arbitrary; SE(3) when the scale is metric; none when both
// share a frame), and take statistics of the remaining position differences, in the ground
// truth's units.

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/eval/associate.hpp"
#include "subslam/eval/umeyama.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

enum class AlignmentKind { sim3, se3, none };

constexpr std::string_view to_string(AlignmentKind kind) noexcept {
  switch (kind) {
    case AlignmentKind::sim3: return "sim3";
    case AlignmentKind::se3: return "se3";
    case AlignmentKind::none: return "none";
  }
  return "unknown";
}

/// "sim3", "se3" or "none"; anything else is an Error(invalid_argument).
inline AlignmentKind parse_alignment_kind(std::string_view text) {
  for (const AlignmentKind kind : {AlignmentKind::sim3, AlignmentKind::se3, AlignmentKind::none})
    if (text == to_string(kind)) return kind;
  throw Error(ErrorKind::invalid_argument,
              "unknown alignment '" + std::string(text) + "' (expected sim3, se3 or none)");
}

struct AteResult {
  double rmse = 0.0, mean = 0.0, median = 0.0, max = 0.0;
  std::size_t count = 0;  ///< associated pose pairs
  Alignment alignment;    ///< maps the estimate onto the ground truth
  double ground_truth_length = 0.0;  ///< path length through the associated ground-truth poses
  std::vector<TimestampMatch> matches;
  std::vector<double> errors;  ///< per match, after alignment

  /// rmse as a fraction of the ground-truth path length (0 for a path of length 0).
  double relative_rmse() const { return ground_truth_length > 0.0 ? rmse / ground_truth_length : 0.0; }
};

/// Error(invalid_argument) when fewer than 3 poses associate within `max_dt` seconds.
inline AteResult compute_ate(std::span<const StampedPose> estimate,
                             std::span<const StampedPose> ground_truth, AlignmentKind kind,
                             double max_dt = 0.02) {
  AteResult result;
  result.matches = associate(estimate, ground_truth, max_dt);
  result.count = result.matches.size();
  if (result.count < 3)
    throw Error(ErrorKind::invalid_argument,
                "compute_ate: only " + std::to_string(result.count) + " of " +
                    std::to_string(estimate.size()) +
                    " estimated poses have a ground-truth pose within max_dt = " +
                    std::to_string(max_dt) + " s (need 3)");
  std::vector<Vector3> src(result.count), dst(result.count);
  for (std::size_t k = 0; k < result.count; ++k) {
    src[k] = estimate[result.matches[k].estimate].pose.translation();
    dst[k] = ground_truth[result.matches[k].ground_truth].pose.translation();
    if (!src[k].allFinite() || !dst[k].allFinite())
      throw Error(ErrorKind::invalid_argument,
                  "compute_ate: a position is not finite (estimate pose " +
                      std::to_string(result.matches[k].estimate) + ")");
    if (k > 0) result.ground_truth_length += (dst[k] - dst[k - 1]).norm();
  }
  if (kind != AlignmentKind::none) result.alignment = align_umeyama(src, dst, kind == AlignmentKind::sim3);

  result.errors.resize(result.count);
  double sum = 0.0, sum_sq = 0.0;
  for (std::size_t k = 0; k < result.count; ++k) {
    const double e = (result.alignment.apply(src[k]) - dst[k]).norm();
    result.errors[k] = e;
    sum += e;
    sum_sq += e * e;
    result.max = std::max(result.max, e);
  }
  const double n = static_cast<double>(result.count);
  result.mean = sum / n;
  result.rmse = std::sqrt(sum_sq / n);
  std::vector<double> sorted = result.errors;
  std::sort(sorted.begin(), sorted.end());
  result.median = result.count % 2 == 1
                      ? sorted[result.count / 2]
                      : 0.5 * (sorted[result.count / 2 - 1] + sorted[result.count / 2]);
  return result;
}

/// `trajectory` with every pose moved by `alignment` (for plotting an estimate over the ground
/// truth, or writing it in the ground truth's frame).
inline std::vector<StampedPose> apply_alignment(std::span<const StampedPose> trajectory,
                                                const Alignment& alignment) {
  std::vector<StampedPose> out(trajectory.begin(), trajectory.end());
  for (StampedPose& p : out) p.pose = alignment.apply(p.pose);
  return out;
}

}  // namespace subslam
