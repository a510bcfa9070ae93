// subslam_solver_bench: the pose-graph solver on the public benchmark graphs, against Ceres in
// the same run (when built with it), plus robustness to outlier loops and scaling on generated
// graphs. Prints one JSON line per row.
//
//   subslam_solver_bench [--data DIR] [--repeat N] [--datasets] [--outliers [--large] [--rules default|all]]
//                        [--outliers-shared] [--scaling]
//                        [--max-vertices N] [--only SUBSTRING] [--max-iterations N]
//                        [--switch-prior file|chi2|both|X] [--monotone-too] [--polish]
//                        [--robust switchable|dcs] [--dcs-phi X] [--dcs-phi-per-dof]
//                        [--ordering auto|amd|nesdis]
//
// DIR is the shared `posegraph/` folder (default: SUBSLAM_SHARED_DATA_DIR/posegraph). Timings
// are wall-clock, best of N repeats, and include parsing for subslam (as the whole
// subslam_optimize process would) but not for Ceres (its problem is built from our parsed graph);
// `cpu_seconds` is the process CPU time of the same run, which a busy machine disturbs less.

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <subslam/graph/outliers.hpp>
#include <subslam/graph/synthetic.hpp>
#include <subslam/io/g2o.hpp>
#include <subslam/solver/chordal_initialization.hpp>
#include <subslam/solver/gauss_newton_solver.hpp>
#include <subslam/solver/switch_prior.hpp>
#include <vector>

#include "common/solver_process.hpp"

#ifdef SUBSLAM_BENCH_HAVE_CERES
#include <ceres/ceres.h>
#endif

namespace fs = std::filesystem;
using namespace subslam;

namespace {

struct Clock {
  std::chrono::steady_clock::time_point wall = std::chrono::steady_clock::now();
  double cpu = cpu_now();
  static double cpu_now() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
  double wall_seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
  }
  double cpu_seconds() const { return cpu_now() - cpu; }
};

struct Run {
  double chi2_initial = 0, chi2_final = 0;
  int iterations = 0;
  bool converged = false;
  double seconds = 0, cpu_seconds = 0, solve_seconds = 0, seconds_per_iteration = 0;
  int pattern_rebuilds = 0;
  int polish_iterations = 0;
  int factorizations = 0;  // numeric factorizations of the solve and its polish
  std::vector<double> switch_values;  // before the polish (empty without one)
  std::vector<SE3> raw_poses;         // before the polish
  G2oGraph result;
};

struct Config {
  std::string name;
  SolveMethod method;
  bool chordal;
  bool chi2_switch_prior = false;
  // Switchable runs: every GN step taken (SolveOptions::monotone = false) and switched-off
  // loops decoupled from H below this ψ, as subslam_optimize does by default on such graphs.
  bool robust = false;
  double decouple = 0.01;
  // Then re-solve with the switches held at 0/1 (binarize_switches), the subslam_optimize
  // --polish step.
  bool polish = false;
  double switch_prior = 0.0;  // > 0: this λ on every switch (--switch-prior X)
  // > 0: DCS on the switched loops (LoopRobustness::dcs) with this Φ, times the edges' degrees
  // of freedom (3 planar, 6) when dcs_per_dof.
  double dcs_phi = 0.0;
  bool dcs_per_dof = false;
  bool staged = false;  // LoopRobustness::staged (the default rule; robust is then ignored)
};

