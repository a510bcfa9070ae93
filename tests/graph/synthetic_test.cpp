#include <doctest/doctest.h>

#include <subslam/graph/synthetic.hpp>

using namespace subslam;

TEST_CASE("synthetic graphs: sizes, determinism, bad options") {
  SyntheticOptions o;
  o.vertices = 400;
  const SyntheticGraph a = make_synthetic_graph(o);
  const SyntheticGraph b = make_synthetic_graph(o);
  CHECK(a.graph.vertex_count() == 400);
  CHECK(a.truth.size() == 400);
  CHECK(a.graph.edge_count() == 399 + 19 * 20);
  CHECK(a.graph.vertex(0).fixed);
  for (std::size_t k = 0; k < a.graph.vertex_count(); ++k)
    CHECK(a.graph.vertex(k).pose.matrix() == b.graph.vertex(k).pose.matrix());
  o.shape = SyntheticShape::grid;
  const SyntheticGraph g = make_synthetic_graph(o);
  CHECK(g.graph.vertex_count() == 400);
  CHECK(g.graph.edge_count() > 399);
  o.vertices = 3;
  CHECK_THROWS_AS(make_synthetic_graph(o), Error);
  o.vertices = 100;
  o.translation_sigma = 0.0;
  CHECK_THROWS_AS(make_synthetic_graph(o), Error);
}
