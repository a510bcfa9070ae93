#pragma once
// What a dataset reader hands to `Sequence`: the frames in time order, the camera and frame rate
// when the dataset states them, and the ground truth (camera-to-world, possibly at another rate
// than the images; empty when the dataset has none).

#include <algorithm>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

struct SequenceFrame {
  double timestamp = 0.0;         ///< seconds, strictly increasing along the sequence
  std::filesystem::path image;    ///< absolute or relative to the working folder
};

struct SequenceData {
  std::string name;                       ///< the sequence folder's name
  std::filesystem::path root;             ///< the folder the reader resolved
  std::vector<SequenceFrame> frames;
  std::optional<Camera> camera;           ///< from the dataset's own calibration file
  std::optional<double> fps;              ///< the dataset's nominal frame rate
  std::vector<StampedPose> ground_truth;  ///< T_world_cam, increasing timestamps
};

namespace detail {

/// The folder's own name, also for paths given with a trailing slash.
inline std::string folder_name(const std::filesystem::path& folder) {
  std::filesystem::path p = folder.lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  if (p.filename() == "." || p.filename().empty())
    p = std::filesystem::absolute(folder).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

inline void require_folder(const std::filesystem::path& folder, const char* what) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec))
    throw Error(ErrorKind::io, folder.string(), std::string(what) + " folder not found");
}

inline bool is_file(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec);
}

/// Median spacing of the frames' timestamps as a rate; nothing for fewer than two frames.
inline std::optional<double> rate_from_timestamps(const std::vector<SequenceFrame>& frames) {
  if (frames.size() < 2) return std::nullopt;
  std::vector<double> dt(frames.size() - 1);
  for (std::size_t i = 1; i < frames.size(); ++i) dt[i - 1] = frames[i].timestamp - frames[i - 1].timestamp;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  const double median = dt[dt.size() / 2];
  if (!(median > 0.0)) return std::nullopt;
  return 1.0 / median;
}

}  // namespace detail
}  // namespace subslam
