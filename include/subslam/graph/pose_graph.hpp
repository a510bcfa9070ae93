#pragma once
// The global pose graph of the paper (section IV): one SE(3) vertex per keyframe, grouped into
// submaps; tracking edges inside a submap, loop-closure edges (usually between submaps) that may
// carry a switchable constraint (Sünderhauf & Protzel, IROS 2012).
//
// Conventions (core/types.hpp): a vertex pose is camera-to-world, X = T_world_cam. An edge from i
// to j measures Z = X_i⁻¹·X_j; its residual is e = Log(Z⁻¹·X_i⁻¹·X_j) in the tangent order
// [υ; ω] and its 6×6 information weighs e in that order (translation first).
//
// Ids are dense and stable: the n-th vertex (edge) added has id n, and nothing is ever erased,
// only marked inactive, so ids index straight into `vertices()` / `edges()`. Insertion is
// amortized O(1); `edges_of(v)` lists a vertex's edges without a search.
//
// Not thread-safe: a graph shared between threads needs the caller's lock or a copy.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>


#include "subslam/core/disjoint_sets.hpp"
#include "subslam/core/error.hpp"
#include "subslam/core/ids.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/small_cholesky.hpp"
#include "subslam/core/types.hpp"

namespace subslam {

enum class EdgeKind { tracking, loop };

/// A switch variable s of a switchable loop edge: the edge's residual is scaled by ψ(s) =
/// clamp(s, 0, 1), and a prior (1 − s) with weight `prior_information` keeps s near 1 unless the
/// loop disagrees with the rest of the graph. The solver writes the optimized s back here.
struct Switch {
  double value = 1.0;
  double prior_information = 1.0;
};

struct Vertex {
  VertexId id = invalid_id<VertexId>;
  SE3 pose;
  SubmapId submap = invalid_id<SubmapId>;
  /// A fixed vertex is not moved by the solver (it also fixes the gauge of its component).
  bool fixed = false;
  /// Inactive vertices (and every edge that touches one) leave the optimization; see
  /// `PoseGraph::discard_inactive`.
  bool active = true;
};

struct Edge {
  EdgeId id = invalid_id<EdgeId>;
  EdgeKind kind = EdgeKind::tracking;
  VertexId from = invalid_id<VertexId>;
  VertexId to = invalid_id<VertexId>;
  /// Z = X_from⁻¹·X_to.
  SE3 measurement;
  /// Weighs e = Log(Z⁻¹·X_from⁻¹·X_to), order [υ; ω]; symmetric positive definite.
  Matrix6 information = Matrix6::Identity();
  /// Present on switchable loop edges only.
  std::optional<Switch> switch_;

  /// ψ(s) of the switch, 1 without one.
  double weight() const { return switch_ ? std::clamp(switch_->value, 0.0, 1.0) : 1.0; }
  /// An edge is "on" unless its switch is below `threshold`.
  bool is_on(double threshold = 0.5) const { return !switch_ || switch_->value >= threshold; }
};

class PoseGraph {
 public:
  PoseGraph() : instance_(next_instance()) {}
  // A copy is a different graph as far as the solvers' caches are concerned.
  PoseGraph(const PoseGraph& other)
      : vertices_(other.vertices_),
        edges_(other.edges_),
        adjacency_(other.adjacency_),
        submap_first_(other.submap_first_),
        topology_version_(other.topology_version_),
        instance_(next_instance()) {}
  PoseGraph& operator=(const PoseGraph& other) {
    if (this != &other) {
      vertices_ = other.vertices_;
      edges_ = other.edges_;
      adjacency_ = other.adjacency_;
      submap_first_ = other.submap_first_;
      topology_version_ = other.topology_version_;
      instance_ = next_instance();
    }
    return *this;
  }
  PoseGraph(PoseGraph&&) noexcept = default;
  PoseGraph& operator=(PoseGraph&&) noexcept = default;

  /// Opens a new, empty submap and returns its id (0, 1, 2, ...).
  SubmapId new_submap() {
    submap_first_.push_back(invalid_id<VertexId>);
    return static_cast<SubmapId>(submap_first_.size() - 1);
  }

