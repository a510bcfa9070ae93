#pragma once
// What a descriptor row is: binary (CV_8UC1 bytes compared by Hamming distance: ORB 32 bytes,
// BRISK 64, AKAZE's MLDB 61) or real (CV_32FC1 floats compared by L2 distance: SIFT 128).
// Vocabularies and map files record it and refuse descriptors of another type; a detector may
// declare the type it makes (`static constexpr DescriptorType descriptor_type`), so that a
// System checks its vocabulary, matcher and maps against it before the first frame.

#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace subslam {

enum class DescriptorKind : std::uint32_t {
  binary = 0,  ///< CV_8UC1 rows, Hamming distance
  real = 1,    ///< CV_32FC1 rows, L2 distance
};

struct DescriptorType {
  DescriptorKind kind = DescriptorKind::binary;
  /// Bytes per row (binary) or floats per row (real).
  int width = 0;

  constexpr int cv_type() const { return kind == DescriptorKind::binary ? CV_8UC1 : CV_32FC1; }
  constexpr int row_bytes() const { return kind == DescriptorKind::binary ? width : 4 * width; }
  /// "32-byte binary" or "128-float".
  std::string to_string() const {
    return kind == DescriptorKind::binary ? std::to_string(width) + "-byte binary"
                                          : std::to_string(width) + "-float";
  }
  friend constexpr bool operator==(const DescriptorType&, const DescriptorType&) = default;
};

/// The type of a descriptor matrix; nullopt when it is neither CV_8UC1 nor CV_32FC1 or has no
/// columns.
inline std::optional<DescriptorType> descriptor_type_of(const cv::Mat& descriptors) {
  if (descriptors.cols <= 0) return std::nullopt;
  if (descriptors.type() == CV_8UC1) return DescriptorType{DescriptorKind::binary, descriptors.cols};
  if (descriptors.type() == CV_32FC1) return DescriptorType{DescriptorKind::real, descriptors.cols};
  return std::nullopt;
}

/// "32-byte binary (CV_8UC1)", "128-float (CV_32FC1)", or the OpenCV type name and width of
/// anything else.
inline std::string describe_descriptors(const cv::Mat& descriptors) {
  if (const auto type = descriptor_type_of(descriptors))
    return type->to_string() + " (" + cv::typeToString(descriptors.type()) + ")";
  return cv::typeToString(descriptors.type()) + " with " + std::to_string(descriptors.cols) +
         " columns";
}

/// The descriptor type a detector declares, if it declares one.
template <class Detector>
constexpr std::optional<DescriptorType> declared_descriptor_type() {
  if constexpr (requires { Detector::descriptor_type; })
    return DescriptorType(Detector::descriptor_type);
  else
    return std::nullopt;
}

/// The descriptor kind a matcher compares, if it declares one
/// (`static constexpr DescriptorKind descriptor_kind`).
template <class Matcher>
constexpr std::optional<DescriptorKind> declared_descriptor_kind() {
  if constexpr (requires { Matcher::descriptor_kind; })
    return DescriptorKind(Matcher::descriptor_kind);
  else
    return std::nullopt;
}

}  // namespace subslam
