#pragma once
// Wrong loop closures for testing robust back-ends, made the way Vertigo's dataset script makes
// them (Sünderhauf & Protzel, IROS 2012): `random` joins two vertices anywhere, `local` two at
// most `local_span` ids apart, `group` adds count / group_size groups of group_size
// consecutive loops (from + j → to + j) sharing one measurement, so that each group is
// consistent in itself. Measurements: a random rotation (yaw only when planar) and a
// translation up to the graph's largest odometry step per axis. Information: the first loop
// edge's, else the first edge's. Used by subslam_add_outliers and subslam_solver_bench.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/graph/pose_graph.hpp"

namespace subslam {

enum class OutlierMode { random, local, group };

struct OutlierOptions {
  OutlierMode mode = OutlierMode::random;
  std::size_t count = 0;
  std::size_t group_size = 10;
  std::size_t local_span = 50;  // capped at vertices − 1
  std::uint64_t seed = 1;
  bool planar = false;  // yaw-only rotations and no z translation (2D files)
};

/// Appends `options.count` wrong loops (EdgeKind::loop, no switch) to `graph`; returns their
/// edge ids. Deterministic in the seed. Needs at least 4 vertices.
inline std::vector<EdgeId> add_outlier_loops(PoseGraph& graph, const OutlierOptions& options) {
  const auto n = static_cast<long>(graph.vertex_count());
  if (n < 4) throw Error(ErrorKind::invalid_argument, "add_outlier_loops: fewer than 4 vertices");
  if (options.group_size < 1) throw Error(ErrorKind::invalid_argument, "add_outlier_loops: group_size < 1");
  long span = static_cast<long>(std::min<std::size_t>(options.local_span, static_cast<std::size_t>(n - 1)));
  const long group = static_cast<long>(options.group_size);
  if (options.mode == OutlierMode::group && group + 2 >= n)
    throw Error(ErrorKind::invalid_argument, "add_outlier_loops: groups too large for the graph");
  if (options.mode == OutlierMode::local && span < 2) span = 2;
  double step = 0.0;
  Matrix6 information = graph.edge_count() ? graph.edge(0).information : Matrix6::Identity();
  bool have_loop_info = false;
  for (const Edge& e : graph.edges()) {
    if (e.kind == EdgeKind::tracking)
      step = std::max(step, e.measurement.translation().cwiseAbs().maxCoeff());
    else if (!have_loop_info) {
      information = e.information;
      have_loop_info = true;
    }
  }
  if (!(step > 0.0)) step = 1.0;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<long> any(0, n - 1);
  const auto random_measurement = [&]() {
    const Vector3 t(step * unit(rng), step * unit(rng), options.planar ? 0.0 : step * unit(rng));
    if (options.planar) return SE3(SO3::exp(Vector3(0, 0, std::numbers::pi * unit(rng))), t);
    Eigen::Quaterniond q(unit(rng), unit(rng), unit(rng), unit(rng));
    while (q.norm() < 1e-3) q = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng));
    return SE3(q.normalized(), t);
  };
  std::vector<EdgeId> added;
  const auto add = [&](long from, long to, const SE3& z) {
    added.push_back(graph.add_edge(EdgeKind::loop, static_cast<VertexId>(from), static_cast<VertexId>(to), z,
                                   information));
  };
  const long count = static_cast<long>(options.count);
  long made = 0;
  while (made < count) {
    if (options.mode == OutlierMode::group) {
      const long k = std::min(group, count - made);
      const long from = std::uniform_int_distribution<long>(0, n - 1 - k)(rng);
      const long to = std::uniform_int_distribution<long>(0, n - 1 - k)(rng);
      if (std::abs(to - from) <= k + 1) continue;
      const SE3 z = random_measurement();
      for (long j = 0; j < k; ++j) add(from + j, to + j, z);
      made += k;
    } else {
      const long from = any(rng);
      const long to = options.mode == OutlierMode::random
                          ? any(rng)
                          : from + std::uniform_int_distribution<long>(-span, span)(rng);
      if (to < 0 || to >= n || std::abs(to - from) <= 1) continue;
      add(from, to, random_measurement());
      ++made;
    }
  }
  return added;
}

}  // namespace subslam
