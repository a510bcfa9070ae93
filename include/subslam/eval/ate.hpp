#pragma once
// Absolute trajectory error (Sturm et al., IROS 2012): associate estimate and ground truth by
// timestamp, align the estimate's positions onto the ground truth's (Umeyama Sim(3) for a
// monocular estimate, whose scale is arbitrary; SE(3) when the scale is metric; none when both
// share a frame), and take statistics of the remaining position differences, in the ground
// truth's units.
//
// A Sim(3) alignment can shrink a wrong estimate towards the ground truth's centroid, and the
// rmse of an estimate collapsed onto that point is the spread of the ground truth itself (its
// RMS radius about its mean, `collapse_rmse`). An ATE is informative only well below that
// baseline: `collapse_ratio()` near 1 says the alignment found nothing to fit, and
// `extent_ratio` near 0 says it did so by shrinking the estimate.

#include <algorithm>
#include <cmath>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/eval/associate.hpp"
#include "subslam/eval/umeyama.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

namespace detail {

/// RMS distance of `points` from their mean.
inline double rms_radius(std::span<const Vector3> points) {
  Vector3 mean = Vector3::Zero();
  for (const Vector3& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  double sum_sq = 0.0;
  for (const Vector3& p : points) sum_sq += (p - mean).squaredNorm();
  return std::sqrt(sum_sq / static_cast<double>(points.size()));
}

}  // namespace detail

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
  /// RMS distance of the associated ground-truth positions from their mean: the rmse of an
  /// estimate with every pose at that mean.
  double collapse_rmse = 0.0;
  /// RMS radius about its mean of the aligned estimate over that of the ground truth
  /// (collapse_rmse); 0 when the ground truth does not move.
  double extent_ratio = 0.0;
  std::vector<TimestampMatch> matches;
  std::vector<double> errors;  ///< per match, after alignment

  /// rmse as a fraction of the ground-truth path length (0 for a path of length 0).
  double relative_rmse() const { return ground_truth_length > 0.0 ? rmse / ground_truth_length : 0.0; }
  /// rmse over collapse_rmse; 1 when the ground truth does not move (no shape to compare).
  double collapse_ratio() const { return collapse_rmse > 0.0 ? rmse / collapse_rmse : 1.0; }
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

  std::vector<Vector3> aligned(result.count);
  for (std::size_t k = 0; k < result.count; ++k) aligned[k] = result.alignment.apply(src[k]);
  result.collapse_rmse = detail::rms_radius(dst);
  if (result.collapse_rmse > 0.0) result.extent_ratio = detail::rms_radius(aligned) / result.collapse_rmse;

  result.errors.resize(result.count);
  double sum = 0.0, sum_sq = 0.0;
  for (std::size_t k = 0; k < result.count; ++k) {
    const double e = (aligned[k] - dst[k]).norm();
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

/// The ATE of one component of an estimate (a set of poses that share no frame with the rest,
/// such as one of a SLAM system's unmerged maps), aligned on its own.
struct ComponentAte {
  std::size_t component = 0;  ///< the label the component's poses carry
  std::size_t poses = 0;      ///< estimated poses with that label (associated or not)
  AteResult ate;
};

/// Each component of `estimate` (the poses with one label in `component_of`, one label per
/// pose) against the ground truth, aligned on its own, in increasing label order. A component
/// with fewer than 3 associated poses, or whose positions coincide (no scale to fit), is left
/// out: there is nothing to align. Error(invalid_argument) when the label count differs from
/// the pose count.
inline std::vector<ComponentAte> compute_component_ates(std::span<const StampedPose> estimate,
                                                        std::span<const std::size_t> component_of,
                                                        std::span<const StampedPose> ground_truth,
                                                        AlignmentKind kind, double max_dt = 0.02) {
  if (component_of.size() != estimate.size())
    throw Error(ErrorKind::invalid_argument,
                "compute_component_ates: " + std::to_string(component_of.size()) + " labels for " +
                    std::to_string(estimate.size()) + " poses");
  std::map<std::size_t, std::vector<StampedPose>> components;
  for (std::size_t i = 0; i < estimate.size(); ++i) components[component_of[i]].push_back(estimate[i]);
  std::vector<ComponentAte> out;
  for (const auto& [label, poses] : components) {
    if (associate(poses, ground_truth, max_dt).size() < 3) continue;
    try {
      out.push_back({label, poses.size(), compute_ate(poses, ground_truth, kind, max_dt)});
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::numeric) throw;
    }
  }
  return out;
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
