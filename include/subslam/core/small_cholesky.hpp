// Cholesky factorization L·Lᵀ of a small symmetric positive definite matrix, with solve and
// inverse, for the fixed sizes (2 to 6) of the normal equations in two-view geometry and the
// information checks of the pose graph.
//
// Why not Eigen::LLT / LDLT: every fixed size of them instantiates its own blocked kernels and
// triangular solvers, about a second of compile time per size in every translation unit that
// reaches the call; these loops cost nothing to compile and are as fast at these sizes.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace subslam {

template <int N>
class SmallCholesky {
 public:
  using Matrix = Eigen::Matrix<double, N, N>;
  using Vector = Eigen::Matrix<double, N, 1>;

  // Reads the lower triangle of `m`. A matrix that is not positive definite (a pivot ≤ 0 or not
  // finite) is reported by positive_definite(); solve() and inverse() then return NaN.
  explicit SmallCholesky(const Matrix& m) {
    static_assert(N >= 1 && N <= 16, "SmallCholesky is meant for small matrices");
    for (int j = 0; j < N && positive_definite_; ++j) {
      double pivot = m(j, j);
      for (int k = 0; k < j; ++k) pivot -= l_[j][k] * l_[j][k];
      if (!(pivot > 0.0) || !std::isfinite(pivot)) {
        positive_definite_ = false;
        break;
      }
      l_[j][j] = std::sqrt(pivot);
      for (int i = j + 1; i < N; ++i) {
        double v = m(i, j);
        for (int k = 0; k < j; ++k) v -= l_[i][k] * l_[j][k];
        l_[i][j] = v / l_[j][j];
      }
    }
  }

  bool positive_definite() const { return positive_definite_; }

  Vector solve(const Vector& b) const {
    Vector x;
    if (!positive_definite_) {
      x.setConstant(std::numeric_limits<double>::quiet_NaN());
      return x;
    }
    for (int i = 0; i < N; ++i) {  // L·y = b
      double v = b(i);
      for (int k = 0; k < i; ++k) v -= l_[i][k] * x(k);
      x(i) = v / l_[i][i];
    }
    for (int i = N - 1; i >= 0; --i) {  // Lᵀ·x = y
      double v = x(i);
      for (int k = i + 1; k < N; ++k) v -= l_[k][i] * x(k);
      x(i) = v / l_[i][i];
    }
    return x;
  }

  Matrix inverse() const {
    Matrix inv;
    for (int c = 0; c < N; ++c) inv.col(c) = solve(Vector::Unit(c));
    return inv;
  }

 private:
  std::array<std::array<double, N>, N> l_{};
  bool positive_definite_ = true;
};

}  // namespace subslam
