#pragma once
// Bundle adjustment of the part of a map that agrees with itself.
//
// A whole map handed to bundle_adjust may hold a few cameras whose poses are wrong beyond what
// the robust kernel absorbs (on real handheld sequences: keyframes posed with a wrong length):
// they drag their neighbours and the points they share, and the solve ends far from the noise
// level. This refinement judges a first pass by its mean robust cost per observation
// (consistent when within huber_px², the tolerance the kernel itself stands for); when it is
// not, the cameras most of whose observations it found beyond outlier_px are left out, and
// the rest is solved again from the input, without the outliers. Either way a last pass runs
// without the outliers of the pass before. The two oldest cameras of every part joined by
// shared points stay fixed (gauge and scale of a monocular map).

#include <algorithm>
#include <cstddef>
#include <span>
#include <unordered_map>
#include <vector>

#include "subslam/core/disjoint_sets.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/types.hpp"
#include "subslam/solver/bundle_adjustment.hpp"

namespace subslam {

/// The two oldest (lowest-index) cameras of each part of a bundle joined by shared points.
inline std::vector<char> fix_oldest_of_each_part(std::size_t cameras, std::size_t points,
                                                 std::span<const BundleObservation> observations) {
  check_bundle_observations(cameras, points, observations);
  DisjointSets<std::size_t> parts(cameras);
  constexpr auto none = static_cast<std::size_t>(-1);
  std::vector<std::size_t> first_camera(points, none);
  for (const BundleObservation& o : observations) {
    if (first_camera[o.point] == none) first_camera[o.point] = o.camera;
    else parts.unite(o.camera, first_camera[o.point]);
  }
  std::vector<char> fixed(cameras, 0);
  std::unordered_map<std::size_t, int> fixed_in_part;
  for (std::size_t c = 0; c < cameras; ++c)
    if (fixed_in_part[parts.find(c)]++ < 2) fixed[c] = 1;
  return fixed;
}

struct ConsistentBundleReport {
  bool ok = false;            ///< a consistent part was found and refined (else nothing changed)
  BundleReport first;         ///< the pass that was judged consistent (or the last one tried)
  BundleReport last;          ///< the pass without its outliers
  std::vector<char> left_out;  ///< per camera: left out, its pose unchanged
  /// Per observation of the last pass: its index among the input observations.
  std::vector<std::size_t> kept;
  /// Per camera: fixed in the passes (left-out cameras are fixed too).
  std::vector<char> fixed;
};

/// Refines `poses` and `points` as described at the top; on return `observations` holds those
/// of the last pass (their input indices in `kept`). Nothing changes when no consistent part
/// with at least `min_observations` observations is found.
inline ConsistentBundleReport bundle_adjust_consistent_part(std::span<SE3> poses, std::span<Vector3> points,
                                                            std::vector<BundleObservation>& observations,
                                                            const BundleOptions& options,
                                                            std::size_t min_observations) {
  options.validate();
  check_bundle_observations(poses.size(), points.size(), observations);
  ConsistentBundleReport result;
  const std::size_t cameras = poses.size();
  result.left_out.assign(cameras, 0);
  result.kept.resize(observations.size());
  for (std::size_t k = 0; k < observations.size(); ++k) result.kept[k] = k;
  if (observations.size() < min_observations) return result;
  const std::vector<SE3> input_poses(poses.begin(), poses.end());
  const std::vector<Vector3> input_points(points.begin(), points.end());
  const auto restore = [&] {
    std::copy(input_poses.begin(), input_poses.end(), poses.begin());
    std::copy(input_points.begin(), input_points.end(), points.begin());
  };
  const auto keep_only = [&](const auto& keep) {
    std::size_t n = 0;
    for (std::size_t k = 0; k < observations.size(); ++k)
      if (keep(k)) {
        observations[n] = observations[k];
        result.kept[n++] = result.kept[k];
      }
    observations.resize(n);
    result.kept.resize(n);
  };
  const auto consistent = [&](const BundleReport& r) {
    return r.final_cost <= options.huber_px * options.huber_px * static_cast<double>(observations.size());
  };
  result.fixed = fix_oldest_of_each_part(cameras, points.size(), observations);
  result.first = bundle_adjust(poses, result.fixed, points, observations, options);
  if (!consistent(result.first)) {
    std::vector<std::size_t> seen(cameras, 0), wrong(cameras, 0);
    for (std::size_t k = 0; k < observations.size(); ++k) {
      ++seen[observations[k].camera];
      if (!result.first.inlier[k]) ++wrong[observations[k].camera];
    }
    for (std::size_t c = 0; c < cameras; ++c) result.left_out[c] = 2 * wrong[c] > seen[c];
    const std::vector<bool> inlier = result.first.inlier;
    keep_only([&](std::size_t k) { return inlier[k] && !result.left_out[observations[k].camera]; });
    restore();
    if (observations.size() < min_observations) return result;
    result.fixed = fix_oldest_of_each_part(cameras, points.size(), observations);
    for (std::size_t c = 0; c < cameras; ++c) result.fixed[c] |= result.left_out[c];
    result.first = bundle_adjust(poses, result.fixed, points, observations, options);
    if (!consistent(result.first)) {
      restore();
      return result;
    }
  }
  const std::vector<bool> inlier = result.first.inlier;
  keep_only([&](std::size_t k) { return static_cast<bool>(inlier[k]); });
  if (observations.size() < min_observations) {
    restore();
    return result;
  }
  result.last = bundle_adjust(poses, result.fixed, points, observations, options);
  for (const SE3& pose : poses)
    if (!pose.is_finite()) {
      restore();
      return result;
    }
  result.ok = true;
  return result;
}

}  // namespace subslam
