#pragma once
// Chordal-relaxation initialization (Carlone, Tron, Daniilidis & Dellaert, ICRA 2015): first the
// rotations, by linear least squares on ‖R_j − R_i·Z_R‖²_F without the orthogonality
// constraint, then projected onto SO(3); then the translations, by linear least squares on
// t_j − t_i − R_i·t_Z with the rotations held. Gauss–Newton from there avoids the local minima
// it falls into from odometry (torus3D, sphere_bignoise, cubicle).
//
// The rows of the rotations decouple (row k of R_j equals row k of R_i times Z_R), so the
// rotation problem is one 3n×3n system with three right-hand sides, and the translation problem
// one n×n Laplacian with three. Weights: the mean diagonal of the rotation (translation) block
// of the information, times ψ(s)² of a switch. Fixed vertices keep their poses; a component
// without one keeps the pose of its lowest-id vertex.

#include <Eigen/SparseCore>
#include <chrono>
#include <cstddef>
#include <string>
#include <vector>

#include "subslam/core/disjoint_sets.hpp"
#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/so3.hpp"
#include "subslam/graph/pose_graph.hpp"
#include "subslam/solver/cholmod_supernodal.hpp"
#include "subslam/solver/linear_solver.hpp"

namespace subslam {

struct ChordalOptions {
  /// Also re-estimate translations (false: keep them, set rotations only).
  bool translations = true;
  void validate() const {}
};

struct ChordalReport {
  std::size_t vertices = 0;  // vertices that were re-estimated
  double seconds = 0.0;
};

namespace detail {

// Solves the symmetric positive definite system given by `triplets` (both triangles or the upper
// one; entries below the diagonal are dropped) for every column of `rhs`.
template <LinearSolver Linear>
Eigen::MatrixXd solve_spd(int n, const std::vector<Eigen::Triplet<double>>& triplets,
                          const Eigen::MatrixXd& rhs, const char* what) {
  Eigen::SparseMatrix<double, Eigen::ColMajor, int> m(n, n);
  std::vector<Eigen::Triplet<double>> upper;
  upper.reserve(triplets.size());
  for (const auto& t : triplets)
    if (t.row() <= t.col()) upper.push_back(t);
  m.setFromTriplets(upper.begin(), upper.end());
  m.makeCompressed();
  SparseSymmetric a;
  a.n = n;
  a.col_ptr.assign(m.outerIndexPtr(), m.outerIndexPtr() + n + 1);
  a.row_index.assign(m.innerIndexPtr(), m.innerIndexPtr() + m.nonZeros());
  a.values.assign(m.valuePtr(), m.valuePtr() + m.nonZeros());
  Linear linear;
  linear.analyze(a);
  if (!linear.factorize(a))
    throw Error(ErrorKind::numeric, std::string("chordal_initialization: ") + what +
                                        " system is not positive definite");
  Eigen::MatrixXd x(n, rhs.cols());
  Eigen::VectorXd b, col;
  for (Eigen::Index k = 0; k < rhs.cols(); ++k) {
    b = rhs.col(k);
    linear.solve(b, col);
    x.col(k) = col;
  }
  return x;
}

}  // namespace detail

/// Replaces the poses of the graph's free vertices by the chordal estimate, solving its two
/// linear systems with the `Linear` policy. Throws Error(numeric) when a system is singular.
template <LinearSolver Linear = CholmodSupernodal>
ChordalReport chordal_initialization(PoseGraph& graph, const ChordalOptions& options = {}) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const auto vertices = graph.vertices();
  const auto edges = graph.edges();
  const std::size_t n_all = vertices.size();

