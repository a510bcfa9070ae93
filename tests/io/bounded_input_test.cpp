// Untrusted input the readers must refuse with a clear Error (kind, file, line) instead of
// crashing, allocating without bound or returning garbage: the cases of issue 8 not already
// covered by the per-reader tests (g2o_test, trajectory_test, sequence_test).
#include <doctest/doctest.h>

#include <string>

#include "io/test_files.hpp"
#include "subslam/io/g2o.hpp"
#include "subslam/io/sequence.hpp"
#include "subslam/system/options_yaml.hpp"
#include "support/data.hpp"

using namespace subslam;
using subslam::test::error_of;
using subslam::test::write_image;
using subslam::test::write_text;

namespace {

bool contains(const Error& e, const std::string& text) {
  INFO(e.what());
  return std::string(e.what()).find(text) != std::string::npos;
}

const std::string v0 = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n";
const std::string v1 = "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n";
const std::string info = " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1";

}  // namespace

TEST_CASE("g2o: NaN/inf anywhere, zero information, self edges and huge ids") {
  struct Case {
    std::string text, expect;
  };
  const std::string zero = " 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0";
  const Case cases[] = {
      {v0 + v1 + "EDGE_SE3:QUAT 0 1 1 0 inf 0 0 0 1" + info + "\n", "t.g2o:3: translation is not finite"},
      {v0 + v1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 NaN 1" + info + "\n", "t.g2o:3: quaternion is not finite"},
      {v0 + v1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 -inf\n",
       "t.g2o:3: information is not finite"},
      {v0 + v1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1" + zero + "\n", "t.g2o:3: information is not positive definite"},
      {v0 + v1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 -1 0 0 0 0 0 -1 0 0 0 0 -1 0 0 0 -1 0 0 -1 0 -1\n",
       "t.g2o:3: information is not positive definite"},
      {"VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\nEDGE_SE2 0 1 1 0 0 0 0 0 0 0 0\n",
       "t.g2o:3: information is not positive definite"},
      {"VERTEX_SE2 0 0 0 nan\n", "t.g2o:1: theta is not finite"},
      {"VERTEX_SWITCH 3 inf\n", "t.g2o:1: switch value is not finite"},
      {"VERTEX_SWITCH 3 1\nEDGE_SWITCH_PRIOR 3 1 0\n", "t.g2o:2: switch prior information must be positive"},
      {"VERTEX_SWITCH 3 1\nEDGE_SWITCH_PRIOR 3 1 -2\n", "t.g2o:2: switch prior information must be positive"},
      {v0 + "VERTEX_SWITCH 0 1\n", "t.g2o:2: duplicate id 0"},
      {v0 + v1 + "EDGE_SE3:QUAT 1 1 0 0 0 0 0 0 1" + info + "\n", "t.g2o:3: edge from a vertex to itself"},
      {v0 + "EDGE_SE3:QUAT 0 1000000000000 0 0 0 0 0 0 1" + info + "\n",
       "t.g2o:2: edge to missing vertex 1000000000000"},
      {v0 + "FIX 1000000000000\n", "t.g2o:2: FIX of missing vertex 1000000000000"},
      {v0 + "VERTEX_SE3:QUAT 99999999999999999999 0 0 0 0 0 0 1\n", "t.g2o:2: malformed vertex id"},
  };
  for (const Case& c : cases) {
    INFO(c.text);
    const Error e = error_of([&] { (void)parse_g2o(c.text, "t.g2o"); });
    CHECK(e.kind() == ErrorKind::parse);
    CHECK(contains(e, c.expect));
  }
}

TEST_CASE("g2o: sparse huge ids cost nothing, huge quaternion components are normalized") {
  // Ids are mapped, never used as array sizes: two vertices with ids 0 and 10^12.
  const G2oGraph g = parse_g2o(v0 + "VERTEX_SE3:QUAT 1000000000000 1 0 0 0 0 0 1\n"
                                    "EDGE_SE3:QUAT 0 1000000000000 1 0 0 0 0 0 1" + info + "\n", "t.g2o");
  CHECK(g.graph.vertex_count() == 2);
  CHECK(g.vertex_ids[1] == 1000000000000);
  // A quaternion with 1e300 components has an infinite naive norm; it is scaled first.
  const G2oGraph h = parse_g2o("VERTEX_SE3:QUAT 0 0 0 0 0 0 1e300 1e300\n", "t.g2o");
  CHECK(h.graph.vertex(0).pose.quaternion().coeffs().allFinite());
  CHECK(std::abs(h.graph.vertex(0).pose.quaternion().norm() - 1.0) < 1e-12);
}

TEST_CASE("timestamps: negative or not increasing is an error naming file and line") {
  const auto dir = test::scratch_dir("bounded_timestamps");
  write_text(dir / "neg.txt", "-1.0 0 0 0 0 0 0 1\n");
  Error e = error_of([&] { (void)read_tum_trajectory(dir / "neg.txt"); });
  CHECK(e.line() == 1);
  CHECK(contains(e, "negative"));
  write_text(dir / "times.txt", "0.0\n-0.1\n");
  e = error_of([&] { (void)read_timestamps(dir / "times.txt"); });
  CHECK(e.line() == 2);
  CHECK(contains(e, "negative"));
  write_text(dir / "same.txt", "0.0\n0.1\n0.1\n");
  e = error_of([&] { (void)read_timestamps(dir / "same.txt"); });
  CHECK(e.line() == 3);
  CHECK(contains(e, "not greater"));
  write_text(dir / "euroc.csv", "#ns,px,py,pz,qw,qx,qy,qz\n-5,0,0,0,1,0,0,0\n");
  e = error_of([&] { (void)read_euroc_trajectory(dir / "euroc.csv"); });
  CHECK(e.line() == 2);
  CHECK(contains(e, "negative"));

  write_image(dir / "tum/a.png", 16, 12, 1);
  write_image(dir / "tum/b.png", 16, 12, 2);
  write_text(dir / "tum/rgb.txt", "5.0 a.png\n-5.0 b.png\n");
  e = error_of([&] { (void)read_image_list(dir / "tum/rgb.txt", dir / "tum"); });
  CHECK(e.line() == 2);
  CHECK(contains(e, "negative"));
  write_text(dir / "tum/rgb.txt", "5.0 a.png\n4.0 b.png\n");
  e = error_of([&] { (void)read_image_list(dir / "tum/rgb.txt", dir / "tum"); });
  CHECK(e.line() == 2);
  CHECK(contains(e, "not greater"));
}

TEST_CASE("empty index files: rgb.txt, cam0/data.csv, times.txt") {
  const auto dir = test::scratch_dir("bounded_empty_index");
  // TUM: an rgb.txt with only comments.
  write_image(dir / "tum/rgb/a.png", 16, 12, 1);
  write_text(dir / "tum/rgb.txt", "# color images\n# timestamp filename\n\n");
  Error e = error_of([&] { (void)Sequence::open(DatasetKind::tum, dir / "tum"); });
  CHECK(e.kind() == ErrorKind::parse);
  CHECK(contains(e, "rgb.txt"));
  CHECK(contains(e, "lists no images"));
  // EuRoC: a data.csv with its header only.
  write_image(dir / "euroc/mav0/cam0/data/1.png", 16, 12, 1);
  write_text(dir / "euroc/mav0/cam0/data.csv", "#timestamp [ns],filename\n");
  e = error_of([&] { (void)Sequence::open(DatasetKind::euroc, dir / "euroc"); });
  CHECK(contains(e, "data.csv"));
  CHECK(contains(e, "lists no images"));
  // KITTI: an empty times.txt beside images.
  write_image(dir / "kitti/image_0/000000.png", 16, 12, 1);
  write_text(dir / "kitti/times.txt", "");
  e = error_of([&] { (void)Sequence::open(DatasetKind::kitti, dir / "kitti"); });
  CHECK(contains(e, "times.txt"));
  CHECK(contains(e, "0 timestamps"));
  // ... and an empty image_0/ beside an empty times.txt.
  std::filesystem::remove(dir / "kitti/image_0/000000.png");
  e = error_of([&] { (void)Sequence::open(DatasetKind::kitti, dir / "kitti"); });
  CHECK(contains(e, "lists no images"));
}

TEST_CASE("images of the wrong size or type in the middle of a sequence") {
  const auto dir = test::scratch_dir("bounded_mid_sequence");
  write_text(dir / "camera.yaml",
             "Camera.fx: 50.0\nCamera.fy: 50.0\nCamera.cx: 31.5\nCamera.cy: 23.5\nCamera.k1: 0.0\n"
             "Camera.k2: 0.0\nCamera.p1: 0.0\nCamera.p2: 0.0\nCamera.width: 64\nCamera.height: 48\n");
  write_image(dir / "rgb/0.png", 64, 48, 1);
  write_image(dir / "rgb/1.png", 64, 48, 2);
  write_image(dir / "rgb/2.png", 32, 24, 3);             // wrong size
  write_image(dir / "rgb/3.png", 64, 48, 4, CV_16UC1);   // wrong depth
  write_text(dir / "rgb/4.png", "not an image");         // wrong content
  write_image(dir / "rgb/5.png", 64, 48, 5, CV_8UC3);    // color: converted, accepted
  write_text(dir / "rgb.txt", "0.0 rgb/0.png\n0.1 rgb/1.png\n0.2 rgb/2.png\n0.3 rgb/3.png\n"
                              "0.4 rgb/4.png\n0.5 rgb/5.png\n");
  const Sequence seq = Sequence::open(DatasetKind::tum, dir);  // opening decodes nothing
  REQUIRE(seq.size() == 6);
  CHECK(seq.load_gray(1).size() == cv::Size(64, 48));
  Error e = error_of([&] { (void)seq.load_gray(2); });
  CHECK(e.kind() == ErrorKind::invalid_argument);
  CHECK(contains(e, "2.png"));
  CHECK(contains(e, "32x24 but the camera expects 64x48"));
  e = error_of([&] { (void)seq.load_gray(3); });
  CHECK(e.kind() == ErrorKind::unsupported);
  CHECK(contains(e, "3.png"));
  CHECK(contains(e, "8-bit"));
  e = error_of([&] { (void)seq.load_gray(4); });
  CHECK(e.kind() == ErrorKind::corrupt_data);
  CHECK(contains(e, "4.png"));
  const cv::Mat color = seq.load_gray(5);
  CHECK(color.type() == CV_8UC1);
  CHECK(color.size() == cv::Size(64, 48));
}

TEST_CASE("yaml: a camera key of the wrong kind, a nested key that is not a map, a huge integer") {
  const auto dir = test::scratch_dir("bounded_yaml");
  write_text(dir / "seq.yaml", "Camera.fx: [1, 2]\n");
  Error e = error_of([&] { (void)load_camera_settings(dir / "seq.yaml"); });
  CHECK(contains(e, "Camera.fx"));
  write_text(dir / "tbs.yaml", "T_BS: 3\nintrinsics: [1, 1, 1, 1]\nresolution: [4, 4]\n"
                               "distortion_coefficients: [0, 0, 0, 0]\n");
  e = error_of([&] { (void)read_euroc_sensor_yaml(dir / "tbs.yaml"); });
  CHECK(e.kind() == ErrorKind::parse);
  CHECK(contains(e, "T_BS"));
  // Out-of-range doubles for integer options were converted unchecked (undefined behaviour).
  for (const char* text : {"System.pnp_min_inliers: 1e300\n", "System.loop_candidates: -3\n",
                           "System.pnp_min_inliers: 2.5\n", "System.information_scale: .nan\n",
                           "System.information_scale: .inf\n"}) {
    INFO(text);
    write_text(dir / "options.yaml", std::string("%YAML:1.0\n") + text);
    SystemOptions options;
    e = error_of([&] { load_system_options(dir / "options.yaml", options); });
    CHECK(e.kind() == ErrorKind::parse);
  }
  write_text(dir / "empty.yaml", "%YAML:1.0\n");
  e = error_of([&] { (void)load_camera_settings(dir / "empty.yaml"); });
  CHECK(e.kind() == ErrorKind::parse);
}
