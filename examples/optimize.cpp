// subslam_optimize: optimizes a g2o pose graph and writes the result as g2o.
//
//   subslam_optimize IN.g2o -o OUT.g2o [--solver gn|lm] [--max-iterations N]
//                    [--init odometry|chordal] [--linear cholmod|ldlt]
//                    [--robust none|staged|switchable|dcs] [--dcs-phi X] [--error g2o|log]
//                    [--switch-prior file|chi2|X] [--steps auto|monotone|all]
//                    [--decouple X] [--polish] [--repair-information]
//                    [--ordering auto|amd|nesdis] [--json]
//
// One progress line per iteration (JSON with --json), then one JSON line with dataset,
// vertices, edges, chi2_initial, chi2_final, iterations, solve_seconds, total_seconds.
// `--error g2o` (default) minimizes g2o's own χ² (error [t; q.vec]), `--error log` the library's
// Log(Z⁻¹·Xi⁻¹·Xj). Without a FIX line the first vertex is held fixed during the solve (as g2o
// does) and not marked fixed in OUT.g2o. `--robust staged|switchable|dcs` gives every loop edge
// (between non-consecutive ids) that has none a switch; OUT.g2o then writes every switch back.
// How switched loops are solved: `staged` (the default, also for a file's own switches;
// LoopRobustness::staged, docs/solver.md "Wrong loops": a switchable phase, loops classified by
// their own χ², chordal initialization and solves with the switches held at 1 / 0 — the file's
// switch priors, `--switch-prior`, `--steps` and `--decouple` do not change it), `switchable`
// (one switchable solve with the file's priors), or `dcs` (Dynamic Covariance Scaling,
// LoopRobustness::dcs, Φ from `--dcs-phi`, default 1): the switch values written are DCS's scales.
// `--switch-prior` sets the information λ of every switch prior: `file` keeps the file's
// (default), `chi2` uses the 99.9% χ² quantile of the edge's degrees of freedom (see
// solver/switch_prior.hpp), a number sets it. Switches added by `--robust switchable` get the
// χ² rule unless a number is given.
// `--steps`: `monotone` damps any GN step that would raise χ², `all` takes every GN step and
// returns the best state met (SolveOptions::monotone = false); `auto` (default) is `all` for GN
// on a graph with switches, `monotone` otherwise. `--decouple X` drops switched loops with
// ψ(s) < X from the pattern of H (SolveOptions::decouple_switch_below); default 0.01 on graphs
// with switches, 0 (off) otherwise. `--polish`: after the solve, every switch is set to 1 (s ≥ 0.5)
// or 0 and the map is solved again with the switches held, i.e. from the loops judged true at
// full weight and without the others (OUT.g2o then carries 0/1 switch values).
// `--ordering`: CHOLMOD's fill-reducing ordering; `auto` (default) is AMD, with nested dissection
// tried as well on large factorizations (CholmodSupernodal::Options).
// `--repair-information` accepts information matrices that are not positive definite by clamping
// their eigenvalues (see G2oReadOptions); without it such a file is rejected.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <subslam/graph/pose_graph.hpp>
#include <subslam/io/g2o.hpp>
#include <subslam/solver/chordal_initialization.hpp>
#include <subslam/solver/eigen_ldlt.hpp>
#include <subslam/solver/gauss_newton_solver.hpp>
#include <subslam/solver/switch_prior.hpp>

#include "common/solver_process.hpp"

