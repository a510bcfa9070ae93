#pragma once
// The default PoseGraphSolver: sparse Gauss–Newton / Levenberg–Marquardt on SE(3) with
// switchable constraints (Sünderhauf & Protzel, IROS 2012), over a LinearSolver policy.
//
// Unknowns: a right perturbation δ (6, or 3 in planar solves, whose errors and Jacobians come
// from solver/planar_edge_error.hpp) per free vertex (active, not fixed, in some edge), and one
// scalar per switch. Per edge, r = ψ(s)·e with e from solver/edge_error.hpp, ψ(s) = s on the
// clamped range [0, 1] (values are projected back into it after every step), and a switch prior
// r_s = 1 − s with weight λ_s. H and the gradient are assembled straight into a CSC pattern
// of 6×6 vertex blocks that is built, with the symbolic factorization, once per topology
// (PoseGraph::topology_version); every iteration only refills the values and refactorizes.
// Switches never enter the sparse system: a switch couples only its loop's two vertices, so it
// is eliminated exactly by a Schur complement on that loop's blocks (a rank-one update of the
// i–i, j–j and i–j blocks, all in the pattern already), and its step recovered afterwards from
// the vertex steps. That keeps one unknown per loop and its fill out of every factorization.
// With SolveOptions::decouple_switch_below, the pattern (and analysis) is also rebuilt when the
// set of switched-off loops left out of it changes. With LoopRobustness::dcs the switched loops
// have no switch unknown: their ψ is DCS's scale at the linearization point, held through the
// iteration's trials, and χ² counts them by DCS's kernel.
//
// Gauge: fixed vertices are not unknowns. Each component of the graph (over the edges without
// a switch) with no fixed vertex gets a weak prior on its lowest-id vertex, pulling it to its
// pose at the start of the solve; with one prior per component the optimum is unaffected.
//
// Not thread-safe: one solver object per thread; the graph must not change during `solve`.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "subslam/core/disjoint_sets.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/graph/pose_graph.hpp"
#include "subslam/solver/chordal_initialization.hpp"
#include "subslam/solver/cholmod_supernodal.hpp"
#include "subslam/solver/dynamic_covariance_scaling.hpp"
#include "subslam/solver/edge_error.hpp"
#include "subslam/solver/linear_solver.hpp"
#include "subslam/solver/planar_edge_error.hpp"
#include "subslam/solver/pose_graph_solver.hpp"
#include "subslam/solver/switch_prior.hpp"

namespace subslam {

template <LinearSolver Linear = CholmodSupernodal>
class GaussNewtonSolver {
 public:
  using LinearSolverType = Linear;

  GaussNewtonSolver() = default;
  explicit GaussNewtonSolver(Linear linear) : linear_(std::move(linear)) {}

  SolveReport solve(PoseGraph& graph, const SolveOptions& options = {}) {
    options.validate();
    if (options.loop_robustness == LoopRobustness::staged && options.optimize_switches) {
      bool switched = false;
      for (const Edge& e : graph.edges()) switched = switched || e.switch_.has_value();
      if (switched) return solve_staged(graph, options);
    }
    return solve_once(graph, options, 0.0);
  }

  const Linear& linear_solver() const { return linear_; }

 private:
  // LoopRobustness::staged (see pose_graph_solver.hpp and docs/solver.md, "Wrong loops"):
  // (1) a switchable solve from every switch at 1, each switch prior's λ the 99.9% χ² quantile
  // of the edge's degrees of freedom (the graph's own priors are not used), every GN step taken;
  // (2) each loop accepted when its own χ² at that map is within the χ² quantile of tail
  // 0.01 / (number of switched loops) (Bonferroni: all true loops pass with probability ≥ 0.99
  // when the information is right), else rejected; (3) chordal initialization from the
  // accepted loops and a solve with the switches held at 1 / 0; every loop classified again at
  // each new map and solved again (without a new initialization) until the set repeats.
  SolveReport solve_staged(PoseGraph& graph, const SolveOptions& options) {
    const auto t_start = Clock::now();
    const int dof = options.planar ? 3 : 6;
    std::vector<EdgeId> loops;
    for (const Edge& e : graph.edges())
      if (e.switch_) loops.push_back(e.id);
    const double prior = chi2_switch_prior(dof);
    const double limit = chi2_quantile_upper(dof, staged_family_error / static_cast<double>(loops.size()));
    SolveReport report;
    const auto append = [&report](const SolveReport& r) {
      for (IterationRow row : r.rows) {
        row.iteration += report.iterations;
        report.rows.push_back(row);
      }
      report.iterations += r.iterations;
      report.final_chi2 = r.final_chi2;
      report.converged = r.converged;
      report.stop_reason = r.stop_reason;
      report.pattern_rebuilds += r.pattern_rebuilds;
      report.setup_seconds += r.setup_seconds;
      report.analyze_seconds += r.analyze_seconds;
    };
    for (EdgeId id : loops) graph.set_switch_value(id, 1.0);
    SolveOptions first = options;
    first.loop_robustness = LoopRobustness::switchable;
    first.monotone = options.method != SolveMethod::gauss_newton;
    first.decouple_switch_below = std::max(options.decouple_switch_below, 0.01);
    report = solve_once(graph, first, prior);
    report.staged_rounds = 1;
    SolveOptions held = options;
    held.loop_robustness = LoopRobustness::switchable;
    held.optimize_switches = false;
    held.monotone = true;
    held.decouple_switch_below = std::max(options.decouple_switch_below, 0.01);
    std::vector<char> accepted(loops.size(), 2);
    for (int round = 0; round < options.staged_max_rounds; ++round) {
      const std::vector<double> q = loop_chi2(graph, loops, options);
      bool changed = false;
      for (std::size_t k = 0; k < loops.size(); ++k) {
        const char on = q[k] <= limit ? 1 : 0;
        changed = changed || on != accepted[k];
        accepted[k] = on;
        graph.set_switch_value(loops[k], on ? 1.0 : 0.0);
      }
      if (!changed) break;
      // Chordal initialization weighs loops by ψ², so it sees the accepted ones only.
      // A failed initialization (a linear system CHOLMOD cannot factor) keeps the robust map.
      if (round == 0) {
        try {
          chordal_initialization<Linear>(graph);
        } catch (const Error&) {
        }
      }
      append(solve_once(graph, held, 0.0));
      ++report.staged_rounds;
    }
    report.switches = loops.size();
    report.total_seconds = seconds_since(t_start);
    return report;
  }

