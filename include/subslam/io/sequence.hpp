#pragma once
// One image sequence of any supported dataset, as the runners and tests consume it:
//
//   auto seq = subslam::Sequence::open(subslam::DatasetKind::tum, "data/tum_fr3_cabinet_sub58");
//   const subslam::Camera camera = seq.camera().value();   // config YAML, else the dataset's
//   for (std::size_t i = 0; i < seq.size(); ++i)
//     system.process(seq.load_gray(i), seq.frames()[i].timestamp);
//   subslam::compute_ate(estimate, seq.ground_truth(), subslam::AlignmentKind::sim3);
//
// Opening checks the layout, that every listed image exists and that timestamps increase; any
// problem is an Error naming the file (and line). Images are decoded lazily by `load_gray`.
// Camera: the `config` YAML (ORB-SLAM keys) when given, else the dataset's own calibration
// (KITTI calib.txt P0, EuRoC cam0/sensor.yaml, camera.yaml in a TUM or image folder), else none.

#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/io/camera_yaml.hpp"
#include "subslam/io/euroc_dataset.hpp"
#include "subslam/io/image.hpp"
#include "subslam/io/image_folder.hpp"
#include "subslam/io/kitti_dataset.hpp"
#include "subslam/io/sequence_data.hpp"
#include "subslam/io/trajectory.hpp"
#include "subslam/io/tum_dataset.hpp"

namespace subslam {

/// `video` and `camera` are streams (io/video_source.hpp), not folders a Sequence opens.
enum class DatasetKind { tum, euroc, kitti, folder, video, camera };

constexpr std::string_view to_string(DatasetKind kind) noexcept {
  switch (kind) {
    case DatasetKind::tum: return "tum";
    case DatasetKind::euroc: return "euroc";
    case DatasetKind::kitti: return "kitti";
    case DatasetKind::folder: return "folder";
    case DatasetKind::video: return "video";
    case DatasetKind::camera: return "camera";
  }
  return "unknown";
}

/// "tum", "euroc", "kitti", "folder", "video" or "camera"; anything else is an
/// Error(invalid_argument).
inline DatasetKind parse_dataset_kind(std::string_view text) {
  for (const DatasetKind kind : {DatasetKind::tum, DatasetKind::euroc, DatasetKind::kitti,
                                 DatasetKind::folder, DatasetKind::video, DatasetKind::camera})
    if (text == to_string(kind)) return kind;
  throw Error(ErrorKind::invalid_argument, "unknown dataset kind '" + std::string(text) +
                                               "' (expected tum, euroc, kitti, folder, video or camera)");
}

/// The layout `folder` looks like: rgb.txt → tum, mav0/ → euroc, image_0/ + times.txt (or
/// sequences/) → kitti, else folder.
inline DatasetKind detect_dataset_kind(const std::filesystem::path& folder) {
  std::error_code ec;
  if (detail::is_file(folder / "rgb.txt")) return DatasetKind::tum;
  if (std::filesystem::is_directory(folder / "mav0", ec) || std::filesystem::is_directory(folder / "cam0", ec))
    return DatasetKind::euroc;
  if (detail::is_kitti_sequence_folder(folder) || std::filesystem::is_directory(folder / "sequences", ec))
    return DatasetKind::kitti;
  return DatasetKind::folder;
}

/// A decoded frame as the frame-by-frame readers (FramePrefetcher, VideoSource) hand it out.
struct LoadedFrame {
  std::size_t index = 0;
  double timestamp = 0.0;
  cv::Mat image;  ///< CV_8UC1, as Sequence::load_gray returns it
};

class Sequence {
 public:
  /// From frames read elsewhere; Error(invalid_argument) unless timestamps are finite and
  /// strictly increasing.
  Sequence(DatasetKind kind, SequenceData data) : kind_(kind), data_(std::move(data)) {
    for (std::size_t i = 0; i < data_.frames.size(); ++i)
      if (!std::isfinite(data_.frames[i].timestamp) ||
          (i > 0 && !(data_.frames[i].timestamp > data_.frames[i - 1].timestamp)))
        throw Error(ErrorKind::invalid_argument,
                    "Sequence: frame " + std::to_string(i) + " has a timestamp that is not finite "
                    "or not greater than the previous one");
  }

  /// Reads the layout of `folder` (see the top of this header). `folder_fps` stamps the images
  /// of a plain folder (i / fps); the other layouts carry their own timestamps.
  static Sequence open(DatasetKind kind, const std::filesystem::path& folder,
                       const std::optional<std::filesystem::path>& config = {},
                       double folder_fps = 30.0) {
    SequenceData data;
    switch (kind) {
      case DatasetKind::tum: data = read_tum_sequence(folder); break;
      case DatasetKind::euroc: data = read_euroc_sequence(folder); break;
      case DatasetKind::kitti: data = read_kitti_sequence(folder); break;
      case DatasetKind::folder: data = read_image_folder(folder, folder_fps); break;
      case DatasetKind::video:
      case DatasetKind::camera:
        throw Error(ErrorKind::invalid_argument, folder.string(),
                    "a " + std::string(to_string(kind)) +
                        " has no frame list: read it with VideoSource (io/video_source.hpp)");
    }
    if (config) {
      CameraSettings settings = load_camera_settings(*config);
      data.camera = settings.camera;
      if (settings.fps) data.fps = settings.fps;
    }
    if (!data.fps) data.fps = detail::rate_from_timestamps(data.frames);
    return Sequence(kind, std::move(data));
  }

  DatasetKind kind() const { return kind_; }
  const std::string& name() const { return data_.name; }
  const std::filesystem::path& root() const { return data_.root; }
  const std::vector<SequenceFrame>& frames() const { return data_.frames; }
  std::size_t size() const { return data_.frames.size(); }
  bool empty() const { return data_.frames.empty(); }

  /// The frame's image as 8-bit gray (color converted). Error when the file is missing, cannot
  /// be decoded, is not 8-bit, or differs in size from the camera.
  cv::Mat load_gray(std::size_t index) const {
    if (index >= size())
      throw Error(ErrorKind::invalid_argument, "Sequence::load_gray: frame " + std::to_string(index) +
                                                   " of a sequence of " + std::to_string(size()));
    std::optional<cv::Size> expected;
    if (data_.camera) expected = cv::Size(data_.camera->width(), data_.camera->height());
    return load_gray_image(data_.frames[index].image, expected);
  }

  std::optional<Camera> camera() const { return data_.camera; }
  /// The nominal frame rate: the config's or dataset's Camera.fps / rate, else the median
  /// spacing of the timestamps; nothing for a single frame.
  std::optional<double> fps() const { return data_.fps; }
  /// T_world_cam at the dataset's ground-truth rate; empty when the dataset has none.
  const std::vector<StampedPose>& ground_truth() const { return data_.ground_truth; }
  bool has_ground_truth() const { return !data_.ground_truth.empty(); }

 private:
  DatasetKind kind_;
  SequenceData data_;
};

}  // namespace subslam
