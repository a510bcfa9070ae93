#pragma once
// The DescriptorMatcher policy: correspondences between the features of two images.
//
//     struct MyMatcher {
//       // Replaces `out` with matches a → b (Match::query indexes a, Match::train indexes b),
//       // each query at most once. Throws subslam::Error(invalid_argument) for descriptors of
//       // a type or width it cannot compare, or a descriptor count that differs from the
//       // keypoint count.
//       void match(const subslam::Features& a, const subslam::Features& b,
//                  std::vector<subslam::Match>& out);
//     };
//
// A matcher may keep scratch buffers: one object per thread. The default is HammingMatcher.

#include <concepts>
#include <vector>

#include "subslam/features/features.hpp"
#include "subslam/features/match.hpp"

namespace subslam {

template <class M>
concept DescriptorMatcher =
    requires(M& m, const Features& a, const Features& b, std::vector<Match>& out) {
      { m.match(a, b, out) };
    };

}  // namespace subslam
