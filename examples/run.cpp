// subslam_run: the SLAM system on an image sequence, with trajectory files, a plot and the ATE.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "common/args.hpp"
#include "common/run_support.hpp"
#include "subslam/subslam.hpp"

namespace fs = std::filesystem;
using namespace subslam;

namespace {

const std::string usage =
    std::string("usage: subslam_run ") + examples::run_usage +
    "       [--save-map FILE] [--load-map FILE]\n"
    "Runs the submap pose-graph SLAM system on a sequence. --output writes every frame's pose\n"
    "(TUM format), --output-keyframes the keyframes; --plot draws the trajectory (colored by\n"
    "submap, ground truth in gray); --viewer writes the map as one HTML page to open in a\n"
    "browser (docs/viewer.md). A final JSON line reports frames, keyframes, submaps,\n"
    "merged_fraction, tracking_percentage, fps (whole run), frame_fps (while the frames came),\n"
    "finish_seconds (final optimization and refinement) and, when ground truth is found, ate_rmse with\n"
    "ate_scale, ate_collapse_ratio, extent_ratio, rotation_rmse_deg, RPE and, for an unmerged\n"
    "run, each merged component aligned on its own (docs/benchmarks.md, \"Reading the figures\").\n"
    "--verbose logs every pair the front-end tries.\n"
    "--save-map writes the map at the end (for subslam_relocalize --map); --load-map continues\n"
    "mapping from a saved map (frames must be later than the map's).";

}  // namespace

int main(int argc, char** argv) {
  subslam::use_single_threaded_blas_unless_set();
  std::set<std::string> options = examples::run_options();
  options.insert({"--save-map", "--load-map"});
  examples::Args args(argc, argv, usage, options, examples::run_flags());
  if (args.positional().size() != 1) args.fail("expected exactly one dataset PATH");
  if (args.flag("--verbose")) set_log_level(LogLevel::debug);
  try {
    examples::RunSetup setup = examples::prepare_run(args);
    const std::optional<Map> loaded =
        args.get("--load-map") ? std::optional<Map>(load_map(*args.get("--load-map"), *setup.vocabulary))
                               : std::nullopt;
    const auto system = loaded ? std::make_unique<System<DefaultPolicies>>(
                                     *loaded, setup.options, BowPlaceRecognizer(setup.vocabulary))
                               : std::make_unique<System<DefaultPolicies>>(
                                     setup.camera, setup.options, BowPlaceRecognizer(setup.vocabulary));
    System<DefaultPolicies>& slam = *system;

    const examples::RunCounts counts = examples::run_sequence(args, slam, setup.source);
    examples::report_run(args, slam, setup.source, counts);
    if (auto out = args.get("--save-map")) save_map(*out, slam.export_map());
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