// Parse, fix the gauge as g2o does, (chordal,) solve: the work of one subslam_optimize call.
Run run_subslam(const fs::path& file, const Config& c, int max_iterations = 100,
                bool repair = false) {
  Run r;
  const Clock clock;
  G2oReadOptions ro;
  ro.repair_information = repair;
  r.result = read_g2o(file, ro);
  PoseGraph& g = r.result.graph;
  if (g.fixed_vertex_count() == 0) g.set_fixed(0, true);
  const Clock solve_clock;
  if (c.chordal) chordal_initialization(g);
  SolveOptions o;
  o.method = c.method;
  o.max_iterations = max_iterations;
  o.error_model = ErrorModel::quaternion;
  o.planar = r.result.planar;
  if (c.robust) {
    o.monotone = false;
    o.decouple_switch_below = c.decouple;
  }
  o.loop_robustness = c.staged ? LoopRobustness::staged : LoopRobustness::switchable;
  if (c.dcs_phi > 0.0) {
    o.loop_robustness = LoopRobustness::dcs;
    o.dcs_phi = c.dcs_phi * (c.dcs_per_dof ? (o.planar ? 3.0 : 6.0) : 1.0);
  }
  GaussNewtonSolver<> solver;
  if (c.switch_prior > 0.0) set_switch_priors(g, c.switch_prior);
  else if (c.chi2_switch_prior) set_switch_priors(g, chi2_switch_prior(o.planar ? 3 : 6));
  const SolveReport rep = solver.solve(g, o);
  if (c.polish) {
    // Detection and the raw map are what the switchable solve gave; the polish only re-solves.
    for (const Edge& e : g.edges()) r.switch_values.push_back(e.switch_ ? e.switch_->value : 1.0);
    for (const Vertex& v : g.vertices()) r.raw_poses.push_back(v.pose);
    binarize_switches(g);
    SolveOptions po = o;
    po.monotone = true;
    po.optimize_switches = false;
    po.loop_robustness = LoopRobustness::switchable;
    po.decouple_switch_below = std::max(c.decouple, 0.01);
    const SolveReport pr = solver.solve(g, po);
    r.polish_iterations = pr.iterations;
    r.factorizations += pr.factorizations();
  }
  r.solve_seconds = solve_clock.wall_seconds();
  r.seconds = clock.wall_seconds();
  r.cpu_seconds = clock.cpu_seconds();
  r.chi2_initial = rep.initial_chi2;
  r.chi2_final = rep.final_chi2;
  r.iterations = rep.iterations;
  r.converged = rep.converged;
  r.pattern_rebuilds = rep.pattern_rebuilds;
  r.factorizations += rep.factorizations();
  double it = 0;
  for (const auto& row : rep.rows) it += row.linearize_seconds + row.assemble_seconds + row.factorize_seconds + row.solve_seconds;
  r.seconds_per_iteration = rep.rows.empty() ? 0.0 : it / static_cast<double>(rep.rows.size());
  return r;
}

#ifdef SUBSLAM_BENCH_HAVE_CERES
// The same residual as ErrorModel::quaternion: [t_E; q_E.vec] of E = Z⁻¹·Xi⁻¹·Xj, whitened with
// the square root of the edge's g2o information. Poses as (t, q) blocks, quaternion manifold.
struct CeresEdge {
  CeresEdge(const SE3& z, const Matrix6& sqrt_info) : z_inv(z.inverse()), l(sqrt_info) {}
  template <class T>
  bool operator()(const T* ti, const T* qi, const T* tj, const T* qj, T* out) const {
    using Q = Eigen::Quaternion<T>;
    using V = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const V> pi(ti), pj(tj);
    const Eigen::Map<const Q> ri(qi), rj(qj);
    const Q ri_inv = ri.conjugate();
    const Q rel_q = ri_inv * rj;
    const V rel_t = ri_inv * (pj - pi);
    const Q zq = z_inv.quaternion().template cast<T>();
    const V zt = z_inv.translation().template cast<T>();
    const Q eq = zq * rel_q;
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = zq * rel_t + zt;
    const T sign = eq.w() < T(0) ? T(-1) : T(1);
    e.template tail<3>() = sign * eq.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(out);
    r = l.template cast<T>() * e;
    return true;
  }
  SE3 z_inv;
  Matrix6 l;
};

Run run_ceres(const fs::path& file, int max_iterations = 100) {
  Run r;
  G2oGraph gg = read_g2o(file);
  PoseGraph& g = gg.graph;
  std::vector<Eigen::Vector3d> t(g.vertex_count());
  std::vector<Eigen::Quaterniond> q(g.vertex_count());
  for (const Vertex& v : g.vertices()) {
    t[v.id] = v.pose.translation();
    q[v.id] = v.pose.quaternion();
  }
  const Clock clock;
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::EigenQuaternionManifold manifold;
  for (const Edge& e : g.edges()) {
    const Matrix6 info = detail::g2o_information_scale(e.information, false);
    const Matrix6 sqrt_info = Eigen::LLT<Matrix6>(info).matrixL().transpose();
    auto* cost = new ceres::AutoDiffCostFunction<CeresEdge, 6, 3, 4, 3, 4>(
        new CeresEdge(e.measurement, sqrt_info));
    problem.AddResidualBlock(cost, nullptr, t[e.from].data(), q[e.from].coeffs().data(),
                             t[e.to].data(), q[e.to].coeffs().data());
  }
  for (const Vertex& v : g.vertices()) problem.SetManifold(q[v.id].coeffs().data(), &manifold);
  problem.SetParameterBlockConstant(t[0].data());
  problem.SetParameterBlockConstant(q[0].coeffs().data());
  ceres::Solver::Options so;
  so.max_num_iterations = max_iterations;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  r.seconds = clock.wall_seconds();
  r.cpu_seconds = clock.cpu_seconds();
  r.solve_seconds = r.seconds;
  r.chi2_initial = 2.0 * summary.initial_cost;
  r.chi2_final = 2.0 * summary.final_cost;
  r.iterations = static_cast<int>(summary.iterations.size()) - 1;
  r.converged = summary.termination_type == ceres::CONVERGENCE;
  return r;
}
#endif

