// Map files and relocalization at scale: save and load time and file size for maps of 100 and
// 1000 keyframes, and relocalization time per image at 1000 keyframes. The maps are built
// straight from rendered views of the synthetic room (features, points from the exact depth,
// ground-truth poses, a tracking chain), so their size is known and the relocalized poses can be
// compared with the truth in metres. JSON lines on stdout.
//
//   subslam_map_bench [--keyframes 100,1000] [--queries 50] [--images] [--dir /tmp]
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "subslam/subslam.hpp"

using namespace subslam;
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
/// Process CPU time in ms: on a loaded machine it says more than the wall clock.
double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

/// Pose k of `laps` ellipses of `per_lap` views, each lap a little wider and higher.
SE3 view_pose(double k, int per_lap) {
  sim::LoopOptions loop;
  const int lap = static_cast<int>(k) / per_lap;
  loop.radius_x = 1.6 + 0.08 * (lap % 6);
  loop.radius_y = 1.2 + 0.06 * (lap % 6);
  loop.centre.z() = 1.3 + 0.05 * (lap % 5);
  loop.frames_per_lap = per_lap;
  loop.laps = 1.0;
  const double phase = 6.283185307179586 * (k - lap * per_lap) / per_lap;
  const Vector3 position = loop.centre + Vector3(loop.radius_x * std::cos(phase), loop.radius_y * std::sin(phase),
                                                 loop.height_wave * std::sin(2.0 * phase));
  const Vector3 outward(loop.radius_y * std::cos(phase), loop.radius_x * std::sin(phase), 0.0);
  return sim::look_along(position, outward);
}

