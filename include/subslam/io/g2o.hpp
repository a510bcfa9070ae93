#pragma once
// g2o pose-graph files: read and write `VERTEX_SE3:QUAT`, `EDGE_SE3:QUAT`, `VERTEX_SE2`,
// `EDGE_SE2`, `FIX`, and Vertigo's switchable constraints (`VERTEX_SWITCH id value`,
// `EDGE_SWITCH_PRIOR switch_id 1 information`, `EDGE_SE3_SWITCHABLE from to switch_id pose info`,
// `EDGE_SE2_SWITCHABLE from to switch_id dx dy dθ info`).
//
// Units. g2o's 3D error is [t; q.vec], ours Log(E) = [υ; ω] with ω ≈ 2·q.vec, so the information
// of a 3D edge is converted on reading, Ω_log = S⁻¹·Ω_g2o·S⁻¹ with S = diag(1, 1, 1, 2, 2, 2), and
// back on writing; with ErrorModel::quaternion the solver reproduces g2o's χ² exactly. A 2D file
// is solved as a planar SE(3) problem: its [x, y, θ] information goes to [υx, υy, ωz] (2D errors
// use θ itself), and z, roll and pitch get the mean x/y and the θ information (their residuals
// stay zero in a planar graph, so χ² does not change). Written back in 2D.
//
// Edges of switchable tags become `EdgeKind::loop` with a Switch; other edges are `tracking`
// when they join consecutive file ids and `loop` otherwise. All vertices go into submap 0.
// Errors: `Error(parse)` naming the file and line for a malformed line, a NaN or infinity, a
// non-positive-definite information, a duplicate id, an edge to a missing vertex or switch;
// `Error(unsupported)` for a tag subslam does not read or a file mixing 2D and 3D; `Error(io)`
// when the file cannot be opened or written.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <vector>


#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/small_cholesky.hpp"
#include "subslam/core/symmetric_eigen.hpp"
#include "subslam/graph/pose_graph.hpp"
#include "subslam/io/text.hpp"

namespace subslam {

struct G2oReadOptions {
  /// Replace a symmetric but not positive definite information matrix by its eigenvalues
  /// clamped to at least 1e-6 of the largest one (some public files, e.g. cubicle, carry such
  /// matrices), instead of rejecting the file. Counted in `G2oGraph::repaired_information`.
  bool repair_information = false;
  void validate() const {}
};

/// A pose graph with what it takes to write it back the way the file had it.
struct G2oGraph {
  PoseGraph graph;
  /// The file is 2D (VERTEX_SE2 / EDGE_SE2): written back in 2D.
  bool planar = false;
  /// File id of each graph vertex (graph.vertex(k) was `VERTEX_* vertex_ids[k]`).
  std::vector<std::int64_t> vertex_ids;
  /// File id of each graph edge's switch variable, -1 for an edge without a switch.
  std::vector<std::int64_t> switch_ids;
  /// How many information matrices were repaired (G2oReadOptions::repair_information).
  std::size_t repaired_information = 0;

  /// Graph vertex of a file id, or nothing.
  std::optional<VertexId> vertex_of(std::int64_t file_id) const {
    const auto it = std::find(vertex_ids.begin(), vertex_ids.end(), file_id);
    if (it == vertex_ids.end()) return std::nullopt;
    return static_cast<VertexId>(it - vertex_ids.begin());
  }
  /// A file id no vertex or switch uses yet (one more than the largest, then counting up).
  std::int64_t take_free_id() {
    if (next_id_ >= 0) return next_id_++;
    std::int64_t m = -1;
    for (auto id : vertex_ids) m = std::max(m, id);
    for (auto id : switch_ids) m = std::max(m, id);
    next_id_ = m + 2;
    return m + 1;
  }
  /// Adds a switch (value 1, given prior information) to `edge`, with a fresh file id.
  void add_switch(EdgeId edge, double prior_information = 1.0);

 private:
  std::int64_t next_id_ = -1;
};

namespace detail {

// S⁻¹·Ω·S⁻¹ (to Log units) or S·Ω·S (to g2o units), S = diag(1, 1, 1, 2, 2, 2).
inline Matrix6 g2o_information_scale(const Matrix6& m, bool to_log) {
  const double f = to_log ? 0.5 : 2.0;
  Matrix6 out = m;
  out.topRightCorner<3, 3>() *= f;
  out.bottomLeftCorner<3, 3>() *= f;
  out.bottomRightCorner<3, 3>() *= f * f;
  return out;
}

class G2oLineReader {
 public:
  G2oLineReader(const std::string& file, std::size_t line, std::string_view text,
                std::size_t* repaired)
      : file_(file), line_(line), text_(text), repaired_(repaired) {}

  [[noreturn]] void fail(const std::string& message, ErrorKind kind = ErrorKind::parse) const {
    throw Error(kind, file_, line_, message);
  }