  // Anchors: fixed vertices, and the lowest-id vertex of every component without one; components
  // over the edges of non-zero weight (a loop switched to 0 joins nothing).
  DisjointSets<VertexId> sets(n_all);
  std::vector<char> used(n_all, 0);
  for (const Edge& e : edges) {
    if (!vertices[e.from].active || !vertices[e.to].active) continue;
    used[e.from] = used[e.to] = 1;
    if (e.weight() > 0.0) sets.unite(e.from, e.to);
  }
  std::vector<char> anchored(n_all, 0), known(n_all, 0);
  for (const Vertex& v : vertices)
    if (used[v.id] && v.fixed) anchored[sets.find(v.id)] = known[v.id] = 1;
  std::vector<int> index(n_all, -1);
  int n = 0;
  for (const Vertex& v : vertices) {
    if (!used[v.id] || known[v.id]) continue;
    const VertexId root = sets.find(v.id);
    if (!anchored[root]) {
      anchored[root] = known[v.id] = 1;
      continue;
    }
    index[v.id] = n++;
  }
  ChordalReport report;
  report.vertices = static_cast<std::size_t>(n);
  if (n == 0) return report;

  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> triplets;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(3 * n, 3);
  const auto weights = [](const Edge& e, double& rotation, double& translation) {
    const double psi = e.weight();
    rotation = psi * psi * e.information.bottomRightCorner<3, 3>().trace() / 3.0;
    translation = psi * psi * e.information.topLeftCorner<3, 3>().trace() / 3.0;
  };

  // Rotations: unknown u_i = (row k of R_i)ᵀ, residual u_j − Zᵀ·u_i, for k = 0, 1, 2 at once.
  triplets.reserve(edges.size() * 24);
  for (const Edge& e : edges) {
    if (!vertices[e.from].active || !vertices[e.to].active) continue;
    double kr, kt;
    weights(e, kr, kt);
    if (kr <= 0.0) continue;
    const Matrix3 z = e.measurement.rotation_matrix();
    const int i = index[e.from], j = index[e.to];
    if (i >= 0)
      for (int a = 0; a < 3; ++a) triplets.emplace_back(3 * i + a, 3 * i + a, kr);
    if (j >= 0)
      for (int a = 0; a < 3; ++a) triplets.emplace_back(3 * j + a, 3 * j + a, kr);
    if (i >= 0 && j >= 0) {
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          triplets.emplace_back(3 * i + a, 3 * j + b, -kr * z(a, b));
          triplets.emplace_back(3 * j + b, 3 * i + a, -kr * z(a, b));
        }
    } else if (i < 0 && j >= 0) {
      const Matrix3 ri = vertices[e.from].pose.rotation_matrix();
      rhs.middleRows<3>(3 * j) += kr * z.transpose() * ri.transpose();
    } else if (i >= 0 && j < 0) {
      const Matrix3 rj = vertices[e.to].pose.rotation_matrix();
      rhs.middleRows<3>(3 * i) += kr * z * rj.transpose();
    }
  }
  const Eigen::MatrixXd u = detail::solve_spd<Linear>(3 * n, triplets, rhs, "rotation");
  std::vector<SO3> rotations(n_all);
  for (const Vertex& v : vertices) {
    rotations[v.id] = v.pose.so3();
    if (index[v.id] >= 0)
      rotations[v.id] = SO3::from_matrix(u.middleRows<3>(3 * index[v.id]).transpose());
  }

  std::vector<Vector3> translations(n_all);
  for (const Vertex& v : vertices) translations[v.id] = v.pose.translation();
  if (options.translations) {
    triplets.clear();
    Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, 3);
    for (const Edge& e : edges) {
      if (!vertices[e.from].active || !vertices[e.to].active) continue;
      double kr, kt;
      weights(e, kr, kt);
      if (kt <= 0.0) continue;
      const Vector3 d = rotations[e.from] * e.measurement.translation();
      const int i = index[e.from], j = index[e.to];
      if (i >= 0) triplets.emplace_back(i, i, kt);
      if (j >= 0) triplets.emplace_back(j, j, kt);
      if (i >= 0 && j >= 0) {
        triplets.emplace_back(i, j, -kt);
        triplets.emplace_back(j, i, -kt);
        b.row(i) -= kt * d.transpose();
        b.row(j) += kt * d.transpose();
      } else if (j >= 0) {
        b.row(j) += kt * (translations[e.from] + d).transpose();
      } else if (i >= 0) {
        b.row(i) += kt * (translations[e.to] - d).transpose();
      }
    }
    const Eigen::MatrixXd t = detail::solve_spd<Linear>(n, triplets, b, "translation");
    for (const Vertex& v : vertices)
      if (index[v.id] >= 0) translations[v.id] = t.row(index[v.id]).transpose();
  }
  for (const Vertex& v : vertices)
    if (index[v.id] >= 0) graph.set_pose(v.id, SE3(rotations[v.id], translations[v.id]));
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace subslam
