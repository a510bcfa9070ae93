#pragma once
// A plain folder of images (png, jpg, jpeg, bmp, pgm, ppm, tif, tiff; other files are ignored),
// taken in the order of their file names, stamped i / fps. An optional `camera.yaml` (ORB-SLAM
// keys) gives the camera and an optional `groundtruth.txt` (TUM format, same time base) the
// ground truth.

#include <cmath>
#include <filesystem>
#include <string>

#include "subslam/io/camera_yaml.hpp"
#include "subslam/io/image.hpp"
#include "subslam/io/sequence_data.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

inline SequenceData read_image_folder(const std::filesystem::path& folder, double fps) {
  if (!(fps > 0.0) || !std::isfinite(fps))
    throw Error(ErrorKind::invalid_argument, "image folder: fps must be positive, got " + std::to_string(fps));
  detail::require_folder(folder, "image");
  SequenceData data;
  data.root = folder;
  data.name = detail::folder_name(folder);
  const std::vector<std::filesystem::path> images = detail::list_images(folder);
  if (images.empty()) throw Error(ErrorKind::io, folder.string(), "holds no image files");
  data.frames.reserve(images.size());
  for (std::size_t i = 0; i < images.size(); ++i)
    data.frames.push_back({static_cast<double>(i) / fps, images[i]});
  data.fps = fps;
  if (const auto yaml = folder / "camera.yaml"; detail::is_file(yaml))
    data.camera = load_camera_yaml(yaml);
  if (const auto gt = folder / "groundtruth.txt"; detail::is_file(gt))
    data.ground_truth = read_tum_trajectory(gt);
  return data;
}

}  // namespace subslam
