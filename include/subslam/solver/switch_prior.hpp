#pragma once
// Choosing the information λ of the switch priors. With prior (1 − s)·√λ, a loop whose own
// χ² contribution q = eᵀΩe exceeds λ ends with s = λ/(λ + q) < 0.5, i.e. switched off. So λ is
// the χ² level beyond which a loop counts as wrong, and a natural choice is a high quantile of
// the χ² distribution with the edge's degrees of freedom: 99.9% gives 22.46 for SE(3) edges and
// 16.27 for planar (x, y, θ) ones. Vertigo's files carry λ = 1, which is below the χ² of many
// true loops: on sphere2500 without any outlier, 66 of its 2450 loops end switched off at the
// optimum of that objective.

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "subslam/core/error.hpp"
#include "subslam/graph/pose_graph.hpp"

namespace subslam {

/// The 99.9% quantile of χ² with `dof` degrees of freedom, for dof 1 … 6.
inline double chi2_switch_prior(int dof) {
  static constexpr double quantile_999[] = {10.828, 13.816, 16.266, 18.467, 20.515, 22.458};
  if (dof < 1 || dof > 6)
    throw Error(ErrorKind::invalid_argument, "chi2_switch_prior: dof must be in 1..6");
  return quantile_999[dof - 1];
}

/// P(X > x) for X ~ χ² with `dof` degrees of freedom (1 … 60): the regularized upper incomplete
/// gamma function Q(dof/2, x/2), by its recursion in steps of one from Q(1/2) = erfc(√(x/2)) or
/// Q(1) = e^(−x/2).
inline double chi2_survival(int dof, double x) {
  if (dof < 1 || dof > 60) throw Error(ErrorKind::invalid_argument, "chi2_survival: dof must be in 1..60");
  if (!(x > 0.0)) return 1.0;
  const double h = 0.5 * x;
  double a = dof % 2 ? 0.5 : 1.0;
  double q = dof % 2 ? std::erfc(std::sqrt(h)) : std::exp(-h);
  // Q(a + 1, h) = Q(a, h) + h^a·e^(−h) / Γ(a + 1)
  double term = dof % 2 ? std::sqrt(h) * std::exp(-h) / std::tgamma(1.5) : h * std::exp(-h);
  while (a + 0.5 < 0.5 * dof) {
    q += term;
    a += 1.0;
    term *= h / a;  // h^a·e^(−h) / Γ(a + 1) for the new a
  }
  return std::min(1.0, q);
}

/// The x with P(X > x) = `tail` for X ~ χ²(dof), by bisection on chi2_survival (0 < tail < 1).
inline double chi2_quantile_upper(int dof, double tail) {
  if (!(tail > 0.0 && tail < 1.0)) throw Error(ErrorKind::invalid_argument, "chi2_quantile_upper: tail must be in (0, 1)");
  double lo = 0.0, hi = 1.0;
  while (chi2_survival(dof, hi) > tail) hi *= 2.0;
  for (int k = 0; k < 200 && hi - lo > 1e-12 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (chi2_survival(dof, mid) > tail ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// Sets the prior information of every switch in `graph` to `information`; returns how many.
inline std::size_t set_switch_priors(PoseGraph& graph, double information) {
  std::size_t n = 0;
  for (const Edge& e : graph.edges()) {
    if (!e.switch_) continue;
    graph.set_switch(e.id, Switch{e.switch_->value, information});
    ++n;
  }
  return n;
}

/// Sets every switch to 1 (on: s ≥ threshold) or 0 (off); returns how many are off. Solving
/// again with `SolveOptions::optimize_switches = false` then re-estimates the map from the loops
/// judged true at full weight and without the wrong ones (with `decouple_switch_below > 0`
/// the off loops also leave H's pattern): the "polish" of subslam_optimize and the bench.
inline std::size_t binarize_switches(PoseGraph& graph, double threshold = 0.5) {
  std::size_t off = 0;
  for (const Edge& e : graph.edges()) {
    if (!e.switch_) continue;
    const bool on = e.switch_->value >= threshold;
    graph.set_switch_value(e.id, on ? 1.0 : 0.0);
    off += on ? 0 : 1;
  }
  return off;
}

}  // namespace subslam