template <class F>
Run best_of(int repeat, F f) {
  Run best = f();
  for (int k = 1; k < repeat; ++k) {
    Run r = f();
    if (r.seconds < best.seconds) best = std::move(r);
  }
  return best;
}

void print_row(const std::string& dataset, const char* solver, const Run& r, double ceres_seconds) {
  std::printf(
      "{\"bench\": \"solver\", \"dataset\": \"%s\", \"solver\": \"%s\", \"chi2_initial\": %.10g, "
      "\"chi2_final\": %.10g, \"iterations\": %d, \"converged\": %s, \"seconds\": %.4f, "
      "\"cpu_seconds\": %.4f, \"solve_seconds\": %.4f, \"seconds_per_iteration\": %.5f",
      dataset.c_str(), solver, r.chi2_initial, r.chi2_final, r.iterations,
      r.converged ? "true" : "false", r.seconds, r.cpu_seconds, r.solve_seconds,
      r.seconds_per_iteration);
  if (ceres_seconds > 0) std::printf(", \"ratio_to_ceres\": %.3f", r.solve_seconds / ceres_seconds);
  std::printf("}\n");
  std::fflush(stdout);
}

void bench_datasets(const fs::path& root, int repeat, const std::string& only) {
  const Config configs[] = {{"subslam_gn", SolveMethod::gauss_newton, false},
                            {"subslam_lm", SolveMethod::levenberg_marquardt, false},
                            {"subslam_chordal_gn", SolveMethod::gauss_newton, true}};
  std::vector<fs::path> files;
  for (const char* sub : {"3d", "2d"}) {
    if (!fs::exists(root / sub)) continue;
    for (const auto& entry : fs::directory_iterator(root / sub))
      if (entry.path().extension() == ".g2o") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    const std::string name = file.parent_path().filename().string() + "/" + file.stem().string();
    if (!only.empty() && name.find(only) == std::string::npos) continue;
    double ceres_seconds = 0.0;
#ifdef SUBSLAM_BENCH_HAVE_CERES
    try {
      const Run c = best_of(repeat, [&] { return run_ceres(file); });
      print_row(name, "ceres_lm", c, 0.0);
      ceres_seconds = c.solve_seconds;
    } catch (const Error& e) {
      std::printf("{\"bench\": \"solver\", \"dataset\": \"%s\", \"solver\": \"ceres_lm\", \"error\": \"%s\"}\n",
                  name.c_str(), e.message().c_str());
    }
#endif
    for (const Config& c : configs) {
      try {
        const Run r = best_of(repeat, [&] { return run_subslam(file, c); });
        print_row(name, c.name.c_str(), r, ceres_seconds);
      } catch (const Error& e) {
        // cubicle carries non-positive-definite information: rerun with the repair, say so.
        const Run r = best_of(repeat, [&] { return run_subslam(file, c, 100, true); });
        print_row(name + " (repaired information)", c.name.c_str(), r, 0.0);
      }
    }
  }
}

// Translation RMSE of solution `a` against reference `b`, in b's gauge: a is moved rigidly so
// that vertex 0 coincides (both were solved with vertex 0 fixed, but the files may start it at
// different poses).
double rmse(const PoseGraph& a, const PoseGraph& b) {
  const SE3 align = b.vertex(0).pose * a.vertex(0).pose.inverse();
  double sum = 0.0;
  for (const Vertex& v : a.vertices())
    sum += ((align * v.pose).translation() - b.vertex(v.id).pose.translation()).squaredNorm();
  return std::sqrt(sum / static_cast<double>(a.vertex_count()));
}

struct Reference {
  G2oGraph solved;
  // The original file's edges by file ids. A spoiled file's edge is true when the original has
  // an edge between the same ids with the same measurement: a random wrong loop may land on a
  // pair the original joins (one in manhattan and in sphere2500 random1000), and is still wrong.
  std::map<std::pair<std::int64_t, std::int64_t>, std::vector<SE3>> pairs;
  bool is_true(std::int64_t from, std::int64_t to, const SE3& z) const {
    const auto it = pairs.find({from, to});
    if (it == pairs.end()) return false;
    for (const SE3& m : it->second)
      if (m.between(z).log().norm() < 1e-4) return true;  // the files print 6 digits
    return false;
  }
};

