#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "subslam/system/scale_drift.hpp"

using namespace subslam;

namespace {

SE3 step() { return SE3(SO3(), Vector3(1, 0, 0)); }

/// A tracking chain 0 → 1 → … → n−1 in one submap, all one component.
PoseGraph chain(std::size_t n) {
  PoseGraph graph;
  const SubmapId submap = graph.new_submap();
  for (std::size_t i = 0; i < n; ++i)
    graph.add_vertex(SE3(SO3(), Vector3(static_cast<double>(i), 0, 0)), submap);
  for (VertexId i = 0; i + 1 < n; ++i)
    graph.add_edge(EdgeKind::tracking, i, i + 1, step(), Matrix6::Identity());
  return graph;
}

std::vector<std::size_t> one_component(std::size_t n) { return std::vector<std::size_t>(n, 0); }

}  // namespace

TEST_CASE("scale drift: a loop's factor ramps along the chain from the oldest vertex") {
  const PoseGraph graph = chain(11);
  const double log_factor = std::log(2.0);
  const ScaleDriftCorrection c =
      solve_scale_drift(graph, one_component(11), {0, 10, log_factor}, 100.0, 0.5);
  REQUIRE(c.factor.size() == 11);
  CHECK(c.anchor == 0);
  // Ten unit-weight steps against one loop of weight 100: each step takes w·L / (1 + 10·w).
  const double step_log = 100.0 * log_factor / (1.0 + 10.0 * 100.0);
  for (std::size_t k = 0; k < 11; ++k)
    CHECK(std::log(c.factor[k]) == doctest::Approx(step_log * static_cast<double>(k)).epsilon(1e-6));
}

TEST_CASE("scale drift: switched-on loops hold their ends together, others do not") {
  PoseGraph graph = chain(11);
  // A loop 0 → 5 that holds the scale: the drift lands on 5 … 10 only.
  graph.add_edge(EdgeKind::loop, 0, 5, step(), Matrix6::Identity(), Switch{1.0, 1.0});
  ScaleDriftCorrection c = solve_scale_drift(graph, one_component(11), {0, 10, std::log(2.0)}, 100.0, 0.5);
  CHECK(std::log(c.factor[5]) == doctest::Approx(0.0).epsilon(1e-2));
  CHECK(c.factor[10] == doctest::Approx(2.0).epsilon(0.02));
  CHECK(c.factor[8] > c.factor[6]);

  // Switched off, or without translation information (a loop whose length was unknown), the
  // same loop holds nothing: the ramp starts at 0 again.
  for (const bool off : {true, false}) {
    PoseGraph other = chain(11);
    Matrix6 information = Matrix6::Identity();
    if (!off) information.topLeftCorner<3, 3>() *= 1e-4;
    other.add_edge(EdgeKind::loop, 0, 5, step(), information, Switch{off ? 0.1 : 1.0, 1.0});
    c = solve_scale_drift(other, one_component(11), {0, 10, std::log(2.0)}, 100.0, 0.5);
    CHECK(std::log(c.factor[5]) == doctest::Approx(0.5 * std::log(2.0)).epsilon(0.02));
  }
}

TEST_CASE("scale drift: other components keep their scale, a loop across components is refused") {
  const PoseGraph graph = chain(6);
  const std::vector<std::size_t> components{0, 0, 0, 3, 3, 3};
  const ScaleDriftCorrection c = solve_scale_drift(graph, components, {0, 2, std::log(0.5)}, 100.0, 0.5);
  CHECK(c.factor[2] == doctest::Approx(0.5).epsilon(0.02));
  for (VertexId v = 3; v < 6; ++v) CHECK(c.factor[v] == 1.0);
  CHECK_THROWS_AS(solve_scale_drift(graph, components, {0, 4, 0.1}, 100.0, 0.5), Error);
  CHECK_THROWS_AS(solve_scale_drift(graph, components, {0, 99, 0.1}, 100.0, 0.5), Error);
}
