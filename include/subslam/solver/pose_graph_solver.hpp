#pragma once
// The pose-graph solver policy: moves the poses (and switch values) of a PoseGraph to a minimum
// of χ² = Σ ψ(s)²·eᵀΩe + Σ λ_s·(1 − s)² (+ the weak gauge priors, see SolveOptions), or with
// LoopRobustness::dcs of Σ eᵀΩe + Σ_switched ρ_Φ(eᵀΩe).
//
// ```cpp
// template <class S> concept PoseGraphSolver = requires(S s, PoseGraph& g, const SolveOptions& o) {
//   { s.solve(g, o) } -> std::same_as<SolveReport>;
// };
// ```
// Contract: `solve` writes the optimized poses and switch values back into the graph (only
// active, non-fixed vertices move), never changes its topology, and may be called again and
// again on a growing graph; it throws `Error(invalid_argument)` for invalid options. Numerical
// trouble is reported in the SolveReport (`converged == false`, `stop_reason`), the graph then
// holds the best state reached. Default: `GaussNewtonSolver<CholmodSupernodal>`
// (solver/gauss_newton_solver.hpp).

#include <concepts>
#include <cstddef>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "subslam/core/error.hpp"
#include "subslam/graph/pose_graph.hpp"
#include "subslam/solver/edge_error.hpp"

namespace subslam {

enum class SolveMethod { gauss_newton, levenberg_marquardt };

/// How a step δ = [υ; ω] moves a pose. `exp` (default): X·Exp(δ) on SE(3); `product` (g2o's):
/// t + R·υ, R·Exp(ω), rotation and translation separately. Same first derivative at δ = 0, so
/// the same Jacobians and the same optimum; they differ only in how large steps travel (Exp
/// swings the translation along an arc). Neither changed an outcome measured in
/// docs/benchmarks.md; `product` reproduces g2o's iterations more closely.
enum class Retraction { product, exp };

/// How the solve treats edges with a switch (loops that may be wrong). `switchable`: each switch
/// is an unknown with its prior λ (Sünderhauf & Protzel, IROS 2012). `dcs`: Dynamic Covariance
/// Scaling (solver/dynamic_covariance_scaling.hpp): no switch unknowns; each such loop weighs s²
/// with s = min(1, 2Φ/(Φ + eᵀΩe)) from the current poses, Φ = SolveOptions::dcs_phi, and the
/// switch priors are not used. The solve writes s at the final poses into the switch values.
/// Either SolveMethod: s is held through an iteration's damped trials, which are accepted on
/// DCS's χ², so LM reaches GN's minimum (tests/solver/robust_options_test.cpp).
/// `staged` (default): the rule of docs/solver.md, "Wrong loops": (1) a switchable solve from
/// all switches at 1 with every switch prior's λ set to the 99.9% χ² quantile of the edge's
/// degrees of freedom (the graph's own priors are not used), (2) every switched loop accepted
/// (s = 1) when its own χ² eᵀΩe at that map is within the same quantile, else rejected (s = 0),
/// (3) a solve with the switches held, re-classifying every loop against the new map and
/// solving again until the accepted set repeats (SolveOptions::staged_max_rounds). The switch
/// values left in the graph are 1 / 0. With `optimize_switches = false` it is `switchable`.
enum class LoopRobustness { switchable, dcs, staged };

enum class StopReason {
  function_tolerance,  // relative χ² decrease below tolerance (converged)
  gradient_tolerance,  // max |gradient| below tolerance (converged)
  step_tolerance,      // max |step| below tolerance (converged)
  max_iterations,
  callback,            // the iteration callback asked to stop
  no_progress,         // no damped step decreased χ² (LM's λ hit its bound)
  nothing_to_solve,    // no free variable
};

constexpr const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::function_tolerance: return "function_tolerance";
    case StopReason::gradient_tolerance: return "gradient_tolerance";
    case StopReason::step_tolerance: return "step_tolerance";
    case StopReason::max_iterations: return "max_iterations";
    case StopReason::callback: return "callback";
    case StopReason::no_progress: return "no_progress";
    case StopReason::nothing_to_solve: return "nothing_to_solve";
  }
  return "unknown";
}

