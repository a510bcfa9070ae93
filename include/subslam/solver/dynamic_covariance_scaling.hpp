#pragma once
// Dynamic Covariance Scaling (Agarwal, Tipaldi, Spinello, Stachniss, Burgard, ICRA 2013): a
// loop with χ² q = eᵀΩe is scaled by s = min(1, 2Φ/(Φ + q)), the closed
// form of its switch variable, so a DCS solve has no switch unknowns. Its Hessian and gradient
// contributions weigh s², recomputed at every linearization (iteratively reweighted least
// squares). That is Gauss–Newton on the kernel whose derivative is s²:
//   ρ(q) = q for q ≤ Φ,   ρ(q) = Φ·(3q − Φ)/(q + Φ) beyond (bounded by 3Φ),
// which is the χ² a DCS solve reports and that its steps are accepted on. s < 0.5, the
// switch-off criterion of the switchable solve, holds exactly for q > 3Φ.

namespace subslam {

/// DCS's scale s of a loop with χ² `q`, for Φ = `phi` > 0.
inline double dcs_scale(double q, double phi) { return q <= phi ? 1.0 : 2.0 * phi / (phi + q); }

/// DCS's cost ρ(q), whose derivative is dcs_scale(q, phi)².
inline double dcs_cost(double q, double phi) { return q <= phi ? q : phi * (3.0 * q - phi) / (q + phi); }

}  // namespace subslam
