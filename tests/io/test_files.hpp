#pragma once
// Small helpers of the io and eval tests: write a text file, make a tiny image sequence.

#include <filesystem>
#include <fstream>
#include <string>

#include <doctest/doctest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam::test {

/// The Error a call throws (fails the test when it throws none).
template <typename F>
Error error_of(F&& call) {
  try {
    call();
  } catch (const Error& e) {
    return e;
  }
  FAIL("expected a subslam::Error");
  return Error(ErrorKind::invalid_state, "unreachable");
}

inline void write_text(const std::filesystem::path& file, const std::string& text) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

/// A gray test image with a pattern that depends on `seed`.
inline void write_image(const std::filesystem::path& file, int width, int height, int seed,
                        int type = CV_8UC1) {
  std::filesystem::create_directories(file.parent_path());
  cv::Mat image(height, width, type);
  cv::randu(image, cv::Scalar::all(seed % 7), cv::Scalar::all(200 + seed % 50));
  REQUIRE(cv::imwrite(file.string(), image));
}

/// A smooth, non-planar trajectory with `n` poses at `rate` Hz.
inline std::vector<StampedPose> helix_trajectory(std::size_t n, double rate = 10.0, double t0 = 0.0) {
  std::vector<StampedPose> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) / static_cast<double>(n);
    const Vector3 p(2.0 * std::cos(6.0 * s), 1.5 * std::sin(6.0 * s), 0.8 * s + 0.3 * std::sin(17.0 * s));
    Vector6 xi;
    xi << 0, 0, 0, 0.1 * std::sin(3.0 * s), 6.0 * s, 0.2 * std::cos(5.0 * s);
    out.push_back({t0 + static_cast<double>(i) / rate, SE3(SE3::exp(xi).so3(), p)});
  }
  return out;
}

}  // namespace subslam::test
