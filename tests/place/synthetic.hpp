#pragma once
// Synthetic binary descriptors with known cluster structure, shared by the place tests.

#include <opencv2/core.hpp>

#include <cstdint>
#include <random>
#include <vector>

namespace subslam::test {

struct Clusters {
  std::vector<cv::Mat> centres;  // one 1×bytes row each
  int bytes = 32;
};

inline Clusters random_clusters(int count, int bytes, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Clusters c;
  c.bytes = bytes;
  for (int i = 0; i < count; ++i) {
    cv::Mat row(1, bytes, CV_8UC1);
    for (int b = 0; b < bytes; ++b) row.at<std::uint8_t>(0, b) = static_cast<std::uint8_t>(rng() & 0xFF);
    c.centres.push_back(row);
  }
  return c;
}

/// A copy of `centre` with `flips` distinct random bits flipped.
inline void noisy_copy(const cv::Mat& centre, int flips, std::mt19937& rng, std::uint8_t* out) {
  const int bytes = centre.cols;
  std::copy(centre.ptr<std::uint8_t>(0), centre.ptr<std::uint8_t>(0) + bytes, out);
  std::vector<int> bits(static_cast<std::size_t>(bytes * 8));
  for (std::size_t i = 0; i < bits.size(); ++i) bits[i] = static_cast<int>(i);
  for (int f = 0; f < flips; ++f) {
    const auto j = static_cast<std::size_t>(f) + rng() % (bits.size() - static_cast<std::size_t>(f));
    std::swap(bits[static_cast<std::size_t>(f)], bits[j]);
    const int bit = bits[static_cast<std::size_t>(f)];
    out[bit / 8] = static_cast<std::uint8_t>(out[bit / 8] ^ (1U << (bit % 8)));
  }
}

/// `rows` descriptors drawn from random clusters of `c`, `flips` bits of noise each; the
/// cluster of row i goes to labels[i] when labels is given.
inline cv::Mat sample(const Clusters& c, int rows, int flips, std::mt19937& rng,
                      std::vector<int>* labels = nullptr, int first_cluster = 0,
                      int cluster_count = -1) {
  if (cluster_count < 0) cluster_count = static_cast<int>(c.centres.size());
  cv::Mat out(rows, c.bytes, CV_8UC1);
  for (int r = 0; r < rows; ++r) {
    const int k = first_cluster + static_cast<int>(rng() % static_cast<std::uint32_t>(cluster_count));
    noisy_copy(c.centres[static_cast<std::size_t>(k)], flips, rng, out.ptr<std::uint8_t>(r));
    if (labels != nullptr) labels->push_back(k);
  }
  return out;
}

}  // namespace subslam::test