/// One row per iteration (a failed damping trial counts within its iteration).
struct IterationRow {
  int iteration = 0;
  double chi2 = 0.0;           // after the iteration
  double relative_decrease = 0.0;
  double gradient_max = 0.0;   // max |g| at the linearization point
  double step_max = 0.0;       // max |Δx| of the accepted step
  double lambda = 0.0;         // damping used by the accepted step (0: pure Gauss–Newton)
  int trials = 1;              // factorizations in this iteration (0: the step reused the last
                               // factor, see SolveOptions::predict_stop)
  double linearize_seconds = 0.0;
  double assemble_seconds = 0.0;
  double factorize_seconds = 0.0;
  double solve_seconds = 0.0;  // back-substitution plus χ² evaluation of the trial
  double seconds = 0.0;        // the whole iteration
};

struct SolveOptions {
  /// Gauss–Newton takes the undamped step while it decreases χ²; where it would not, it damps
  /// as LM does, and lets that damping decay 10× per accepted step back to 0 (below 1e-3 ×
  /// initial_lambda). Levenberg–Marquardt damps throughout.
  SolveMethod method = SolveMethod::gauss_newton;
  /// true: a step must not increase χ² (it is damped until it does not). false (Gauss–Newton
  /// only): every undamped step is taken, as g2o's GN does, and the best state met is returned;
  /// converged when |relative change| < function_tolerance. On switchable problems from an
  /// odometry start the early uphill steps are what escapes the minimum where true loops stay
  /// switched off (docs/benchmarks.md, "Outlier loops").
  bool monotone = true;
  int max_iterations = 50;
  /// Converged when (χ²_prev − χ²)/χ²_prev < this.
  double function_tolerance = 1e-6;
  /// Gauss–Newton: before factorizing, predict the iteration's decrease gᵀH⁻¹g from the last
  /// factor (the undamped H one step back, when the pattern is unchanged; one triangular solve),
  /// and stop as converged when it is below function_tolerance·χ², after taking that step if it
  /// does not raise χ². This saves the factorization that would only confirm convergence.
  bool predict_stop = true;
  /// Converged when max |gradient| < this.
  double gradient_tolerance = 1e-10;
  /// Converged when max |Δx| < this.
  double step_tolerance = 1e-10;
  /// Initial Marquardt damping λ (relative to diag(H)) of LM, and of GN's fallback.
  double initial_lambda = 1e-5;
  double max_lambda = 1e10;
  /// Optimize the switch variables (false: hold them at their current values). Switchable only.
  bool optimize_switches = true;
  LoopRobustness loop_robustness = LoopRobustness::staged;
  /// LoopRobustness::staged: classify-and-solve rounds after the switchable phase at most.
  int staged_max_rounds = 8;
  /// DCS's Φ (loop_robustness == dcs): a switched loop counts as off (s < 0.5) beyond χ² = 3Φ.
  double dcs_phi = 1.0;
  /// Information (times I₆) of the weak prior that pins a component without a fixed vertex to
  /// its first vertex's pose at the start of the solve. Components are taken over the edges
  /// without a switch, so a loop whose switch goes to 0 can never leave a part unanchored.
  double gauge_prior_information = 1e-6;
  ErrorModel error_model = ErrorModel::log;
  Retraction retraction = Retraction::exp;
  /// Move vertices only in x, y and yaw (3 unknowns each instead of 6): for planar graphs (2D
  /// files as planar SE(3)), whose out-of-plane residuals and gradients stay exactly zero. About
  /// 8× fewer factorization flops than the full problem, the same optimum. Errors and Jacobians
  /// are then computed in SE(2) (solver/planar_edge_error.hpp) from each pose's yaw and x, y and
  /// the information's [υx, υy, ωz] block: out-of-plane parts of poses, measurements and
  /// information are not read, so χ² is the planar one.
  bool planar = false;
  /// Switched loops whose ψ(s) is below this at the start of an iteration (switches optimized or
  /// held) leave the pattern of H: their i–j and switch couplings (∝ ψ², ψ) are dropped from the
  /// Hessian, while χ², the
  /// gradient and the diagonal blocks keep them. Wrong loops join far-apart vertices, so their
  /// couplings fill the factor in (one GN iteration on sphere2500 with 1000 of them costs 30×
  /// one without); once switched off they carry almost no weight. The step is then an
  /// approximate Newton step with the same fixed points (the gradient is exact); the pattern is
  /// rebuilt (a new symbolic analysis) whenever the set of decoupled loops changes. 0 disables.
  double decouple_switch_below = 0.0;
  /// Called after every iteration; return false to stop the solve.
  std::function<bool(const IterationRow&)> callback;