  // Family-wise error of LoopRobustness::staged's acceptance test over all switched loops.
  static constexpr double staged_family_error = 0.01;

  // Each loop's own χ² eᵀΩe at the graph's poses, in the options' error model.
  static std::vector<double> loop_chi2(const PoseGraph& graph, const std::vector<EdgeId>& loops,
                                       const SolveOptions& options) {
    std::vector<double> q(loops.size());
    for (std::size_t k = 0; k < loops.size(); ++k) {
      const Edge& e = graph.edge(loops[k]);
      const Matrix6 w = model_information(e.information, options.error_model);
      const SE3& xi = graph.vertex(e.from).pose;
      const SE3& xj = graph.vertex(e.to).pose;
      const SE3 z_inv = e.measurement.inverse();
      if (options.planar) {
        const Vector3 r = planar_edge_error(PlanarPose(z_inv), PlanarPose(xi), PlanarPose(xj),
                                            options.error_model, nullptr, nullptr);
        q[k] = r.dot(planar_block(w) * r);
      } else {
        const Vector6 r = edge_error(z_inv, xi, xj, options.error_model, nullptr, nullptr);
        q[k] = r.dot(w * r);
      }
    }
    return q;
  }

  // One solve of the objective `options` describe; `prior_override` > 0 replaces every switch
  // prior's information.
  SolveReport solve_once(PoseGraph& graph, const SolveOptions& options, double prior_override) {
    const auto t_start = Clock::now();
    SolveReport report;
    report.solver = "GaussNewtonSolver";
    report.linear_solver = Linear::name;
    report.method = options.method;

    const Key key{graph.instance_id(), graph.topology_version(), options.optimize_switches,
                  options.error_model, options.planar, options.loop_robustness, prior_override};
    report.symbolic_reused = have_structure_ && key == key_;
    if (!report.symbolic_reused) build_structure(graph, options, prior_override);
    load_state(graph, options);
    if (!report.symbolic_reused) {
      // The first pattern already leaves out the loops decoupled at the start (a polish solve
      // holds its wrong loops at 0): analyzing them in only to rebuild at iteration 1 cost a
      // full analysis of the filled pattern (AMD and NESDIS on manhattan random1000).
      update_coupling(options.decouple_switch_below);
      build_pattern();
      const auto t_analyze = Clock::now();
      if (h_.n > 0) linear_.analyze(h_);
      report.analyze_seconds = seconds_since(t_analyze);
      key_ = key;
      have_structure_ = true;
    }
    report.setup_seconds = seconds_since(t_start);
    report.vertices = free_vertices_.size();
    report.edges = terms_.size();
    report.switches = switch_terms_.size();
    report.unknowns = static_cast<std::size_t>(unknowns_);
    report.hessian_nonzeros = h_.nonzeros();
    report.gauge_priors = priors_.size();

    double chi2 = evaluate(poses_, switches_);
    report.initial_chi2 = chi2;
    if (unknowns_ == 0) {
      report.final_chi2 = chi2;
      report.converged = true;
      report.stop_reason = StopReason::nothing_to_solve;
      report.total_seconds = seconds_since(t_start);
      return report;
    }

    // A non-monotone solve returns the best state it met, not the last.
    double best_chi2 = chi2;
    if (!options.monotone) {
      best_poses_ = poses_;
      best_switches_ = switches_;
    }
    const bool lm = options.method == SolveMethod::levenberg_marquardt;
    double lambda = lm ? options.initial_lambda : 0.0;
    report.stop_reason = StopReason::max_iterations;
    // linear_ holds the factor of the undamped H of the last accepted step, on the current
    // pattern: the next iteration can predict its decrease from it (SolveOptions::predict_stop).
    bool factor_current = false;
    for (int it = 1; it <= options.max_iterations; ++it) {
      IterationRow row;
      row.iteration = it;
      const auto t_iter = Clock::now();
      auto t = Clock::now();
      // Linearized first: it sets DCS's scales, which decide the coupling as switches do.
      linearize();
      row.linearize_seconds = seconds_since(t);
      if (update_coupling(options.decouple_switch_below)) {
        build_pattern();
        if (h_.n > 0) linear_.analyze(h_);
        ++report.pattern_rebuilds;
        factor_current = false;
      }
      t = Clock::now();
      assemble();
      row.assemble_seconds = seconds_since(t);
      row.gradient_max = rhs_.size() > 0 ? rhs_.cwiseAbs().maxCoeff() : 0.0;
      if (row.gradient_max < options.gradient_tolerance) {
        report.converged = true;
        report.stop_reason = StopReason::gradient_tolerance;
        break;
      }
      bool accepted = false;
      bool stop = false;
      double trial_chi2 = chi2;
      row.trials = 0;
      // The Gauss–Newton model with the last factor predicts that this iteration's step lowers
      // χ² by gᵀH⁻¹g; below the function tolerance the solve has converged, and the step is
      // taken from that factor (if it does not raise χ²) instead of a new factorization.
      bool predicted_converged = false;
      if (options.predict_stop && factor_current && chi2 > 0.0) {
        t = Clock::now();
        if (solve_step(0.0) && rhs_.dot(step_) < options.function_tolerance * chi2) {
          predicted_converged = true;
          apply_step(step_);
          trial_chi2 = evaluate(trial_poses_, trial_switches_);
          accepted = std::isfinite(trial_chi2) && trial_chi2 <= chi2;
        }
        row.solve_seconds += seconds_since(t);
      }
      while (!predicted_converged) {
        ++row.trials;
        const bool pivots_positive = set_damping(lambda);
        t = Clock::now();
        const bool factored = pivots_positive && (h_.n == 0 || linear_.factorize(h_));
        row.factorize_seconds += seconds_since(t);
        if (factored) {
          t = Clock::now();
          solve_step(lambda);
          apply_step(step_);
          trial_chi2 = evaluate(trial_poses_, trial_switches_);
          row.solve_seconds += seconds_since(t);
          if (std::isfinite(trial_chi2)) {
            const double rel = chi2 > 0.0 ? (chi2 - trial_chi2) / chi2 : 0.0;
            if (rel >= 0.0 || !options.monotone) {
              accepted = true;
              break;
            }
            if (-rel < options.function_tolerance) {
              // A rounding-level increase: the current state is the optimum.
              stop = true;
              break;
            }
          }
        }
        lambda = lambda == 0.0 ? options.initial_lambda : lambda * 10.0;
        if (lambda > options.max_lambda) {
          report.stop_reason = StopReason::no_progress;
          stop = true;
          break;
        }
      }
      if ((stop || predicted_converged) && !accepted) {
        if (report.stop_reason != StopReason::no_progress) {
          report.converged = true;
          report.stop_reason = StopReason::function_tolerance;
        }
        break;
      }
      row.lambda = predicted_converged ? 0.0 : lambda;
      factor_current = !predicted_converged && lambda == 0.0;
      row.step_max = step_.size() > 0 ? step_.cwiseAbs().maxCoeff() : 0.0;
      row.relative_decrease = chi2 > 0.0 ? (chi2 - trial_chi2) / chi2 : 0.0;
      std::swap(poses_, trial_poses_);
      std::swap(switches_, trial_switches_);
      chi2 = trial_chi2;
      if (!options.monotone && chi2 < best_chi2) {
        best_chi2 = chi2;
        best_poses_ = poses_;
        best_switches_ = switches_;
      }
      // LM relaxes its damping; GN returns to the undamped step once the damping it needed has
      // decayed far below where it started (resetting at once would waste a trial per iteration
      // on problems where the undamped step keeps failing).
      lambda /= 10.0;
      if (lm) lambda = std::max(lambda, 1e-15);
      else if (lambda < 1e-3 * options.initial_lambda) lambda = 0.0;
      row.chi2 = chi2;
      row.seconds = seconds_since(t_iter);
      report.rows.push_back(row);
      report.iterations = it;
      if (options.callback && !options.callback(row)) {
        report.stop_reason = StopReason::callback;
        break;
      }
      if (predicted_converged || std::abs(row.relative_decrease) < options.function_tolerance) {
        report.converged = true;
        report.stop_reason = StopReason::function_tolerance;
        break;
      }
      if (row.step_max < options.step_tolerance) {
        report.converged = true;
        report.stop_reason = StopReason::step_tolerance;
        break;
      }
    }
    if (!options.monotone && best_chi2 < chi2) {
      std::swap(poses_, best_poses_);
      std::swap(switches_, best_switches_);
      chi2 = best_chi2;
    }
    store_state(graph);
    report.final_chi2 = chi2;
    report.total_seconds = seconds_since(t_start);
    return report;
  }