namespace {

struct Arguments {
  std::string input, output;
  subslam::SolveOptions solve;
  bool chordal = false;
  bool ldlt = false;
  bool switchable = false;
  bool json = false;
  double switch_prior = 0.0;  // 0: the file's (added switches: the χ² rule)
  int steps = 0;              // 0 auto, 1 monotone, 2 all
  double decouple = -1.0;     // < 0: auto
  bool polish = false;
  subslam::CholmodSupernodal::Options cholmod;
  subslam::G2oReadOptions read;
};

[[noreturn]] void usage(const char* message) {
  std::fprintf(stderr,
               "subslam_optimize: %s\nusage: subslam_optimize IN.g2o -o OUT.g2o [--solver gn|lm] "
               "[--max-iterations N] [--init odometry|chordal] [--linear cholmod|ldlt] "
               "[--robust none|staged|switchable|dcs] [--dcs-phi X] [--error g2o|log] [--switch-prior file|chi2|X] [--steps auto|monotone|all] [--decouple X] "
               "[--polish] [--repair-information] [--ordering auto|amd|nesdis] [--json]\n",
               message);
  std::exit(2);
}

Arguments parse(int argc, char** argv) {
  Arguments a;
  a.solve.error_model = subslam::ErrorModel::quaternion;
  a.solve.max_iterations = 100;
  for (int k = 1; k < argc; ++k) {
    const std::string arg = argv[k];
    const auto value = [&]() -> std::string {
      if (k + 1 >= argc) usage(("missing value after " + arg).c_str());
      return argv[++k];
    };
    const auto choose = [&](const std::string& v, const char* x, const char* y) {
      if (v == x) return true;
      if (v == y) return false;
      usage(("bad value '" + v + "' for " + arg).c_str());
    };
    if (arg == "-o" || arg == "--output") {
      a.output = value();
    } else if (arg == "--solver") {
      a.solve.method = choose(value(), "gn", "lm") ? subslam::SolveMethod::gauss_newton
                                                   : subslam::SolveMethod::levenberg_marquardt;
    } else if (arg == "--max-iterations") {
      const std::string v = value();
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || n < 0 || n > 1000000)
        usage(("bad value '" + v + "' for --max-iterations").c_str());
      a.solve.max_iterations = static_cast<int>(n);
    } else if (arg == "--init") {
      a.chordal = !choose(value(), "odometry", "chordal");
    } else if (arg == "--linear") {
      a.ldlt = !choose(value(), "cholmod", "ldlt");
    } else if (arg == "--robust") {
      const std::string v = value();
      if (v != "none" && v != "staged" && v != "switchable" && v != "dcs")
        usage(("bad value '" + v + "' for --robust").c_str());
      a.switchable = v != "none";
      a.solve.loop_robustness = v == "dcs"          ? subslam::LoopRobustness::dcs
                                : v == "switchable" ? subslam::LoopRobustness::switchable
                                                    : subslam::LoopRobustness::staged;
    } else if (arg == "--dcs-phi") {
      const std::string v = value();
      char* end = nullptr;
      a.solve.dcs_phi = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(a.solve.dcs_phi > 0.0))
        usage(("bad value '" + v + "' for --dcs-phi").c_str());
    } else if (arg == "--error") {
      a.solve.error_model =
          choose(value(), "g2o", "log") ? subslam::ErrorModel::quaternion : subslam::ErrorModel::log;
    } else if (arg == "--switch-prior") {
      const std::string v = value();
      if (v == "file") {
        a.switch_prior = 0.0;
      } else if (v == "chi2") {
        a.switch_prior = -1.0;
      } else {
        char* end = nullptr;
        a.switch_prior = std::strtod(v.c_str(), &end);
        if (end == v.c_str() || *end != '\0' || !(a.switch_prior > 0.0))
          usage(("bad value '" + v + "' for --switch-prior").c_str());
      }
    } else if (arg == "--steps") {
      const std::string v = value();
      if (v == "auto") a.steps = 0;
      else if (v == "monotone") a.steps = 1;
      else if (v == "all") a.steps = 2;
      else usage(("bad value '" + v + "' for --steps").c_str());
    } else if (arg == "--decouple") {
      const std::string v = value();
      char* end = nullptr;
      a.decouple = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(a.decouple >= 0.0 && a.decouple < 1.0))
        usage(("bad value '" + v + "' for --decouple (need 0 <= X < 1)").c_str());
    } else if (arg == "--ordering") {
      const std::string v = value();
      using Ordering = subslam::CholmodSupernodal::Ordering;
      if (v == "auto") a.cholmod.ordering = Ordering::automatic;
      else if (v == "amd") a.cholmod.ordering = Ordering::amd;
      else if (v == "nesdis") a.cholmod.ordering = Ordering::nested_dissection;
      else usage(("bad value '" + v + "' for --ordering").c_str());
    } else if (arg == "--polish") {
      a.polish = true;
    } else if (arg == "--repair-information") {
      a.read.repair_information = true;
    } else if (arg == "--json") {
      a.json = true;
    } else if (arg == "-h" || arg == "--help") {
      usage("optimizes a g2o pose graph");
    } else if (!arg.empty() && arg[0] == '-') {
      usage(("unknown option " + arg).c_str());
    } else if (a.input.empty()) {
      a.input = arg;
    } else {
      usage(("unexpected argument " + arg).c_str());
    }
  }
  if (a.input.empty()) usage("no input file");
  if (a.output.empty()) usage("no output file (-o OUT.g2o)");
  return a;
}

