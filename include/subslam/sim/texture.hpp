#pragma once
// Procedural textures for the synthetic scenes: blobs, bars and speckle at several scales, so
// that FAST finds corners at every pyramid level, different for every seed (no repeats that a
// place recognizer could mistake for a loop).

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "subslam/core/error.hpp"

namespace subslam::sim {

/// A `width`×`height` CV_8UC1 texture from `seed`.
inline cv::Mat procedural_texture(int width, int height, std::uint64_t seed) {
  if (width < 8 || height < 8 || width > 16384 || height > 16384)
    throw Error(ErrorKind::invalid_argument,
                "procedural_texture: size must be in [8, 16384], got " + std::to_string(width) +
                    "x" + std::to_string(height));
  std::mt19937_64 rng(seed);
  auto uniform = [&](int lo, int hi) {
    return lo + static_cast<int>(rng() % static_cast<std::uint64_t>(hi - lo + 1));
  };
  cv::Mat texture(height, width, CV_8UC1);
  // A smooth base so that flat stretches still differ from place to place.
  cv::Mat coarse(std::max(2, height / 64), std::max(2, width / 64), CV_8UC1);
  for (int y = 0; y < coarse.rows; ++y)
    for (int x = 0; x < coarse.cols; ++x) coarse.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(uniform(60, 190));
  cv::resize(coarse, texture, texture.size(), 0, 0, cv::INTER_CUBIC);
  const int area = width * height;
  for (int i = 0; i < area / 400; ++i) {
    const cv::Point centre(uniform(0, width - 1), uniform(0, height - 1));
    const int radius = uniform(2, 3 + 40 * (uniform(0, 9) == 0));
    cv::circle(texture, centre, radius + uniform(0, 8), cv::Scalar(uniform(0, 255)), cv::FILLED, cv::LINE_AA);
  }
  for (int i = 0; i < area / 1500; ++i) {
    const cv::Point corner(uniform(0, width - 1), uniform(0, height - 1));
    cv::rectangle(texture, cv::Rect(corner.x, corner.y, uniform(3, 30), uniform(3, 30)),
                  cv::Scalar(uniform(0, 255)), cv::FILLED);
  }
  for (int i = 0; i < area / 6000; ++i) {
    const cv::Point from(uniform(0, width - 1), uniform(0, height - 1));
    const cv::Point to(from.x + uniform(-60, 60), from.y + uniform(-60, 60));
    cv::line(texture, from, to, cv::Scalar(uniform(0, 255)), uniform(1, 4), cv::LINE_AA);
  }
  cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0.7);
  return texture;
}

}  // namespace subslam::sim