  using Clock = std::chrono::steady_clock;
  static double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  }

  struct Key {
    std::uint64_t instance = 0;
    std::uint64_t version = 0;
    bool switches = true;
    ErrorModel model = ErrorModel::log;
    bool planar = false;
    LoopRobustness robustness = LoopRobustness::switchable;
    double prior_override = 0.0;
    bool operator==(const Key&) const = default;
  };

  // Where a block pair of H lives in the CSC values: entry (a, k) of the stored block is at
  // base + k·stride + a. `transposed`: the pair is stored as its transpose (upper part).
  struct Slot {
    int base = -1;
    int stride = 0;
    bool transposed = false;
  };

  struct Term {
    EdgeId edge = 0;
    VertexId from = 0, to = 0;
    int bi = -1, bj = -1;  // vertex blocks (-1: fixed)
    int sw = -1;           // index into switches_ (-1: no switch variable)
    bool dcs = false;      // a switched loop under LoopRobustness::dcs
    double fixed_weight = 1.0;  // ψ of a switch that is held constant, or DCS's scale
    double prior_information = 0.0;
    SE3 z_inv;
    Matrix6 w;
    PlanarPose z_inv_planar;  // planar solves: z_inv and the [υx, υy, ωz] block of w
    Matrix3 w_planar;
    Slot ii, jj, ij;
    // The i–j and switch couplings are in H's pattern (see SolveOptions::decouple_switch_below).
    bool coupled = true;
  };

