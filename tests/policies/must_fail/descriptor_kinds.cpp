// expect: descriptors of another kind than its Matcher
// A detector of real (SIFT-like) descriptors with the Hamming matcher is refused at compile time.
#include "subslam/system/system.hpp"

struct RealDetector {
  static constexpr subslam::DescriptorType descriptor_type{subslam::DescriptorKind::real, 128};
  void detect(const cv::Mat&, const subslam::Camera&, subslam::Features&) {}
};
struct Mismatched : subslam::DefaultPolicies {
  using Detector = RealDetector;
};

int main() { return sizeof(subslam::System<Mismatched>); }
