// The HTML map viewer: the file's structure and embedded counts, landmark decimation, skipped
// non-finite values, the legend, an unwritable path, and the input built from a Map.
// (tests/browser/ loads a real run's page in headless Chromium.)
#include <doctest/doctest.h>

#include <limits>
#include <string>

#include "io/test_files.hpp"
#include "subslam/io/map_viewer.hpp"
#include "subslam/system/map_view.hpp"
#include "support/data.hpp"

using namespace subslam;
using subslam::test::error_of;

namespace {

ViewerInput small_input() {
  ViewerInput view;
  view.title = "test <map>";
  for (const StampedPose& p : test::helix_trajectory(5)) {
    view.keyframes.push_back(p.pose);
    view.keyframe_submaps.push_back(view.keyframes.size() / 3);
    view.trajectory.push_back(p.pose.translation());
  }
  view.edges = {{view.trajectory[0], view.trajectory[1], false, true},
                {view.trajectory[0], view.trajectory[4], true, true},
                {view.trajectory[1], view.trajectory[3], true, false}};
  for (int i = 0; i < 10; ++i) view.landmarks.push_back(Vector3(i, 1.0, 2.0));
  view.figures = {{"keyframes", "5"}, {"ATE (Sim3)", "0.03 m"}};
  return view;
}

std::string read_page(const std::filesystem::path& path) {
  const std::vector<char> bytes = test::read_bytes(path);
  return {bytes.begin(), bytes.end()};
}

/// The page's `"counts": {...}` object, where the script reads the layer sizes.
std::string counts_of(const std::string& html) {
  const auto begin = html.find("\"counts\": {");
  REQUIRE(begin != std::string::npos);
  return html.substr(begin, html.find('}', begin) - begin + 1);
}

}  // namespace

TEST_CASE("write_viewer writes one self-contained page with the counts, legend and layers") {
  const auto dir = test::scratch_dir("io_map_viewer");
  const ViewerReport report = write_viewer(dir / "map.html", small_input());
  const std::string html = read_page(dir / "map.html");
  CHECK(report.bytes == html.size());
  CHECK(report.keyframes == 5);
  CHECK(report.landmarks == 10);
  CHECK(report.skipped == 0);
  CHECK(html.starts_with("<!doctype html>"));
  CHECK(html.ends_with("</body></html>\n"));
  CHECK(html.find("<canvas id=\"view\">") != std::string::npos);
  // Nothing is fetched: no external script, stylesheet or URL.
  CHECK(html.find("src=") == std::string::npos);
  CHECK(html.find("http") == std::string::npos);
  CHECK(html.find("<title>test &lt;map&gt;</title>") != std::string::npos);
  CHECK(html.find("<tr><th>keyframes</th><td>5</td></tr>") != std::string::npos);
  CHECK(html.find("<tr><th>ATE (Sim3)</th><td>0.03 m</td></tr>") != std::string::npos);
  CHECK(counts_of(html) ==
        "\"counts\": {\"keyframes\": 5, \"frames\": 5, \"tracking_edges\": 1, \"loops\": 1, \"loops_off\": 1, "
        "\"landmarks\": 10, \"ground_truth\": 0, \"queries\": 0}");
  // Five frusta of 12 floats: 240 bytes, 320 base64 characters.
  const auto keyframes = html.find("\"keyframes\": \"");
  REQUIRE(keyframes != std::string::npos);
  CHECK(html.find('"', keyframes + 14) - (keyframes + 14) == 320);
  CHECK_FALSE(std::filesystem::exists(dir / ".map.html.tmp~"));
}

TEST_CASE("write_viewer decimates landmarks above the cap with a fixed stride and says so") {
  const auto dir = test::scratch_dir("io_map_viewer_cap");
  ViewerInput view = small_input();
  view.landmarks.resize(1001, Vector3(1.0, 2.0, 3.0));
  ViewerOptions options;
  options.max_landmarks = 100;
  const ViewerReport report = write_viewer(dir / "map.html", view, options);
  CHECK(report.landmark_stride == 11);  // 10 would keep 101
  CHECK(report.landmarks == 91);        // indices 0, 11, ..., 990
  CHECK(report.landmarks <= options.max_landmarks);
  const std::string html = read_page(dir / "map.html");
  CHECK(counts_of(html).find("\"landmarks\": 91,") != std::string::npos);
  CHECK(html.find("landmarks: 1 in 11 of 1001 shown") != std::string::npos);
  // The same input gives the same file: the stride is deterministic.
  write_viewer(dir / "again.html", view, options);
  CHECK(read_page(dir / "again.html") == html);
}

