#pragma once

#define SUBSLAM_VERSION_MAJOR 0
#define SUBSLAM_VERSION_MINOR 1
#define SUBSLAM_VERSION_PATCH 0

namespace subslam {
inline constexpr int version_major = SUBSLAM_VERSION_MAJOR;
inline constexpr int version_minor = SUBSLAM_VERSION_MINOR;
inline constexpr int version_patch = SUBSLAM_VERSION_PATCH;
inline constexpr const char* version_string = "0.1.0";
}  // namespace subslam