  // A switch's row of the full H: its diagonal, its couplings to the loop's two vertex blocks
  // (zero where the vertex is fixed or the loop decoupled; only the first dof_ entries are
  // used), and the inverse pivot whose Schur update is in h_ now.
  struct SwitchRow {
    double diagonal = 0.0;
    Vector6 to_i = Vector6::Zero(), to_j = Vector6::Zero();
    double applied_inverse_pivot = 0.0;
  };

  template <int D>
  using VectorD = Eigen::Matrix<double, D, 1>;
  template <int D>
  using MatrixD = Eigen::Matrix<double, D, D>;

  // e and its Jacobians in the D unknowns of a vertex (planar solves compute them in 3), and Ω·e,
  // which DCS's scale needs before assembly and the assembly needs again.
  template <int D>
  struct Linearization {
    VectorD<D> e;
    VectorD<D> we;
    MatrixD<D> ji, jj;
  };

  struct Prior {
    VertexId vertex = 0;
    int block = -1;
    SE3 anchor_inverse;
    Slot slot;
  };

  int block_size(int b, int vertex_blocks) const { return b < vertex_blocks ? dof_ : 1; }

  void build_structure(const PoseGraph& graph, const SolveOptions& options, double prior_override) {
    dof_ = options.planar ? 3 : 6;
    const auto vertices = graph.vertices();
    const auto edges = graph.edges();
    terms_.clear();
    free_vertices_.clear();
    switch_terms_.clear();
    priors_.clear();
    vertex_block_.assign(vertices.size(), -1);

    std::vector<char> used(vertices.size(), 0);
    for (const Edge& e : edges) {
      if (!vertices[e.from].active || !vertices[e.to].active) continue;
      used[e.from] = used[e.to] = 1;
    }
    for (const Vertex& v : vertices) {
      if (used[v.id] && !v.fixed) {
        vertex_block_[v.id] = static_cast<int>(free_vertices_.size());
        free_vertices_.push_back(v.id);
      }
    }
    const int nv = static_cast<int>(free_vertices_.size());

    for (const Edge& e : edges) {
      if (!vertices[e.from].active || !vertices[e.to].active) continue;
      Term term;
      term.edge = e.id;
      term.from = e.from;
      term.to = e.to;
      term.bi = vertex_block_[e.from];
      term.bj = vertex_block_[e.to];
      term.z_inv = e.measurement.inverse();
      term.w = model_information(e.information, options.error_model);
      if (options.planar) {
        term.z_inv_planar = PlanarPose(term.z_inv);
        term.w_planar = planar_block(term.w);
      }
      if (e.switch_) {
        term.prior_information = prior_override > 0.0 ? prior_override : e.switch_->prior_information;
        if (options.loop_robustness == LoopRobustness::dcs) {
          term.dcs = true;
        } else if (options.optimize_switches) {
          term.sw = static_cast<int>(switch_terms_.size());
          switch_terms_.push_back(terms_.size());
        }
      }
      terms_.push_back(term);
    }
    vertex_count_ = nv;

    // Gauge: components over the edges without a switch.
    DisjointSets<VertexId> sets(vertices.size());
    for (const Term& t : terms_)
      if (!edges[t.edge].switch_) sets.unite(t.from, t.to);
    std::vector<char> anchored(vertices.size(), 0);
    for (const Vertex& v : vertices)
      if (used[v.id] && v.fixed) anchored[sets.find(v.id)] = 1;
    for (VertexId v : free_vertices_) {
      const VertexId root = sets.find(v);
      if (!anchored[root]) {
        anchored[root] = 1;  // the root is the lowest id of its component, met first here
        Prior p;
        p.vertex = v;
        p.block = vertex_block_[v];
        priors_.push_back(p);
      }
    }
    rhs_.resize(dof_ * nv + static_cast<int>(switch_terms_.size()));
    step_.resize(rhs_.size());
    if (dof_ == 6) linearization_.resize(terms_.size());
    else planar_linearization_.resize(terms_.size());
  }