// How a switchable config handles its loops, as its variants' names say it: DCS, one fixed
// switch prior, the χ² rule, or (no suffix) the file's switch priors.
std::string loop_handling_suffix(const Config& c) {
  if (c.dcs_phi > 0.0) return "_dcs";
  if (c.switch_prior > 0.0) return "_fixedprior";
  return c.chi2_switch_prior ? "_chi2prior" : "";
}

void bench_outliers(const fs::path& root, int repeat, const std::string& only, int max_iterations,
                    const std::string& priors, bool monotone_too, bool polish, double dcs_phi,
                    bool dcs_per_dof) {
  const std::map<std::string, fs::path> originals = {
      {"manhattan", root / "2d/manhattanOlson3500.g2o"},
      {"sphere2500", root / "3d/sphere2500.g2o"},
      {"city10000", root / "2d/city10000.g2o"}};
  std::map<std::string, Reference> references;
  std::vector<fs::path> files;
  if (fs::exists(root / "outliers"))
    for (const auto& entry : fs::directory_iterator(root / "outliers"))
      if (entry.path().extension() == ".g2o") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    const std::string stem = file.stem().string();
    if (!only.empty() && stem.find(only) == std::string::npos) continue;
    const std::string base = stem.substr(0, stem.find('_'));
    const auto original = originals.find(base);
    if (original == originals.end() || !fs::exists(original->second)) continue;
    if (!references.count(base)) {
      Reference ref;
      ref.solved = run_subslam(original->second, {"ref", SolveMethod::gauss_newton, true}).result;
      for (const Edge& e : ref.solved.graph.edges())
        ref.pairs[{ref.solved.vertex_ids[e.from], ref.solved.vertex_ids[e.to]}].push_back(e.measurement);
      references[base] = std::move(ref);
    }
    const Reference& ref = references[base];
    // The outlier-free solution: this file without its wrong loops (see Reference), switches
    // dropped, solved by chordal initialization + GN. Vertigo's
    // files may differ from the originals in initial values and measurements, so the original's
    // own solution is not the reference.
    PoseGraph clean;
    {
      const G2oGraph spoiled = read_g2o(file);
      clean.new_submap();
      for (const Vertex& v : spoiled.graph.vertices()) clean.add_vertex(v.pose, 0, v.id == 0);
      for (const Edge& e : spoiled.graph.edges())
        if (ref.is_true(spoiled.vertex_ids[e.from], spoiled.vertex_ids[e.to], e.measurement))
          clean.add_edge(e.kind, e.from, e.to, e.measurement, e.information);
      chordal_initialization(clean);
      SolveOptions o;
      o.error_model = ErrorModel::quaternion;
      o.planar = spoiled.planar;
      o.max_iterations = 100;
      GaussNewtonSolver<> solver;
      solver.solve(clean, o);
    }
    const bool switchable = stem.find("_switchable") != std::string::npos;
    std::vector<Config> configs;
    const double fixed_prior = std::strtod(priors.c_str(), nullptr);
    if (switchable && dcs_phi > 0.0) {
      Config c{"subslam_gn_dcs", SolveMethod::gauss_newton, false, false, true};
      c.dcs_phi = dcs_phi;
      c.dcs_per_dof = dcs_per_dof;
      configs.push_back(c);
    } else if (switchable && fixed_prior > 0.0) {
      Config c{"subslam_gn_switchable_fixedprior", SolveMethod::gauss_newton, false, false, true};
      c.switch_prior = fixed_prior;
      configs.push_back(c);
    } else if (switchable) {
      if (priors != "chi2")
        configs.push_back({"subslam_gn_switchable", SolveMethod::gauss_newton, false, false, true});
      if (priors != "file")
        configs.push_back({"subslam_gn_switchable_chi2prior", SolveMethod::gauss_newton, false, true, true});
    } else {
      configs.push_back({"subslam_gn_plain", SolveMethod::gauss_newton, false, false});
    }
    if (switchable) {
      // The default rule (LoopRobustness::staged) first; it ignores the other settings.
      Config c{"subslam_gn_staged", SolveMethod::gauss_newton, false, false, false};
      c.staged = true;
      configs.insert(configs.begin(), c);
    }
    if (switchable && monotone_too) {
      const std::size_t n = configs.size();
      for (std::size_t k = 0; k < n; ++k) {
        Config m = configs[k];
        m.robust = false;
        m.name = "subslam_gn_monotone" + loop_handling_suffix(m);
        configs.push_back(m);
      }
    }
    if (switchable && polish) {
      const std::size_t n = configs.size();
      for (std::size_t k = 0; k < n; ++k) {
        if (!configs[k].robust) continue;
        Config m = configs[k];
        m.polish = true;
        m.name += "_polish";
        configs.push_back(m);
      }
    }
    for (const Config& config : configs) {
    const Run r = best_of(repeat, [&] { return run_subslam(file, config, max_iterations); });
    const PoseGraph& g = r.result.graph;
    std::size_t outliers = 0, off = 0, true_off = 0;
    for (const Edge& e : g.edges()) {
      const bool outlier = !ref.is_true(r.result.vertex_ids[e.from], r.result.vertex_ids[e.to], e.measurement);
      outliers += outlier;
      const double value = r.switch_values.empty() ? (e.switch_ ? e.switch_->value : 1.0) : r.switch_values[e.id];
      if (e.switch_ && value < 0.5) {
        ++off;
        true_off += outlier;
      }
    }
    double raw_rmse = rmse(g, clean);
    if (!r.raw_poses.empty()) {
      PoseGraph raw = g;
      for (const Vertex& v : g.vertices()) raw.set_pose(v.id, r.raw_poses[v.id]);
      raw_rmse = rmse(raw, clean);
    }
    std::printf(
        "{\"bench\": \"outliers\", \"dataset\": \"%s\", \"solver\": \"%s\", \"outliers\": %zu, "
        "\"switched_off\": %zu, \"precision\": %.4f, \"recall\": %.4f, \"rmse\": %.5g, "
        "\"rmse_raw\": %.5g, \"switch_prior\": %g, \"dcs_phi\": %g, \"dcs_per_dof\": %s, \"chi2_final\": %.8g, \"iterations\": %d, \"polish_iterations\": %d, "
        "\"factorizations\": %d, \"pattern_rebuilds\": %d, \"converged\": %s, \"seconds\": %.4f, \"cpu_seconds\": %.4f}\n",
        stem.c_str(), config.name.c_str(), outliers, off,
        off ? static_cast<double>(true_off) / static_cast<double>(off) : (outliers ? 0.0 : 1.0),
        outliers ? static_cast<double>(true_off) / static_cast<double>(outliers) : 1.0,
        rmse(g, clean), raw_rmse, config.switch_prior, config.dcs_phi,
        config.dcs_per_dof ? "true" : "false", r.chi2_final, r.iterations, r.polish_iterations, r.factorizations, r.pattern_rebuilds,
        r.converged ? "true" : "false",
        r.seconds, r.cpu_seconds);
    std::fflush(stdout);
    }
  }
}

