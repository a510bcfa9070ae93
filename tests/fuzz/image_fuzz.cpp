// Image decoding as the sequences do it (8-bit gray, expected size), on arbitrary file bytes.
#include "fuzz_support.hpp"
#include "subslam/io/image.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = subslam::fuzz::write_input(data, size, "image.png");
  subslam::fuzz::accepts([&] { subslam::load_gray_image(path, cv::Size(64, 48)); });
  return 0;
}
