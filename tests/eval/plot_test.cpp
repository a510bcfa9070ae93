// Trajectory plot and Graphviz export.
#include <doctest/doctest.h>

#include <fstream>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/test_files.hpp"
#include "subslam/eval/graph_dot.hpp"
#include "subslam/eval/plot.hpp"
#include "support/data.hpp"

using namespace subslam;

namespace {

/// Pixels of color `bgr`, within `tolerance` per channel (anti-aliased thin lines blend).
int colored_pixels(const cv::Mat& image, const cv::Scalar& bgr, double tolerance = 1.0) {
  cv::Mat mask;
  cv::inRange(image, bgr - cv::Scalar::all(tolerance), bgr + cv::Scalar::all(tolerance), mask);
  return cv::countNonZero(mask);
}

PlotInput loop_plot() {
  PlotInput in;
  const auto gt = test::helix_trajectory(120);
  for (std::size_t i = 0; i < gt.size(); ++i) {
    in.ground_truth.push_back(gt[i].pose.translation());
    in.estimate.push_back(gt[i].pose.translation() + Vector3(0.05, -0.03, 0.0));
    in.submap.push_back(i < 60 ? 0 : (i < 90 ? 3 : 1));
  }
  in.loops.push_back({in.estimate[10], in.estimate[100], true});
  in.loops.push_back({in.estimate[20], in.estimate[70], false});
  in.title = "helix, 3 submaps";
  return in;
}

}  // namespace

TEST_CASE("Plot: colors per submap, gray ground truth, written as PNG") {
  const PlotInput in = loop_plot();
  const cv::Mat image = render_trajectories(in);
  CHECK(image.size() == cv::Size(1000, 800));
  CHECK(image.type() == CV_8UC3);
  for (std::size_t k = 0; k < 3; ++k) CHECK(colored_pixels(image, detail::palette_color(k)) > 50);
  CHECK(colored_pixels(image, detail::palette_color(3)) == 0);
  CHECK(colored_pixels(image, cv::Scalar(175, 175, 175)) > 100);
  CHECK(colored_pixels(image, cv::Scalar(255, 0, 255), 90.0) > 10);  // the dashed, switched-off loop

  const auto dir = test::scratch_dir("eval_plot");
  plot_trajectories(dir / "traj.png", in);
  const cv::Mat back = cv::imread((dir / "traj.png").string());
  CHECK(back.size() == image.size());
  CHECK(cv::norm(back, image, cv::NORM_INF) == 0.0);
  CHECK(std::distance(std::filesystem::directory_iterator(dir), {}) == 1);  // no temporary left
}

TEST_CASE("Plot: a long title stays inside the image") {
  PlotInput in = loop_plot();
  const auto dark_in = [](const cv::Mat& image, cv::Rect band) {
    cv::Mat gray;
    cv::cvtColor(image(band), gray, cv::COLOR_BGR2GRAY);
    return cv::countNonZero(gray < 128);
  };
  const cv::Rect title_band(0, 0, 1000, 44), right_edge(1000 - 8, 0, 8, 44);
  for (const std::string& title :
       {std::string("tum_fr1_rpy  ATE (Sim3) 0.0211, 0.345 of collapse, scale 0.0198, orientation 1.6 deg"),
        std::string(300, 'x'),
        "a much longer title " + std::string(40, 'y') + " with words " + std::string(40, 'z') + " to wrap"}) {
    CAPTURE(title);
    in.title = title;
    const cv::Mat image = render_trajectories(in);
    CHECK(dark_in(image, title_band) > 200);
    CHECK(dark_in(image, right_edge) == 0);
  }
}

TEST_CASE("Plot: bad input and unwritable files") {
  PlotInput in = loop_plot();
  in.submap.pop_back();
  CHECK_THROWS_WITH_AS((void)render_trajectories(in), doctest::Contains("submap ids"), Error);
  CHECK_THROWS_WITH_AS((void)render_trajectories(PlotInput{}), doctest::Contains("nothing to plot"), Error);
  PlotInput nan = loop_plot();
  nan.estimate[3].x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS((void)render_trajectories(nan), Error);
  PlotInput tiny = loop_plot();
  tiny.width = 100;
  CHECK_THROWS_AS((void)render_trajectories(tiny), Error);
  // One point, no ground truth: a degenerate extent still renders.
  PlotInput single;
  single.estimate.push_back(Vector3(1, 2, 3));
  CHECK(render_trajectories(single).cols == 1000);
  const auto dir = test::scratch_dir("eval_plot_bad");
  CHECK_THROWS_AS(plot_trajectories(dir / "missing" / "t.png", loop_plot()), Error);
  CHECK_THROWS_AS(plot_trajectories(dir / "t.unknownext", loop_plot()), Error);
}

TEST_CASE("Graphviz export: submaps as clusters, switched-off loops dashed") {
  const auto dir = test::scratch_dir("eval_dot");
  const std::vector<DotVertex> v{{0, 0, true}, {1, 0, false}, {2, 1, false}, {3, 1, false}};
  const std::vector<DotEdge> e{{0, 1, false, true}, {2, 3, false, true}, {3, 0, true, true}, {2, 1, true, false}};
  write_graph_dot(dir / "g.dot", v, e);
  std::ifstream in(dir / "g.dot");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  CHECK(text.find("subgraph cluster_0") != std::string::npos);
  CHECK(text.find("subgraph cluster_1") != std::string::npos);
  CHECK(text.find("0 [shape=box]") != std::string::npos);
  CHECK(text.find("2 -- 1 [color=gray, style=dashed]") != std::string::npos);
  CHECK(text.find("3 -- 0 [color=") != std::string::npos);
  CHECK(text.find("0 -- 1;") != std::string::npos);
}
