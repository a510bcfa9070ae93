// Front-end stages on the real images of the shared data folder, one thread, against OpenCV
// in the same run: detect+describe (GridOrbDetector vs cv::ORB), match (HammingMatcher vs
// cv::BFMatcher with cross-check), two-view (TwoView vs cv::findFundamentalMat +
// cv::findHomography RANSAC; TwoView_essential: the same with Options::essential). One JSON
// line per stage and dataset, each with `name` and `median_ms`; where the data has ground
// truth, TwoView_accuracy rows count the pairs solved within 2° / 10° and the matches
// consistent with the true epipolar geometry.
//
//     build/bin/subslam_frontend_bench [data folder] [max frames per dataset]

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "subslam/features.hpp"

namespace fs = std::filesystem;
using namespace subslam;

namespace {

struct Dataset {
  std::string name;
  Camera camera;
  std::vector<fs::path> images;
  int pair_gap = 1;  // frames between the two views of a pair
  std::vector<SE3> poses;  // ground truth T_world_cam per image, when known
};

// TUM-format ground truth, one pose per listed image (our sequences' groundtruth.txt).
std::vector<SE3> tum_poses(const fs::path& file) {
  std::vector<SE3> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double t, tx, ty, tz, qx, qy, qz, qw;
    if (fields >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw)
      out.push_back(SE3(Eigen::Quaterniond(qw, qx, qy, qz).normalized(), Vector3(tx, ty, tz)));
  }
  return out;
}

// KITTI poses: 3×4 row-major T_world_cam0 per line.
std::vector<SE3> kitti_poses(const fs::path& file) {
  std::vector<SE3> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    Matrix4 m = Matrix4::Identity();
    bool ok = true;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) ok = ok && static_cast<bool>(fields >> m(r, c));
    if (ok) out.push_back(SE3::from_matrix(m));
  }
  return out;
}

// Two-view accuracy against the ground truth: a pose is right within 2° of rotation and 10°
// of translation direction (a rotation-only result: rotation alone); a match is consistent
// within 2 px Sampson error of the true epipolar geometry.
struct Accuracy {
  int pairs = 0, solved = 0, right = 0, strict_right = 0, strict_wrong = 0;
  double matches = 0.0, consistent = 0.0;

  void add(const TwoViewResult& result, const SE3& truth, const Features& a, const Features& b,
           std::span<const Match> matches_ab, const Camera& camera, int strict) {
    constexpr double deg = 180.0 / 3.14159265358979323846;
    const Matrix3 k_inv = camera.K().inverse();
    const Matrix3 f = k_inv.transpose() * SO3::hat(truth.translation().normalized()) * truth.so3().matrix() * k_inv;
    ++pairs;
    matches += static_cast<double>(matches_ab.size());
    for (const Match& m : matches_ab) {
      const Vector2& pa = a.undistorted[static_cast<std::size_t>(m.query)];
      const Vector2& pb = b.undistorted[static_cast<std::size_t>(m.train)];
      const Vector3 xa(pa.x(), pa.y(), 1.0), xb(pb.x(), pb.y(), 1.0);
      const Vector3 fb = f * xb, fa = f.transpose() * xa;
      consistent += std::abs(xa.dot(fb)) / std::sqrt(fb.head<2>().squaredNorm() + fa.head<2>().squaredNorm()) < 2.0;
    }
    if (!result.ok) return;
    ++solved;
    const SE3& pose = result.relative.pose;
    const double rotation = (pose.so3().inverse() * truth.so3()).log().norm() * deg;
    const double direction = std::acos(std::clamp(
        pose.translation().normalized().dot(truth.translation().normalized()), -1.0, 1.0)) * deg;
    const bool ok = rotation < 2.0 && (result.relative.rotation_only || direction < 10.0);
    right += ok;
    if (result.relative.inlier_count >= strict) (ok ? strict_right : strict_wrong) += 1;
  }

  std::string json() const {
    char text[320];
    std::snprintf(text, sizeof text,
                  "\"pairs\": %d, \"solved\": %d, \"right_2deg_10deg\": %d, \"s30_right\": %d, "
                  "\"s30_wrong\": %d, \"matches\": %.1f, \"consistent_matches\": %.1f",
                  pairs, solved, right, strict_right, strict_wrong, matches / std::max(1, pairs),
                  consistent / std::max(1, pairs));
    return text;
  }
};

