#pragma once
// A Levenberg–Marquardt bundle adjuster for cameras and the points they see.
//
// The system refines its newest keyframes with it so that the scale carried along the tracking
// chain rests on every view of a point, not on the one pair that triangulated it, and the whole
// map at the end of a run. The points are eliminated by the Schur complement; the reduced
// camera system couples only cameras that share a point: a window of up to 32 free cameras is
// solved densely, more (a whole map) sparse by CHOLMOD, its pattern analyzed once per call.
// Residuals are reprojection errors in normalized image coordinates scaled by `focal` (so
// thresholds are in pixels), under a Huber kernel.
// A problem of many observations (a whole map) is split over threads (BundleOptions::threads):
// by points for the linearization, the point blocks and the cost, by cameras of the reduced
// system for the Schur complement, each sum taken in the same order as on one thread, so the
// result is the same to the last bit whatever the thread count.
// Poses are camera-to-world with the right perturbation X·Exp(δ), δ = [υ; ω].

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/core/parallel_for.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/types.hpp"
#include "subslam/solver/cholmod_supernodal.hpp"
#include "subslam/solver/linear_solver.hpp"

namespace subslam {

struct BundleObservation {
  std::uint32_t camera = 0;
  std::uint32_t point = 0;
  Vector2 normalized = Vector2::Zero();  ///< undistorted normalized image coordinates (x/z, y/z)
};

struct BundleOptions {
  int max_iterations = 10;
  double focal = 500.0;     ///< pixels per normalized unit: turns residuals into pixels
  double huber_px = 2.0;    ///< Huber threshold of the reprojection error
  double outlier_px = 6.0;  ///< an observation above this after the solve is reported an outlier
  double min_relative_decrease = 1e-6;
  double initial_lambda = 1e-4;
  /// Threads for a problem of at least detail::parallel_min_observations observations; 0: every
  /// hardware thread. The result does not depend on it.
  int threads = 0;

