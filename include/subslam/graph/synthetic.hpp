#pragma once
// Synthetic pose graphs with known ground truth, for tests, demos and scaling benchmarks.
//
// `sphere`: poses on rings of a sphere (like sphere2500: rings × poses per ring), odometry along
// the rings and from ring to ring, a loop from every pose to the same longitude on the previous
// ring. `grid`: a walk over a square lattice in the plane (boustrophedon rows), odometry along
// the walk, a loop to each lattice neighbour visited earlier. Both are surface-like graphs, so
// sparse Cholesky fill grows near n·log n. Measurements are the true relative poses times
// Exp(noise), noise ~ N(0, σ²) per tangent coordinate; the information is diag(1/σ_t², 1/σ_r²)
// in Log units. Initial values: the first vertex at its true pose (fixed), every other one
// composed from the noisy odometry — as in the public benchmark files.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/graph/pose_graph.hpp"

namespace subslam {

enum class SyntheticShape { sphere, grid };

struct SyntheticOptions {
  SyntheticShape shape = SyntheticShape::sphere;
  std::size_t vertices = 2500;  // rounded down to a whole number of rings / rows (≥ 4)
  double translation_sigma = 0.05;
  double rotation_sigma = 0.01;
  /// Length of one odometry step (the sphere's radius and the grid's spacing follow from it).
  double step = 1.0;
  std::uint64_t seed = 1;

  void validate() const {
    if (vertices < 16)
      throw Error(ErrorKind::invalid_argument, "SyntheticOptions: need at least 16 vertices");
    if (!(translation_sigma > 0.0) || !(rotation_sigma > 0.0) || !std::isfinite(translation_sigma) ||
        !std::isfinite(rotation_sigma))
      throw Error(ErrorKind::invalid_argument, "SyntheticOptions: sigmas must be positive");
    if (!(step > 0.0) || !std::isfinite(step))
      throw Error(ErrorKind::invalid_argument, "SyntheticOptions: step must be positive");
  }
};

struct SyntheticGraph {
  PoseGraph graph;         // noisy measurements, odometry initial values, vertex 0 fixed
  std::vector<SE3> truth;  // the true pose of every vertex
};

inline SyntheticGraph make_synthetic_graph(const SyntheticOptions& options) {
  options.validate();
  const auto side = static_cast<std::size_t>(std::floor(std::sqrt(static_cast<double>(options.vertices))));
  const std::size_t rows = side;
  const std::size_t cols = options.vertices / side;
  const std::size_t n = rows * cols;
  SyntheticGraph out;
  out.truth.resize(n);
  std::vector<std::size_t> index(n);  // lattice cell (row·cols + col) -> vertex id
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < cols; ++c) {
      const std::size_t k = r * cols + c;
      SE3 pose;
      if (options.shape == SyntheticShape::sphere) {
        // Ring r at latitude from pole to pole, pose c around it, heading along the ring.
        const double radius = options.step * static_cast<double>(cols) / (2.0 * M_PI);
        const double lat = M_PI * (static_cast<double>(r) + 0.5) / static_cast<double>(rows) - M_PI / 2;
        const double lon = 2.0 * M_PI * static_cast<double>(c) / static_cast<double>(cols);
        const Vector3 p(radius * std::cos(lat) * std::cos(lon), radius * std::cos(lat) * std::sin(lon),
                        radius * std::sin(lat));
        const Vector3 x(-std::sin(lon), std::cos(lon), 0.0);  // east
        const Vector3 z = p.normalized();                     // outward
        Matrix3 rot;
        rot.col(0) = x;
        rot.col(1) = z.cross(x);
        rot.col(2) = z;
        pose = SE3(rot, p);
        index[k] = k;
      } else {
        // Boustrophedon: even rows left to right, odd rows right to left.
        const std::size_t col = r % 2 == 0 ? c : cols - 1 - c;
        const double yaw = r % 2 == 0 ? 0.0 : M_PI;
        pose = SE3(SO3::exp(Vector3(0, 0, yaw)),
                   Vector3(options.step * static_cast<double>(col), options.step * static_cast<double>(r), 0.0));
        index[r * cols + col] = k;
      }
      out.truth[k] = pose;
    }
  }
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix6 information = Matrix6::Zero();
  information.diagonal().head<3>().setConstant(1.0 / (options.translation_sigma * options.translation_sigma));
  information.diagonal().tail<3>().setConstant(1.0 / (options.rotation_sigma * options.rotation_sigma));
  const auto measure = [&](std::size_t a, std::size_t b) {
    Vector6 xi;
    for (int k = 0; k < 3; ++k) xi[k] = options.translation_sigma * normal(rng);
    for (int k = 3; k < 6; ++k) xi[k] = options.rotation_sigma * normal(rng);
    return out.truth[a].between(out.truth[b]) * SE3::exp(xi);
  };
  std::vector<SE3> odometry(n);
  for (std::size_t k = 0; k + 1 < n; ++k) odometry[k] = measure(k, k + 1);
  PoseGraph& g = out.graph;
  const SubmapId s = g.new_submap();
  SE3 pose = out.truth[0];
  for (std::size_t k = 0; k < n; ++k) {
    g.add_vertex(pose, s, k == 0);
    if (k + 1 < n) pose = pose * odometry[k];
  }
  for (std::size_t k = 0; k + 1 < n; ++k)
    g.add_edge(EdgeKind::tracking, k, k + 1, odometry[k], information);
  for (std::size_t r = 1; r < rows; ++r) {
    for (std::size_t c = 0; c < cols; ++c) {
      const std::size_t a = index[(r - 1) * cols + c];
      const std::size_t b = index[r * cols + c];
      if (a + 1 == b || b + 1 == a) continue;  // already joined by odometry
      g.add_edge(EdgeKind::loop, std::min(a, b), std::max(a, b), measure(std::min(a, b), std::max(a, b)),
                 information);
    }
  }
  return out;
}

}  // namespace subslam
