// The HTML map viewer at scale: writes the page of a synthetic map (a spiral of keyframes in
// submaps of 500, a tracking chain, every 200th keyframe closing a loop with every 4th loop
// switched off, landmarks scattered around the path) and prints one JSON line with its size and
// the time to write it. tests/browser/viewer_selftest.sh then times its first frame in
// headless Chromium (docs/viewer.md):
//
//   subslam_viewer_bench [--keyframes 10000] [--landmarks 1000000] /tmp/big.html > /tmp/big.json
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <string_view>

#include "subslam/io/map_viewer.hpp"

using namespace subslam;

int main(int argc, char** argv) {
  std::size_t keyframes = 10'000, landmarks = 1'000'000;
  const char* path = nullptr;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--keyframes" && i + 1 < argc) keyframes = std::strtoul(argv[++i], nullptr, 10);
    else if (arg == "--landmarks" && i + 1 < argc) landmarks = std::strtoul(argv[++i], nullptr, 10);
    else path = argv[i];
  }
  if (!path || keyframes < 2) {
    std::fprintf(stderr, "usage: subslam_viewer_bench [--keyframes N>=2] [--landmarks M] OUT.html\n");
    return 2;
  }
  ViewerInput view;
  view.title = "synthetic map";
  const auto position = [&](std::size_t k) {
    const double s = static_cast<double>(k) / static_cast<double>(keyframes);
    return Vector3(20.0 * s * std::cos(40.0 * s), 20.0 * s * std::sin(40.0 * s), 0.5 * std::sin(90.0 * s));
  };
  for (std::size_t k = 0; k < keyframes; ++k) {
    const Vector3 p = position(k), ahead = (position(k + 1) - p).normalized();
    // The camera looks along the path (z), its y axis as close to the world's down as that allows.
    const Vector3 right = Vector3(0.0, 0.0, -1.0).cross(ahead).normalized();
    Matrix3 r;
    r << right, ahead.cross(right), ahead;
    view.keyframes.push_back(SE3(SO3::from_matrix(r), p));
    view.keyframe_submaps.push_back(k / 500);
    view.trajectory.push_back(p);
    if (k > 0) view.edges.push_back({position(k - 1), p, false, true});
    if (k >= 400 && k % 200 == 0) view.edges.push_back({p, position(k - 400), true, k % 800 != 0});
  }
  std::mt19937 random(7);
  std::normal_distribution<double> spread(0.0, 1.5);
  for (std::size_t i = 0; i < landmarks; ++i)
    view.landmarks.push_back(position(random() % keyframes) + Vector3(spread(random), spread(random), spread(random)));
  view.figures = {{"keyframes", std::to_string(keyframes)}, {"landmarks", std::to_string(landmarks)}};

  const auto started = std::chrono::steady_clock::now();
  const ViewerReport report = write_viewer(path, view);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::printf("{\"bench\":\"viewer\",\"keyframes\":%zu,\"landmarks_given\":%zu,\"landmarks_written\":%zu,"
              "\"landmark_stride\":%zu,\"bytes\":%zu,\"write_seconds\":%.3f}\n",
              keyframes, landmarks, report.landmarks, report.landmark_stride, report.bytes, seconds);
  return 0;
}
