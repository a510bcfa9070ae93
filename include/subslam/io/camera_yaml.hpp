#pragma once
// Camera files with ORB-SLAM's key names (read by io/yaml_config.hpp, written as plain text):
//
//   %YAML:1.0
//   Camera.fx: 535.4        # required: fx fy cx cy (pixels), width height (pixels)
//   Camera.fy: 539.2
//   Camera.cx: 320.1
//   Camera.cy: 247.6
//   Camera.k1: 0.0          # required: k1 k2 p1 p2 (radial-tangential); k3 optional (0)
//   Camera.k2: 0.0
//   Camera.p1: 0.0
//   Camera.p2: 0.0
//   Camera.k3: 0.0
//   Camera.width: 640
//   Camera.height: 480
//   Camera.fps: 30.0        # optional, frames per second
//
// Any other keys (the system's parameters) may share the file. A missing required key, a value
// that is not a number, or a value the camera model rejects (fx ≤ 0, width ≤ 0, fps ≤ 0) is an
// Error(parse) naming the file and the key.

#include <filesystem>
#include <optional>
#include <string>

#include "subslam/core/camera.hpp"
#include "subslam/io/text.hpp"
#include "subslam/io/yaml_config.hpp"

namespace subslam {

struct CameraSettings {
  Camera camera;
  std::optional<double> fps;  ///< Camera.fps when the file gives it
};

/// Camera and frame rate from the ORB-SLAM keys of `config`.
inline CameraSettings camera_settings_from(const YamlConfig& config) {
  const auto positive = [&](std::string_view key) {
    const double v = config.get_double(key);
    if (!(v > 0.0)) config.fail(key, "must be positive, got " + std::to_string(v));
    return v;
  };
  const auto positive_int = [&](std::string_view key) {
    const int v = config.get_int(key);
    if (v <= 0) config.fail(key, "must be positive, got " + std::to_string(v));
    return v;
  };
  const double fx = positive("Camera.fx");
  const double fy = positive("Camera.fy");
  const double cx = config.get_double("Camera.cx");
  const double cy = config.get_double("Camera.cy");
  Distortion d;
  d.k1 = config.get_double("Camera.k1");
  d.k2 = config.get_double("Camera.k2");
  d.p1 = config.get_double("Camera.p1");
  d.p2 = config.get_double("Camera.p2");
  d.k3 = config.get_double("Camera.k3", 0.0);
  const int width = positive_int("Camera.width");
  const int height = positive_int("Camera.height");
  std::optional<double> fps;
  if (config.has("Camera.fps")) fps = positive("Camera.fps");
  return {Camera(fx, fy, cx, cy, width, height, d), fps};
}

inline CameraSettings load_camera_settings(const std::filesystem::path& file) {
  return camera_settings_from(YamlConfig(file));
}

/// The camera of an ORB-SLAM-style YAML file (see the top of this header for the keys).
inline Camera load_camera_yaml(const std::filesystem::path& file) {
  return load_camera_settings(file).camera;
}

/// Writes `camera` (and `fps`) with the ORB-SLAM keys, atomically.
inline void write_camera_yaml(const std::filesystem::path& file, const Camera& camera,
                              std::optional<double> fps = {}) {
  detail::write_file_atomically(file, [&](std::ostream& out) {
    std::string text = "%YAML:1.0\n";
    const auto put = [&](const char* key, double value) {
      text.append(key).append(": ");
      detail::append_double(text, value);
      // "500" reads as an integer; keep reals real so the file round-trips by type.
      if (text.find_first_of(".eE", text.rfind(' ') + 1) == std::string::npos) text.append(".0");
      text.push_back('\n');
    };
    put("Camera.fx", camera.fx());
    put("Camera.fy", camera.fy());
    put("Camera.cx", camera.cx());
    put("Camera.cy", camera.cy());
    const Distortion& d = camera.distortion();
    put("Camera.k1", d.k1);
    put("Camera.k2", d.k2);
    put("Camera.p1", d.p1);
    put("Camera.p2", d.p2);
    put("Camera.k3", d.k3);
    text.append("Camera.width: ").append(std::to_string(camera.width())).push_back('\n');
    text.append("Camera.height: ").append(std::to_string(camera.height())).push_back('\n');
    if (fps) put("Camera.fps", *fps);
    out << text;
  });
}

}  // namespace subslam
