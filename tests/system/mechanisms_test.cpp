// The system's pieces that stand alone: options, end-condition, scale ratio, options YAML.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "subslam/system/end_condition.hpp"
#include "subslam/system/options.hpp"
#include "subslam/system/options_yaml.hpp"
#include "subslam/system/scale.hpp"
#include "support/data.hpp"

using namespace subslam;

TEST_CASE("SystemOptions::validate names what is wrong") {
  SystemOptions ok;
  CHECK_NOTHROW(ok.validate());
  SystemOptions lax_above_strict;
  lax_above_strict.loop_min_inliers = 80;
  lax_above_strict.tracking_min_inliers = 40;
  CHECK_THROWS_WITH_AS(lax_above_strict.validate(), doctest::Contains("loop_min_inliers"), Error);
  SystemOptions zero_te;
  zero_te.regular_optimization_edges = 0;
  CHECK_THROWS_WITH_AS(zero_te.validate(), doctest::Contains("T_e"), Error);
  SystemOptions nan_information;
  nan_information.information_scale = std::nan("");
  CHECK_THROWS_WITH_AS(nan_information.validate(), doctest::Contains("information_scale"), Error);
  SystemOptions bad_threshold;
  bad_threshold.switch_off_threshold = 1.0;
  CHECK_THROWS_AS(bad_threshold.validate(), Error);
  SystemOptions negative_tolerance;
  negative_tolerance.scale_drift_tolerance = -0.1;
  CHECK_THROWS_WITH_AS(negative_tolerance.validate(), doctest::Contains("scale_drift_tolerance"), Error);
  SystemOptions infinite_tolerance;
  infinite_tolerance.scale_drift_tolerance = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(infinite_tolerance.validate(), doctest::Contains("scale_drift_tolerance"), Error);
  for (const double weight : {0.0, -1.0, std::nan("")}) {
    SystemOptions bad_weight;
    bad_weight.scale_drift_loop_weight = weight;
    CHECK_THROWS_WITH_AS(bad_weight.validate(), doctest::Contains("scale_drift_loop_weight"), Error);
  }
  SystemOptions negative_refinement;
  negative_refinement.final_refinement_iterations = -1;
  CHECK_THROWS_WITH_AS(negative_refinement.validate(), doctest::Contains("final_refinement_iterations"), Error);
  SystemOptions no_refinement;
  no_refinement.final_refinement_iterations = 0;
  CHECK_NOTHROW(no_refinement.validate());
}

TEST_CASE("SystemOptions::validate refuses bad local-map options by name") {
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  auto refused = [](auto change, const char* name) {
    SystemOptions options;
    options.local_map_keyframes = 10;
    change(options);
    CHECK_THROWS_WITH_AS(options.validate(), doctest::Contains(name), Error);
  };
  for (const int inliers : {5, 0, -3})
    refused([=](SystemOptions& o) { o.map_min_inliers = inliers; }, "map_min_inliers");
  for (const double radius : {0.0, -1.0, nan, inf})
    refused([=](SystemOptions& o) { o.map_search_radius_px = radius; }, "map_search_radius_px");
  for (const double factor : {0.0, -0.5, nan, inf})
    refused([=](SystemOptions& o) { o.map_distance_factor = factor; }, "map_distance_factor");
  for (const double ratio : {0.0, 1.01, -0.2, nan})
    refused([=](SystemOptions& o) { o.map_ratio = ratio; }, "map_ratio");
  for (const double share : {-0.01, 1.5, nan})
    refused([=](SystemOptions& o) { o.map_cull_found_share = share; }, "map_cull_found_share");
  // The edges of each range are values a user may mean.
  SystemOptions edges;
  edges.local_map_keyframes = 10;
  edges.map_min_inliers = 6;
  edges.map_ratio = 1.0;
  edges.map_cull_found_share = 0.0;
  CHECK_NOTHROW(edges.validate());
  edges.map_cull_found_share = 1.0;
  CHECK_NOTHROW(edges.validate());
}

TEST_CASE("EndCondition counts consecutive dense rounds: S_nv <= T_e/(k+1), c times") {
  EndCondition end(20, 3, 3);  // T_e = 20, k = 3: threshold 5 new active vertices
  CHECK(end.threshold() == doctest::Approx(5.0));
  CHECK_FALSE(end.record(12));
  CHECK_FALSE(end.record(5));
  CHECK_FALSE(end.record(4));
  CHECK(end.counter() == 2);
  CHECK_FALSE(end.record(6));  // not dense: the count starts again
  CHECK(end.counter() == 0);
  CHECK_FALSE(end.record(3));
  CHECK_FALSE(end.record(5));
  CHECK(end.record(2));
  CHECK(end.complete());
  CHECK(end.record(100));  // complete stays complete
}

TEST_CASE("median_ratio ignores outliers and invalid ratios") {
  std::vector<double> ratios{2.0, 2.1, 1.9, 2.0, 50.0, -1.0, std::nan(""), 0.0, 2.05};
  const auto scale = median_ratio(ratios, 4);
  REQUIRE(scale.has_value());
  CHECK(*scale == doctest::Approx(2.0).epsilon(0.03));
  std::vector<double> few{1.0, 2.0};
  CHECK_FALSE(median_ratio(few, 3).has_value());
}

TEST_CASE("load_system_options reads System.* keys and refuses bad ones") {
  const auto dir = test::scratch_dir("system_options_yaml");
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << "%YAML:1.0\n" << text;
    return dir / name;
  };
  SystemOptions options;
  load_system_options(write("good.yaml", "Camera.fx: 500.0\nSystem.loop_candidates: 5\n"
                                         "System.edge_scale: \"unit\"\nSystem.synchronous: 1\n"),
                      options);
  CHECK(options.loop_candidates == 5);
  CHECK(options.edge_scale == EdgeScale::unit);
  CHECK(options.synchronous);

  SystemOptions untouched;
  CHECK_THROWS_WITH_AS(load_system_options(write("typo.yaml", "System.loop_candidatez: 5\n"), untouched),
                       doctest::Contains("unknown option System.loop_candidatez"), Error);
  CHECK_THROWS_WITH_AS(load_system_options(write("neg.yaml", "System.loop_candidates: -2\n"), untouched),
                       doctest::Contains("non-negative integer"), Error);
  CHECK_THROWS_WITH_AS(load_system_options(write("text.yaml", "System.information_scale: \"big\"\n"), untouched),
                       doctest::Contains("must be a number"), Error);
  CHECK_THROWS_WITH_AS(
      load_system_options(write("invalid.yaml", "System.tracking_min_inliers: 3\n"), untouched),
      doctest::Contains("tracking_min_inliers"), Error);
  CHECK_THROWS_AS(load_system_options(dir / "missing.yaml", untouched), Error);
  CHECK_THROWS_AS(load_system_options(write("garbage.yaml", "{{{ not yaml"), untouched), Error);
}
