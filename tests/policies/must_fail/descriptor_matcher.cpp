// expect: DescriptorMatcher
// A matcher that returns its matches instead of filling the caller's vector is not a
// DescriptorMatcher.
#include <vector>

#include "subslam/features/descriptor_matcher.hpp"

struct NotAMatcher {
  std::vector<subslam::Match> match(const subslam::Features&, const subslam::Features&) { return {}; }
};
template <subslam::DescriptorMatcher M>
void use(M&) {}

int main() {
  NotAMatcher m;
  use(m);
}