  std::string_view token() {
    while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  double number(const char* what) {
    const std::string_view t = token();
    if (t.empty()) fail(std::string("missing ") + what);
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size()) {
      // from_chars rejects "nan"/"inf" spelled in some ways; report non-finite values uniformly.
      const std::string s(t);
      char* end = nullptr;
      const double w = std::strtod(s.c_str(), &end);
      if (end != s.c_str() + s.size())
        fail(std::string("malformed ") + what + " '" + s + "'");
      v = w;
    }
    if (!std::isfinite(v)) fail(std::string(what) + " is not finite");
    return v;
  }

  std::int64_t id(const char* what) {
    const std::string_view t = token();
    if (t.empty()) fail(std::string("missing ") + what);
    std::int64_t v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size())
      fail(std::string("malformed ") + what + " '" + std::string(t) + "'");
    return v;
  }

  void expect_end() {
    const std::string_view t = token();
    if (!t.empty()) fail("unexpected extra value '" + std::string(t) + "'");
  }
  bool at_end() {
    while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
    return pos_ >= text_.size();
  }

  SE3 pose3() {
    Vector3 t;
    for (int k = 0; k < 3; ++k) t[k] = number("translation");
    double q[4];
    for (double& c : q) c = number("quaternion");
    Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);  // file order qx qy qz qw
    // Scaled by its largest component first: the norm of huge components overflows to inf.
    const double largest = quat.coeffs().cwiseAbs().maxCoeff();
    if (!(largest > 1e-12)) fail("quaternion has zero norm");
    quat.coeffs() /= largest;
    return SE3(quat.normalized(), t);
  }

  SE3 pose2() {
    const double x = number("x"), y = number("y"), theta = number("theta");
    return SE3(SO3::exp(Vector3(0, 0, theta)), Vector3(x, y, 0));
  }

  // 21 values, upper triangle by rows, g2o units; returned in Log units.
  Matrix6 information3() {
    Matrix6 m;
    for (int r = 0; r < 6; ++r)
      for (int c = r; c < 6; ++c) m(r, c) = m(c, r) = number("information");
    check_information(m);
    return g2o_information_scale(m, true);
  }

  // 6 values (xx xy xθ yy yθ θθ); returned as a 6×6 in Log units, see the header comment.
  Matrix6 information2() {
    Eigen::Matrix3d m;
    for (int r = 0; r < 3; ++r)
      for (int c = r; c < 3; ++c) m(r, c) = m(c, r) = number("information");
    if (!SmallCholesky<3>(m).positive_definite()) m = repair(m);
    Matrix6 out = Matrix6::Zero();
    const int map[3] = {0, 1, 5};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out(map[r], map[c]) = m(r, c);
    out(2, 2) = 0.5 * (m(0, 0) + m(1, 1));
    out(3, 3) = out(4, 4) = m(2, 2);
    return out;
  }

  void check_information(Matrix6& m) {
    if (const char* why = PoseGraph::information_problem(m)) {
      if (repaired_ == nullptr || std::string_view(why) != "information is not positive definite")
        fail(why);
      m = repair(m);
    }
  }

  template <class M>
  M repair(const M& m) {
    if (repaired_ == nullptr) fail("information is not positive definite");
    const auto eig = symmetric_eigen<M::RowsAtCompileTime>(m);
    const double top = eig.values.maxCoeff();
    if (!(top > 0.0)) fail("information has no positive eigenvalue");
    ++*repaired_;
    const M clamped = eig.values.cwiseMax(1e-6 * top).asDiagonal();
    return eig.vectors * clamped * eig.vectors.transpose();
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

  const std::string& file_;
  std::size_t line_;
  std::string_view text_;
  std::size_t* repaired_;
  std::size_t pos_ = 0;
};

inline void g2o_put(std::string& out, double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  out.append(buf, r.ptr);
}

}  // namespace detail

inline void G2oGraph::add_switch(EdgeId edge, double prior_information) {
  if (graph.edge(edge).switch_)
    throw Error(ErrorKind::invalid_argument,
                "G2oGraph::add_switch: edge " + std::to_string(edge) + " already has a switch");
  const std::int64_t id = take_free_id();
  graph.set_switch(edge, Switch{1.0, prior_information});
  switch_ids[edge] = id;
}