  // Sets which terms are coupled in H: ψ ≥ threshold (so every edge without a switch, as
  // threshold < 1), all when threshold is 0. True when that changed.
  bool update_coupling(double threshold) {
    bool changed = false;
    for (Term& t : terms_) {
      const bool c = !(threshold > 0.0) || weight(t, switches_) >= threshold;
      changed = changed || c != t.coupled;
      t.coupled = c;
    }
    return changed;
  }

  // The CSC pattern of H (upper triangle) from the terms and their coupling, and every term's
  // slots in it.
  void build_pattern() {
    const int nv = vertex_count_;
    const int nblocks = nv;

    // Block pattern of the upper triangle: for each block column, its row blocks above it.
    std::vector<std::vector<int>> rows(static_cast<std::size_t>(nblocks));
    const auto couple = [&](int a, int b) {
      if (a < 0 || b < 0) return;
      rows[static_cast<std::size_t>(std::max(a, b))].push_back(std::min(a, b));
    };
    for (const Term& t : terms_)
      if (t.coupled && t.bi != t.bj) couple(t.bi, t.bj);
    column_start_.assign(static_cast<std::size_t>(nblocks) + 1, 0);
    column_length_.assign(static_cast<std::size_t>(nblocks), 0);
    row_offsets_.assign(static_cast<std::size_t>(nblocks), {});
    int total = 0;
    for (int c = 0; c < nblocks; ++c) {
      auto& r = rows[static_cast<std::size_t>(c)];
      std::sort(r.begin(), r.end());
      r.erase(std::unique(r.begin(), r.end()), r.end());
      r.push_back(c);
      auto& off = row_offsets_[static_cast<std::size_t>(c)];
      off.resize(r.size());
      int len = 0;
      for (std::size_t k = 0; k < r.size(); ++k) {
        off[k] = len;
        len += block_size(r[k], nv);
      }
      column_length_[static_cast<std::size_t>(c)] = len;
      column_start_[static_cast<std::size_t>(c)] = total;
      total += len * block_size(c, nv);
    }
    column_start_[static_cast<std::size_t>(nblocks)] = total;
    row_blocks_ = std::move(rows);

    unknowns_ = dof_ * nv + static_cast<int>(switch_terms_.size());
    h_.n = dof_ * nv;
    h_.col_ptr.assign(static_cast<std::size_t>(h_.n) + 1, 0);
    h_.row_index.resize(static_cast<std::size_t>(total));
    h_.values.assign(static_cast<std::size_t>(total), 0.0);
    const auto offset = [&](int b) { return b < nv ? dof_ * b : dof_ * nv + (b - nv); };
    diagonal_index_.clear();
    for (int c = 0; c < nblocks; ++c) {
      const int size = block_size(c, nv);
      const int len = column_length_[static_cast<std::size_t>(c)];
      const int start = column_start_[static_cast<std::size_t>(c)];
      for (int k = 0; k < size; ++k) {
        h_.col_ptr[static_cast<std::size_t>(offset(c) + k)] = start + k * len;
        int pos = start + k * len;
        for (int r : row_blocks_[static_cast<std::size_t>(c)])
          for (int a = 0; a < block_size(r, nv); ++a) h_.row_index[static_cast<std::size_t>(pos++)] = offset(r) + a;
        diagonal_index_.push_back(start + k * len + (len - size) + k);
      }
    }
    h_.col_ptr[static_cast<std::size_t>(h_.n)] = total;

    const auto slot = [&](int a, int b) {
      Slot s;
      if (a < 0 || b < 0) return s;
      const int r = std::min(a, b), c = std::max(a, b);
      const auto& list = row_blocks_[static_cast<std::size_t>(c)];
      const auto pos = static_cast<std::size_t>(std::lower_bound(list.begin(), list.end(), r) - list.begin());
      s.base = column_start_[static_cast<std::size_t>(c)] + row_offsets_[static_cast<std::size_t>(c)][pos];
      s.stride = column_length_[static_cast<std::size_t>(c)];
      s.transposed = a > b;
      return s;
    };
    for (Term& t : terms_) {
      t.ii = slot(t.bi, t.bi);
      t.jj = slot(t.bj, t.bj);
      t.ij = t.coupled && t.bi != t.bj ? slot(t.bi, t.bj) : Slot{};
    }
    for (Prior& p : priors_) p.slot = slot(p.block, p.block);
    saved_diagonal_.resize(diagonal_index_.size());
    switch_rows_.resize(switch_terms_.size());
    reduced_rhs_.resize(h_.n);
    vertex_step_.resize(h_.n);
  }

