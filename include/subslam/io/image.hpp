#pragma once
// Loading a frame as the front-end wants it: 8-bit, one channel. Color (BGR, BGRA) is converted
// to gray; a file that is missing or not a decodable image, an image of another depth (16-bit,
// float) or of another size than the camera expects is an Error naming the file.

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "subslam/core/error.hpp"

namespace subslam {

namespace detail {

inline bool has_image_extension(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".pgm" ||
         ext == ".ppm" || ext == ".tif" || ext == ".tiff";
}

/// The image files of `folder`, sorted by name.
inline std::vector<std::filesystem::path> list_images(const std::filesystem::path& folder) {
  std::vector<std::filesystem::path> images;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    if (entry.is_regular_file() && has_image_extension(entry.path())) images.push_back(entry.path());
  std::sort(images.begin(), images.end(),
            [](const auto& a, const auto& b) { return a.filename().string() < b.filename().string(); });
  return images;
}

}  // namespace detail

/// Reads `file` as 8-bit gray; `expected_size` (when given) must match.
inline cv::Mat load_gray_image(const std::filesystem::path& file,
                               std::optional<cv::Size> expected_size = {}) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw Error(ErrorKind::io, file.string(), "image file not found");
  cv::Mat raw;
  try {
    raw = cv::imread(file.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw Error(ErrorKind::corrupt_data, file.string(), "cannot decode the image: " + e.msg);
  }
  if (raw.empty())
    throw Error(ErrorKind::corrupt_data, file.string(), "cannot decode the image (corrupt or not an image)");
  if (raw.depth() != CV_8U)
    throw Error(ErrorKind::unsupported, file.string(),
                "expected an 8-bit image, got depth " + std::to_string(raw.elemSize1() * 8) +
                    " bits per channel");
  cv::Mat gray;
  switch (raw.channels()) {
    case 1: gray = raw; break;
    case 3: cv::cvtColor(raw, gray, cv::COLOR_BGR2GRAY); break;
    case 4: cv::cvtColor(raw, gray, cv::COLOR_BGRA2GRAY); break;
    default:
      throw Error(ErrorKind::unsupported, file.string(),
                  "expected 1, 3 or 4 channels, got " + std::to_string(raw.channels()));
  }
  if (expected_size && gray.size() != *expected_size)
    throw Error(ErrorKind::invalid_argument, file.string(),
                "image is " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
                    " but the camera expects " + std::to_string(expected_size->width) + "x" +
                    std::to_string(expected_size->height));
  return gray;
}

}  // namespace subslam
