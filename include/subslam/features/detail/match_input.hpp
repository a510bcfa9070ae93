#pragma once
// The input check that HammingMatcher and L2Matcher share: each side holds descriptors of the
// matcher's type with one row per keypoint (or nothing at all), and both sides are equally wide.

#include <cstddef>
#include <string>

#include <opencv2/core.hpp>

#include "subslam/core/error.hpp"
#include "subslam/features/descriptor.hpp"
#include "subslam/features/features.hpp"

namespace subslam::detail {

/// What a matcher takes: its name for messages, the descriptor type (`CV_8UC1`, `CV_32FC1`) and
/// how that type is named, the unit of a row's width, and the advice given to descriptors of
/// `other_depth` (the type the other matcher takes).
struct MatchInput {
  const char* matcher;
  int type;
  const char* type_name;
  const char* width_unit;
  int other_depth;
  const char* other_advice;
};

inline void check_match_input(const MatchInput& input, const Features& a, const Features& b) {
  const std::string where = std::string(input.matcher) + "::match: ";
  auto check_one = [&](const Features& f, const char* name) {
    if (f.descriptors.empty() && f.empty()) return;
    if (f.descriptors.type() != input.type) {
      std::string message = where + "descriptors of " + name + " must be " + input.type_name + ", got ";
      message += describe_descriptors(f.descriptors);
      if (f.descriptors.depth() == input.other_depth) message += input.other_advice;
      throw Error(ErrorKind::invalid_argument, message);
    }
    if (static_cast<std::size_t>(f.descriptors.rows) != f.size()) {
      std::string message = where + name + " has ";
      message += std::to_string(f.descriptors.rows);
      message += " descriptor rows for ";
      message += std::to_string(f.size());
      message += " keypoints";
      throw Error(ErrorKind::invalid_argument, message);
    }
  };
  check_one(a, "a");
  check_one(b, "b");
  if (!a.descriptors.empty() && !b.descriptors.empty() && a.descriptors.cols != b.descriptors.cols) {
    std::string message = where + "descriptor widths differ (";
    message += std::to_string(a.descriptors.cols);
    message += " and ";
    message += std::to_string(b.descriptors.cols);
    message += std::string(" ") + input.width_unit + ")";
    throw Error(ErrorKind::invalid_argument, message);
  }
}

}  // namespace subslam::detail
