// Image index files: TUM rgb.txt (`timestamp filename`) and EuRoC cam0/data.csv
// (`ns,filename`). The listed images are looked up in a scratch folder that holds a.png, b.png
// and c.png, so inputs naming them get past the existence check.
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "fuzz_support.hpp"
#include "subslam/io/euroc_dataset.hpp"
#include "subslam/io/tum_dataset.hpp"

namespace {

const std::filesystem::path& image_folder() {
  static const std::filesystem::path folder = [] {
    const auto f = subslam::fuzz::scratch_folder() / "images";
    std::filesystem::create_directories(f);
    for (const char* name : {"a.png", "b.png", "c.png"}) std::ofstream(f / name) << "x";
    return f;
  }();
  return folder;
}

void check(const std::vector<subslam::SequenceFrame>& frames) {
  if (frames.empty()) std::abort();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const double t = frames[i].timestamp;
    if (!std::isfinite(t) || t < 0.0 || (i > 0 && !(t > frames[i - 1].timestamp))) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = subslam::fuzz::write_input(data, size, "list.txt");
  using subslam::fuzz::accepts;
  accepts([&] { check(subslam::read_image_list(path, image_folder())); });
  accepts([&] { check(subslam::read_euroc_image_list(path, image_folder())); });
  return 0;
}