  void load_state(const PoseGraph& graph, const SolveOptions& options) {
    const auto vertices = graph.vertices();
    poses_.resize(vertices.size());
    for (const Vertex& v : vertices) poses_[v.id] = v.pose;
    trial_poses_ = poses_;
    switches_.resize(switch_terms_.size());
    for (std::size_t k = 0; k < switch_terms_.size(); ++k) {
      const Edge& e = graph.edge(terms_[switch_terms_[k]].edge);
      switches_[k] = std::clamp(e.switch_->value, 0.0, 1.0);
    }
    trial_switches_ = switches_;
    model_ = options.error_model;
    dcs_phi_ = options.dcs_phi;
    for (Term& t : terms_) {
      const Edge& e = graph.edge(t.edge);
      if (t.dcs) t.fixed_weight = dcs_scale(chi2_of(t, poses_), dcs_phi_);
      else t.fixed_weight = (e.switch_ && t.sw < 0) ? e.weight() : 1.0;
    }
    retraction_ = options.retraction;
    prior_information_ = options.gauge_prior_information;
    for (Prior& p : priors_) p.anchor_inverse = poses_[p.vertex].inverse();
  }

  void store_state(PoseGraph& graph) const {
    for (VertexId v : free_vertices_) graph.set_pose(v, poses_[v]);
    for (std::size_t k = 0; k < switch_terms_.size(); ++k)
      graph.set_switch_value(terms_[switch_terms_[k]].edge, switches_[k]);
    for (const Term& t : terms_)
      if (t.dcs) graph.set_switch_value(t.edge, dcs_scale(chi2_of(t, poses_), dcs_phi_));
  }

  double chi2_of(const Term& t, const std::vector<SE3>& poses) const {
    if (dof_ == 3) {
      const VectorD<3> e = error<3>(t, poses);
      return e.dot(information<3>(t) * e);
    }
    const VectorD<6> e = error<6>(t, poses);
    return e.dot(information<6>(t) * e);
  }

  double weight(const Term& t, const std::vector<double>& switches) const {
    return t.sw >= 0 ? switches[static_cast<std::size_t>(t.sw)] : t.fixed_weight;
  }

  // The edge error in the D unknowns of a vertex, its Jacobians when non-null.
  template <int D>
  VectorD<D> error(const Term& t, const std::vector<SE3>& poses, MatrixD<D>* ji = nullptr,
                   MatrixD<D>* jj = nullptr) const {
    if constexpr (D == 6)
      return edge_error(t.z_inv, poses[t.from], poses[t.to], model_, ji, jj);
    else
      return planar_edge_error(t.z_inv_planar, PlanarPose(poses[t.from]), PlanarPose(poses[t.to]), model_, ji,
                               jj);
  }

  template <int D>
  const MatrixD<D>& information(const Term& t) const {
    if constexpr (D == 6) return t.w;
    else return t.w_planar;
  }

  // A gauge prior's error Log(anchor⁻¹·X), with J_r⁻¹ of it when `j` is non-null.
  template <int D>
  VectorD<D> prior_error(const Prior& p, const std::vector<SE3>& poses, MatrixD<D>* j = nullptr) const {
    if constexpr (D == 6) return (p.anchor_inverse * poses[p.vertex]).log(j);
    else return PlanarPose(p.anchor_inverse).compose(PlanarPose(poses[p.vertex])).log(j);
  }

  double evaluate(const std::vector<SE3>& poses, const std::vector<double>& switches) const {
    return dof_ == 6 ? evaluate_blocks<6>(poses, switches) : evaluate_blocks<3>(poses, switches);
  }

  template <int D>
  double evaluate_blocks(const std::vector<SE3>& poses, const std::vector<double>& switches) const {
    double chi2 = 0.0;
    for (const Term& t : terms_) {
      const VectorD<D> e = error<D>(t, poses);
      if (t.dcs) {
        chi2 += dcs_cost(e.dot(information<D>(t) * e), dcs_phi_);
        continue;
      }
      const double psi = weight(t, switches);
      chi2 += psi * psi * e.dot(information<D>(t) * e);
      if (t.sw >= 0) chi2 += t.prior_information * (1.0 - psi) * (1.0 - psi);
    }
    for (const Prior& p : priors_) chi2 += prior_information_ * prior_error<D>(p, poses).squaredNorm();
    return chi2;
  }

  void linearize() {
    if (dof_ == 6) linearize_blocks<6>(linearization_);
    else linearize_blocks<3>(planar_linearization_);
  }

