// Camera and parameter YAML with ORB-SLAM keys: the shipped config files, a round trip, and
// every missing or bad key named in the error.
#include <doctest/doctest.h>

#include <string>

#include "io/test_files.hpp"
#include "subslam/io/camera_yaml.hpp"
#include "subslam/io/euroc_dataset.hpp"
#include "subslam/io/kitti_dataset.hpp"
#include "subslam/io/yaml_config.hpp"
#include "support/data.hpp"

using namespace subslam;
using subslam::test::write_text;

namespace {

const char* const complete_yaml =
    "%YAML:1.0\n"
    "Camera.fx: 535.4\nCamera.fy: 539.2\nCamera.cx: 320.1\nCamera.cy: 247.6\n"
    "Camera.k1: 0.1\nCamera.k2: -0.2\nCamera.p1: 0.001\nCamera.p2: -0.002\nCamera.k3: 0.05\n"
    "Camera.width: 640\nCamera.height: 480\nCamera.fps: 30.0\n"
    "ORBextractor.nFeatures: 1000\nSystem.synchronous: 1\nSystem.name: \"demo\"\n";

std::string without(const std::string& text, const std::string& key) {
  std::string out;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    const std::string line = text.substr(start, end - start + 1);
    if (line.rfind(key + ":", 0) != 0) out += line;
    start = end + 1;
  }
  return out;
}

std::string replaced(const std::string& text, const std::string& key, const std::string& value) {
  return without(text, key) + key + ": " + value + "\n";
}

}  // namespace

TEST_CASE("Camera YAML with ORB-SLAM keys") {
  const auto dir = test::scratch_dir("io_camera_yaml");
  write_text(dir / "cam.yaml", complete_yaml);
  const CameraSettings s = load_camera_settings(dir / "cam.yaml");
  CHECK(s.camera.fx() == 535.4);
  CHECK(s.camera.cy() == 247.6);
  CHECK(s.camera.distortion().k3 == 0.05);
  CHECK(s.camera.distortion().p2 == -0.002);
  CHECK(s.camera.width() == 640);
  CHECK(s.camera.height() == 480);
  REQUIRE(s.fps);
  CHECK(*s.fps == 30.0);

  // k3 and fps are optional; integers are accepted for real-valued keys.
  write_text(dir / "min.yaml", replaced(without(without(complete_yaml, "Camera.k3"), "Camera.fps"), "Camera.fx", "500"));
  const CameraSettings m = load_camera_settings(dir / "min.yaml");
  CHECK(m.camera.fx() == 500.0);
  CHECK(m.camera.distortion().k3 == 0.0);
  CHECK_FALSE(m.fps);

  write_camera_yaml(dir / "out.yaml", s.camera, 30.0);
  const CameraSettings r = load_camera_settings(dir / "out.yaml");
  CHECK(r.camera.fx() == s.camera.fx());
  CHECK(r.camera.distortion().k1 == s.camera.distortion().k1);
  CHECK(r.camera.width() == 640);
  CHECK(*r.fps == 30.0);
  // Hand-written YAML without the "%YAML:1.0" line that FileStorage wants.
  write_text(dir / "plain.yml", std::string(complete_yaml).substr(std::string("%YAML:1.0\n").size()));
  CHECK(load_camera_yaml(dir / "plain.yml").fy() == 539.2);
  const Camera whole(500, 500, 320, 240, 640, 480);
  write_camera_yaml(dir / "whole.yaml", whole);
  CHECK(load_camera_yaml(dir / "whole.yaml").cx() == 320.0);
}

