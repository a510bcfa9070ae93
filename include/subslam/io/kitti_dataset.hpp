#pragma once
// KITTI odometry layout (Geiger et al., CVPR 2012): `sequences/XX/image_0/*.png` (left gray
// camera), `sequences/XX/times.txt` (seconds, one per image), `sequences/XX/calib.txt` (P0 is
// the rectified 3×4 projection of image_0) and the ground truth `poses/XX.txt` (T_world_cam0,
// one per image). The poses file is looked for where the official archives put it
// (`dataset/poses/XX.txt` next to `dataset/sequences/`), and next to the sequence.

#include <algorithm>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "subslam/io/image.hpp"
#include "subslam/io/sequence_data.hpp"
#include "subslam/io/text.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

/// fx, fy, cx, cy of projection matrix `name` (default P0) of a KITTI `calib.txt`, for images of
/// `width`×`height` (the file does not state the size).
inline Camera read_kitti_calibration(const std::filesystem::path& file, int width, int height,
                                     std::string_view name = "P0") {
  detail::LineReader reader(file);
  std::vector<std::string_view> fields;
  std::string_view line;
  const std::string label = std::string(name) + ":";
  while (reader.next(line)) {
    detail::split_fields(line, " \t", fields);
    if (fields.empty() || fields[0] != label) continue;
    if (fields.size() != 13)
      reader.fail(std::string(name) + " needs 12 numbers, found " + std::to_string(fields.size() - 1));
    double p[12];
    for (std::size_t i = 0; i < 12; ++i) p[i] = detail::parse_double(reader, fields[i + 1], std::string(name) + " value");
    try {
      return Camera(p[0], p[5], p[2], p[6], width, height);
    } catch (const Error& e) {
      reader.fail(e.message());
    }
  }
  throw Error(ErrorKind::parse, file.string(), "no " + std::string(name) + " line");
}

namespace detail {

inline bool is_kitti_sequence_folder(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_directory(p / "image_0", ec) && is_file(p / "times.txt");
}

/// The sequence folder (holding image_0/ and times.txt): `folder` itself, or the only sequence
/// under `folder/sequences` or `folder/dataset/sequences`.
inline std::filesystem::path find_kitti_sequence(const std::filesystem::path& folder) {
  require_folder(folder, "KITTI sequence");
  if (is_kitti_sequence_folder(folder)) return folder;
  for (const auto& parent : {folder / "sequences", folder / "dataset" / "sequences"}) {
    std::error_code ec;
    if (!std::filesystem::is_directory(parent, ec)) continue;
    std::vector<std::filesystem::path> found;
    for (const auto& entry : std::filesystem::directory_iterator(parent))
      if (is_kitti_sequence_folder(entry.path())) found.push_back(entry.path());
    if (found.size() == 1) return found.front();
    if (found.size() > 1)
      throw Error(ErrorKind::invalid_argument, parent.string(),
                  "holds " + std::to_string(found.size()) +
                      " sequences: give the sequence folder (e.g. " + found.front().string() + ")");
  }
  throw Error(ErrorKind::io, folder.string(),
              "no image_0/ and times.txt here or under sequences/: not a KITTI odometry sequence");
}

inline std::optional<std::filesystem::path> find_kitti_poses(const std::filesystem::path& sequence,
                                                             const std::filesystem::path& given) {
  const std::string id = folder_name(sequence);
  const std::filesystem::path candidates[] = {
      sequence.parent_path().parent_path() / "poses" / (id + ".txt"),  // dataset/poses/XX.txt
      given / "poses" / (id + ".txt"),
      sequence / "poses" / (id + ".txt"),
      sequence / "poses.txt",
  };
  for (const auto& c : candidates)
    if (is_file(c)) return c;
  return std::nullopt;
}

}  // namespace detail

/// A KITTI odometry sequence: the sequence folder (`.../sequences/07`) or a folder holding
/// exactly one under `sequences/`.
inline SequenceData read_kitti_sequence(const std::filesystem::path& folder) {
  const std::filesystem::path sequence = detail::find_kitti_sequence(folder);
  SequenceData data;
  data.root = sequence;
  data.name = detail::folder_name(sequence);
  const auto times_file = sequence / "times.txt";
  const std::vector<double> times = read_timestamps(times_file);
  const std::vector<std::filesystem::path> images = detail::list_images(sequence / "image_0");
  if (images.size() != times.size())
    throw Error(ErrorKind::parse, times_file.string(),
                "lists " + std::to_string(times.size()) + " timestamps but image_0/ holds " +
                    std::to_string(images.size()) + " images");
  if (images.empty()) throw Error(ErrorKind::parse, times_file.string(), "lists no images");
  data.frames.reserve(images.size());
  for (std::size_t i = 0; i < images.size(); ++i) data.frames.push_back({times[i], images[i]});
  data.fps = detail::rate_from_timestamps(data.frames);

  if (const auto calib = sequence / "calib.txt"; detail::is_file(calib)) {
    const cv::Mat first = load_gray_image(images.front());
    data.camera = read_kitti_calibration(calib, first.cols, first.rows);
  }
  if (const auto poses = detail::find_kitti_poses(sequence, folder))
    data.ground_truth = read_kitti_trajectory(*poses, times);
  return data;
}

}  // namespace subslam
