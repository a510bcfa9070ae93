#pragma once
// Scale drift along monocular tracking chains, measured by loop closures and spread over the
// chain.
//
// A loop inside one merged component sees the same points at the old keyframe's scale and at the
// scale the chain has reached; their ratio f is the drift in between. SE(3) edges carry lengths,
// so a graph of them cannot absorb f and the loop's switch turns it off. Instead the log-scale
// correction σ of every vertex of the component comes from one small linear least-squares
// problem: each tracking edge asks σ_to = σ_from, each switched-on loop already in the graph asks
// the same `loop_weight` times as firmly (its two ends agree already), the new loop asks
// σ_to − σ_from = log f as firmly as that, and the component's oldest vertex keeps σ = 0. Edges
// weigh in proportion to their translation information (a loop whose length was unknown holds
// no scale; a standard edge, diag(1,1,1) in translation, weighs 1). The
// drift spreads over the stretch of chain that no earlier loop holds, as a Sim(3) pose graph
// would spread it (Strasdat, Montiel and Davison, RSS 2010), with one unknown per vertex.

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/graph/pose_graph.hpp"

namespace subslam {

/// The loop that measured the drift: lengths at `to` times exp(log_factor) are lengths at
/// `from`'s scale.
struct ScaleDriftLoop {
  VertexId from = invalid_id<VertexId>;
  VertexId to = invalid_id<VertexId>;
  double log_factor = 0.0;
};

struct ScaleDriftCorrection {
  /// exp(σ) per vertex id, 1 outside the component: multiplying the lengths around vertex v by
  /// factor[v] makes the loop's two ends agree.
  std::vector<double> factor;
  VertexId anchor = invalid_id<VertexId>;  ///< the component's oldest vertex, factor 1
};

/// `components[v]` labels vertex v's component (tracking edges and switched-on loops).
inline ScaleDriftCorrection solve_scale_drift(const PoseGraph& graph,
                                             std::span<const std::size_t> components,
                                             const ScaleDriftLoop& loop, double loop_weight,
                                             double switch_off_threshold) {
  if (loop.from >= components.size() || loop.to >= components.size() ||
      components[loop.from] != components[loop.to])
    throw Error(ErrorKind::invalid_argument,
                "solve_scale_drift: the loop's vertices must lie in one component");
  const std::size_t component = components[loop.from];
  constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> local(components.size(), none);
  std::vector<VertexId> members;
  for (VertexId v = 0; v < components.size(); ++v)
    if (components[v] == component) {
      local[v] = members.size();
      members.push_back(v);
    }

  const auto n = static_cast<Eigen::Index>(members.size());
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  auto add_difference = [&](VertexId from, VertexId to, double weight, double target) {
    const auto i = static_cast<Eigen::Index>(local[from]);
    const auto j = static_cast<Eigen::Index>(local[to]);
    entries.emplace_back(i, i, weight);
    entries.emplace_back(j, j, weight);
    entries.emplace_back(i, j, -weight);
    entries.emplace_back(j, i, -weight);
    rhs[i] -= weight * target;
    rhs[j] += weight * target;
  };
  for (const Edge& e : graph.edges()) {
    if (local[e.from] == none || local[e.to] == none) continue;
    if (e.kind == EdgeKind::loop && e.switch_ && e.switch_->value < switch_off_threshold) continue;
    const double holds_scale = e.information.topLeftCorner<3, 3>().trace() / 3.0;
    add_difference(e.from, e.to, (e.kind == EdgeKind::loop ? loop_weight : 1.0) * holds_scale, 0.0);
  }
  add_difference(loop.from, loop.to, loop_weight, loop.log_factor);
  // The oldest vertex holds the gauge; a tiny diagonal keeps vertices that only a switched-off
  // loop joined from making the system singular.
  entries.emplace_back(0, 0, 1e6 * (1.0 + loop_weight));
  for (Eigen::Index i = 0; i < n; ++i) entries.emplace_back(i, i, 1e-9);

  Eigen::SparseMatrix<double> normal(n, n);
  normal.setFromTriplets(entries.begin(), entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  ScaleDriftCorrection correction{std::vector<double>(components.size(), 1.0), members.front()};
  if (solver.info() != Eigen::Success) return correction;
  const Eigen::VectorXd solution = solver.solve(rhs);
  if (solver.info() != Eigen::Success || !solution.allFinite()) return correction;
  for (std::size_t k = 0; k < members.size(); ++k)
    correction.factor[members[k]] = std::exp(solution[static_cast<Eigen::Index>(k)]);
  return correction;
}

}  // namespace subslam
