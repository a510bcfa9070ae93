// subslam_run: the SLAM system on an image sequence, with trajectory files, a plot and the ATE.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "common/args.hpp"
#include "common/run_support.hpp"
#include "subslam/subslam.hpp"

namespace fs = std::filesystem;
using namespace subslam;

namespace {

const char* usage =
    "usage: subslam_run --dataset tum|euroc|kitti|folder PATH [--config YAML] [--vocabulary FILE]\n"
    "                   [--output traj.txt] [--output-keyframes kf.txt] [--plot traj.png]\n"
    "                   [--fps F (folder)] [--max-frames N] [--progress N] [--edge-scale unit|propagated]\n"
    "                   [--synchronous] [--quiet] [--verbose] [--json] [--save-map FILE] [--load-map FILE]\n"
    "Runs the submap pose-graph SLAM system on a sequence. --output writes every frame's pose\n"
    "(TUM format), --output-keyframes the keyframes; --plot draws the trajectory (colored by\n"
    "submap, ground truth in gray). A final JSON line reports frames, keyframes, submaps,\n"
    "merged_fraction, tracking_percentage, fps and, when ground truth is found, ate_rmse.\n"
    "--verbose logs every pair the front-end tries.\n"
    "--save-map writes the map at the end (for subslam_relocalize --map); --load-map continues\n"
    "mapping from a saved map (frames must be later than the map's).";

}  // namespace

int main(int argc, char** argv) {
  examples::Args args(argc, argv, usage,
                      {"--dataset", "--config", "--vocabulary", "--output", "--output-keyframes",
                       "--plot", "--fps", "--max-frames", "--progress", "--edge-scale", "--save-map",
                       "--load-map"},
                      {"--synchronous", "--quiet", "--verbose", "--json"});
  if (args.positional().size() != 1) args.fail("expected exactly one dataset PATH");
  if (args.flag("--verbose")) set_log_level(LogLevel::debug);
  try {
    const examples::RunSetup setup = examples::prepare_run(args);
    const Sequence& sequence = setup.sequence;
    const std::optional<Map> loaded =
        args.get("--load-map") ? std::optional<Map>(load_map(*args.get("--load-map"), *setup.vocabulary))
                               : std::nullopt;
    const auto system = loaded ? std::make_unique<System<DefaultPolicies>>(
                                     *loaded, setup.options, BowPlaceRecognizer(setup.vocabulary))
                               : std::make_unique<System<DefaultPolicies>>(
                                     setup.camera, setup.options, BowPlaceRecognizer(setup.vocabulary));
    System<DefaultPolicies>& slam = *system;

    const std::size_t total = examples::frame_limit(args, sequence.size());
    const std::size_t progress_every =
        static_cast<std::size_t>(args.number("--progress", total >= 200 ? 50 : 10));
    const bool quiet = args.flag("--quiet");
    const auto started = std::chrono::steady_clock::now();
    std::size_t unreadable = 0;
    for (std::size_t i = 0; i < total; ++i) {
      cv::Mat image;
      try {
        image = sequence.load_gray(i);
      } catch (const Error& e) {
        ++unreadable;
        std::cerr << "warning: skipping frame " << i << ": " << e.what() << '\n';
        continue;
      }
      slam.process(image, sequence.frames()[i].timestamp);
      if (!quiet && ((i + 1) % progress_every == 0 || i + 1 == total))
        examples::print_progress(slam, i + 1, total, started);
    }
    slam.finish();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    examples::report_run(args, slam, sequence, total, unreadable, seconds);
    if (auto out = args.get("--save-map")) save_map(*out, slam.export_map());
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