  /// Adds a vertex to an existing submap. Throws `Error(invalid_argument)` for an unknown submap
  /// or a non-finite pose.
  VertexId add_vertex(const SE3& pose, SubmapId submap, bool fixed = false) {
    if (submap >= submap_first_.size())
      throw Error(ErrorKind::invalid_argument,
                  "PoseGraph::add_vertex: unknown submap " + std::to_string(submap));
    if (!pose.is_finite())
      throw Error(ErrorKind::invalid_argument, "PoseGraph::add_vertex: pose is not finite");
    const auto id = static_cast<VertexId>(vertices_.size());
    Vertex v;
    v.id = id;
    v.pose = pose;
    v.submap = submap;
    v.fixed = fixed;
    vertices_.push_back(v);
    adjacency_.emplace_back();
    if (submap_first_[submap] == invalid_id<VertexId>) submap_first_[submap] = id;
    ++topology_version_;
    return id;
  }

  /// Adds an edge. Throws `Error(invalid_argument)` when a vertex does not exist, from == to, the
  /// measurement or information is not finite, the information is not symmetric positive
  /// definite, or the switch is out of range.
  EdgeId add_edge(EdgeKind kind, VertexId from, VertexId to, const SE3& measurement,
                  const Matrix6& information, std::optional<Switch> switch_ = {}) {
    const auto fail = [](const std::string& what) {
      throw Error(ErrorKind::invalid_argument, "PoseGraph::add_edge: " + what);
    };
    if (from >= vertices_.size()) fail("vertex " + std::to_string(from) + " does not exist");
    if (to >= vertices_.size()) fail("vertex " + std::to_string(to) + " does not exist");
    if (from == to) fail("an edge needs two different vertices (got " + std::to_string(from) + ")");
    if (!measurement.is_finite()) fail("measurement is not finite");
    if (const char* why = information_problem(information)) fail(why);
    if (switch_) {
      if (!std::isfinite(switch_->value)) fail("switch value is not finite");
      if (!(switch_->prior_information > 0.0) || !std::isfinite(switch_->prior_information))
        fail("switch prior information must be positive and finite");
    }
    const auto id = static_cast<EdgeId>(edges_.size());
    Edge e;
    e.id = id;
    e.kind = kind;
    e.from = from;
    e.to = to;
    e.measurement = measurement;
    e.information = information;
    e.switch_ = switch_;
    edges_.push_back(e);
    adjacency_[from].push_back(id);
    adjacency_[to].push_back(id);
    ++topology_version_;
    return id;
  }

