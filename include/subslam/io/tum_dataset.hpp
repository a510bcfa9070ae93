#pragma once
// TUM RGB-D layout (Sturm et al., IROS 2012): `rgb.txt` lists `timestamp filename` per image
// (filenames relative to the folder), `groundtruth.txt` holds the TUM trajectory (at its own
// rate, associate by timestamp), and an optional `camera.yaml` with ORB-SLAM keys gives the
// camera (the dataset itself ships no calibration file). The rendered and subsampled sequences
// of subslam use the same layout.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "subslam/io/camera_yaml.hpp"
#include "subslam/io/sequence_data.hpp"
#include "subslam/io/text.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

/// Reads the image list `list` (`timestamp filename [...]` per line); filenames are resolved
/// against `base`. Every image must exist and timestamps must increase.
inline std::vector<SequenceFrame> read_image_list(const std::filesystem::path& list,
                                                  const std::filesystem::path& base) {
  detail::LineReader reader(list);
  std::vector<SequenceFrame> frames;
  std::vector<std::string_view> fields;
  std::string_view line;
  while (reader.next(line)) {
    detail::split_fields(line, " \t", fields);
    if (fields.size() < 2)
      reader.fail("expected 'timestamp filename', found " + std::to_string(fields.size()) + " field(s)");
    const double t = detail::parse_double(reader, fields[0], "timestamp");
    detail::check_increasing(reader, frames.empty() ? 0.0 : frames.back().timestamp, t, frames.empty());
    const std::filesystem::path image = base / std::filesystem::path(std::string(fields[1]));
    if (!detail::is_file(image)) reader.fail("image " + image.string() + " not found");
    frames.push_back({t, image});
  }
  if (frames.empty()) throw Error(ErrorKind::parse, list.string(), "lists no images");
  return frames;
}

/// A TUM RGB-D folder (the one holding `rgb.txt`).
inline SequenceData read_tum_sequence(const std::filesystem::path& folder) {
  detail::require_folder(folder, "TUM sequence");
  const std::filesystem::path list = folder / "rgb.txt";
  if (!detail::is_file(list)) throw Error(ErrorKind::io, list.string(), "TUM image list not found");
  SequenceData data;
  data.name = detail::folder_name(folder);
  data.root = folder;
  data.frames = read_image_list(list, folder);
  if (const auto yaml = folder / "camera.yaml"; detail::is_file(yaml)) {
    CameraSettings settings = load_camera_settings(yaml);
    data.camera = settings.camera;
    data.fps = settings.fps;
  }
  if (const auto gt = folder / "groundtruth.txt"; detail::is_file(gt))
    data.ground_truth = read_tum_trajectory(gt);
  return data;
}

}  // namespace subslam