TEST_CASE("write_viewer skips non-finite poses, points and edges instead of writing NaN") {
  const auto dir = test::scratch_dir("io_map_viewer_nan");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ViewerInput view = small_input();
  view.keyframes[2] = SE3(SO3(), Vector3(nan, 0.0, 0.0));
  view.trajectory.push_back(Vector3(0.0, std::numeric_limits<double>::infinity(), 0.0));
  view.landmarks.push_back(Vector3(nan, nan, nan));
  view.edges.push_back({Vector3::Zero(), Vector3(0.0, 0.0, nan), true, true});
  view.ground_truth = {Vector3(nan, 0.0, 0.0), Vector3(1.0, 2.0, 3.0)};
  const ViewerReport report = write_viewer(dir / "map.html", view);
  CHECK(report.keyframes == 4);
  CHECK(report.landmarks == 10);
  CHECK(report.skipped == 5);
  const std::string html = read_page(dir / "map.html");
  CHECK(html.find("NaN") == std::string::npos);
  CHECK(html.find("Infinity\"") == std::string::npos);
  CHECK(counts_of(html) ==
        "\"counts\": {\"keyframes\": 4, \"frames\": 5, \"tracking_edges\": 1, \"loops\": 1, \"loops_off\": 1, "
        "\"landmarks\": 10, \"ground_truth\": 1, \"queries\": 0}");
}

TEST_CASE("write_viewer to an unwritable path is an Error(io) naming it") {
  const auto dir = test::scratch_dir("io_map_viewer_unwritable");
  const Error e = error_of([&] { write_viewer(dir / "absent" / "map.html", small_input()); });
  CHECK(e.kind() == ErrorKind::io);
  CHECK(std::string(e.what()).find("absent/map.html") != std::string::npos);
  CHECK(std::filesystem::is_empty(dir));
}

TEST_CASE("viewer_input draws a Map's active keyframes, each landmark once, its edges and figures") {
  Map map(Camera(400.0, 400.0, 319.5, 239.5, 640, 480));
  const SubmapId first = map.graph.new_submap(), second = map.graph.new_submap();
  for (KeyframeId id = 0; id < 3; ++id) {
    Keyframe kf;
    kf.id = id;
    kf.submap = id < 2 ? first : second;
    kf.vertex = map.graph.add_vertex(SE3(SO3(), Vector3(id, 0.0, 0.0)), kf.submap);
    // A shared landmark 7, one of its own, and a feature without a point.
    kf.points = {Vector3(0.0, 0.0, 1.0), Vector3(0.0, 1.0, 1.0), Vector3::Constant(std::numeric_limits<double>::quiet_NaN())};
    kf.landmarks = {7, static_cast<LandmarkId>(10 + id), invalid_id<LandmarkId>};
    map.keyframes.push_back(kf);
    map.frames.push_back({id, static_cast<double>(id), FrameStatus::tracked, id, SE3(), false});
  }
  map.graph.add_edge(EdgeKind::tracking, 0, 1, SE3(), Matrix6::Identity());
  map.graph.add_edge(EdgeKind::loop, 0, 2, SE3(), Matrix6::Identity(), Switch{0.1, 1.0});
  Alignment alignment;
  alignment.scale = 2.0;
  alignment.transform = SE3(SO3(), Vector3(0.0, 0.0, 5.0));

  const ViewerInput view = viewer_input(map, alignment);
  REQUIRE(view.keyframes.size() == 3);
  CHECK(view.keyframes[1].translation().isApprox(Vector3(2.0, 0.0, 5.0)));
  CHECK(view.keyframe_submaps == std::vector<std::size_t>{first, first, second});
  CHECK(view.landmarks.size() == 4);  // landmark 7 once, 10, 11 and 12
  CHECK(view.landmarks.front().isApprox(Vector3(0.0, 0.0, 7.0)));
  CHECK(view.trajectory.size() == 3);
  REQUIRE(view.edges.size() == 2);
  CHECK_FALSE(view.edges[0].loop);
  CHECK(view.edges[1].loop);
  CHECK_FALSE(view.edges[1].on);  // its switch is below the map's switch_off_threshold
  CHECK(view.figures[0] == std::pair<std::string, std::string>{"keyframes", "3"});
  CHECK(view.figures[1] == std::pair<std::string, std::string>{"submaps", "2"});
}
