#pragma once
// A textured image and a known perspective warp of it, described by any detector, and the share
// of matches the warp confirms: the matchers' tests on real descriptors.

#include <cmath>
#include <cstddef>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "features/test_images.hpp"
#include "subslam/core/camera.hpp"
#include "subslam/features/features.hpp"
#include "subslam/features/match.hpp"

namespace subslam::test {

struct WarpedPair {
  Features a, b;
  cv::Matx33d H;  // maps pixels of a to pixels of b
};

/// `test::textured_image(640, 480, seed)` and its warp, each described by
/// `describe(const cv::Mat& gray, const Camera& camera, Features& out)`.
template <class Describe>
WarpedPair warped_pair(unsigned seed, Describe&& describe) {
  const cv::Mat image = textured_image(640, 480, seed);
  const cv::Matx33d H(0.98, 0.06, 12.0, -0.05, 1.01, -8.0, 0.00002, 0.00001, 1.0);
  cv::Mat warped;
  cv::warpPerspective(image, warped, H, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  const Camera camera(500.0, 500.0, 320.0, 240.0, 640, 480);
  WarpedPair pair;
  pair.H = H;
  describe(image, camera, pair.a);
  describe(warped, camera, pair.b);
  return pair;
}

/// Share of `matches` (query in a, train in b) that the warp maps within 3 px.
inline double correct_share(const WarpedPair& pair, const std::vector<Match>& matches) {
  int correct = 0;
  for (const Match& m : matches) {
    const cv::Point2f pa = pair.a.keypoints[static_cast<std::size_t>(m.query)].pt;
    const cv::Point2f pb = pair.b.keypoints[static_cast<std::size_t>(m.train)].pt;
    const cv::Vec3d h = pair.H * cv::Vec3d(pa.x, pa.y, 1.0);
    correct += std::hypot(h[0] / h[2] - pb.x, h[1] / h[2] - pb.y) < 3.0;
  }
  return matches.empty() ? 0.0 : double(correct) / double(matches.size());
}

}  // namespace subslam::test
