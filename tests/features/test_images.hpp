#pragma once
// Images and ground truth for the front-end tests: a procedural texture (always available) and
// a few lines of parsing for the real sequences in the shared data folder.

#include <array>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "subslam/core/se3.hpp"

namespace subslam::test {

/// A gray image full of blobs and edges at several scales, from `seed`.
inline cv::Mat textured_image(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> x(0, width - 1), y(0, height - 1), r(2, 30), v(0, 255);
  cv::Mat image(height, width, CV_8UC1, cv::Scalar(128));
  for (int i = 0; i < width * height / 300; ++i)
    cv::circle(image, {x(rng), y(rng)}, r(rng), cv::Scalar(v(rng)), cv::FILLED, cv::LINE_AA);
  for (int i = 0; i < width * height / 1500; ++i)
    cv::rectangle(image, cv::Rect(x(rng), y(rng), r(rng), r(rng)), cv::Scalar(v(rng)), cv::FILLED);
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.8);
  return image;
}

struct PosedImage {
  cv::Mat gray;
  SE3 T_world_cam;
};

/// Frame `index` of the KITTI 07 excerpt with its pose (calib P0: fx = fy = 707.0912).
inline std::optional<PosedImage> kitti_frame(const std::filesystem::path& root, int index) {
  std::ifstream poses(root / "poses" / "07.txt");
  std::string line;
  for (int i = 0; i <= index; ++i)
    if (!std::getline(poses, line)) return std::nullopt;
  std::istringstream in(line);
  Matrix4 m = Matrix4::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) in >> m(r, c);
  char name[16];
  std::snprintf(name, sizeof name, "%06d.png", index);
  PosedImage out{cv::imread((root / "sequences" / "07" / "image_0" / name).string(),
                            cv::IMREAD_GRAYSCALE),
                 SE3::from_matrix(m)};
  if (out.gray.empty()) return std::nullopt;
  return out;
}

/// Frame `index` of the TUM fr3 cabinet excerpt (rgb.txt order) with its ground-truth pose.
inline std::optional<PosedImage> tum_frame(const std::filesystem::path& root, int index) {
  auto nth_data_line = [](const std::filesystem::path& file, int n) -> std::optional<std::string> {
    std::ifstream in(file);
    std::string line;
    int k = 0;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      if (k++ == n) return line;
    }
    return std::nullopt;
  };
  const auto image_line = nth_data_line(root / "rgb.txt", index);
  const auto pose_line = nth_data_line(root / "groundtruth.txt", index);
  if (!image_line || !pose_line) return std::nullopt;
  std::istringstream image_in(*image_line), pose_in(*pose_line);
  std::string stamp, file;
  image_in >> stamp >> file;
  double t, tx, ty, tz, qx, qy, qz, qw;
  pose_in >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw;
  PosedImage out{cv::imread((root / file).string(), cv::IMREAD_GRAYSCALE),
                 SE3(Eigen::Quaterniond(qw, qx, qy, qz), Vector3(tx, ty, tz))};
  if (out.gray.empty()) return std::nullopt;
  return out;
}

}  // namespace subslam::test
