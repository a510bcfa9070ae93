// expect: FeatureDetector
// A detector whose detect() takes no camera is not a FeatureDetector.
#include "subslam/features/feature_detector.hpp"

struct NotADetector {
  void detect(const cv::Mat&, subslam::Features&) {}
};
template <subslam::FeatureDetector D>
void use(D&) {}

int main() {
  NotADetector d;
  use(d);
}