// `only` is empty (everything) or comma-separated substrings, one of which `name` must contain.
bool matches(const std::string& only, const std::string& name) {
  if (only.empty()) return true;
  std::size_t start = 0;
  while (start <= only.size()) {
    const std::size_t end = std::min(only.find(',', start), only.size());
    const std::string part = only.substr(start, end - start);
    if (!part.empty() && name.find(part) != std::string::npos) return true;
    start = end + 1;
  }
  return false;
}

// One spoiled graph of the generated set: a base file, a kind of wrong loops, their count, a seed.
struct Spoil {
  std::string base;  // path under the data root
  OutlierMode mode;
  std::size_t count;
  std::uint64_t seed;
};

const char* mode_name(OutlierMode m) {
  return m == OutlierMode::random ? "random" : m == OutlierMode::local ? "local" : "group";
}

// The generated set: every graph of 2d/ and 3d/ (tinyGrid3D, 9 vertices, is too small for 100
// wrong loops), with random, local and group wrong loops (groups of 10). `large` adds 2000 of
// each kind and more seeds (documented in docs/benchmarks.md; takes much longer).
std::vector<Spoil> spoil_set(bool large) {
  const char* bases[] = {"2d/MIT.g2o",         "2d/ais2klinik.g2o",  "2d/city10000.g2o",
                         "2d/intel.g2o",       "2d/manhattanOlson3500.g2o", "2d/ring.g2o",
                         "2d/ringCity.g2o",    "3d/smallGrid3D.g2o", "3d/sphere2500.g2o",
                         "3d/torus3D.g2o",     "3d/parking-garage.g2o", "3d/cubicle.g2o",
                         "3d/sphere_bignoise_vertex3.g2o"};
  std::vector<Spoil> out;
  for (const char* b : bases) {
    out.push_back({b, OutlierMode::random, 100, 11});
    out.push_back({b, OutlierMode::random, 1000, 12});
    out.push_back({b, OutlierMode::local, 300, 13});
    out.push_back({b, OutlierMode::group, 200, 14});
    if (large) {
      for (std::uint64_t seed : {21u, 22u, 23u}) {
        out.push_back({b, OutlierMode::random, 2000, seed});
        out.push_back({b, OutlierMode::local, 2000, seed});
        out.push_back({b, OutlierMode::group, 2000, seed});
        out.push_back({b, OutlierMode::random, 300, seed});
      }
    }
  }
  return out;
}

