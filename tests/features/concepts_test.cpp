// Compile-time checks of the front-end policy concepts with mock types.
#include <doctest/doctest.h>

#include <vector>

#include "subslam/features/descriptor_matcher.hpp"
#include "subslam/features/feature_detector.hpp"
#include "subslam/features/grid_orb_detector.hpp"
#include "subslam/features/hamming_matcher.hpp"

namespace {

struct MockDetector {
  void detect(const cv::Mat&, const subslam::Camera&, subslam::Features& out) { out.clear(); }
};
struct DetectorWithoutCamera {  // misses the camera argument
  void detect(const cv::Mat&, subslam::Features&) {}
};
struct MockMatcher {
  void match(const subslam::Features&, const subslam::Features&, std::vector<subslam::Match>& out) {
    out.clear();
  }
};
struct MatcherWithWrongOutput {  // writes cv::DMatch instead of subslam::Match
  void match(const subslam::Features&, const subslam::Features&, std::vector<cv::DMatch>&) {}
};

static_assert(subslam::FeatureDetector<MockDetector>);
static_assert(subslam::FeatureDetector<subslam::GridOrbDetector>);
static_assert(!subslam::FeatureDetector<DetectorWithoutCamera>);
static_assert(!subslam::FeatureDetector<int>);
static_assert(subslam::DescriptorMatcher<MockMatcher>);
static_assert(subslam::DescriptorMatcher<subslam::HammingMatcher>);
static_assert(!subslam::DescriptorMatcher<MatcherWithWrongOutput>);

// A policy slot constrained by the concept: using it with a type that misses the contract is a
// compile error naming `FeatureDetector` (see docs/frontend.md for the message GCC prints).
template <subslam::FeatureDetector D>
struct UsesDetector {
  D detector;
};

}  // namespace

TEST_CASE("front-end concepts accept the defaults and mocks, and reject incomplete types") {
  UsesDetector<MockDetector> ok;
  subslam::Features features;
  ok.detector.detect(cv::Mat(), subslam::Camera(1, 1, 0, 0, 1, 1), features);
  CHECK(features.empty());
}