TEST_CASE("Camera YAML errors name the file and the key") {
  const auto dir = test::scratch_dir("io_camera_yaml_bad");
  const auto check = [&](const std::string& text, const std::string& key, const std::string& words) {
    write_text(dir / "bad.yaml", text);
    try {
      (void)load_camera_yaml(dir / "bad.yaml");
      FAIL("no error for " << key);
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::parse);
      CHECK(e.file() == (dir / "bad.yaml").string());
      CHECK_MESSAGE(e.message().find("'" + key + "'") != std::string::npos, e.what());
      CHECK_MESSAGE(e.message().find(words) != std::string::npos, e.what());
    }
  };
  for (const char* key : {"Camera.fx", "Camera.fy", "Camera.cx", "Camera.cy", "Camera.k1", "Camera.k2",
                          "Camera.p1", "Camera.p2", "Camera.width", "Camera.height"})
    check(without(complete_yaml, key), key, "missing");
  check(replaced(complete_yaml, "Camera.fx", "abc"), "Camera.fx", "expected a number");
  check(replaced(complete_yaml, "Camera.fx", "-5.0"), "Camera.fx", "must be positive");
  check(replaced(complete_yaml, "Camera.fy", "0"), "Camera.fy", "must be positive");
  check(replaced(complete_yaml, "Camera.k1", ".nan"), "Camera.k1", "finite");
  check(replaced(complete_yaml, "Camera.width", "640.5"), "Camera.width", "integer");
  check(replaced(complete_yaml, "Camera.height", "-480"), "Camera.height", "must be positive");
  check(replaced(complete_yaml, "Camera.fps", "0.0"), "Camera.fps", "must be positive");

  try {
    (void)load_camera_yaml(dir / "missing.yaml");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::io);
    CHECK(e.file() == (dir / "missing.yaml").string());
  }
  write_text(dir / "garbage.yaml", "%YAML:1.0\nCamera.fx: [1, 2\n  : : {\n");
  CHECK_THROWS_AS((void)load_camera_yaml(dir / "garbage.yaml"), Error);
}

TEST_CASE("YamlConfig: typed parameters with defaults") {
  const auto dir = test::scratch_dir("io_yaml_config");
  write_text(dir / "p.yaml", complete_yaml);
  const YamlConfig config(dir / "p.yaml");
  CHECK(config.get_int("ORBextractor.nFeatures") == 1000);
  CHECK(config.get_int("Missing.key", 7) == 7);
  CHECK(config.get_bool("System.synchronous"));
  CHECK(config.get_bool("Missing.flag", false) == false);
  CHECK(config.get_string("System.name") == "demo");
  CHECK(config.get_double("Camera.fx", 1.0) == 535.4);
  CHECK_FALSE(config.find_double("Nope"));
  CHECK_THROWS_WITH_AS((void)config.get_string("Camera.fx"), doctest::Contains("expected a string"), Error);
  CHECK_THROWS_WITH_AS((void)config.get_bool("Camera.fx"), doctest::Contains("Camera.fx"), Error);
  CHECK_THROWS_WITH_AS((void)config.get_doubles("Camera.fx"), doctest::Contains("sequence"), Error);
}

TEST_CASE("Shipped config files load") {
  const std::filesystem::path configs = std::filesystem::path(SUBSLAM_REPO_DATA_DIR).parent_path() / "examples" / "config";
  struct Expected { const char* file; double fx; int width, height; };
  for (const Expected& e : {Expected{"tum_fr1.yaml", 517.3, 640, 480}, Expected{"tum_fr2.yaml", 520.9, 640, 480},
                            Expected{"tum_fr3.yaml", 535.4, 640, 480}, Expected{"euroc.yaml", 458.654, 752, 480},
                            Expected{"kitti_00-02.yaml", 718.856, 1241, 376}, Expected{"kitti_03.yaml", 721.5377, 1242, 375},
                            Expected{"kitti_04-12.yaml", 707.0912, 1226, 370}}) {
    CAPTURE(e.file);
    const CameraSettings s = load_camera_settings(configs / e.file);
    CHECK(s.camera.fx() == doctest::Approx(e.fx));
    CHECK(s.camera.width() == e.width);
    CHECK(s.camera.height() == e.height);
    CHECK(s.fps);
  }
  // The shipped files agree with the datasets' own calibration files.
  if (auto p = test::shared_data("sequences/kitti_07_first160/sequences/07/calib.txt")) {
    const Camera shipped = load_camera_yaml(configs / "kitti_04-12.yaml");
    const Camera calib = read_kitti_calibration(*p, shipped.width(), shipped.height());
    CHECK(calib.K().isApprox(shipped.K(), 1e-12));
  }
  if (auto p = test::shared_data("sequences/euroc_v101_first20/mav0/cam0/sensor.yaml")) {
    const Camera shipped = load_camera_yaml(configs / "euroc.yaml");
    const Camera sensor = read_euroc_sensor_yaml(*p).camera;
    CHECK(sensor.K().isApprox(shipped.K(), 1e-12));
    CHECK(sensor.distortion().k1 == shipped.distortion().k1);
    CHECK(sensor.distortion().p2 == shipped.distortion().p2);
    CHECK(sensor.width() == shipped.width());
  }
  if (auto p = test::shared_data("sequences/rendered_room_loop/camera.yaml")) {
    CHECK(load_camera_yaml(*p).fx() == 500.0);
  }
}

