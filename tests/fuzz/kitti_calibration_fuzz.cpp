// KITTI calib.txt: the P0 projection (and P1, which the seeds also carry).
#include "fuzz_support.hpp"
#include "subslam/io/kitti_dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = subslam::fuzz::write_input(data, size, "calib.txt");
  using subslam::fuzz::accepts;
  accepts([&] { subslam::read_kitti_calibration(path, 1241, 376); });
  accepts([&] { subslam::read_kitti_calibration(path, 1241, 376, "P1"); });
  return 0;
}