// A rule of the generated-outliers bench: how subslam_optimize would treat the file's loops.
struct Rule {
  const char* name;
  LoopRobustness robustness;
  bool polish;  // switchable / DCS: re-solve with the switches held at 0/1
};

// --outliers: makes each spoiled graph of spoil_set() (subslam_add_outliers' generator, switches
// with Vertigo's prior 1 on every loop) in a temporary folder, solves it with each rule as
// subslam_optimize does (parse included), and scores it: precision = share of the switched-off
// loops that are wrong, recall = share of the wrong loops switched off, RMSE of the positions
// against the solution of the graph without its wrong loops (chordal initialization + GN). One
// JSON line per graph and rule, then the worst row per rule and measure.
void bench_generated_outliers(const fs::path& root, const std::string& only, bool large, bool all_rules,
                              int repeat) {
  const fs::path dir = fs::temp_directory_path() / ("subslam_outliers_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::vector<Rule> rules = {{"staged", LoopRobustness::staged, false}};
  if (all_rules) {
    rules.push_back({"switchable", LoopRobustness::switchable, false});
    rules.push_back({"dcs_polish", LoopRobustness::dcs, true});
  }
  struct Worst {
    double precision = 2, recall = 2, rmse = -1;
    std::string precision_row, recall_row, rmse_row;
  };
  std::map<std::string, Worst> worst;
  std::map<std::string, G2oGraph> references;
  for (const Spoil& spoil : spoil_set(large)) {
    const fs::path base = root / spoil.base;
    if (!fs::exists(base)) continue;
    const std::string stem = base.stem().string();
    const std::string name = stem + "_" + mode_name(spoil.mode) + std::to_string(spoil.count) + "_s" +
                             std::to_string(spoil.seed);
    if (!matches(only, name)) continue;
    const bool repair = stem == "cubicle";
    G2oReadOptions ro;
    ro.repair_information = repair;
    if (!references.count(stem)) {
      // The outlier-free solution: chordal initialization and Gauss–Newton on the base file (the
      // lower χ² than from odometry on every graph here).
      references[stem] = run_subslam(base, {"ref", SolveMethod::gauss_newton, true}, 100, repair).result;
    }
    const PoseGraph& clean = references[stem].graph;
    G2oGraph spoiled = read_g2o(base, ro);
    const std::size_t original_edges = spoiled.graph.edge_count();
    OutlierOptions oo;
    oo.mode = spoil.mode;
    oo.count = spoil.count;
    oo.seed = spoil.seed;
    oo.planar = spoiled.planar;
    add_outlier_loops(spoiled.graph, oo);
    spoiled.switch_ids.resize(spoiled.graph.edge_count(), -1);
    for (const Edge& e : spoiled.graph.edges())
      if (e.kind == EdgeKind::loop && !e.switch_) spoiled.add_switch(e.id, 1.0);
    const fs::path file = dir / (name + ".g2o");
    write_g2o(file, spoiled);
    const auto bytes = fs::file_size(file);
    for (const Rule& rule : rules) {
      Config c{rule.name, SolveMethod::gauss_newton, false, false, rule.robustness != LoopRobustness::staged};
      c.polish = rule.polish;
      if (rule.robustness == LoopRobustness::dcs) c.dcs_phi = 1.0;
      c.staged = rule.robustness == LoopRobustness::staged;
      const Run r = best_of(repeat, [&] { return run_subslam(file, c, 100, repair); });
      const PoseGraph& g = r.result.graph;
      std::size_t wrong = 0, off = 0, wrong_off = 0;
      for (const Edge& e : g.edges()) {
        const bool outlier = e.id >= original_edges;
        wrong += outlier;
        const double value = r.switch_values.empty() ? (e.switch_ ? e.switch_->value : 1.0) : r.switch_values[e.id];
        if (e.switch_ && value < 0.5) {
          ++off;
          wrong_off += outlier;
        }
      }
      const double precision = off ? static_cast<double>(wrong_off) / static_cast<double>(off) : (wrong ? 0.0 : 1.0);
      const double recall = wrong ? static_cast<double>(wrong_off) / static_cast<double>(wrong) : 1.0;
      const double error = rmse(g, clean);
      char row[1024];
      std::snprintf(row, sizeof row,
                    "{\"bench\": \"outliers_generated\", \"graph\": \"%s\", \"vertices\": %zu, \"edges\": %zu, "
                    "\"outlier_kind\": \"%s\", \"outliers\": %zu, \"seed\": %llu, \"rule\": \"%s\", "
                    "\"precision\": %.4f, \"recall\": %.4f, \"rmse\": %.4g, \"switched_off\": %zu, "
                    "\"iterations\": %d, \"converged\": %s, \"seconds\": %.4f, \"cpu_seconds\": %.4f, "
                    "\"file_bytes\": %llu}",
                    stem.c_str(), g.vertex_count(), g.edge_count(), mode_name(spoil.mode), spoil.count,
                    static_cast<unsigned long long>(spoil.seed), rule.name, precision, recall, error, off,
                    r.iterations + r.polish_iterations, r.converged ? "true" : "false", r.seconds, r.cpu_seconds,
                    static_cast<unsigned long long>(bytes));
      std::printf("%s\n", row);
      std::fflush(stdout);
      Worst& w = worst[rule.name];
      if (precision < w.precision) { w.precision = precision; w.precision_row = row; }
      if (recall < w.recall) { w.recall = recall; w.recall_row = row; }
      if (error > w.rmse) { w.rmse = error; w.rmse_row = row; }
    }
    fs::remove(file);
  }
  for (const auto& [rule, w] : worst) {
    std::printf("{\"bench\": \"outliers_generated_worst\", \"rule\": \"%s\", \"by\": \"precision\", \"row\": %s}\n",
                rule.c_str(), w.precision_row.c_str());
    std::printf("{\"bench\": \"outliers_generated_worst\", \"rule\": \"%s\", \"by\": \"recall\", \"row\": %s}\n",
                rule.c_str(), w.recall_row.c_str());
    std::printf("{\"bench\": \"outliers_generated_worst\", \"rule\": \"%s\", \"by\": \"rmse\", \"row\": %s}\n",
                rule.c_str(), w.rmse_row.c_str());
  }
  fs::remove_all(dir);
}

// Time per iteration against size on generated sphere graphs; the exponents are the slopes of
// log(time per iteration) and log(flops per factorization) over log(vertices) between the
// smallest and the largest size. `ordering`: amd, nesdis (CholmodSupernodal::Options) or auto
// (CholmodSupernodal's default rule).
void bench_scaling(std::size_t max_vertices, const std::string& ordering) {
  std::vector<std::array<double, 3>> points;  // log n, log s/iteration, log flops
  for (std::size_t n : {1000, 3000, 10000, 30000, 100000}) {
    if (n > max_vertices) break;
    SyntheticOptions so;
    so.vertices = n;
    so.seed = 1;
    SyntheticGraph s = make_synthetic_graph(so);
    PoseGraph& g = s.graph;
    const Clock clock;
    SolveOptions o;
    o.max_iterations = 5;  // enough to time an iteration; the rows say whether it converged
    // CPU per iteration from the callback's clock readings, from the end of the first iteration
    // to the end of the last: the machine is shared, so wall time per iteration carries the load.
    std::vector<double> cpu_marks;
    o.callback = [&cpu_marks](const IterationRow&) {
      cpu_marks.push_back(Clock::cpu_now());
      return true;
    };
    CholmodSupernodal::Options lo;
    if (ordering == "amd") lo.ordering = CholmodSupernodal::Ordering::amd;
    if (ordering == "nesdis") lo.ordering = CholmodSupernodal::Ordering::nested_dissection;
    GaussNewtonSolver<> solver{CholmodSupernodal(lo)};
    const SolveReport rep = solver.solve(g, o);
    double it = 0, factorize = 0;
    for (const auto& row : rep.rows) {
      it += row.linearize_seconds + row.assemble_seconds + row.factorize_seconds + row.solve_seconds;
      factorize += row.factorize_seconds;
    }
    const double per = rep.rows.empty() ? 0.0 : it / static_cast<double>(rep.rows.size());
    const double it_cpu = cpu_marks.size() < 2 ? 0.0
                                                : (cpu_marks.back() - cpu_marks.front()) /
                                                      static_cast<double>(cpu_marks.size() - 1);
    double worst = 0.0;
    for (const Vertex& v : g.vertices())
      worst = std::max(worst, (v.pose.translation() - s.truth[v.id].translation()).norm());
    const CholmodSupernodal& linear = solver.linear_solver();
    std::printf("{\"bench\": \"scaling\", \"shape\": \"sphere\", \"vertices\": %zu, \"edges\": %zu, "
                "\"unknowns\": %zu, \"ordering\": \"%s\", \"factorization\": \"%s\", \"factor_flops\": %.4g, "
                "\"factor_nonzeros\": %zu, \"chi2_final\": %.8g, \"iterations\": %d, \"converged\": %s, "
                "\"seconds\": %.4f, \"cpu_seconds\": %.4f, \"setup_seconds\": %.4f, "
                "\"seconds_per_iteration\": %.5f, \"cpu_seconds_per_iteration\": %.5f, \"factorize_share\": %.3f, "
                "\"max_error_to_truth\": %.4g}\n",
                g.vertex_count(), g.edge_count(), rep.unknowns, linear.ordering(),
                linear.supernodal() ? "supernodal" : "simplicial", linear.factor_flops(), linear.factor_nonzeros(),
                rep.final_chi2, rep.iterations, rep.converged ? "true" : "false", clock.wall_seconds(),
                clock.cpu_seconds(), rep.setup_seconds, per, it_cpu, it > 0 ? factorize / it : 0.0, worst);
    std::fflush(stdout);
    points.push_back({std::log(static_cast<double>(g.vertex_count())), std::log(it_cpu), std::log(linear.factor_flops())});
  }
  if (points.size() >= 2) {
    const double span = points.back()[0] - points.front()[0];
    std::printf("{\"bench\": \"scaling_exponent\", \"shape\": \"sphere\", \"ordering\": \"%s\", "
                "\"cpu_per_iteration_exponent\": %.3f, \"flops_exponent\": %.3f}\n",
                ordering.c_str(), (points.back()[1] - points.front()[1]) / span,
                (points.back()[2] - points.front()[2]) / span);
  }
}

}  // namespace