Map build_map(std::size_t keyframes, int per_lap, bool images, const Camera& camera, const sim::Renderer& renderer,
              const std::shared_ptr<const Vocabulary>& vocabulary) {
  Map map(camera);
  map.options.synchronous = true;
  map.vocabulary_checksum = vocabulary->checksum();
  GridOrbDetector detector;
  const SubmapId submap = map.graph.new_submap();
  cv::Mat image, depth;
  for (std::size_t k = 0; k < keyframes; ++k) {
    const SE3 pose = view_pose(static_cast<double>(k), per_lap);
    renderer.render(pose, camera, sim::RenderOptions{}, image, &depth);
    Keyframe kf;
    kf.id = k;
    kf.frame = k;
    kf.timestamp = 0.1 * static_cast<double>(k);
    kf.submap = submap;
    detector.detect(image, camera, kf.features);
    kf.points.assign(kf.features.size(), Vector3::Constant(std::numeric_limits<double>::quiet_NaN()));
    kf.landmarks.assign(kf.features.size(), invalid_id<LandmarkId>);
    for (std::size_t i = 0; i < kf.features.size(); ++i) {
      const cv::Point2f& pt = kf.features.keypoints[i].pt;
      const double z = depth.at<double>(static_cast<int>(std::lround(pt.y)), static_cast<int>(std::lround(pt.x)));
      if (std::isfinite(z) && z > 0.0)
        kf.points[i] = z * Vector3(kf.features.normalized[i].x(), kf.features.normalized[i].y(), 1.0);
    }
    if (images) kf.image = image.clone();
    kf.vertex = map.graph.add_vertex(pose, submap, true);
    if (k > 0) {
      const SE3 previous = map.graph.vertex(k - 1).pose;
      map.graph.add_edge(EdgeKind::tracking, k - 1, kf.vertex, previous.between(pose), Matrix6::Identity());
    }
    map.edge_scales.push_back(k > 0 ? (map.graph.vertex(k - 1).pose.translation() - pose.translation()).norm() : 1.0);
    map.frames.push_back({k, kf.timestamp, FrameStatus::keyframe, k, SE3(), false});
    map.keyframes.push_back(std::move(kf));
  }
  return map;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> sizes = {100, 1000};
  std::size_t queries = 50;
  bool images = false;
  fs::path dir = fs::temp_directory_path();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--keyframes" && i + 1 < argc) {
      sizes.clear();
      std::stringstream list(argv[++i]);
      for (std::string item; std::getline(list, item, ',');) sizes.push_back(std::stoul(item));
    } else if (a == "--queries" && i + 1 < argc) {
      queries = std::stoul(argv[++i]);
    } else if (a == "--images") {
      images = true;
    } else if (a == "--dir" && i + 1 < argc) {
      dir = argv[++i];
    } else {
      std::cerr << "usage: subslam_map_bench [--keyframes 100,1000] [--queries 50] [--images] [--dir DIR]\n";
      return 2;
    }
  }
  try {
    const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
    const sim::Renderer renderer(sim::make_room());
    const auto vocabulary = std::make_shared<const Vocabulary>(Vocabulary::load(default_vocabulary_path()));
    for (const std::size_t n : sizes) {
      const int per_lap = 100;
      auto t = Clock::now();
      auto map = std::make_shared<Map>(build_map(n, per_lap, images, camera, renderer, vocabulary));
      const double build_ms = ms_since(t);
      const fs::path path = dir / ("subslam_map_bench_" + std::to_string(n) + ".map");
      t = Clock::now();
      double cpu0 = cpu_ms();
      save_map(path, *map);
      const double save_ms = ms_since(t), save_cpu_ms = cpu_ms() - cpu0;
      t = Clock::now();
      cpu0 = cpu_ms();
      const Map loaded = load_map(path, *vocabulary);
      const double load_ms = ms_since(t), load_cpu_ms = cpu_ms() - cpu0;
      t = Clock::now();
      Relocalizer<DefaultPolicies> relocalizer(map, BowPlaceRecognizer(vocabulary));
      const double refill_ms = ms_since(t);
      std::printf("{\"bench\":\"map_file\",\"keyframes\":%zu,\"images\":%s,\"features\":%zu,\"bytes\":%ju,"
                  "\"save_ms\":%.2f,\"save_cpu_ms\":%.2f,\"load_ms\":%.2f,\"load_cpu_ms\":%.2f,"
                  "\"place_refill_ms\":%.2f,\"build_ms\":%.0f}\n",
                  n, images ? "true" : "false", map->keyframes.front().features.size(),
                  static_cast<std::uintmax_t>(fs::file_size(path)), save_ms, save_cpu_ms, load_ms,
                  load_cpu_ms, refill_ms, build_ms);
      std::fflush(stdout);
      fs::remove(path);

      // Views between the keyframes (a third of the way to the next one, a little off the path).
      double total_ms = 0.0, cpu_total_ms = 0.0, features_ms = 0.0, sum_sq = 0.0;
      std::size_t localized = 0;
      GridOrbDetector detector;
      Features features;
      for (std::size_t q = 0; q < queries; ++q) {
        const double k = (static_cast<double>(q) + 0.33) * static_cast<double>(n) / static_cast<double>(queries);
        const SE3 truth = view_pose(k, per_lap) * SE3::exp((Vector6() << 0.03, -0.02, 0.0, 0.0, 0.02, 0.0).finished());
        const cv::Mat image = renderer.render(truth, camera);
        t = Clock::now();
        const double cpu0 = cpu_ms();
        const Relocalization r = relocalizer.localize(image);
        total_ms += ms_since(t);
        cpu_total_ms += cpu_ms() - cpu0;
        detector.detect(image, camera, features);
        t = Clock::now();
        (void)relocalizer.localize(features);
        features_ms += ms_since(t);
        if (!r) continue;
        ++localized;
        sum_sq += (r.pose.translation() - truth.translation()).squaredNorm();
      }
      std::printf("{\"bench\":\"relocalize\",\"keyframes\":%zu,\"queries\":%zu,\"localized\":%zu,"
                  "\"ms_per_image\":%.2f,\"cpu_ms_per_image\":%.2f,\"ms_per_image_without_detection\":%.2f,"
                  "\"rmse_m\":%.4f,\"candidates\":%zu}\n",
                  n, queries, localized, total_ms / static_cast<double>(queries),
                  cpu_total_ms / static_cast<double>(queries),
                  features_ms / static_cast<double>(queries),
                  localized ? std::sqrt(sum_sq / static_cast<double>(localized)) : 0.0,
                  relocalizer.options().candidates);
      std::fflush(stdout);
    }
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