  void validate() const {
    auto require = [](bool ok, const char* what) {
      if (!ok) throw Error(ErrorKind::invalid_argument, std::string("BundleOptions: ") + what);
    };
    require(max_iterations >= 0, "max_iterations must be >= 0");
    require(focal > 0.0 && std::isfinite(focal), "focal must be positive");
    require(huber_px > 0.0 && std::isfinite(huber_px), "huber_px must be positive");
    require(outlier_px > 0.0, "outlier_px must be positive");
    require(min_relative_decrease >= 0.0, "min_relative_decrease must be >= 0");
    require(initial_lambda > 0.0, "initial_lambda must be positive");
    require(threads >= 0, "threads must be >= 0");
  }
};

struct BundleReport {
  int iterations = 0;
  double initial_cost = 0.0;  ///< robust cost, pixels²
  double final_cost = 0.0;
  std::size_t outliers = 0;  ///< observations above outlier_px after the solve
  /// Per observation: within outlier_px and in front of its camera after the solve.
  std::vector<bool> inlier;
};

namespace detail {

// Free cameras up to which bundle_adjust solves the reduced camera system densely.
inline constexpr int dense_below_cameras = 32;
// Observations from which bundle_adjust splits its work over threads: a local window (a few
// hundred to a thousand) would spend more on starting threads than it saves.
inline constexpr std::size_t parallel_min_observations = 8192;

/// Huber weight for a squared residual norm (pixels²) and the robust cost it contributes.
inline void huber(double squared, double threshold, double& weight, double& cost) {
  const double t2 = threshold * threshold;
  if (squared <= t2) {
    weight = 1.0;
    cost = squared;
  } else {
    const double norm = std::sqrt(squared);
    weight = threshold / norm;
    cost = 2.0 * threshold * norm - t2;
  }
}

/// The reduced camera system's pattern for the linear solver: the upper triangle in compressed
/// columns, block (ci, cj) of `pairs` (sorted, ci ≥ cj) in the columns of ci and the rows of cj.
/// value_at[b][6r + c] is where entry (r, c) of block b sits among the values.
inline SparseSymmetric reduced_pattern(const std::vector<std::pair<int, int>>& pairs, int dim,
                                       std::vector<std::array<int, 36>>& value_at) {
  SparseSymmetric reduced;
  reduced.n = dim;
  reduced.col_ptr.assign(1, 0);
  value_at.assign(pairs.size(), {});
  for (std::size_t first = 0; first < pairs.size();) {
    std::size_t last = first;
    while (last < pairs.size() && pairs[last].first == pairs[first].first) ++last;
    for (int r = 0; r < 6; ++r) {
      for (std::size_t b = first; b < last; ++b)
        for (int c = 0; c < 6; ++c) {
          value_at[b][6 * r + c] = static_cast<int>(reduced.row_index.size());
          reduced.row_index.push_back(6 * pairs[b].second + c);
        }
      reduced.col_ptr.push_back(static_cast<int>(reduced.row_index.size()));
    }
    first = last;
  }
  reduced.values.assign(reduced.row_index.size(), 0.0);
  return reduced;
}

}  // namespace detail

/// Throws invalid_argument unless every observation names an existing camera and point and
/// its normalized coordinates are finite.
inline void check_bundle_observations(std::size_t cameras, std::size_t points,
                                      std::span<const BundleObservation> observations) {
  for (const BundleObservation& o : observations)
    if (o.camera >= cameras || o.point >= points || !o.normalized.allFinite())
      throw Error(ErrorKind::invalid_argument, "bundle_adjust: observation out of range or not finite");
}

/// Refines `poses` (those not `fixed`) and `points` (world frame) to minimize the robust
/// reprojection error of `observations`. Points behind a camera contribute no residual.
inline BundleReport bundle_adjust(std::span<SE3> poses, std::span<const char> fixed,
                                  std::span<Vector3> points,
                                  std::span<const BundleObservation> observations,
                                  const BundleOptions& options = {}) {
  options.validate();
  if (fixed.size() != poses.size())
    throw Error(ErrorKind::invalid_argument, "bundle_adjust: one fixed flag per pose");
  check_bundle_observations(poses.size(), points.size(), observations);

  // Free cameras get consecutive blocks of the reduced system.
  std::vector<int> block(poses.size(), -1);
  int free_cameras = 0;
  for (std::size_t c = 0; c < poses.size(); ++c)
    if (!fixed[c]) block[c] = free_cameras++;
  const int dim = 6 * free_cameras;

  using Matrix36 = Eigen::Matrix<double, 3, 6>;
  using Matrix26 = Eigen::Matrix<double, 2, 6>;
  using Matrix23 = Eigen::Matrix<double, 2, 3>;

  const double focal = options.focal;
  auto residual = [&](const SE3& pose, const Vector3& point, const Vector2& measured,
                      Vector3& in_camera) {
    in_camera = pose.inverse() * point;
    return Vector2(focal * (in_camera.x() / in_camera.z() - measured.x()),
                   focal * (in_camera.y() / in_camera.z() - measured.y()));
  };
  constexpr double min_depth = 1e-6;
  const int threads = observations.size() >= detail::parallel_min_observations
                          ? resolve_thread_count(options.threads)
                          : 1;
  // Every observation of each point (fixed cameras too), in input order; and of each free
  // camera. Sums over either follow that order, so they do not depend on the split.
  std::vector<std::size_t> point_start(points.size() + 1, 0), camera_start(static_cast<std::size_t>(free_cameras) + 1, 0);
  for (const BundleObservation& o : observations) {
    ++point_start[o.point + 1];
    if (block[o.camera] >= 0) ++camera_start[static_cast<std::size_t>(block[o.camera]) + 1];
  }
  for (std::size_t p = 0; p < points.size(); ++p) point_start[p + 1] += point_start[p];
  for (std::size_t c = 0; c < static_cast<std::size_t>(free_cameras); ++c) camera_start[c + 1] += camera_start[c];
  std::vector<std::size_t> of_point(observations.size()), of_camera(camera_start.back());
  {
    std::vector<std::size_t> next_p(point_start.begin(), point_start.end() - 1);
    std::vector<std::size_t> next_c(camera_start.begin(), camera_start.end() - 1);
    for (std::size_t k = 0; k < observations.size(); ++k) {
      of_point[next_p[observations[k].point]++] = k;
      const int cb = block[observations[k].camera];
      if (cb >= 0) of_camera[next_c[static_cast<std::size_t>(cb)]++] = k;
    }
  }
  // Points in ranges of about equal observation counts.
  const std::vector<std::size_t>& point_weight = point_start;

  std::vector<double> observation_cost(observations.size());
  auto total_cost = [&](std::span<const SE3> xs, std::span<const Vector3> ps) {
    parallel_for(
        points.size(), threads,
        [&](std::size_t begin, std::size_t end) {
          for (std::size_t p = begin; p < end; ++p)
            for (std::size_t at = point_start[p]; at < point_start[p + 1]; ++at) {
              const std::size_t k = of_point[at];
              const BundleObservation& o = observations[k];
              Vector3 pc;
              const Vector2 r = residual(xs[o.camera], ps[o.point], o.normalized, pc);
              double w = 0.0, c = 0.0;
              if (pc.z() > min_depth) detail::huber(r.squaredNorm(), options.huber_px, w, c);
              observation_cost[k] = c;
            }
        },
        point_weight);
    double cost = 0.0;
    for (double c : observation_cost) cost += c;
    return cost;
  };

  BundleReport report;
  report.initial_cost = total_cost(poses, points);
  double cost = report.initial_cost;
  double lambda = options.initial_lambda;

  std::vector<Matrix6> h_cc(static_cast<std::size_t>(free_cameras));
  Eigen::VectorXd b_c(dim);
  std::vector<Matrix3> h_pp(points.size());
  std::vector<Vector3> b_p(points.size());
  // Camera–point coupling blocks, one per observation (points see few cameras), and each
  // observation's camera Jacobian, weight and residual for its camera's blocks.
  std::vector<Matrix36> h_pc(observations.size());
  std::vector<Matrix26> j_camera_of(observations.size());
  std::vector<Vector2> residual_of(observations.size());
  std::vector<double> weight_of(observations.size());
  std::vector<SE3> trial_poses(poses.begin(), poses.end());
  std::vector<Vector3> trial_points(points.begin(), points.end());
  std::vector<Vector3> point_step(points.size());
  std::vector<Matrix3> h_pp_inverse(points.size());
  std::vector<char> point_used(points.size(), 0);
  // The observations of each point by a free camera, for the Schur complement.
  std::vector<std::vector<std::size_t>> by_point(points.size());
  for (std::size_t k = 0; k < observations.size(); ++k)
    if (block[observations[k].camera] >= 0) by_point[observations[k].point].push_back(k);
  // The reduced system's 6×6 blocks (ci ≥ cj: its lower triangle): the diagonal and every pair
  // of free cameras that share a point, sorted; per point, the block of each pair of its
  // observations.
  std::vector<std::pair<int, int>> pairs;
  for (int c = 0; c < free_cameras; ++c) pairs.emplace_back(c, c);
  for (const auto& views : by_point)
    for (std::size_t i : views)
      for (std::size_t j : views) {
        const int ci = block[observations[i].camera], cj = block[observations[j].camera];
        if (ci > cj) pairs.emplace_back(ci, cj);
      }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  const auto block_of = [&](int ci, int cj) {
    const std::pair<int, int> key = ci >= cj ? std::pair(ci, cj) : std::pair(cj, ci);
    return static_cast<std::size_t>(std::lower_bound(pairs.begin(), pairs.end(), key) - pairs.begin());
  };
  std::vector<std::vector<std::size_t>> pair_block(points.size());
  // Schur work per free camera (the blocks its observations update), to split cameras evenly.
  std::vector<std::size_t> schur_weight(static_cast<std::size_t>(free_cameras) + 1, 0);
  for (std::size_t p = 0; p < points.size(); ++p)
    for (std::size_t i : by_point[p]) {
      const int ci = block[observations[i].camera];
      for (std::size_t j : by_point[p]) {
        const int cj = block[observations[j].camera];
        pair_block[p].push_back(block_of(ci, cj));
        if (cj <= ci) ++schur_weight[static_cast<std::size_t>(ci) + 1];
      }
    }
  for (std::size_t c = 0; c < static_cast<std::size_t>(free_cameras); ++c) schur_weight[c + 1] += schur_weight[c];
  std::vector<Matrix6> reduced_blocks(pairs.size());
  // (c, c) sorts last among the pairs of column block c.
  std::vector<std::size_t> diagonal_block(static_cast<std::size_t>(free_cameras));
  for (std::size_t b = 0; b < pairs.size(); ++b)
    if (pairs[b].first == pairs[b].second) diagonal_block[static_cast<std::size_t>(pairs[b].first)] = b;
  // A window of a few cameras is solved densely (no pattern, no analysis to pay for), a map sparse.
  const bool dense = free_cameras > 0 && free_cameras <= detail::dense_below_cameras;
  SparseSymmetric reduced;
  std::vector<std::array<int, 36>> value_at;
  CholmodSupernodal linear;
  if (dim > 0 && !dense) {
    reduced = detail::reduced_pattern(pairs, dim, value_at);
    linear.analyze(reduced);
  }

  // Per point: its blocks and each observation's Jacobian products, in observation order.
  const auto linearize_points = [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      h_pp[p].setZero();
      b_p[p].setZero();
      for (std::size_t at = point_start[p]; at < point_start[p + 1]; ++at) {
        const std::size_t k = of_point[at];
        const BundleObservation& o = observations[k];
        h_pc[k].setZero();
        weight_of[k] = 0.0;
        Vector3 pc;
        const Vector2 r = residual(poses[o.camera], points[o.point], o.normalized, pc);
        if (!(pc.z() > min_depth)) continue;
        double w, c;
        detail::huber(r.squaredNorm(), options.huber_px, w, c);
        const double iz = 1.0 / pc.z();
        Matrix23 d_proj;
        d_proj << iz, 0.0, -pc.x() * iz * iz, 0.0, iz, -pc.y() * iz * iz;
        d_proj *= focal;
        const Matrix23 j_point = d_proj * poses[o.camera].rotation_matrix().transpose();
        h_pp[p] += w * j_point.transpose() * j_point;
        b_p[p] -= w * j_point.transpose() * r;
        if (block[o.camera] < 0) continue;
        Matrix36 d_camera;
        d_camera.leftCols<3>() = -Matrix3::Identity();
        d_camera.rightCols<3>() = SO3::hat(pc);
        const Matrix26 j_camera = d_proj * d_camera;
        j_camera_of[k] = j_camera;
        residual_of[k] = r;
        weight_of[k] = w;
        h_pc[k] = w * j_point.transpose() * j_camera;
      }
    }
  };
  const auto accumulate_cameras = [&](std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c) {
      h_cc[c].setZero();
      auto g = b_c.segment<6>(6 * static_cast<Eigen::Index>(c));
      g.setZero();
      for (std::size_t at = camera_start[c]; at < camera_start[c + 1]; ++at) {
        const std::size_t k = of_camera[at];
        if (weight_of[k] == 0.0) continue;  // behind the camera
        const double w = weight_of[k];
        h_cc[c] += w * j_camera_of[k].transpose() * j_camera_of[k];
        g -= w * j_camera_of[k].transpose() * residual_of[k];
      }
    }
  };
  // Damped point blocks, inverted once per attempt.
  const auto invert_points = [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      Matrix3 damped = h_pp[p];
      damped.diagonal() *= 1.0 + lambda;
      damped.diagonal().array() += 1e-12;
      point_used[p] = 0;
      if (damped.trace() <= 1e-10) continue;
      Eigen::LDLT<Matrix3> ldlt(damped);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) continue;
      h_pp_inverse[p] = ldlt.solve(Matrix3::Identity());
      point_used[p] = 1;
    }
  };
  Eigen::VectorXd rhs(dim);
  // Σ over points of H_cp H_pp⁻¹ H_pc, pairing the observations of each point, for the
  // free cameras in [begin, end): each block (ci, cj ≤ ci) and rhs segment ci is summed over
  // the points in order by the one range that holds ci.
  const auto schur_cameras = [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = 0; p < points.size(); ++p) {
      if (!point_used[p]) continue;
      std::size_t k = 0;
      for (std::size_t i : by_point[p]) {
        const int ci = block[observations[i].camera];
        if (static_cast<std::size_t>(ci) < begin || static_cast<std::size_t>(ci) >= end) {
          k += by_point[p].size();
          continue;
        }
        const Eigen::Matrix<double, 6, 3> left = h_pc[i].transpose() * h_pp_inverse[p];
        rhs.segment<6>(6 * ci) -= left * b_p[p];
        for (std::size_t j : by_point[p]) {
          const std::size_t b = pair_block[p][k++];
          if (block[observations[j].camera] <= ci) reduced_blocks[b] -= left * h_pc[j];
        }
      }
    }
  };
  Eigen::VectorXd camera_step = Eigen::VectorXd::Zero(dim);
  const auto step_points = [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      if (!point_used[p]) {
        point_step[p].setZero();
        continue;
      }
      Vector3 g = b_p[p];
      for (std::size_t i : by_point[p])
        g -= h_pc[i] * camera_step.segment<6>(6 * block[observations[i].camera]);
      point_step[p] = h_pp_inverse[p] * g;
    }
  };

  bool converged = false;
  for (int iteration = 0; iteration < options.max_iterations && !converged; ++iteration) {
    parallel_for(points.size(), threads, linearize_points, point_weight);
    parallel_for(static_cast<std::size_t>(free_cameras), threads, accumulate_cameras);

    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      parallel_for(points.size(), threads, invert_points, point_weight);
      for (Matrix6& m : reduced_blocks) m.setZero();
      for (std::size_t c = 0; c < h_cc.size(); ++c) {
        Matrix6& d = reduced_blocks[diagonal_block[c]];
        d = h_cc[c];
        d.diagonal() *= 1.0 + lambda;
        d.diagonal().array() += 1e-9;
      }
      rhs = b_c;
      parallel_for(static_cast<std::size_t>(free_cameras), threads, schur_cameras, schur_weight);
      camera_step.setZero();
      if (dense) {
        Eigen::MatrixXd lower = Eigen::MatrixXd::Zero(dim, dim);
        for (std::size_t b = 0; b < pairs.size(); ++b)
          lower.block<6, 6>(6 * pairs[b].first, 6 * pairs[b].second) = reduced_blocks[b];
        const Eigen::LDLT<Eigen::MatrixXd> ldlt(lower);  // reads the lower triangle only
        if (ldlt.info() != Eigen::Success) {
          lambda *= 10.0;
          continue;
        }
        camera_step = ldlt.solve(rhs);
      } else if (dim > 0) {
        for (std::size_t b = 0; b < pairs.size(); ++b)
          for (int e = 0; e < 36; ++e) reduced.values[static_cast<std::size_t>(value_at[b][e])] = reduced_blocks[b](e / 6, e % 6);
        if (!linear.factorize(reduced)) {
          lambda *= 10.0;
          continue;
        }
        linear.solve(rhs, camera_step);
        if (!camera_step.allFinite()) {
          lambda *= 10.0;
          continue;
        }
      }
      parallel_for(points.size(), threads, step_points, point_weight);
      for (std::size_t c = 0; c < poses.size(); ++c)
        trial_poses[c] = block[c] < 0 ? poses[c]
                                      : poses[c] * SE3::exp(camera_step.segment<6>(6 * block[c]));
      for (std::size_t p = 0; p < points.size(); ++p) trial_points[p] = points[p] + point_step[p];
      const double trial_cost = total_cost(trial_poses, trial_points);
      if (std::isfinite(trial_cost) && trial_cost < cost) {
        const double decrease = (cost - trial_cost) / std::max(cost, 1e-300);
        std::copy(trial_poses.begin(), trial_poses.end(), poses.begin());
        std::copy(trial_points.begin(), trial_points.end(), points.begin());
        cost = trial_cost;
        lambda = std::max(lambda * 0.3, 1e-12);
        improved = true;
        converged = decrease < options.min_relative_decrease;
      } else {
        lambda *= 10.0;
      }
    }
    ++report.iterations;
    if (!improved) break;
  }
  report.final_cost = cost;
  report.inlier.assign(observations.size(), false);
  const double outlier2 = options.outlier_px * options.outlier_px;
  for (std::size_t k = 0; k < observations.size(); ++k) {
    const BundleObservation& o = observations[k];
    Vector3 pc;
    const Vector2 r = residual(poses[o.camera], points[o.point], o.normalized, pc);
    report.inlier[k] = pc.z() > min_depth && r.squaredNorm() <= outlier2;
    report.outliers += report.inlier[k] ? 0 : 1;
  }
  return report;
}

}  // namespace subslam
