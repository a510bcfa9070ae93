#pragma once
// Relative pose error (Sturm et al., IROS 2012): the drift between poses a fixed number of
// associated frames apart, E = (G_i⁻¹·G_j)⁻¹·(P_i⁻¹·P_j), free of the global alignment that ATE
// needs. A monocular estimate's relative translations are multiplied by `scale` first (take
// the Sim(3) scale of `compute_ate`).

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/eval/associate.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

struct RpeResult {
  double translation_rmse = 0.0;   ///< ground-truth units
  double translation_mean = 0.0;
  double rotation_rmse = 0.0;      ///< radians
  double rotation_mean = 0.0;
  std::size_t count = 0;           ///< pose pairs
};

/// Pairs of associated poses `delta` (≥ 1) associations apart. Error(invalid_argument) when no
/// pair exists or `scale` is not positive.
inline RpeResult compute_rpe(std::span<const StampedPose> estimate,
                             std::span<const StampedPose> ground_truth, std::size_t delta = 1,
                             double scale = 1.0, double max_dt = 0.02) {
  if (delta == 0) throw Error(ErrorKind::invalid_argument, "compute_rpe: delta must be >= 1");
  if (!(scale > 0.0) || !std::isfinite(scale))
    throw Error(ErrorKind::invalid_argument, "compute_rpe: scale must be positive");
  const std::vector<TimestampMatch> matches = associate(estimate, ground_truth, max_dt);
  if (matches.size() <= delta)
    throw Error(ErrorKind::invalid_argument,
                "compute_rpe: " + std::to_string(matches.size()) +
                    " associated poses, need more than delta = " + std::to_string(delta));
  RpeResult r;
  double t_sq = 0.0, r_sq = 0.0;
  for (std::size_t k = 0; k + delta < matches.size(); ++k) {
    const SE3 g = ground_truth[matches[k].ground_truth].pose.between(ground_truth[matches[k + delta].ground_truth].pose);
    SE3 p = estimate[matches[k].estimate].pose.between(estimate[matches[k + delta].estimate].pose);
    p.translation() *= scale;
    const SE3 e = g.between(p);
    const double te = e.translation().norm();
    const double re = e.so3().log().norm();
    r.translation_mean += te;
    r.rotation_mean += re;
    t_sq += te * te;
    r_sq += re * re;
    ++r.count;
  }
  const double n = static_cast<double>(r.count);
  r.translation_mean /= n;
  r.rotation_mean /= n;
  r.translation_rmse = std::sqrt(t_sq / n);
  r.rotation_rmse = std::sqrt(r_sq / n);
  return r;
}

}  // namespace subslam
