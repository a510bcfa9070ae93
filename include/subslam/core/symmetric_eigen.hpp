// Eigenvalues and eigenvectors of a small symmetric matrix by cyclic Jacobi rotations.
//
// Why not Eigen::SelfAdjointEigenSolver: every fixed size of it instantiates Householder
// tridiagonalization with blocked products, several seconds of compile time per size in every
// translation unit that reaches the call (two-view geometry, the g2o reader: nearly all of them).
// For the sizes used here (2 to 9) Jacobi is as accurate (it is the reference method for small
// symmetric matrices) and a few sweeps converge to machine precision.
#pragma once

#include <utility>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Core>

namespace subslam {

template <int N>
struct SymmetricEigen {
  Eigen::Matrix<double, N, 1> values;   // ascending
  Eigen::Matrix<double, N, N> vectors;  // unit columns, column i belongs to values(i)
};

// Only the lower triangle of `m` is read. A non-finite input gives NaN values and vectors (the
// caller checks them); the sweep count is bounded either way.
template <int N>
SymmetricEigen<N> symmetric_eigen(const Eigen::Matrix<double, N, N>& m) {
  static_assert(N >= 1 && N <= 16, "symmetric_eigen is meant for small matrices");
  bool finite = true;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j <= i; ++j) finite = finite && std::isfinite(m(i, j));
  if (!finite) {
    SymmetricEigen<N> nan;
    nan.values.setConstant(std::numeric_limits<double>::quiet_NaN());
    nan.vectors.setConstant(std::numeric_limits<double>::quiet_NaN());
    return nan;
  }
  std::array<std::array<double, N>, N> a{};
  std::array<std::array<double, N>, N> v{};
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) a[i][j] = i >= j ? m(i, j) : m(j, i);
    v[i][i] = 1.0;
  }
  constexpr int max_sweeps = 60;
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    double off = 0.0;
    double diagonal = 0.0;
    for (int i = 0; i < N; ++i) {
      diagonal += a[i][i] * a[i][i];
      for (int j = i + 1; j < N; ++j) off += a[i][j] * a[i][j];
    }
    // Converged when the off-diagonal mass is negligible against the diagonal.
    if (!(off > 1e-32 * diagonal)) break;
    for (int p = 0; p < N - 1; ++p) {
      for (int q = p + 1; q < N; ++q) {
        const double apq = a[p][q];
        if (apq == 0.0) continue;
        // The rotation angle that zeroes a[p][q]: tan(θ) is the smaller root of
        // t² + 2·t·τ − 1 = 0 with τ = (a_qq − a_pp) / (2·a_pq), so |θ| ≤ π/4.
        const double tau = (a[q][q] - a[p][p]) / (2.0 * apq);
        const double t = (tau >= 0.0 ? 1.0 : -1.0) / (std::abs(tau) + std::sqrt(1.0 + tau * tau));
        const double c = 1.0 / std::sqrt(1.0 + t * t);
        const double s = t * c;
        // A ← Jᵀ·A·J touches rows and columns p and q only; a_pq becomes 0.
        for (int k = 0; k < N; ++k) {
          if (k == p || k == q) continue;
          const double akp = a[k][p];
          const double akq = a[k][q];
          a[k][p] = a[p][k] = c * akp - s * akq;
          a[k][q] = a[q][k] = s * akp + c * akq;
        }
        a[p][p] -= t * apq;
        a[q][q] += t * apq;
        a[p][q] = a[q][p] = 0.0;
        for (int k = 0; k < N; ++k) {  // V ← V·J
          const double vkp = v[k][p];
          const double vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
    }
  }
  // Insertion sort: safe with NaN on the diagonal (std::sort needs a strict weak order).
  std::array<int, N> order;
  std::iota(order.begin(), order.end(), 0);
  for (int i = 1; i < N; ++i) {
    for (int j = i; j > 0 && a[order[j]][order[j]] < a[order[j - 1]][order[j - 1]]; --j) {
      std::swap(order[j], order[j - 1]);
    }
  }
  SymmetricEigen<N> result;
  for (int c = 0; c < N; ++c) {
    result.values(c) = a[order[c]][order[c]];
    for (int r = 0; r < N; ++r) result.vectors(r, c) = v[r][order[c]];
  }
  return result;
}

}  // namespace subslam