template <class Solver>
subslam::SolveReport run(Solver& solver, subslam::PoseGraph& graph, const subslam::SolveOptions& o) {
  return solver.solve(graph, o);
}

}  // namespace

int main(int argc, char** argv) {
  const auto t0 = std::chrono::steady_clock::now();
  subslam::examples::configure_solver_process();
  const auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  Arguments args = parse(argc, argv);
  try {
    subslam::G2oGraph g = subslam::read_g2o(args.input, args.read);
    const double read_seconds = since(t0);
    subslam::PoseGraph& graph = g.graph;
    if (graph.empty()) throw subslam::Error(subslam::ErrorKind::invalid_argument, args.input, "no vertices");
    args.solve.planar = g.planar;
    const bool auto_fixed = graph.fixed_vertex_count() == 0;
    if (auto_fixed) graph.set_fixed(0, true);
    std::size_t added = 0;
    if (args.switchable) {
      for (const subslam::Edge& e : graph.edges()) {
        if (e.kind == subslam::EdgeKind::loop && !e.switch_) {
          g.add_switch(e.id, args.switch_prior > 0.0 ? args.switch_prior
                                                     : subslam::chi2_switch_prior(g.planar ? 3 : 6));
          ++added;
        }
      }
    }
    if (args.switch_prior != 0.0)
      subslam::set_switch_priors(graph, args.switch_prior > 0.0 ? args.switch_prior
                                                         : subslam::chi2_switch_prior(g.planar ? 3 : 6));
    bool has_switches = false;
    for (const subslam::Edge& e : graph.edges()) has_switches = has_switches || e.switch_.has_value();
    const bool gn = args.solve.method == subslam::SolveMethod::gauss_newton;
    args.solve.monotone = args.steps == 1 || (args.steps == 0 && !(gn && has_switches));
    args.solve.decouple_switch_below = args.decouple >= 0.0 ? args.decouple : (has_switches ? 0.01 : 0.0);
    args.solve.validate();
    const auto t_solve = std::chrono::steady_clock::now();
    double init_seconds = 0.0;
    if (args.chordal) init_seconds = subslam::chordal_initialization(graph).seconds;
    const bool json = args.json;
    args.solve.callback = [json](const subslam::IterationRow& r) {
      if (json)
        std::printf("{\"iteration\": %d, \"chi2\": %.10g, \"relative_decrease\": %.3e, \"lambda\": %.3g, \"seconds\": %.5f}\n",
                    r.iteration, r.chi2, r.relative_decrease, r.lambda, r.seconds);
      else
        std::printf("iteration %3d  chi2 %.10g  rel.decrease %.3e  |dx| %.3e  lambda %.2g  %.3f s\n",
                    r.iteration, r.chi2, r.relative_decrease, r.step_max, r.lambda, r.seconds);
      std::fflush(stdout);
      return true;
    };
    subslam::SolveReport report;
    if (args.ldlt) {
      subslam::GaussNewtonSolver<subslam::EigenLDLT> solver;
      report = run(solver, graph, args.solve);
    } else {
      subslam::GaussNewtonSolver<subslam::CholmodSupernodal> solver{subslam::CholmodSupernodal(args.cholmod)};
      report = run(solver, graph, args.solve);
    }
    std::size_t off = 0, switches = 0;
    for (const subslam::Edge& e : graph.edges())
      if (e.switch_) {
        ++switches;
        off += e.switch_->value < 0.5 ? 1 : 0;
      }
    int polish_iterations = 0;
    int factorizations = report.factorizations();
    if (args.polish && switches > 0) {
      subslam::binarize_switches(graph);
      subslam::SolveOptions po = args.solve;
      po.monotone = true;
      po.optimize_switches = false;
      po.loop_robustness = subslam::LoopRobustness::switchable;
      po.decouple_switch_below = std::max(po.decouple_switch_below, 0.01);
      subslam::SolveReport pr;
      if (args.ldlt) {
        subslam::GaussNewtonSolver<subslam::EigenLDLT> solver;
        pr = run(solver, graph, po);
      } else {
        subslam::GaussNewtonSolver<subslam::CholmodSupernodal> solver{subslam::CholmodSupernodal(args.cholmod)};
        pr = run(solver, graph, po);
      }
      polish_iterations = pr.iterations;
      factorizations += pr.factorizations();
      report.converged = report.converged && pr.converged;
      report.final_chi2 = pr.final_chi2;
    }
    const double solve_seconds = since(t_solve);
    if (!json) std::fprintf(stderr, "%s", report.full_report().c_str());
    if (auto_fixed) graph.set_fixed(0, false);
    subslam::write_g2o(args.output, g);
    const std::string dataset = std::filesystem::path(args.input).stem().string();
    // What handled the loops (a file's own switches included).
    const bool dcs = switches > 0 && args.solve.loop_robustness == subslam::LoopRobustness::dcs;
    const char* robust = switches == 0 ? "none"
                         : dcs         ? "dcs"
                         : args.solve.loop_robustness == subslam::LoopRobustness::staged ? "staged"
                                                                                          : "switchable";
    std::printf(
        "{\"dataset\": \"%s\", \"vertices\": %zu, \"edges\": %zu, \"switches\": %zu, "
        "\"switches_added\": %zu, \"switches_off\": %zu, \"repaired_information\": %zu, \"robust\": \"%s\", "
        "\"dcs_phi\": %.6g, \"solver\": \"%s\", \"linear\": \"%s\", "
        "\"init\": \"%s\", \"error\": \"%s\", \"chi2_initial\": %.10g, \"chi2_final\": %.10g, "
        "\"iterations\": %d, \"converged\": %s, \"stop\": \"%s\", \"staged_rounds\": %d, \"polish_iterations\": %d, \"factorizations\": %d, \"read_seconds\": %.4f, "
        "\"init_seconds\": %.4f, \"solve_seconds\": %.4f, \"total_seconds\": %.4f}\n",
        dataset.c_str(), graph.vertex_count(), graph.edge_count(), switches, added, off,
        g.repaired_information, robust, dcs ? args.solve.dcs_phi : 0.0,
        args.solve.method == subslam::SolveMethod::gauss_newton ? "gn" : "lm",
        report.linear_solver, args.chordal ? "chordal" : "odometry",
        args.solve.error_model == subslam::ErrorModel::quaternion ? "g2o" : "log",
        report.initial_chi2, report.final_chi2, report.iterations,
        report.converged ? "true" : "false", subslam::to_string(report.stop_reason), report.staged_rounds, polish_iterations, factorizations,
        read_seconds, init_seconds, solve_seconds, since(t0));
    return report.converged ? 0 : 3;
  } catch (const subslam::Error& e) {
    std::fprintf(stderr, "subslam_optimize: %s\n", e.what());
    return 1;
  }
}