  template <int D>
  void linearize_blocks(std::vector<Linearization<D>>& out) {
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      Term& t = terms_[k];
      Linearization<D>& l = out[k];
      l.e = error<D>(t, poses_, &l.ji, &l.jj);
      l.we = information<D>(t) * l.e;
      if (t.dcs) t.fixed_weight = dcs_scale(l.e.dot(l.we), dcs_phi_);
    }
  }

  template <int R, int C>
  void add(const Slot& s, const Eigen::Matrix<double, R, C>& m) {
    double* v = h_.values.data();
    if (!s.transposed) {
      for (int k = 0; k < C; ++k)
        for (int a = 0; a < R; ++a) v[s.base + k * s.stride + a] += m(a, k);
    } else {
      for (int k = 0; k < R; ++k)
        for (int a = 0; a < C; ++a) v[s.base + k * s.stride + a] += m(k, a);
    }
  }

  void assemble() {
    if (dof_ == 6) assemble_blocks<6>(linearization_);
    else assemble_blocks<3>(planar_linearization_);
  }

  template <int D>
  void assemble_blocks(const std::vector<Linearization<D>>& linearization) {
    std::fill(h_.values.begin(), h_.values.end(), 0.0);
    Eigen::VectorXd& g = rhs_;
    g.setZero();
    const int nv = vertex_count_;
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const Term& t = terms_[k];
      const Linearization<D>& l = linearization[k];
      const MatrixD<D>& w = information<D>(t);
      const MatrixD<D>& ji = l.ji;
      const MatrixD<D>& jj = l.jj;
      const double psi = weight(t, switches_);
      const double psi2 = psi * psi;
      const VectorD<D>& we = l.we;
      if (t.bi >= 0) {
        MatrixD<D> ai;
        ai.noalias() = ji.transpose() * w;
        add<D, D>(t.ii, MatrixD<D>(psi2 * ai * ji));
        g.template segment<D>(D * t.bi) += psi2 * (ji.transpose() * we);
        if (t.ij.base >= 0) add<D, D>(t.ij, MatrixD<D>(psi2 * ai * jj));  // only with bj ≥ 0 too
      }
      if (t.bj >= 0) {
        MatrixD<D> aj;
        aj.noalias() = jj.transpose() * w;
        add<D, D>(t.jj, MatrixD<D>(psi2 * aj * jj));
        g.template segment<D>(D * t.bj) += psi2 * (jj.transpose() * we);
      }
      if (t.sw >= 0) {
        const double q = l.e.dot(we);
        SwitchRow& r = switch_rows_[static_cast<std::size_t>(t.sw)];
        r.diagonal = q + t.prior_information;
        r.applied_inverse_pivot = 0.0;
        g[D * nv + t.sw] += psi * q - t.prior_information * (1.0 - psi);
        r.to_i.setZero();
        r.to_j.setZero();
        if (t.coupled && t.bi >= 0) r.to_i.template head<D>() = psi * (ji.transpose() * we);
        if (t.coupled && t.bj >= 0) r.to_j.template head<D>() = psi * (jj.transpose() * we);
      }
    }
    for (const Prior& p : priors_) {
      MatrixD<D> j;
      const VectorD<D> e = prior_error<D>(p, poses_, &j);
      add<D, D>(p.slot, MatrixD<D>(prior_information_ * j.transpose() * j));
      g.template segment<D>(D * p.block) += prior_information_ * (j.transpose() * e);
    }
    g = -g;
    for (std::size_t k = 0; k < diagonal_index_.size(); ++k)
      saved_diagonal_[k] = h_.values[static_cast<std::size_t>(diagonal_index_[k])];
    applied_lambda_ = 0.0;
  }

  // Marquardt damping of a diagonal entry d of the full H.
  static double damped(double d, double lambda) {
    return lambda > 0.0 ? d + lambda * std::clamp(d, 1e-6, 1e32) : d;
  }

  // h_ becomes the Schur complement (switches eliminated) of the full H damped by lambda. Both
  // the damping and the switch updates are applied as differences to what h_ holds, so a new
  // trial's λ costs one pass over the diagonal and the switched loops, not a reassembly. False
  // when a switch's pivot is not positive (H is not positive definite).
  bool set_damping(double lambda) {
    return dof_ == 6 ? set_damping_blocks<6>(lambda) : set_damping_blocks<3>(lambda);
  }

  template <int D>
  bool set_damping_blocks(double lambda) {
    for (std::size_t k = 0; k < diagonal_index_.size(); ++k) {
      const double d = saved_diagonal_[k];
      h_.values[static_cast<std::size_t>(diagonal_index_[k])] += damped(d, lambda) - damped(d, applied_lambda_);
    }
    applied_lambda_ = lambda;
    bool positive = true;
    for (std::size_t k = 0; k < switch_rows_.size(); ++k) {
      SwitchRow& r = switch_rows_[k];
      const double pivot = damped(r.diagonal, lambda);
      positive = positive && pivot > 0.0;
      const double inverse = pivot > 0.0 ? 1.0 / pivot : 0.0;
      const double c = inverse - r.applied_inverse_pivot;
      r.applied_inverse_pivot = inverse;
      if (c == 0.0) continue;
      const Term& t = terms_[switch_terms_[k]];
      const auto hi = r.to_i.template head<D>();
      const auto hj = r.to_j.template head<D>();
      if (t.ii.base >= 0 && t.coupled) add<D, D>(t.ii, MatrixD<D>(-c * hi * hi.transpose()));
      if (t.jj.base >= 0 && t.coupled) add<D, D>(t.jj, MatrixD<D>(-c * hj * hj.transpose()));
      if (t.ij.base >= 0) add<D, D>(t.ij, MatrixD<D>(-c * hi * hj.transpose()));
    }
    return positive;
  }

  // step_ from the factor in linear_ (of H damped by lambda, switches eliminated): the vertex
  // steps from the reduced right-hand side, then each switch's from its own row. False when a
  // switch's pivot is not positive (H not positive definite).
  bool solve_step(double lambda) {
    const int nv_dof = h_.n;
    reduced_rhs_ = rhs_.head(nv_dof);
    const auto block = [&](int b) { return static_cast<Eigen::Index>(dof_) * b; };
    bool positive = true;
    for (std::size_t k = 0; k < switch_rows_.size(); ++k) {
      const SwitchRow& r = switch_rows_[k];
      const double pivot = damped(r.diagonal, lambda);
      positive = positive && pivot > 0.0;
      if (!(pivot > 0.0)) continue;
      const Term& t = terms_[switch_terms_[k]];
      const double ratio = rhs_[nv_dof + static_cast<Eigen::Index>(k)] / pivot;
      if (t.bi >= 0) reduced_rhs_.segment(block(t.bi), dof_) -= ratio * r.to_i.head(dof_);
      if (t.bj >= 0) reduced_rhs_.segment(block(t.bj), dof_) -= ratio * r.to_j.head(dof_);
    }
    if (nv_dof > 0) linear_.solve(reduced_rhs_, vertex_step_);
    step_.head(nv_dof) = vertex_step_;
    for (std::size_t k = 0; k < switch_rows_.size(); ++k) {
      const SwitchRow& r = switch_rows_[k];
      const double pivot = damped(r.diagonal, lambda);
      const Term& t = terms_[switch_terms_[k]];
      double b = rhs_[nv_dof + static_cast<Eigen::Index>(k)];
      if (t.bi >= 0) b -= r.to_i.head(dof_).dot(vertex_step_.segment(block(t.bi), dof_));
      if (t.bj >= 0) b -= r.to_j.head(dof_).dot(vertex_step_.segment(block(t.bj), dof_));
      step_[nv_dof + static_cast<Eigen::Index>(k)] = pivot > 0.0 ? b / pivot : 0.0;
    }
    return positive;
  }

  // X ⊞ δ. Both retractions have the derivative of X·Exp(δ) at δ = 0, so the Jacobians hold for
  // either; they differ for large steps, where Exp swings the translation along an arc.
  SE3 retract(const SE3& x, const Vector6& d) const {
    if (retraction_ == Retraction::exp) return x * SE3::exp(d);
    return SE3(x.so3() * SO3::exp(Vector3(d.tail<3>())), x.translation() + x.so3() * Vector3(d.head<3>()));
  }

  void apply_step(const Eigen::VectorXd& dx) {
    trial_poses_ = poses_;
    for (VertexId v : free_vertices_) {
      Vector6 d;
      const Eigen::Index o = dof_ * vertex_block_[v];
      if (dof_ == 6) d = dx.segment<6>(o);
      else d << dx[o], dx[o + 1], 0.0, 0.0, 0.0, dx[o + 2];
      trial_poses_[v] = retract(poses_[v], d);
    }
    for (std::size_t k = 0; k < switches_.size(); ++k)
      trial_switches_[k] = std::clamp(
          switches_[k] + dx[static_cast<Eigen::Index>(dof_ * vertex_count_ + static_cast<int>(k))],
          0.0, 1.0);
  }

  Linear linear_;
  bool have_structure_ = false;
  Key key_;
  ErrorModel model_ = ErrorModel::log;
  Retraction retraction_ = Retraction::exp;
  double prior_information_ = 1e-6;
  double dcs_phi_ = 1.0;
  int vertex_count_ = 0;
  int dof_ = 6;  // unknowns per vertex: 6, or 3 (x, y, yaw) in planar solves
  int unknowns_ = 0;
  std::vector<Term> terms_;
  std::vector<VertexId> free_vertices_;
  std::vector<int> vertex_block_;
  std::vector<std::size_t> switch_terms_;
  std::vector<Prior> priors_;
  std::vector<std::vector<int>> row_blocks_;
  std::vector<std::vector<int>> row_offsets_;
  std::vector<int> column_start_;
  std::vector<int> column_length_;
  std::vector<int> diagonal_index_;
  std::vector<double> saved_diagonal_;
  double applied_lambda_ = 0.0;  // the damping h_ holds now
  std::vector<SwitchRow> switch_rows_;
  Eigen::VectorXd reduced_rhs_, vertex_step_;
  SparseSymmetric h_;
  Eigen::VectorXd rhs_;
  Eigen::VectorXd step_;
  std::vector<Linearization<6>> linearization_;
  std::vector<Linearization<3>> planar_linearization_;
  std::vector<SE3> poses_, trial_poses_, best_poses_;
  std::vector<double> switches_, trial_switches_, best_switches_;
};

static_assert(PoseGraphSolver<GaussNewtonSolver<>>);

}  // namespace subslam