  void validate() const {
    const auto fail = [](const std::string& what) {
      throw Error(ErrorKind::invalid_argument, "SolveOptions: " + what);
    };
    if (max_iterations < 0) fail("max_iterations must be >= 0");
    if (staged_max_rounds < 1) fail("staged_max_rounds must be >= 1");
    if (!(function_tolerance >= 0.0)) fail("function_tolerance must be >= 0");
    if (!(gradient_tolerance >= 0.0)) fail("gradient_tolerance must be >= 0");
    if (!(step_tolerance >= 0.0)) fail("step_tolerance must be >= 0");
    if (!(initial_lambda > 0.0) || !(max_lambda >= initial_lambda))
      fail("need 0 < initial_lambda <= max_lambda");
    if (!monotone && method != SolveMethod::gauss_newton)
      fail("monotone = false needs method gauss_newton");
    if (!(decouple_switch_below >= 0.0 && decouple_switch_below < 1.0))
      fail("decouple_switch_below must be in [0, 1)");
    if (!(dcs_phi > 0.0) || dcs_phi > 1e300) fail("dcs_phi must be positive and finite");
    if (!(gauge_prior_information > 0.0) || gauge_prior_information > 1e300)
      fail("gauge_prior_information must be positive and finite");
  }
};

struct SolveReport {
  const char* solver = "";
  const char* linear_solver = "";
  SolveMethod method = SolveMethod::gauss_newton;
  std::size_t vertices = 0;     // free vertices in the system
  std::size_t edges = 0;        // edges in the objective
  std::size_t switches = 0;     // switch variables in the system
  std::size_t unknowns = 0;
  std::size_t hessian_nonzeros = 0;  // stored entries of H (upper part and diagonal blocks of the
                                     // vertex unknowns: switches are eliminated, see the solver)
  std::size_t gauge_priors = 0;
  bool symbolic_reused = false;  // the topology was unchanged since the last solve
  int pattern_rebuilds = 0;      // new patterns (and analyses) for decoupled switched loops
  int staged_rounds = 0;         // LoopRobustness::staged: solves (the switchable one included)
  double initial_chi2 = 0.0;
  double final_chi2 = 0.0;
  int iterations = 0;
  bool converged = false;
  StopReason stop_reason = StopReason::max_iterations;
  double setup_seconds = 0.0;    // structure, symbolic analysis and loading the state
  double analyze_seconds = 0.0;  // the symbolic analysis alone
  double total_seconds = 0.0;
  std::vector<IterationRow> rows;

  /// Numeric factorizations over all iterations (the sum of IterationRow::trials).
  int factorizations() const {
    int n = 0;
    for (const IterationRow& r : rows) n += r.trials;
    return n;
  }

  /// One line: "GN/cholmod: 2500 v, 4949 e, 0 s: chi2 2.55e+06 -> 727.15, 6 it, converged
  /// (function_tolerance), 0.31 s".
  std::string brief_report() const {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "%s/%s: %zu vertices, %zu edges, %zu switches: chi2 %.6g -> %.10g in %d "
                  "iterations, %s (%s), %.3f s",
                  method == SolveMethod::gauss_newton ? "GN" : "LM", linear_solver, vertices,
                  edges, switches, initial_chi2, final_chi2, iterations,
                  converged ? "converged" : "not converged", to_string(stop_reason),
                  total_seconds);
    return buf;
  }

  /// The brief report, the problem size, and a table of the iterations.
  std::string full_report() const {
    std::string out = brief_report();
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "\nunknowns %zu, nnz(H) %zu, gauge priors %zu, symbolic analysis %s, setup "
                  "%.4f s (analysis %.4f s)\n%4s %16s %10s %10s %10s %9s %3s %9s %9s %9s %9s\n",
                  unknowns, hessian_nonzeros, gauge_priors, symbolic_reused ? "reused" : "new",
                  setup_seconds, analyze_seconds, "it", "chi2", "rel.decr", "|g|max", "|dx|max", "lambda", "tr",
                  "lin s", "asm s", "fact s", "solve s");
    out += buf;
    for (const IterationRow& r : rows) {
      std::snprintf(buf, sizeof buf,
                    "%4d %16.10g %10.3e %10.3e %10.3e %9.2e %3d %9.5f %9.5f %9.5f %9.5f\n",
                    r.iteration, r.chi2, r.relative_decrease, r.gradient_max, r.step_max,
                    r.lambda, r.trials, r.linearize_seconds, r.assemble_seconds,
                    r.factorize_seconds, r.solve_seconds);
      out += buf;
    }
    return out;
  }
};

template <class S>
concept PoseGraphSolver = requires(S s, PoseGraph& graph, const SolveOptions& options) {
  { s.solve(graph, options) } -> std::same_as<SolveReport>;
};

}  // namespace subslam