int main(int argc, char** argv) {
  subslam::examples::configure_solver_process();
  fs::path root = fs::path(SUBSLAM_SHARED_DATA_DIR) / "posegraph";
  int repeat = 1;
  bool datasets = false, outliers = false, scaling = false, shared_outliers = false;
  bool large = false, all_rules = false;
  std::string only;
  int max_iterations = 50;
  std::string priors = "both";
  bool monotone_too = false, polish = false;
  std::string robust = "switchable";
  double dcs_phi = 1.0;
  bool dcs_per_dof = false;
  std::size_t max_vertices = 100000;
  std::string ordering = "auto";
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--data" && k + 1 < argc) root = argv[++k];
    else if (a == "--repeat" && k + 1 < argc) repeat = std::max(1, std::atoi(argv[++k]));
    else if (a == "--only" && k + 1 < argc) only = argv[++k];
    else if (a == "--max-iterations" && k + 1 < argc) max_iterations = std::max(1, std::atoi(argv[++k]));
    else if (a == "--max-vertices" && k + 1 < argc) max_vertices = std::strtoul(argv[++k], nullptr, 10);
    else if (a == "--switch-prior" && k + 1 < argc) priors = argv[++k];
    else if (a == "--ordering" && k + 1 < argc) ordering = argv[++k];
    else if (a == "--datasets") datasets = true;
    else if (a == "--monotone-too") monotone_too = true;
    else if (a == "--polish") polish = true;
    else if (a == "--robust" && k + 1 < argc) robust = argv[++k];
    else if (a == "--dcs-phi" && k + 1 < argc) dcs_phi = std::strtod(argv[++k], nullptr);
    else if (a == "--dcs-phi-per-dof") dcs_per_dof = true;
    else if (a == "--outliers") outliers = true;
    else if (a == "--outliers-shared") shared_outliers = true;
    else if (a == "--large") large = true;
    else if (a == "--rules" && k + 1 < argc) all_rules = std::string(argv[++k]) == "all";
    else if (a == "--scaling") scaling = true;
    else {
      std::fprintf(stderr, "usage: subslam_solver_bench [--data DIR] [--repeat N] [--datasets] [--outliers [--large] [--rules default|all]] [--outliers-shared] [--scaling]\n");
      return 2;
    }
  }
  if (!datasets && !outliers && !scaling && !shared_outliers) datasets = outliers = scaling = true;
  if ((robust != "switchable" && robust != "dcs") || !(dcs_phi > 0.0)) {
    std::fprintf(stderr, "subslam_solver_bench: --robust switchable|dcs, --dcs-phi X > 0\n");
    return 2;
  }
  if (!fs::exists(root) && (datasets || outliers || shared_outliers)) {
    std::fprintf(stderr, "subslam_solver_bench: no data at %s (use --data)\n", root.string().c_str());
    return 1;
  }
  if (datasets) bench_datasets(root, repeat, only);
  if (outliers) bench_generated_outliers(root, only, large, all_rules, repeat);
  if (shared_outliers)
    bench_outliers(root, repeat, only, max_iterations, priors, monotone_too, polish,
                   robust == "dcs" ? dcs_phi : 0.0, dcs_per_dof);
  if (ordering != "auto" && ordering != "amd" && ordering != "nesdis") {
    std::fprintf(stderr, "subslam_solver_bench: --ordering auto|amd|nesdis\n");
    return 2;
  }
  if (scaling) bench_scaling(max_vertices, ordering);
  return 0;
}