TEST_CASE("YamlConfig: the YAML subset of ORB-SLAM and ASL files, and what lies outside it") {
  const auto dir = test::scratch_dir("io_yaml_subset");
  write_text(dir / "all.yaml",
             "%YAML:1.0\n---\n# a comment\n\n"
             "Camera.fx: 535.4   # trailing comment\r\n"
             "name: \"a # not a comment\"\n"
             "quoted: 'it''s'\n"
             "plain: VI-Sensor cam0 (MT9M034)\n"
             "number_text: \"12\"\n"
             "big: 1e400\n"
             "tiny: -1e-400\n"
             "ints: [1, -2, +3]\n"
             "empty: []\n"
             "T_BS: !!opencv-matrix\n"
             "   rows: 4\n"
             "   dt: f\n"
             "   data: [1.0, 2.0,\n"
             "          3.0, 4.0]  # continued\n"
             "   inner:\n"
             "      deep: 1\n"
             "after: 2\n"
             "---\n"
             "later: [ not read\n");
  const YamlConfig c(dir / "all.yaml");
  CHECK(c.get_double("Camera.fx") == 535.4);
  CHECK(c.get_string("name") == "a # not a comment");
  CHECK(c.get_string("quoted") == "it's");
  CHECK(c.get_string("plain") == "VI-Sensor cam0 (MT9M034)");
  CHECK(c.get_string("number_text") == "12");  // quoted: a string, not a number
  CHECK_THROWS_WITH_AS((void)c.get_double("number_text"), doctest::Contains("expected a number"), Error);
  CHECK_THROWS_WITH_AS((void)c.get_double("big"), doctest::Contains("finite"), Error);
  CHECK(c.get_double("tiny") == 0.0);
  CHECK(c.get_doubles("ints") == std::vector<double>{1, -2, 3});
  CHECK(c.get_doubles("empty").empty());
  CHECK(c.get_int("after") == 2);
  CHECK_FALSE(c.has("later"));
  const YamlNode& t = c.node("T_BS");
  REQUIRE(t.is_map());
  CHECK(c.to_doubles(c.child(t, "T_BS", "data"), "T_BS.data", 4) == std::vector<double>{1, 2, 3, 4});
  CHECK(c.child(t, "T_BS", "rows").is_integer());
  CHECK(c.child(t, "T_BS", "dt").text() == "f");
  CHECK(c.child(c.child(t, "T_BS", "inner"), "inner", "deep").number() == 1.0);
  CHECK_THROWS_WITH_AS((void)c.child(c.node("after"), "after", "x"), doctest::Contains("expected a map"), Error);

  // Outside the subset: an Error(parse) naming the line, never a hang or a guess.
  struct Bad { const char* text; std::size_t line; const char* words; };
  for (const Bad& b : {Bad{"a: 1\nb: {x: 1}\n", 2, "flow maps"},
                       Bad{"a: 1\nb:\n  - 1\n", 3, "block sequences"},
                       Bad{"- 1\n", 1, "block sequences"},
                       Bad{"a: |\n  text\n", 1, "block scalars"},
                       Bad{"a: &x 1\n", 1, "anchors"},
                       Bad{"a: [1, 2\nb: 3\n", 1, "not closed"},
                       Bad{"a: [1, [2]]\n", 1, "nested"},
                       Bad{"a: [1,, 2]\n", 1, "empty item"},
                       Bad{"a: [1 2] x\n", 1, "after ']'"},
                       Bad{"a: \"open\n", 1, "not closed"},
                       Bad{"a: 1\na: 2\n", 2, "duplicate key"},
                       Bad{" a: 1\n", 1, "indented"},
                       Bad{"a: 1\n  b: 2\n", 2, "indented line"},
                       Bad{"a:\n    b: 1\n  c: 2\n", 3, "indentation"},
                       Bad{"a: 1\n\tb: 2\n", 2, "tab"},
                       Bad{"a: 1\n%YAML:1.0\n", 2, "directive"},
                       Bad{"just text\n", 1, "key: value"},
                       Bad{"a:\n b:\n  c:\n   d:\n    e:\n     f:\n      g:\n       h:\n        i:\n         j: 1\n",
                           10, "nested deeper"}}) {
    INFO(b.text);
    write_text(dir / "bad.yaml", b.text);
    try {
      (void)YamlConfig(dir / "bad.yaml");
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::parse);
      CHECK(e.line() == b.line);
      CHECK_MESSAGE(e.message().find(b.words) != std::string::npos, e.what());
    }
  }
}
