#pragma once
// --viewer of the sequence-running examples: a run's map as a self-contained HTML page
// (io/map_viewer.hpp), aligned onto the ground truth as the run's ATE was, with its figures.

#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "subslam/subslam.hpp"

namespace subslam::examples {

/// The map's layers moved by `ate`'s alignment (none without ground truth), the ground truth,
/// and the ATE with its collapse ratio in the legend.
inline ViewerInput run_viewer_input(const Map& map, const std::vector<StampedPose>& truth,
                                    const AteResult* ate, const std::string& title) {
  ViewerInput view = viewer_input(map, ate ? ate->alignment : Alignment{});
  view.title = title;
  for (const StampedPose& p : truth) view.ground_truth.push_back(p.pose.translation());
  if (ate) {
    std::ostringstream rmse, collapse;
    rmse.precision(3);
    collapse.precision(3);
    rmse << ate->rmse << " m";
    collapse << ate->collapse_ratio();
    view.figures.push_back({"ATE (Sim3)", rmse.str()});
    view.figures.push_back({"collapse ratio", collapse.str()});
  }
  return view;
}

/// Writes the page and, unless quiet, says where and how large.
inline void write_run_viewer(const std::filesystem::path& path, const ViewerInput& view, bool quiet) {
  const ViewerReport written = write_viewer(path, view);
  if (!quiet)
    std::cerr << "viewer: " << path.string() << ", " << written.bytes << " bytes, " << written.keyframes
              << " keyframes, " << written.landmarks << " landmarks\n";
}

}  // namespace subslam::examples
