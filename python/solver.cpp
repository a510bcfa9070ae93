// The pose graph, g2o files and the pose-graph solver.

#include <optional>
#include <string>

#include "bindings.hpp"
#include "subslam/graph/pose_graph.hpp"
#include "subslam/io/g2o.hpp"
#include "subslam/solver/blas_threads.hpp"
#include "subslam/solver/chordal_initialization.hpp"
#include "subslam/solver/gauss_newton_solver.hpp"
#include "subslam/solver/switch_prior.hpp"

namespace subslam::python {

namespace {

// What subslam_optimize solves a file with unless told otherwise: g2o's own error (so that χ²
// compares with g2o's), 100 iterations, and for a graph with switches all GN steps taken and
// the switched-off loops decoupled (examples/optimize.cpp).
SolveOptions g2o_solve_options(const G2oGraph& g) {
  SolveOptions o;
  o.error_model = ErrorModel::quaternion;
  o.max_iterations = 100;
  bool has_switches = false;
  for (const Edge& e : g.graph.edges()) has_switches = has_switches || e.switch_.has_value();
  o.monotone = !has_switches;
  o.decouple_switch_below = has_switches ? 0.01 : 0.0;
  o.planar = g.planar;
  return o;
}

SolveReport solve(PoseGraph& graph, SolveOptions options, const std::string& init, bool fix_first) {
  if (init != "odometry" && init != "chordal")
    throw py::value_error("optimize: init must be 'odometry' or 'chordal', got '" + init + "'");
  if (graph.empty()) throw Error(ErrorKind::invalid_argument, "optimize: the graph has no vertices");
  options.validate();
  py::gil_scoped_release nogil;
  // As subslam_optimize: without a fixed vertex the first one holds the gauge during the solve
  // and is released after it.
  const bool auto_fixed = fix_first && graph.fixed_vertex_count() == 0;
  if (auto_fixed) graph.set_fixed(0, true);
  struct Release {
    PoseGraph& graph;
    bool active;
    ~Release() {
      if (active) graph.set_fixed(0, false);
    }
  } release{graph, auto_fixed};
  if (init == "chordal") chordal_initialization(graph);
  GaussNewtonSolver<CholmodSupernodal> solver;
  return solver.solve(graph, options);
}

py::array_t<double> vertex_matrices(const PoseGraph& graph) {
  py::array_t<double> out({static_cast<py::ssize_t>(graph.vertex_count()), py::ssize_t{4}, py::ssize_t{4}});
  auto a = out.mutable_unchecked<3>();
  for (const Vertex& v : graph.vertices()) {
    const Matrix4 m = v.pose.matrix();
    for (py::ssize_t r = 0; r < 4; ++r)
      for (py::ssize_t c = 0; c < 4; ++c) a(static_cast<py::ssize_t>(v.id), r, c) = m(r, c);
  }
  return out;
}

void bind_graph(py::module_& m) {
  py::enum_<EdgeKind>(m, "EdgeKind").value("tracking", EdgeKind::tracking).value("loop", EdgeKind::loop);

  py::class_<Vertex>(m, "Vertex")
      .def_readonly("id", &Vertex::id)
      .def_readonly("pose", &Vertex::pose, "Camera-to-world.")
      .def_readonly("submap", &Vertex::submap)
      .def_readonly("fixed", &Vertex::fixed)
      .def_readonly("active", &Vertex::active);

  py::class_<Edge>(m, "Edge", "Z = X_from⁻¹·X_to with its 6×6 information ([υ; ω] order).")
      .def_readonly("id", &Edge::id)
      .def_readonly("kind", &Edge::kind)
      .def_readonly("from_vertex", &Edge::from)
      .def_readonly("to_vertex", &Edge::to)
      .def_readonly("measurement", &Edge::measurement)
      .def_readonly("information", &Edge::information)
      .def_property_readonly("switch_value", [](const Edge& e) -> std::optional<double> {
        return e.switch_ ? std::optional<double>(e.switch_->value) : std::nullopt;
      }, "The switch variable s of a switchable loop, None without one.")
      .def("is_on", &Edge::is_on, py::arg("threshold") = 0.5);

  py::class_<PoseGraph>(m, "PoseGraph", "The SE(3) pose graph with submaps and switchable loops (graph/pose_graph.hpp).")
      .def(py::init<>())
      .def("new_submap", &PoseGraph::new_submap)
      .def("add_vertex", &PoseGraph::add_vertex, py::arg("pose"), py::arg("submap"), py::arg("fixed") = false)
      .def(
          "add_edge",
          [](PoseGraph& g, EdgeKind kind, VertexId from, VertexId to, const SE3& measurement,
             const Matrix6& information, std::optional<double> switch_prior) {
            std::optional<Switch> sw;
            if (switch_prior) sw = Switch{1.0, *switch_prior};
            return g.add_edge(kind, from, to, measurement, information, sw);
          },
          py::arg("kind"), py::arg("from_vertex"), py::arg("to_vertex"), py::arg("measurement"),
          py::arg("information") = Matrix6(Matrix6::Identity()), py::arg("switch_prior") = py::none(),
          "A switch (value 1, this prior information) when `switch_prior` is given.")
      .def("vertex", &PoseGraph::vertex, py::arg("id"))
      .def("edge", &PoseGraph::edge, py::arg("id"))
      .def_property_readonly("vertices", [](const PoseGraph& g) { return std::vector<Vertex>(g.vertices().begin(), g.vertices().end()); })
      .def_property_readonly("edges", [](const PoseGraph& g) { return std::vector<Edge>(g.edges().begin(), g.edges().end()); })
      .def("poses", &vertex_matrices, "Every vertex pose as an N×4×4 array.")
      .def("set_pose", &PoseGraph::set_pose, py::arg("id"), py::arg("pose"))
      .def("set_fixed", &PoseGraph::set_fixed, py::arg("id"), py::arg("fixed"))
      .def_property_readonly("vertex_count", &PoseGraph::vertex_count)
      .def_property_readonly("edge_count", &PoseGraph::edge_count)
      .def_property_readonly("submap_count", &PoseGraph::submap_count)
      .def_property_readonly("fixed_vertex_count", &PoseGraph::fixed_vertex_count)
      .def("component_labels", &PoseGraph::component_labels, py::arg("threshold") = 0.5)
      .def("__len__", &PoseGraph::vertex_count)
      .def("__copy__", [](const PoseGraph& g) { return g; })
      .def("__deepcopy__", [](const PoseGraph& g, const py::dict&) { return g; })
      .def("__repr__", [](const PoseGraph& g) {
        return "PoseGraph(" + std::to_string(g.vertex_count()) + " vertices, " + std::to_string(g.edge_count()) +
               " edges, " + std::to_string(g.submap_count()) + " submaps)";
      });

  py::class_<G2oGraph>(m, "G2oGraph", "A pose graph read from a g2o file, with the file's ids and dimension.")
      .def_readwrite("graph", &G2oGraph::graph)
      .def_readonly("planar", &G2oGraph::planar, "The file is 2D (VERTEX_SE2 / EDGE_SE2).")
      .def_readonly("vertex_ids", &G2oGraph::vertex_ids)
      .def_readonly("switch_ids", &G2oGraph::switch_ids)
      .def_readonly("repaired_information", &G2oGraph::repaired_information)
      .def("add_switch", &G2oGraph::add_switch, py::arg("edge"), py::arg("prior_information") = 1.0)
      .def(
          "add_loop_switches",
          [](G2oGraph& g, std::optional<double> prior) {
            const double information = prior.value_or(chi2_switch_prior(g.planar ? 3 : 6));
            std::size_t added = 0;
            for (const Edge& e : g.graph.edges())
              if (e.kind == EdgeKind::loop && !e.switch_) {
                g.add_switch(e.id, information);
                ++added;
              }
            return added;
          },
          py::arg("prior_information") = py::none(),
          "A switch on every loop edge without one (subslam_optimize --robust): prior information "
          "from the 99.9 % χ² rule when None. Returns how many were added.");

  m.def(
      "read_g2o",
      [](const std::filesystem::path& path, bool repair_information) {
        G2oReadOptions options;
        options.repair_information = repair_information;
        py::gil_scoped_release nogil;
        return read_g2o(path, options);
      },
      py::arg("path"), py::arg("repair_information") = false,
      "VERTEX_SE3:QUAT / EDGE_SE3:QUAT / FIX (and the 2D forms); subslam.Error naming file and line.");
  m.def(
      "write_g2o",
      [](const std::filesystem::path& path, const G2oGraph& g) {
        py::gil_scoped_release nogil;
        write_g2o(path, g);
      },
      py::arg("path"), py::arg("graph"), "Writes atomically, every switch included.");
}

void bind_solve(py::module_& m) {
  py::enum_<SolveMethod>(m, "SolveMethod")
      .value("gauss_newton", SolveMethod::gauss_newton)
      .value("levenberg_marquardt", SolveMethod::levenberg_marquardt);
  py::enum_<LoopRobustness>(m, "LoopRobustness")
      .value("switchable", LoopRobustness::switchable)
      .value("dcs", LoopRobustness::dcs)
      .value("staged", LoopRobustness::staged);
  py::enum_<ErrorModel>(m, "ErrorModel").value("log", ErrorModel::log).value("quaternion", ErrorModel::quaternion);
  py::enum_<Retraction>(m, "Retraction").value("product", Retraction::product).value("exp", Retraction::exp);
  py::enum_<StopReason>(m, "StopReason")
      .value("function_tolerance", StopReason::function_tolerance)
      .value("gradient_tolerance", StopReason::gradient_tolerance)
      .value("step_tolerance", StopReason::step_tolerance)
      .value("max_iterations", StopReason::max_iterations)
      .value("callback", StopReason::callback)
      .value("no_progress", StopReason::no_progress)
      .value("nothing_to_solve", StopReason::nothing_to_solve);

  py::class_<SolveOptions>(m, "SolveOptions", "Options of the pose-graph solver (solver/pose_graph_solver.hpp).")
      .def(py::init<>())
      .def_static("for_g2o", &g2o_solve_options, py::arg("graph"),
                  "The settings subslam_optimize uses for this file by default.")
      .def_readwrite("method", &SolveOptions::method)
      .def_readwrite("monotone", &SolveOptions::monotone)
      .def_readwrite("max_iterations", &SolveOptions::max_iterations)
      .def_readwrite("function_tolerance", &SolveOptions::function_tolerance)
      .def_readwrite("predict_stop", &SolveOptions::predict_stop)
      .def_readwrite("gradient_tolerance", &SolveOptions::gradient_tolerance)
      .def_readwrite("step_tolerance", &SolveOptions::step_tolerance)
      .def_readwrite("initial_lambda", &SolveOptions::initial_lambda)
      .def_readwrite("max_lambda", &SolveOptions::max_lambda)
      .def_readwrite("optimize_switches", &SolveOptions::optimize_switches)
      .def_readwrite("loop_robustness", &SolveOptions::loop_robustness)
      .def_readwrite("staged_max_rounds", &SolveOptions::staged_max_rounds)
      .def_readwrite("dcs_phi", &SolveOptions::dcs_phi)
      .def_readwrite("gauge_prior_information", &SolveOptions::gauge_prior_information)
      .def_readwrite("error_model", &SolveOptions::error_model)
      .def_readwrite("retraction", &SolveOptions::retraction)
      .def_readwrite("planar", &SolveOptions::planar)
      .def_readwrite("decouple_switch_below", &SolveOptions::decouple_switch_below)
      .def("validate", &SolveOptions::validate);

  py::class_<IterationRow>(m, "IterationRow")
      .def_readonly("iteration", &IterationRow::iteration)
      .def_readonly("chi2", &IterationRow::chi2)
      .def_readonly("relative_decrease", &IterationRow::relative_decrease)
      .def_readonly("gradient_max", &IterationRow::gradient_max)
      .def_readonly("step_max", &IterationRow::step_max)
      .def_readonly("lambda_", &IterationRow::lambda)
      .def_readonly("trials", &IterationRow::trials)
      .def_readonly("seconds", &IterationRow::seconds);

  py::class_<SolveReport>(m, "SolveReport", "The summary of a solve.")
      .def_property_readonly("solver", [](const SolveReport& r) { return std::string(r.solver); })
      .def_property_readonly("linear_solver", [](const SolveReport& r) { return std::string(r.linear_solver); })
      .def_readonly("method", &SolveReport::method)
      .def_readonly("vertices", &SolveReport::vertices)
      .def_readonly("edges", &SolveReport::edges)
      .def_readonly("switches", &SolveReport::switches)
      .def_readonly("unknowns", &SolveReport::unknowns)
      .def_readonly("initial_chi2", &SolveReport::initial_chi2)
      .def_readonly("final_chi2", &SolveReport::final_chi2)
      .def_readonly("iterations", &SolveReport::iterations)
      .def_readonly("converged", &SolveReport::converged)
      .def_readonly("stop_reason", &SolveReport::stop_reason)
      .def_readonly("staged_rounds", &SolveReport::staged_rounds)
      .def_readonly("total_seconds", &SolveReport::total_seconds)
      .def_readonly("rows", &SolveReport::rows)
      .def("factorizations", &SolveReport::factorizations)
      .def("brief_report", &SolveReport::brief_report)
      .def("full_report", &SolveReport::full_report)
      .def("__repr__", [](const SolveReport& r) { return "<SolveReport " + r.brief_report() + ">"; });

  m.def(
      "optimize",
      [](G2oGraph& g, std::optional<SolveOptions> options, const std::string& init, bool fix_first) {
        return solve(g.graph, options.value_or(g2o_solve_options(g)), init, fix_first);
      },
      py::arg("graph"), py::arg("options") = py::none(), py::kw_only(), py::arg("init") = "odometry",
      py::arg("fix_first") = true,
      "Optimizes the graph in place with Gauss–Newton on CHOLMOD and returns the SolveReport. "
      "`options` None: SolveOptions.for_g2o(graph), as subslam_optimize. `init` 'chordal' "
      "re-estimates the poses first. `fix_first`: without a fixed vertex, vertex 0 holds the "
      "gauge during the solve. The GIL is released meanwhile.");
  m.def(
      "optimize",
      [](PoseGraph& graph, std::optional<SolveOptions> options, const std::string& init, bool fix_first) {
        return solve(graph, options.value_or(SolveOptions{}), init, fix_first);
      },
      py::arg("graph"), py::arg("options") = py::none(), py::kw_only(), py::arg("init") = "odometry",
      py::arg("fix_first") = true, "As above on a PoseGraph; `options` None: SolveOptions().");
  m.def("chi2_switch_prior", &chi2_switch_prior, py::arg("dof"),
        "Switch-prior information from the 99.9 % χ² quantile of `dof` degrees of freedom.");
  m.def("set_blas_threads", &set_blas_threads, py::arg("threads"),
        "Threads of the BLAS under CHOLMOD (OpenBLAS's openblas_set_num_threads), for the whole\n"
        "process, numpy's BLAS included when it is the same library; False when that BLAS has no\n"
        "such setter (ATLAS, the reference BLAS). One thread suits small machines best.");
}

}  // namespace

void bind_solver(py::module_& m) {
  bind_graph(m);
  bind_solve(m);
}

}  // namespace subslam::python