  /// Why `information` cannot weigh an edge (a static string), or nullptr when it can.
  static const char* information_problem(const Matrix6& information) {
    if (!information.allFinite()) return "information is not finite";
    const double scale = std::max(information.cwiseAbs().maxCoeff(), 1e-300);
    if ((information - information.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
      return "information is not symmetric";
    if (!SmallCholesky<6>(information).positive_definite())
      return "information is not positive definite";
    return nullptr;
  }

  const Vertex& vertex(VertexId id) const { return vertices_.at(id); }
  const Edge& edge(EdgeId id) const { return edges_.at(id); }
  std::span<const Vertex> vertices() const { return vertices_; }
  std::span<const Edge> edges() const { return edges_; }
  /// The ids of every edge that starts or ends at `id`, in insertion order.
  std::span<const EdgeId> edges_of(VertexId id) const { return adjacency_.at(id); }

  SubmapId submap_of(VertexId id) const { return vertices_.at(id).submap; }
  /// The first vertex added to `submap`, or invalid_id when it has none yet.
  VertexId first_vertex(SubmapId submap) const { return submap_first_.at(submap); }

  std::size_t vertex_count() const { return vertices_.size(); }
  std::size_t edge_count() const { return edges_.size(); }
  std::size_t submap_count() const { return submap_first_.size(); }
  std::size_t active_vertex_count() const {
    return static_cast<std::size_t>(std::count_if(vertices_.begin(), vertices_.end(),
                                                  [](const Vertex& v) { return v.active; }));
  }
  std::size_t fixed_vertex_count() const {
    return static_cast<std::size_t>(std::count_if(vertices_.begin(), vertices_.end(),
                                                  [](const Vertex& v) { return v.fixed; }));
  }
  bool empty() const { return vertices_.empty(); }

  // Changes that keep the topology (what the solvers cache) as it is.
  void set_pose(VertexId id, const SE3& pose) {
    if (!pose.is_finite())
      throw Error(ErrorKind::invalid_argument, "PoseGraph::set_pose: pose is not finite");
    vertices_.at(id).pose = pose;
  }
  /// Replaces an edge's measurement (e.g. when the system rescales a submap).
  void set_measurement(EdgeId id, const SE3& measurement) {
    if (!measurement.is_finite())
      throw Error(ErrorKind::invalid_argument, "PoseGraph::set_measurement: measurement is not finite");
    edges_.at(id).measurement = measurement;
  }
  /// Sets the value of an edge's switch; throws when the edge has none.
  void set_switch_value(EdgeId id, double value) {
    Edge& e = edges_.at(id);
    if (!e.switch_)
      throw Error(ErrorKind::invalid_argument,
                  "PoseGraph::set_switch_value: edge " + std::to_string(id) + " has no switch");
    if (!std::isfinite(value))
      throw Error(ErrorKind::invalid_argument, "PoseGraph::set_switch_value: value not finite");
    e.switch_->value = value;
  }

  // Changes of the topology.
  /// Gives an edge a switch, replaces its switch, or (nullopt) removes it.
  void set_switch(EdgeId id, std::optional<Switch> sw) {
    Edge& e = edges_.at(id);
    if (sw && (!std::isfinite(sw->value) || !(sw->prior_information > 0.0) ||
               !std::isfinite(sw->prior_information)))
      throw Error(ErrorKind::invalid_argument, "PoseGraph::set_switch: invalid switch");
    e.switch_ = sw;
    ++topology_version_;
  }
  void set_fixed(VertexId id, bool fixed) {
    Vertex& v = vertices_.at(id);
    if (v.fixed != fixed) {
      v.fixed = fixed;
      ++topology_version_;
    }
  }
  void set_active(VertexId id, bool active) {
    Vertex& v = vertices_.at(id);
    if (v.active != active) {
      v.active = active;
      ++topology_version_;
    }
  }

  /// The paper's discard rule: an active vertex none of whose edges is on (no edge at all, or
  /// every edge switched below `threshold`, or every neighbour already inactive) becomes
  /// inactive. One pass, no cascade. Returns how many vertices became inactive.
  std::size_t discard_inactive(double threshold = 0.5) {
    std::vector<VertexId> newly;
    for (const Vertex& v : vertices_) {
      if (!v.active) continue;
      const bool has_on_edge =
          std::any_of(adjacency_[v.id].begin(), adjacency_[v.id].end(), [&](EdgeId eid) {
            const Edge& e = edges_[eid];
            const VertexId other = e.from == v.id ? e.to : e.from;
            return e.is_on(threshold) && vertices_[other].active;
          });
      if (!has_on_edge) newly.push_back(v.id);
    }
    for (VertexId id : newly) set_active(id, false);
    return newly.size();
  }

  /// For every submap, the smallest submap id it is merged with: union-find over the edges that
  /// are on (tracking edges, loop edges without a switch, and switched loops with value ≥
  /// `threshold`) between active vertices. Submaps A and B are merged iff labels agree.
  std::vector<SubmapId> component_labels(double threshold = 0.5) const {
    DisjointSets<SubmapId> sets(submap_first_.size());
    for (const Edge& e : edges_)
      if (e.is_on(threshold) && vertices_[e.from].active && vertices_[e.to].active)
        sets.unite(vertices_[e.from].submap, vertices_[e.to].submap);
    return sets.labels();
  }

  /// The merged components as lists of submap ids, each list ascending, the lists ordered by
  /// their first element (see `component_labels`).
  std::vector<std::vector<SubmapId>> merged_components(double threshold = 0.5) const {
    const std::vector<SubmapId> label = component_labels(threshold);
    std::vector<std::vector<SubmapId>> by_root(label.size());
    for (SubmapId s = 0; s < label.size(); ++s) by_root[label[s]].push_back(s);
    std::vector<std::vector<SubmapId>> out;
    for (auto& c : by_root)
      if (!c.empty()) out.push_back(std::move(c));
    return out;
  }

  /// Incremented by every change of the topology (vertices, edges, fixed or active flags); a
  /// solver may keep its symbolic analysis while (instance_id, topology_version) is unchanged.
  std::uint64_t topology_version() const { return topology_version_; }
  /// Unique per graph object (a copy gets a new one).
  std::uint64_t instance_id() const { return instance_; }

 private:
  static std::uint64_t next_instance() {
    static std::atomic<std::uint64_t> counter{1};
    return counter.fetch_add(1);
  }

  std::vector<Vertex> vertices_;
  std::vector<Edge> edges_;
  std::vector<std::vector<EdgeId>> adjacency_;
  std::vector<VertexId> submap_first_;
  std::uint64_t topology_version_ = 0;
  std::uint64_t instance_ = 0;
};

}  // namespace subslam
