// Binary vocabulary files. The first input byte steers the harness, the rest is the file: with
// bit 0 set the harness rewrites the trailing content hash to match, so that mutations reach
// the structure checks behind the checksum instead of all stopping at it. A vocabulary that
// loads must transform descriptors without leaving its arrays.
#include <opencv2/core.hpp>

#include "fuzz_support.hpp"
#include "subslam/place/vocabulary.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool fix_hash = (data[0] & 1) != 0;
  std::vector<std::uint8_t> file(data + 1, data + size);
  if (fix_hash && file.size() >= 8) {
    const std::uint64_t h = subslam::detail::content_hash(file.data(), file.size() - 8);
    for (int i = 0; i < 8; ++i) file[file.size() - 8 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(h >> (8 * i));
  }
  const auto path = subslam::fuzz::write_input(file.data(), file.size(), "input.ssvoc");
  subslam::fuzz::accepts([&] {
    const subslam::Vocabulary v = subslam::Vocabulary::load(path);
    cv::Mat descriptors(4, v.descriptor_bytes(), CV_8UC1);
    for (int r = 0; r < descriptors.rows; ++r)
      for (int c = 0; c < descriptors.cols; ++c) descriptors.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(37 * r + 11 * c);
    subslam::BowVector bow;
    v.transform(descriptors, bow);
  });
  return 0;
}