/// Parses g2o text; `name` is used in error messages.
inline G2oGraph parse_g2o(std::string_view text, const std::string& name,
                          const G2oReadOptions& options = {}) {
  options.validate();
  G2oGraph out;
  out.graph.new_submap();
  struct PendingEdge {
    std::size_t line;
    std::int64_t from, to, switch_id;
    bool switchable;
    SE3 measurement;
    Matrix6 information;
  };
  std::vector<PendingEdge> pending;
  // At most one element per line: reserving avoids regrowing the large PendingEdge records.
  pending.reserve(static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1);
  std::unordered_map<std::int64_t, VertexId> vertex_index;
  std::unordered_map<std::int64_t, double> switch_value;
  std::unordered_map<std::int64_t, double> switch_prior;
  std::unordered_map<std::int64_t, std::size_t> switch_line;
  std::vector<std::pair<std::size_t, std::int64_t>> fixes;
  int dimension = 0;  // 2 or 3 once known
  std::size_t dimension_line = 0;

  std::size_t line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    detail::G2oLineReader r(name, line_number, line,
                            options.repair_information ? &out.repaired_information : nullptr);
    if (r.at_end()) continue;
    const std::string_view tag = r.token();
    if (tag.front() == '#') continue;
    const auto set_dimension = [&](int d) {
      if (dimension == 0) {
        dimension = d;
        dimension_line = line_number;
      } else if (dimension != d) {
        r.fail("mixes 2D and 3D elements (the first of the other kind is at line " +
                   std::to_string(dimension_line) + ")",
               ErrorKind::unsupported);
      }
    };
    if (tag == "VERTEX_SE3:QUAT" || tag == "VERTEX_SE2") {
      const bool three = tag == "VERTEX_SE3:QUAT";
      set_dimension(three ? 3 : 2);
      const std::int64_t id = r.id("vertex id");
      const SE3 pose = three ? r.pose3() : r.pose2();
      r.expect_end();
      if (vertex_index.count(id) || switch_line.count(id))
        r.fail("duplicate id " + std::to_string(id));
      try {
        vertex_index[id] = out.graph.add_vertex(pose, 0);
      } catch (const Error& error) {
        r.fail(error.message());
      }
      out.vertex_ids.push_back(id);
    } else if (tag == "EDGE_SE3:QUAT" || tag == "EDGE_SE2" || tag == "EDGE_SE3_SWITCHABLE" ||
               tag == "EDGE_SE2_SWITCHABLE") {
      const bool three = tag == "EDGE_SE3:QUAT" || tag == "EDGE_SE3_SWITCHABLE";
      const bool switchable = tag == "EDGE_SE3_SWITCHABLE" || tag == "EDGE_SE2_SWITCHABLE";
      set_dimension(three ? 3 : 2);
      PendingEdge e;
      e.line = line_number;
      e.from = r.id("from id");
      e.to = r.id("to id");
      e.switchable = switchable;
      e.switch_id = switchable ? r.id("switch id") : -1;
      e.measurement = three ? r.pose3() : r.pose2();
      e.information = three ? r.information3() : r.information2();
      r.expect_end();
      pending.push_back(e);
    } else if (tag == "VERTEX_SWITCH") {
      const std::int64_t id = r.id("switch id");
      const double value = r.number("switch value");
      r.expect_end();
      if (vertex_index.count(id) || switch_line.count(id))
        r.fail("duplicate id " + std::to_string(id));
      switch_value[id] = value;
      switch_line[id] = line_number;
    } else if (tag == "EDGE_SWITCH_PRIOR") {
      const std::int64_t id = r.id("switch id");
      const double prior = r.number("switch prior");
      const double information = r.number("switch prior information");
      r.expect_end();
      if (prior != 1.0) r.fail("switch priors other than 1 are not supported", ErrorKind::unsupported);
      if (!(information > 0.0)) r.fail("switch prior information must be positive");
      if (switch_prior.count(id)) r.fail("second prior for switch " + std::to_string(id));
      switch_prior[id] = information;
    } else if (tag == "FIX") {
      if (r.at_end()) r.fail("FIX without a vertex id");
      while (!r.at_end()) fixes.emplace_back(line_number, r.id("fixed vertex id"));
    } else {
      r.fail("unsupported tag '" + std::string(tag) + "'", ErrorKind::unsupported);
    }
  }
  out.planar = dimension == 2;

  const auto vertex = [&](std::int64_t id, std::size_t line) {
    const auto it = vertex_index.find(id);
    if (it == vertex_index.end())
      throw Error(ErrorKind::parse, name, line, "edge to missing vertex " + std::to_string(id));
    return it->second;
  };
  for (const PendingEdge& e : pending) {
    const VertexId from = vertex(e.from, e.line), to = vertex(e.to, e.line);
    if (from == to)
      throw Error(ErrorKind::parse, name, e.line, "edge from a vertex to itself");
    std::optional<Switch> sw;
    EdgeKind kind = (e.to - e.from == 1 || e.from - e.to == 1) ? EdgeKind::tracking : EdgeKind::loop;
    if (e.switchable) {
      const auto it = switch_value.find(e.switch_id);
      if (it == switch_value.end())
        throw Error(ErrorKind::parse, name, e.line,
                    "edge to missing switch " + std::to_string(e.switch_id));
      const auto p = switch_prior.find(e.switch_id);
      sw = Switch{it->second, p == switch_prior.end() ? 1.0 : p->second};
      kind = EdgeKind::loop;
    }
    try {
      out.graph.add_edge(kind, from, to, e.measurement, e.information, sw);
    } catch (const Error& error) {
      throw Error(ErrorKind::parse, name, e.line, error.message());
    }
    out.switch_ids.push_back(sw ? e.switch_id : -1);
  }
  for (const auto& [line, id] : fixes) {
    const auto it = vertex_index.find(id);
    if (it == vertex_index.end())
      throw Error(ErrorKind::parse, name, line, "FIX of missing vertex " + std::to_string(id));
    out.graph.set_fixed(it->second, true);
  }
  return out;
}

