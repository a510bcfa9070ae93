#pragma once
// The distance between two descriptor rows, for either kind (features/descriptor.hpp): Hamming
// bits for binary rows, the Euclidean distance for real ones, on the same scale as the
// matchers' Match::distance (HammingMatcher, L2Matcher), so that a ceiling taken from a
// matcher's matches applies here too.

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <opencv2/core.hpp>

#include "subslam/core/error.hpp"

namespace subslam {

/// Distance of row `i` of `a` to row `j` of `b`; both CV_8UC1 or both CV_32FC1, of one width.
inline double descriptor_distance(const cv::Mat& a, int i, const cv::Mat& b, int j) {
  if (a.type() != b.type() || a.cols != b.cols)
    throw Error(ErrorKind::invalid_argument, "descriptor_distance: rows of different types or widths");
  if (a.type() == CV_8UC1) {
    const std::uint8_t* x = a.ptr<std::uint8_t>(i);
    const std::uint8_t* y = b.ptr<std::uint8_t>(j);
    int bits = 0, k = 0;
    for (; k + 8 <= a.cols; k += 8) {
      std::uint64_t u, v;
      std::memcpy(&u, x + k, 8);
      std::memcpy(&v, y + k, 8);
      bits += std::popcount(u ^ v);
    }
    for (; k < a.cols; ++k) bits += std::popcount(static_cast<unsigned>(x[k] ^ y[k]));
    return bits;
  }
  if (a.type() == CV_32FC1) {
    const float* x = a.ptr<float>(i);
    const float* y = b.ptr<float>(j);
    double sum = 0.0;
    for (int k = 0; k < a.cols; ++k) {
      const double d = static_cast<double>(x[k]) - y[k];
      sum += d * d;
    }
    return std::sqrt(sum);
  }
  throw Error(ErrorKind::invalid_argument, "descriptor_distance: descriptors must be CV_8UC1 or CV_32FC1");
}

}  // namespace subslam
