#pragma once
// Loading a frame as the front-end wants it: 8-bit, one channel. Color (BGR, BGRA) is converted
// to gray (luma, ITU-R BT.601 weights); a file that is missing or not a decodable image, an image of another depth (16-bit,
// float) or of another size than the camera expects is an Error naming the file.

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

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

/// Error(invalid_argument) naming `source` unless `image` is `expected` in size.
inline void check_image_size(const cv::Mat& image, cv::Size expected, const std::string& source) {
  if (image.size() != expected)
    throw Error(ErrorKind::invalid_argument, source,
                "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                    " but the camera expects " + std::to_string(expected.width) + "x" +
                    std::to_string(expected.height));
}

}  // namespace detail

/// Reads `file` as 8-bit gray; `expected_size` (when given) must match.
inline cv::Mat load_gray_image(const std::filesystem::path& file,
                               std::optional<cv::Size> expected_size = {}) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw Error(ErrorKind::io, file.string(), "image file not found");
  // Decoding straight to gray lets libjpeg skip chroma upsampling and color conversion (about
  // 2.4x faster on 640x480 JPEGs than decoding color and converting); ANYDEPTH keeps a 16-bit
  // file 16-bit so it is refused below instead of being silently rescaled.
  cv::Mat gray;
  try {
    gray = cv::imread(file.string(), cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    throw Error(ErrorKind::corrupt_data, file.string(), "cannot decode the image: " + e.msg);
  }
  if (gray.empty())
    throw Error(ErrorKind::corrupt_data, file.string(), "cannot decode the image (corrupt or not an image)");
  if (gray.depth() != CV_8U)
    throw Error(ErrorKind::unsupported, file.string(),
                "expected an 8-bit image, got " + std::to_string(gray.elemSize1() * 8) +
                    " bits per channel");
  if (expected_size) detail::check_image_size(gray, *expected_size, file.string());
  return gray;
}

}  // namespace subslam