/// Reads a g2o file (see the header comment for what is accepted and which errors it throws).
inline G2oGraph read_g2o(const std::filesystem::path& path, const G2oReadOptions& options = {}) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::io, path.string(), "cannot open g2o file");
  // One read into a string of the file's size (not through a stringstream, which copies the
  // text twice); the loop still reads to the end if the file grows meanwhile.
  std::string text;
  std::error_code size_error;
  const auto size = std::filesystem::file_size(path, size_error);
  if (!size_error) text.reserve(static_cast<std::size_t>(size));
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0)
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw Error(ErrorKind::io, path.string(), "read error");
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw Error(ErrorKind::parse, path.string(), "empty g2o file");
  return parse_g2o(text, path.string(), options);
}

/// The g2o text of `g`: vertices, FIX lines, switches, edges, in graph order.
inline std::string format_g2o(const G2oGraph& g) {
  const PoseGraph& graph = g.graph;
  if (g.vertex_ids.size() != graph.vertex_count() || g.switch_ids.size() != graph.edge_count())
    throw Error(ErrorKind::invalid_argument, "format_g2o: id tables do not match the graph");
  std::string out;
  out.reserve(graph.vertex_count() * 80 + graph.edge_count() * 220);
  const auto put = [&](double v) {
    out.push_back(' ');
    detail::g2o_put(out, v);
  };
  const auto put_id = [&](std::int64_t id) {
    out.push_back(' ');
    out += std::to_string(id);
  };
  const auto put_pose = [&](const SE3& p) {
    if (g.planar) {
      const Matrix3 r = p.rotation_matrix();
      put(p.translation().x());
      put(p.translation().y());
      put(std::atan2(r(1, 0), r(0, 0)));
    } else {
      const Eigen::Quaterniond& q = p.quaternion();
      for (int k = 0; k < 3; ++k) put(p.translation()[k]);
      put(q.x());
      put(q.y());
      put(q.z());
      put(q.w());
    }
  };
  for (const Vertex& v : graph.vertices()) {
    out += g.planar ? "VERTEX_SE2" : "VERTEX_SE3:QUAT";
    put_id(g.vertex_ids[v.id]);
    put_pose(v.pose);
    out.push_back('\n');
  }
  for (const Vertex& v : graph.vertices()) {
    if (!v.fixed) continue;
    out += "FIX";
    put_id(g.vertex_ids[v.id]);
    out.push_back('\n');
  }
  for (const Edge& e : graph.edges()) {
    const bool sw = e.switch_.has_value();
    if (sw) {
      if (g.switch_ids[e.id] < 0)
        throw Error(ErrorKind::invalid_argument,
                    "format_g2o: edge " + std::to_string(e.id) + " has a switch without a file id");
      out += "VERTEX_SWITCH";
      put_id(g.switch_ids[e.id]);
      put(e.switch_->value);
      out += "\nEDGE_SWITCH_PRIOR";
      put_id(g.switch_ids[e.id]);
      out += " 1";
      put(e.switch_->prior_information);
      out.push_back('\n');
    }
    if (g.planar)
      out += sw ? "EDGE_SE2_SWITCHABLE" : "EDGE_SE2";
    else
      out += sw ? "EDGE_SE3_SWITCHABLE" : "EDGE_SE3:QUAT";
    put_id(g.vertex_ids[e.from]);
    put_id(g.vertex_ids[e.to]);
    if (sw) put_id(g.switch_ids[e.id]);
    put_pose(e.measurement);
    if (g.planar) {
      const int map[3] = {0, 1, 5};
      for (int r = 0; r < 3; ++r)
        for (int c = r; c < 3; ++c) put(e.information(map[r], map[c]));
    } else {
      const Matrix6 m = detail::g2o_information_scale(e.information, false);
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) put(m(r, c));
    }
    out.push_back('\n');
  }
  return out;
}

/// Writes `g` to `path` atomically (detail::write_file_atomically).
inline void write_g2o(const std::filesystem::path& path, const G2oGraph& g) {
  detail::write_file_atomically(path, std::string_view(format_g2o(g)));
}

}  // namespace subslam
