// Trajectory files: TUM groundtruth.txt, KITTI poses, EuRoC ground-truth csv, format detection,
// and KITTI times.txt. Every reader sees every input; a trajectory that reads must have finite,
// strictly increasing, non-negative timestamps.
#include <cmath>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "subslam/io/trajectory.hpp"

namespace {

void check(const std::vector<subslam::StampedPose>& poses) {
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const double t = poses[i].timestamp;
    if (!std::isfinite(t) || t < 0.0 || (i > 0 && !(t > poses[i - 1].timestamp))) std::abort();
    if (!poses[i].pose.matrix().allFinite()) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = subslam::fuzz::write_input(data, size, "trajectory.txt");
  using subslam::fuzz::accepts;
  accepts([&] { check(subslam::read_tum_trajectory(path)); });
  accepts([&] { check(subslam::read_euroc_trajectory(path)); });
  accepts([&] { check(subslam::read_kitti_trajectory(path)); });
  accepts([&] { check(subslam::read_trajectory(path)); });
  accepts([&] {
    const std::vector<double> times = subslam::read_timestamps(path);
    for (std::size_t i = 0; i < times.size(); ++i)
      if (!std::isfinite(times[i]) || times[i] < 0.0 || (i > 0 && !(times[i] > times[i - 1])))
        std::abort();
  });
  return 0;
}
