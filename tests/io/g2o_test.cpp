#include <doctest/doctest.h>

#include <fstream>
#include <subslam/io/g2o.hpp>
#include <subslam/solver/gauss_newton_solver.hpp>

#include "support/data.hpp"

using namespace subslam;

namespace {

const char* const three_d =
    "# a comment\n"
    "VERTEX_SE3:QUAT 10 0 0 0 0 0 0 1\n"
    "VERTEX_SE3:QUAT 11 1 0 0 0 0 0.0998334 0.995004\n"
    "VERTEX_SE3:QUAT 12 2 0.1 0 0 0 0.198669 0.980067\n"
    "FIX 10\n"
    "EDGE_SE3:QUAT 10 11 1 0 0 0 0 0.0998334 0.995004 10 0 0 0 0 0 10 0 0 0 0 10 0 0 0 400 0 0 400 0 400\n"
    "EDGE_SE3:QUAT 11 12 1 0.1 0 0 0 0.0998334 0.995004 10 0 0 0 0 0 10 0 0 0 0 10 0 0 0 400 1 0 400 0 400\n"
    "VERTEX_SWITCH 13 0.75\n"
    "EDGE_SWITCH_PRIOR 13 1 2.5\n"
    "EDGE_SE3_SWITCHABLE 10 12 13 2 0.1 0 0 0 0.198669 0.980067 10 0 0 0 0 0 10 0 0 0 0 10 0 0 0 400 0 0 400 0 400\n";

const char* const two_d =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1 0 0.1\n"
    "VERTEX_SE2 2 2 0.2 0.2\n"
    "EDGE_SE2 0 1 1 0 0.1 44.7 0 0 44.7 0 44.7\n"
    "EDGE_SE2 1 2 1 0.1 0.1 44.7 0 0 44.7 0 44.7\n"
    "VERTEX_SWITCH 3 1\n"
    "EDGE_SWITCH_PRIOR 3 1 1.0\n"
    "EDGE_SE2_SWITCHABLE 0 2 3 2 0.2 0.2 44.7 0 0 44.7 0 44.7\n";

void check_same(const G2oGraph& a, const G2oGraph& b) {
  REQUIRE(a.graph.vertex_count() == b.graph.vertex_count());
  REQUIRE(a.graph.edge_count() == b.graph.edge_count());
  CHECK(a.planar == b.planar);
  CHECK(a.vertex_ids == b.vertex_ids);
  CHECK(a.switch_ids == b.switch_ids);
  for (std::size_t k = 0; k < a.graph.vertex_count(); ++k) {
    CHECK((a.graph.vertex(k).pose.matrix() - b.graph.vertex(k).pose.matrix()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(a.graph.vertex(k).fixed == b.graph.vertex(k).fixed);
  }
  for (std::size_t k = 0; k < a.graph.edge_count(); ++k) {
    const Edge& x = a.graph.edge(k);
    const Edge& y = b.graph.edge(k);
    CHECK(x.from == y.from);
    CHECK(x.to == y.to);
    CHECK(x.kind == y.kind);
    CHECK((x.measurement.matrix() - y.measurement.matrix()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((x.information - y.information).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(x.switch_.has_value() == y.switch_.has_value());
    if (x.switch_) {
      CHECK(x.switch_->value == y.switch_->value);
      CHECK(x.switch_->prior_information == y.switch_->prior_information);
    }
  }
}

std::string error_of(const std::string& text, ErrorKind* kind = nullptr) {
  try {
    parse_g2o(text, "test.g2o");
  } catch (const Error& e) {
    if (kind != nullptr) *kind = e.kind();
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("3D file with FIX and Vertigo switches: read, units, write, read again") {
  const G2oGraph g = parse_g2o(three_d, "three.g2o");
  CHECK_FALSE(g.planar);
  REQUIRE(g.graph.vertex_count() == 3);
  REQUIRE(g.graph.edge_count() == 3);
  CHECK(g.vertex_ids == std::vector<std::int64_t>{10, 11, 12});
  CHECK(g.switch_ids == std::vector<std::int64_t>{-1, -1, 13});
  CHECK(g.graph.vertex(0).fixed);
  CHECK_FALSE(g.graph.vertex(1).fixed);
  CHECK(g.graph.edge(0).kind == EdgeKind::tracking);
  CHECK(g.graph.edge(2).kind == EdgeKind::loop);
  REQUIRE(g.graph.edge(2).switch_);
  CHECK(g.graph.edge(2).switch_->value == 0.75);
  CHECK(g.graph.edge(2).switch_->prior_information == 2.5);
  // q.vec information 400 is ω information 100 (ω ≈ 2·q.vec); the coupling 1 becomes 0.25.
  CHECK(g.graph.edge(1).information(3, 3) == doctest::Approx(100.0));
  CHECK(g.graph.edge(1).information(3, 4) == doctest::Approx(0.25));
  CHECK(g.graph.edge(1).information(0, 0) == doctest::Approx(10.0));
  const auto dir = test::scratch_dir("g2o_round_trip");
  write_g2o(dir / "out.g2o", g);
  check_same(g, read_g2o(dir / "out.g2o"));
  // Writing twice gives the same bytes.
  CHECK(format_g2o(g) == format_g2o(read_g2o(dir / "out.g2o")));
}

TEST_CASE("2D file: planar SE(3) inside, 2D again outside") {
  const G2oGraph g = parse_g2o(two_d, "two.g2o");
  CHECK(g.planar);
  CHECK(g.graph.vertex(2).pose.translation().y() == doctest::Approx(0.2));
  CHECK(g.graph.edge(0).information(5, 5) == doctest::Approx(44.7));
  CHECK(g.graph.edge(0).information(2, 2) > 0.0);  // z and roll/pitch get a weight too
  const std::string text = format_g2o(g);
  CHECK(text.find("VERTEX_SE2 2 2 0.2 0.2") != std::string::npos);
  CHECK(text.find("EDGE_SE2_SWITCHABLE 0 2 3 ") != std::string::npos);
  check_same(g, parse_g2o(text, "again.g2o"));
}

TEST_CASE("added switches get fresh ids and are written back") {
  G2oGraph g = parse_g2o(two_d, "two.g2o");
  g.add_switch(1);
  CHECK(g.switch_ids[1] == 4);
  CHECK_THROWS_AS(g.add_switch(1), Error);
  const G2oGraph again = parse_g2o(format_g2o(g), "again.g2o");
  REQUIRE(again.graph.edge(1).switch_);
  CHECK(again.switch_ids[1] == 4);
}

TEST_CASE("malformed files give an error naming the file and line") {
  struct Case {
    std::string text;
    std::string expect;
    ErrorKind kind;
  };
  const std::string v0 = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n";
  const std::string v1 = "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n";
  const std::string info = " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1";
  const Case cases[] = {
      {v0 + "VERTEX_SE3:QUAT 1 1 0 0 0 0 0\n", "test.g2o:2: missing quaternion", ErrorKind::parse},
      {v0 + "VERTEX_SE3:QUAT 1 1 0 x 0 0 0 1\n", "test.g2o:2: malformed translation 'x'",
       ErrorKind::parse},
      {v0 + "VERTEX_SE3:QUAT 1 1 0 nan 0 0 0 1\n", "test.g2o:2: translation is not finite",
       ErrorKind::parse},
      {v0 + "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1 7\n", "test.g2o:2: unexpected extra value '7'",
       ErrorKind::parse},
      {v0 + "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 0\n", "test.g2o:2: quaternion has zero norm",
       ErrorKind::parse},
      {v0 + v0, "test.g2o:2: duplicate id 0", ErrorKind::parse},
      {v0 + v1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 -1 0 0 1 0 1\n",
       "test.g2o:3: information is not positive definite", ErrorKind::parse},
      {v0 + v1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1" + info.substr(0, 20) + "\n",
       "test.g2o:3: missing information", ErrorKind::parse},
      {v0 + v1 + "EDGE_SE3:QUAT 0 5 1 0 0 0 0 0 1" + info + "\n",
       "test.g2o:3: edge to missing vertex 5", ErrorKind::parse},
      {v0 + v1 + "EDGE_SE3_SWITCHABLE 0 1 9 1 0 0 0 0 0 1" + info + "\n",
       "test.g2o:3: edge to missing switch 9", ErrorKind::parse},
      {v0 + "FIX 4\n", "test.g2o:2: FIX of missing vertex 4", ErrorKind::parse},
      {v0 + "VERTEX_XYZ 3 0 0 0\n", "test.g2o:2: unsupported tag 'VERTEX_XYZ'",
       ErrorKind::unsupported},
      {v0 + "VERTEX_SE2 3 0 0 0\n", "test.g2o:2: mixes 2D and 3D", ErrorKind::unsupported},
      {"VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 inf\n",
       "test.g2o:3: information is not finite", ErrorKind::parse},
      {"VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 -1 0 1\n",
       "test.g2o:3: information is not positive definite", ErrorKind::parse},
      {"VERTEX_SWITCH 3 1\nEDGE_SWITCH_PRIOR 3 0.5 1\n", "test.g2o:2: switch priors other than 1",
       ErrorKind::unsupported},
      {v0 + "VERTEX_SE3:QUAT 1.5 0 0 0 0 0 0 1\n", "test.g2o:2: malformed vertex id '1.5'",
       ErrorKind::parse},
  };
  for (const Case& c : cases) {
    ErrorKind kind{};
    const std::string what = error_of(c.text, &kind);
    INFO(c.text);
    CHECK(what.rfind(c.expect, 0) == 0);
    if (what.rfind(c.expect, 0) != 0) MESSAGE("got: " << what);
    CHECK(kind == c.kind);
  }
}

TEST_CASE("missing and empty files") {
  const auto dir = test::scratch_dir("g2o_errors");
  try {
    read_g2o(dir / "absent.g2o");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::io);
    CHECK(std::string(e.what()).find("absent.g2o") != std::string::npos);
  }
  std::ofstream(dir / "empty.g2o") << "\n  \n";
  CHECK_THROWS_AS(read_g2o(dir / "empty.g2o"), Error);
  CHECK_THROWS_AS(write_g2o(dir / "no_such_dir" / "x.g2o", parse_g2o(two_d, "two")), Error);
}

TEST_CASE("sphere2500 reads and its chi2 in g2o's error model matches the published figure") {
  const auto path = test::shared_data("posegraph/3d/sphere2500.g2o");
  if (!path) return;
  G2oGraph g = read_g2o(*path);
  CHECK(g.graph.vertex_count() == 2500);
  CHECK(g.graph.edge_count() == 4949);
  g.graph.set_fixed(0, true);
  GaussNewtonSolver<> solver;
  SolveOptions o;
  o.error_model = ErrorModel::quaternion;
  o.max_iterations = 0;
  const SolveReport r = solver.solve(g.graph, o);
  CHECK(r.initial_chi2 == doctest::Approx(2.548e6).epsilon(1e-3));
}
