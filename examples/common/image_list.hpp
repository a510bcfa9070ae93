#pragma once
// The images of a folder (recursive, in name order), of a list file (TUM rgb.txt, EuRoC
// data.csv, one path per line) or a single image: the inputs of vocabulary training.

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "subslam/core/error.hpp"

namespace subslam::examples {

namespace fs = std::filesystem;

inline bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".ppm" ||
         ext == ".bmp" || ext == ".tif" || ext == ".tiff";
}

inline std::vector<fs::path> images_of_list(const fs::path& list) {
  std::ifstream in(list);
  if (!in) throw subslam::Error(subslam::ErrorKind::io, list.string(), "cannot open the image list");
  const fs::path base = list.parent_path();
  const bool csv = list.extension() == ".csv";
  std::vector<fs::path> out;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    if (csv) std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    std::string token, last;
    while (fields >> token) last = token;
    if (last.empty()) continue;
    fs::path p = base / last;
    if (csv && !fs::exists(p)) p = base / "data" / last;
    if (!fs::exists(p))
      throw subslam::Error(subslam::ErrorKind::parse, list.string(), number,
                           "image " + p.string() + " does not exist");
    out.push_back(p);
  }
  return out;
}

inline std::vector<fs::path> images_of(const fs::path& input) {
  if (fs::is_directory(input)) {
    std::vector<fs::path> out;
    for (const auto& e : fs::recursive_directory_iterator(input))
      if (e.is_regular_file() && is_image(e.path())) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
  }
  if (!fs::exists(input))
    throw subslam::Error(subslam::ErrorKind::io, input.string(), "no such file or folder");
  if (is_image(input)) return {input};
  return images_of_list(input);
}

}  // namespace subslam::examples
