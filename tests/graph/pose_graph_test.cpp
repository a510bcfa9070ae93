#include <doctest/doctest.h>

#include <subslam/graph/pose_graph.hpp>

using namespace subslam;

namespace {
SE3 pose(double x, double yaw = 0.0) { return SE3(SO3::exp(Vector3(0, 0, yaw)), Vector3(x, 0, 0)); }
}  // namespace

TEST_CASE("ids are dense and stable, edges_of lists both ends") {
  PoseGraph g;
  const SubmapId s = g.new_submap();
  CHECK(s == 0);
  const VertexId a = g.add_vertex(pose(0), s, true);
  const VertexId b = g.add_vertex(pose(1), s);
  const VertexId c = g.add_vertex(pose(2), s);
  CHECK(a == 0);
  CHECK(c == 2);
  const EdgeId e0 = g.add_edge(EdgeKind::tracking, a, b, pose(1), Matrix6::Identity());
  const EdgeId e1 = g.add_edge(EdgeKind::tracking, b, c, pose(1), Matrix6::Identity());
  CHECK(g.edges_of(b).size() == 2);
  CHECK(g.edges_of(b)[0] == e0);
  CHECK(g.edges_of(b)[1] == e1);
  CHECK(g.edges_of(a).size() == 1);
  CHECK(g.vertex(b).submap == s);
  CHECK(g.first_vertex(s) == a);
  CHECK(g.vertex_count() == 3);
  CHECK(g.edge_count() == 2);
  CHECK(g.fixed_vertex_count() == 1);
  g.set_fixed(a, false);
  CHECK(g.fixed_vertex_count() == 0);
}

TEST_CASE("add_vertex and add_edge reject bad input") {
  PoseGraph g;
  CHECK_THROWS_AS(g.add_vertex(pose(0), 0), Error);  // no submap yet
  const SubmapId s = g.new_submap();
  const VertexId a = g.add_vertex(pose(0), s);
  const VertexId b = g.add_vertex(pose(1), s);
  SE3 nan_pose = pose(0);
  nan_pose.translation().x() = std::nan("");
  CHECK_THROWS_AS(g.add_vertex(nan_pose, s), Error);
  const Matrix6 I = Matrix6::Identity();
  CHECK_THROWS_AS(g.add_edge(EdgeKind::tracking, a, 7, pose(1), I), Error);
  CHECK_THROWS_AS(g.add_edge(EdgeKind::tracking, a, a, pose(1), I), Error);
  CHECK_THROWS_AS(g.add_edge(EdgeKind::tracking, a, b, nan_pose, I), Error);
  Matrix6 asym = I;
  asym(0, 1) = 0.5;
  CHECK_THROWS_AS(g.add_edge(EdgeKind::tracking, a, b, pose(1), asym), Error);
  Matrix6 indefinite = I;
  indefinite(3, 3) = -1.0;
  CHECK_THROWS_AS(g.add_edge(EdgeKind::tracking, a, b, pose(1), indefinite), Error);
  CHECK_THROWS_AS(g.add_edge(EdgeKind::tracking, a, b, pose(1), Matrix6::Zero()), Error);
  Matrix6 nan_info = I;
  nan_info(2, 2) = std::nan("");
  CHECK_THROWS_AS(g.add_edge(EdgeKind::tracking, a, b, pose(1), nan_info), Error);
  CHECK_THROWS_AS(g.add_edge(EdgeKind::loop, a, b, pose(1), I, Switch{1.0, 0.0}), Error);
  CHECK(g.edge_count() == 0);
  try {
    g.add_edge(EdgeKind::tracking, a, 9, pose(1), I);
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::invalid_argument);
    CHECK(std::string(e.what()).find("vertex 9") != std::string::npos);
  }
}

TEST_CASE("merged components follow loops whose switch is on") {
  PoseGraph g;
  const Matrix6 I = Matrix6::Identity();
  std::vector<VertexId> first;
  for (int s = 0; s < 4; ++s) {
    const SubmapId id = g.new_submap();
    const VertexId a = g.add_vertex(pose(0), id);
    const VertexId b = g.add_vertex(pose(1), id);
    g.add_edge(EdgeKind::tracking, a, b, pose(1), I);
    first.push_back(a);
  }
  g.add_edge(EdgeKind::loop, first[0], first[1], pose(0), I);                      // no switch
  g.add_edge(EdgeKind::loop, first[1], first[3], pose(0), I, Switch{0.9, 1.0});   // on
  const EdgeId off = g.add_edge(EdgeKind::loop, first[0], first[2], pose(0), I, Switch{0.1, 1.0});
  auto components = g.merged_components();
  REQUIRE(components.size() == 2);
  CHECK(components[0] == std::vector<SubmapId>{0, 1, 3});
  CHECK(components[1] == std::vector<SubmapId>{2});
  CHECK(g.merged_components(0.05).size() == 1);
  g.set_switch_value(off, 0.7);
  CHECK(g.merged_components().size() == 1);
  const auto labels = g.component_labels(0.95);
  CHECK(labels == std::vector<SubmapId>{0, 0, 2, 3});
}

TEST_CASE("discard rule: no edge, or every edge switched off") {
  PoseGraph g;
  const Matrix6 I = Matrix6::Identity();
  const SubmapId s0 = g.new_submap();
  const SubmapId s1 = g.new_submap();
  const VertexId a = g.add_vertex(pose(0), s0, true);
  const VertexId b = g.add_vertex(pose(1), s0);
  const VertexId lonely = g.add_vertex(pose(5), s0);
  const VertexId c = g.add_vertex(pose(2), s1);
  g.add_edge(EdgeKind::tracking, a, b, pose(1), I);
  const EdgeId loop = g.add_edge(EdgeKind::loop, b, c, pose(1), I, Switch{0.2, 1.0});
  const auto version = g.topology_version();
  CHECK(g.discard_inactive() == 2);  // lonely (no edge) and c (its only edge is off)
  CHECK(g.topology_version() != version);
  CHECK_FALSE(g.vertex(lonely).active);
  CHECK_FALSE(g.vertex(c).active);
  CHECK(g.vertex(b).active);
  CHECK(g.active_vertex_count() == 2);
  CHECK(g.discard_inactive() == 0);
  g.set_switch_value(loop, 1.0);
  g.set_active(c, true);
  CHECK(g.discard_inactive() == 0);  // lonely stays inactive, c is back for good
  CHECK(g.vertex(c).active);
}

TEST_CASE("a copy is a new graph for solver caches") {
  PoseGraph g;
  g.add_vertex(pose(0), g.new_submap());
  const PoseGraph h = g;
  CHECK(h.instance_id() != g.instance_id());
  CHECK(h.vertex_count() == 1);
}