std::vector<fs::path> list_from(const fs::path& index, const fs::path& base, int column, char separator) {
  std::vector<fs::path> out;
  std::ifstream in(index);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields;
    std::string field;
    for (char c : line) {
      if (c == separator) {
        if (!field.empty()) fields.push_back(field);
        field.clear();
      } else if (c != '\r') {
        field += c;
      }
    }
    if (!field.empty()) fields.push_back(field);
    if (static_cast<int>(fields.size()) > column) out.push_back(base / fields[static_cast<std::size_t>(column)]);
  }
  return out;
}

std::vector<Dataset> datasets(const fs::path& root) {
  std::vector<Dataset> out;
  const fs::path kitti = root / "sequences/kitti_07_first160/sequences/07/image_0";
  if (fs::exists(kitti)) {
    Dataset d{"kitti_07", Camera(707.0912, 707.0912, 601.8873, 183.1104, 1226, 370), {}, 3, {}};
    for (const auto& entry : fs::directory_iterator(kitti)) d.images.push_back(entry.path());
    std::sort(d.images.begin(), d.images.end());
    d.poses = kitti_poses(root / "sequences/kitti_07_first160/poses/07.txt");
    out.push_back(d);
  }
  const fs::path tum = root / "sequences/tum_fr3_cabinet_sub58";
  if (fs::exists(tum))
    out.push_back({"tum_fr3_cabinet", Camera(535.4, 539.2, 320.1, 247.6, 640, 480),
                   list_from(tum / "rgb.txt", tum, 1, ' '), 1, tum_poses(tum / "groundtruth.txt")});
  const fs::path room = root / "sequences/rendered_room_loop";
  if (fs::exists(room))
    out.push_back({"rendered_room", Camera(500, 500, 319.5, 239.5, 640, 480),
                   list_from(room / "rgb.txt", room, 1, ' '), 1, tum_poses(room / "groundtruth.txt")});
  const fs::path euroc = root / "sequences/euroc_v101_first20/mav0/cam0";
  if (fs::exists(euroc))
    out.push_back({"euroc_v101", Camera(458.654, 457.296, 367.215, 248.375, 752, 480,
                                        Distortion{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05, 0.0}),
                   list_from(euroc / "data.csv", euroc / "data", 1, ','), 1, {}});
  return out;
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

// Wall and thread CPU time of each timed call: on a shared machine the CPU time is steadier.
struct Timings {
  std::vector<double> wall, cpu;

  template <class F>
  void add(F&& f) {
    const double cpu_start = thread_cpu_ms();
    const auto start = std::chrono::steady_clock::now();
    f();
    wall.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    cpu.push_back(thread_cpu_ms() - cpu_start);
  }
};

void emit(const std::string& name, const std::string& dataset, const Timings& t,
          const std::string& extra = "") {
  std::printf("{\"name\": \"%s\", \"dataset\": \"%s\", \"median_ms\": %.4f, \"median_cpu_ms\": %.4f, "
              "\"runs\": %zu%s%s}\n",
              name.c_str(), dataset.c_str(), median(t.wall), median(t.cpu), t.wall.size(),
              extra.empty() ? "" : ", ", extra.c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const fs::path root = argc > 1 ? fs::path(argv[1]) : fs::path(SUBSLAM_SHARED_DATA_DIR);
  const std::size_t max_frames = argc > 2 ? static_cast<std::size_t>(std::stoul(argv[2])) : 60;
  cv::setNumThreads(1);
  const std::vector<Dataset> all = datasets(root);
  if (all.empty()) {
    std::fprintf(stderr, "no datasets under %s\n", root.string().c_str());
    return 1;
  }
  for (const Dataset& d : all) {
    std::vector<cv::Mat> images;
    for (std::size_t i = 0; i < d.images.size() && images.size() < max_frames; ++i) {
      cv::Mat gray = cv::imread(d.images[i].string(), cv::IMREAD_GRAYSCALE);
      if (!gray.empty()) images.push_back(gray);
    }
    if (images.size() < static_cast<std::size_t>(d.pair_gap) + 1) continue;
    const std::string size = "\"image\": \"" + std::to_string(images[0].cols) + "x" + std::to_string(images[0].rows) + "\"";

    // Detect + describe; every image twice, the first as a warm-up.
    GridOrbDetector detector;
    cv::Ptr<cv::ORB> orb = cv::ORB::create(500);
    std::vector<Features> features(images.size());
    Timings ours_ms, orb_ms;
    double ours_coverage = 0.0, orb_coverage = 0.0, ours_count = 0.0, orb_count = 0.0;
    std::vector<cv::KeyPoint> orb_keypoints;
    std::vector<cv::Mat> orb_descriptors(images.size());
    GridOrbDetector::Options per_level_options;
    per_level_options.describe_per_level = true;
    GridOrbDetector per_level(per_level_options);
    Features scratch;
    Timings per_level_ms;
    for (std::size_t i = 0; i < images.size(); ++i) {
      per_level.detect(images[i], d.camera, scratch);
      per_level_ms.add([&] { per_level.detect(images[i], d.camera, scratch); });
      detector.detect(images[i], d.camera, features[i]);
      ours_ms.add([&] { detector.detect(images[i], d.camera, features[i]); });
      orb->detectAndCompute(images[i], cv::noArray(), orb_keypoints, orb_descriptors[i]);
      orb_ms.add([&] { orb->detectAndCompute(images[i], cv::noArray(), orb_keypoints, orb_descriptors[i]); });
      ours_coverage += grid_coverage(features[i].keypoints, images[i].cols, images[i].rows);
      orb_coverage += grid_coverage(orb_keypoints, images[i].cols, images[i].rows);
      ours_count += static_cast<double>(features[i].size());
      orb_count += static_cast<double>(orb_keypoints.size());
    }
    const double n = static_cast<double>(images.size());
    char extra[256];
    std::snprintf(extra, sizeof extra, "%s, \"features\": %.1f, \"grid_coverage_16x12\": %.3f", size.c_str(),
                  ours_count / n, ours_coverage / n);
    emit("GridOrbDetector", d.name, ours_ms, extra);
    std::snprintf(extra, sizeof extra, "%s, \"features\": %.1f, \"grid_coverage_16x12\": %.3f", size.c_str(),
                  orb_count / n, orb_coverage / n);
    emit("cv::ORB", d.name, orb_ms, extra);
    std::printf("{\"name\": \"detect_describe_ratio_to_cv::ORB\", \"dataset\": \"%s\", \"wall\": %.3f, \"cpu\": %.3f}\n",
                d.name.c_str(), median(ours_ms.wall) / median(orb_ms.wall), median(ours_ms.cpu) / median(orb_ms.cpu));
    emit("GridOrbDetector_describe_per_level", d.name, per_level_ms, size);
    std::printf("{\"name\": \"detect_describe_per_level_ratio_to_cv::ORB\", \"dataset\": \"%s\", \"wall\": %.3f, \"cpu\": %.3f}\n",
                d.name.c_str(), median(per_level_ms.wall) / median(orb_ms.wall),
                median(per_level_ms.cpu) / median(orb_ms.cpu));

    // Match consecutive pairs (pair_gap apart).
    HammingMatcher matcher;
    TwoView two_view;
    TwoView::Options essential_options;
    essential_options.essential = true;
    TwoView two_view_essential(essential_options);
    cv::BFMatcher bf(cv::NORM_HAMMING, true);
    std::vector<Match> matches;
    std::vector<cv::DMatch> cv_matches;
    Timings match_ms, bf_ms, two_view_ms, essential_ms, f_ms, h_ms;
    std::vector<double> sizes;
    int solved = 0, solved_essential = 0, pairs = 0;
    Accuracy accuracy, accuracy_essential;
    constexpr int kStrict = 30;  // the system's strict threshold on s (SystemOptions)
    for (std::size_t i = 0; i + static_cast<std::size_t>(d.pair_gap) < images.size(); ++i) {
      const Features& a = features[i];
      const Features& b = features[i + static_cast<std::size_t>(d.pair_gap)];
      match_ms.add([&] { matcher.match(a, b, matches); });
      sizes.push_back(static_cast<double>(a.size() * b.size()));
      bf_ms.add([&] { bf.match(a.descriptors, b.descriptors, cv_matches); });
      TwoViewResult result;
      two_view_ms.add([&] { result = two_view.estimate(a, b, matches, d.camera); });
      ++pairs;
      solved += result.ok;
      // Ground truth for pairs that moved (standing pairs have no direction to compare).
      const std::size_t j = i + static_cast<std::size_t>(d.pair_gap);
      const bool with_truth = j < d.poses.size() &&
                              (d.poses[i].inverse() * d.poses[j]).translation().norm() > 0.01;
      if (with_truth)
        accuracy.add(result, d.poses[i].inverse() * d.poses[j], a, b, matches, d.camera, kStrict);
      essential_ms.add([&] { result = two_view_essential.estimate(a, b, matches, d.camera); });
      solved_essential += result.ok;
      if (with_truth)
        accuracy_essential.add(result, d.poses[i].inverse() * d.poses[j], a, b, matches, d.camera, kStrict);
      if (matches.size() >= 8) {
        std::vector<cv::Point2f> pa, pb;
        for (const Match& m : matches) {
          pa.emplace_back(static_cast<float>(a.undistorted[static_cast<std::size_t>(m.query)].x()),
                          static_cast<float>(a.undistorted[static_cast<std::size_t>(m.query)].y()));
          pb.emplace_back(static_cast<float>(b.undistorted[static_cast<std::size_t>(m.train)].x()),
                          static_cast<float>(b.undistorted[static_cast<std::size_t>(m.train)].y()));
        }
        f_ms.add([&] { cv::findFundamentalMat(pa, pb, cv::FM_RANSAC, 1.0, 0.999); });
        h_ms.add([&] { cv::findHomography(pa, pb, cv::RANSAC, 2.45); });
      }
    }
    std::snprintf(extra, sizeof extra, "\"pairs\": %d, \"median_candidates\": %.0f", pairs, median(sizes));
    emit("HammingMatcher", d.name, match_ms, extra);
    emit("cv::BFMatcher_crosscheck", d.name, bf_ms, extra);
    std::snprintf(extra, sizeof extra, "\"pairs\": %d, \"solved\": %d, \"pair_gap\": %d", pairs, solved, d.pair_gap);
    emit("TwoView", d.name, two_view_ms, extra);
    std::snprintf(extra, sizeof extra, "\"pairs\": %d, \"solved\": %d, \"pair_gap\": %d", pairs, solved_essential,
                  d.pair_gap);
    emit("TwoView_essential", d.name, essential_ms, extra);
    if (accuracy.pairs > 0) {
      std::printf("{\"name\": \"TwoView_accuracy\", \"dataset\": \"%s\", \"pair_gap\": %d, %s}\n",
                  d.name.c_str(), d.pair_gap, accuracy.json().c_str());
      std::printf("{\"name\": \"TwoView_essential_accuracy\", \"dataset\": \"%s\", \"pair_gap\": %d, %s}\n",
                  d.name.c_str(), d.pair_gap, accuracy_essential.json().c_str());
    }
    emit("cv::findFundamentalMat_RANSAC", d.name, f_ms);
    emit("cv::findHomography_RANSAC", d.name, h_ms);
  }

  // Matching at exactly 500 × 500 descriptors (random bits), the target size.
  {
    Features a, b;
    cv::RNG rng(1);
    for (Features* f : {&a, &b}) {
      f->keypoints.assign(500, cv::KeyPoint());
      f->descriptors.create(500, 32, CV_8U);
      rng.fill(f->descriptors, cv::RNG::UNIFORM, 0, 256);
    }
    HammingMatcher matcher;
    std::vector<Match> matches;
    Timings times;
    for (int i = 0; i < 200; ++i) times.add([&] { matcher.match(a, b, matches); });
    emit("HammingMatcher", "random_500x500", times);
    std::vector<std::uint32_t> nodes_a(500), nodes_b(500);
    for (int i = 0; i < 500; ++i) {
      nodes_a[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(i % 64);
      nodes_b[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>((i * 7) % 64);
    }
    Timings guided;
    for (int i = 0; i < 200; ++i) guided.add([&] { matcher.match(a, b, nodes_a, nodes_b, matches); });
    emit("HammingMatcher_guided_64_nodes", "random_500x500", guided);
  }
  return 0;
}
