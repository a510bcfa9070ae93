// subslam_system_bench: the whole system on each available sequence, frames fed as fast as it
// takes them (images decoded beforehand), in the default configuration and in the baselines
// the default claims to beat, measured in the same run:
//   default          propagated edge scale, local refinement, free-time worker thread
//   synchronous      the same in the caller's thread (deterministic)
//   no_refinement    propagated scale without the local bundle adjustment
//   unit             the paper's unit-translation edges
// One JSON line per (sequence, configuration): fps (whole run), frame_fps (while the frames
// came), finish_seconds (finish()'s final optimization and refinement), per-frame latency
// quantiles, keyframes, submaps, merged share, tracking percentage and, when there is ground
// truth, the ATE (Sim3)
// with the figures it takes to read it (TrajectoryReport: scale, collapse ratio, extent,
// orientation RMSE, RPE; docs/benchmarks.md, "Reading the figures").
// Then one "flow_odometry" line per sequence: FlowOdometry alone (no keyframes, no loops),
// its fps, posed share, segments, and the ATE (Sim3) of its longest segment.
//
// --sensitivity runs instead the synchronous default once per small change of one threshold
// (a few percent either way), then one "system_sensitivity" line per sequence with the
// median, minimum and maximum ATE over them, and the medians of the collapse ratio and the
// orientation RMSE: a single run's ATE can sit at a lucky or an unlucky point, and a robust
// system keeps the spread small.
//
// --options FILE starts every configuration from the `System.*` keys of a YAML file
// (system/options_yaml.hpp) instead of the defaults, to compare a change in the same run.
//
// usage: subslam_system_bench [--shared DIR] [--repeat N] [--only NAME] [--sensitivity]
//                             [--options FILE]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "subslam/subslam.hpp"

namespace fs = std::filesystem;
using namespace subslam;

namespace {

struct BenchSequence {
  std::string name;
  DatasetKind kind;
  fs::path path;
};

struct LoadedSequence {
  std::string name;
  Camera camera;
  std::vector<cv::Mat> images;
  std::vector<double> timestamps;
  std::vector<StampedPose> ground_truth;
};

struct Configuration {
  std::string name;
  SystemOptions options;
};

std::optional<LoadedSequence> load(const BenchSequence& entry) {
  if (!fs::exists(entry.path)) {
    std::fprintf(stderr, "skipping %s: %s not found\n", entry.name.c_str(), entry.path.c_str());
    return std::nullopt;
  }
  const Sequence sequence = Sequence::open(entry.kind, entry.path);
  if (!sequence.camera()) {
    std::fprintf(stderr, "skipping %s: no camera calibration\n", entry.name.c_str());
    return std::nullopt;
  }
  LoadedSequence loaded{entry.name, *sequence.camera(), {}, {}, sequence.ground_truth()};
  std::fprintf(stderr, "loading %s (%zu frames)\n", entry.name.c_str(), sequence.size());
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    loaded.images.push_back(sequence.load_gray(i));
    loaded.timestamps.push_back(sequence.frames()[i].timestamp);
  }
  return loaded;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1) + 0.5);
  return values[std::min(index, values.size() - 1)];
}

struct RunFigures {
  double ate_rmse = 0.0, ate_collapse_ratio = 0.0, rotation_rmse_deg = 0.0;
};

/// Prints the configuration's JSON line; returns its figures when there is ground truth.
std::optional<RunFigures> run(const LoadedSequence& sequence, const Configuration& configuration,
                          const std::shared_ptr<const Vocabulary>& vocabulary, int repeat) {
  std::optional<RunFigures> figures;
  std::vector<double> fps_runs, frame_fps_runs, finish_runs;
  std::vector<double> frame_ms;
  std::string tail;
  for (int r = 0; r < repeat; ++r) {
    System<DefaultPolicies> slam(sequence.camera, configuration.options, BowPlaceRecognizer(vocabulary));
    frame_ms.clear();
    const auto started = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < sequence.images.size(); ++i) {
      const auto frame_started = std::chrono::steady_clock::now();
      slam.process(sequence.images[i], sequence.timestamps[i]);
      frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                                   frame_started).count());
    }
    const auto finishing = std::chrono::steady_clock::now();
    slam.finish();
    const auto finished = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(finished - started).count();
    const double streaming = std::chrono::duration<double>(finishing - started).count();
    fps_runs.push_back(static_cast<double>(sequence.images.size()) / seconds);
    frame_fps_runs.push_back(static_cast<double>(sequence.images.size()) / streaming);
    finish_runs.push_back(std::chrono::duration<double>(finished - finishing).count());
    if (r + 1 < repeat) continue;

    const std::vector<StampedFramePose> poses = slam.frame_poses();
    std::vector<StampedPose> estimate;
    for (const StampedFramePose& p : poses)
      if (p.active) estimate.push_back({p.timestamp, p.pose});
    std::ostringstream out;
    out.precision(6);
    const SystemStatistics& stats = slam.statistics();
    out << ",\"frames\":" << sequence.images.size() << ",\"keyframes\":" << stats.keyframes
        << ",\"submaps\":" << stats.submaps << ",\"merged_fraction\":" << slam.merged_fraction()
        << ",\"tracking_percentage\":" << tracking_percentage(estimate.size(), sequence.images.size())
        << ",\"posed_percentage\":" << tracking_percentage(poses.size(), sequence.images.size())
        << ",\"loops_accepted\":" << stats.loops_accepted
        << ",\"optimization_seconds\":" << stats.optimization_seconds;
    if (!sequence.ground_truth.empty() && estimate.size() >= 3) {
      try {
        const TrajectoryReport report = evaluate_trajectory(estimate, sequence.ground_truth, AlignmentKind::sim3);
        out << ",\"ate_rmse\":" << report.ate.rmse << ",\"ate_relative\":" << report.ate.relative_rmse()
            << report.json_fields();
        if (report.warning())
          std::fprintf(stderr, "warning: %s %s: %s\n", sequence.name.c_str(), configuration.name.c_str(),
                       report.warning()->c_str());
        figures = RunFigures{report.ate.rmse, report.ate.collapse_ratio(), report.orientation.rmse_deg};
      } catch (const Error& e) {
        std::fprintf(stderr, "no ATE for %s: %s\n", sequence.name.c_str(), e.what());
      }
    }
    tail = out.str();
  }
  std::cout.precision(6);
  std::cout << "{\"name\":\"system\",\"sequence\":\"" << sequence.name << "\",\"config\":\""
            << configuration.name << "\",\"repeat\":" << repeat
            << ",\"fps\":" << quantile(fps_runs, 0.5) << ",\"frame_fps\":" << quantile(frame_fps_runs, 0.5)
            << ",\"finish_seconds\":" << quantile(finish_runs, 0.5) << ",\"median_ms\":" << quantile(frame_ms, 0.5)
            << ",\"p95_ms\":" << quantile(frame_ms, 0.95) << ",\"max_ms\":" << quantile(frame_ms, 1.0)
            << tail << "}" << std::endl;
  return figures;
}

/// FlowOdometry on the sequence, once: its JSON line.
void run_flow_odometry(const LoadedSequence& sequence) {
  FlowOdometry odometry(sequence.camera);
  std::vector<double> frame_ms;
  const auto started = std::chrono::steady_clock::now();
  for (const cv::Mat& image : sequence.images) {
    const auto frame_started = std::chrono::steady_clock::now();
    odometry.process(image);
    frame_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - frame_started).count());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::size_t posed = 0;
  std::vector<StampedPose> longest;
  for (const FlowSegment& segment : odometry.segments()) {
    posed += segment.frames.size();
    if (segment.frames.size() <= longest.size()) continue;
    longest.clear();
    for (const std::size_t k : segment.frames) longest.push_back({sequence.timestamps[k], odometry.pose(k)});
  }
  std::ostringstream out;
  out.precision(6);
  out << "{\"name\":\"flow_odometry\",\"sequence\":\"" << sequence.name << "\",\"fps\":"
      << static_cast<double>(sequence.images.size()) / seconds << ",\"median_ms\":" << quantile(frame_ms, 0.5)
      << ",\"p95_ms\":" << quantile(frame_ms, 0.95) << ",\"frames\":" << sequence.images.size()
      << ",\"posed_percentage\":" << tracking_percentage(posed, sequence.images.size())
      << ",\"segments\":" << odometry.segment(odometry.frame_count() - 1) + 1
      << ",\"longest_segment_frames\":" << longest.size();
  if (!sequence.ground_truth.empty() && longest.size() >= 3) {
    try {
      const AteResult ate = compute_ate(longest, sequence.ground_truth, AlignmentKind::sim3);
      out << ",\"ate_rmse\":" << ate.rmse << ",\"ate_relative\":" << ate.relative_rmse();
    } catch (const Error& e) {
      std::fprintf(stderr, "no ATE for %s: %s\n", sequence.name.c_str(), e.what());
    }
  }
  std::cout << out.str() << "}" << std::endl;
}

/// The synchronous default and one change of one threshold per configuration.
std::vector<Configuration> sensitivity_configurations(const SystemOptions& base) {
  std::vector<Configuration> out;
  auto add = [&](std::string name, auto change) {
    Configuration c{std::move(name), base};
    c.options.synchronous = true;
    change(c.options);
    out.push_back(std::move(c));
  };
  add("synchronous", [](SystemOptions&) {});
  for (double px : {2.8, 2.9, 3.1, 3.2})
    add("pnp_reprojection_px=" + std::to_string(px).substr(0, 3),
        [px](SystemOptions& o) { o.pnp_reprojection_px = px; });
  for (int s : {28, 32})
    add("tracking_min_inliers=" + std::to_string(s), [s](SystemOptions& o) { o.tracking_min_inliers = s; });
  for (double d : {0.45, 0.55})
    add("triangulation_min_parallax_deg=" + std::to_string(d).substr(0, 4),
        [d](SystemOptions& o) { o.triangulation_min_parallax_deg = d; });
  for (double share : {0.45, 0.55})
    add("keyframe_min_inlier_share=" + std::to_string(share).substr(0, 4),
        [share](SystemOptions& o) { o.keyframe_min_inlier_share = share; });
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  subslam::use_single_threaded_blas_unless_set();
  fs::path shared = SUBSLAM_SHARED_DATA_DIR;
  int repeat = 3;
  std::string only;
  bool sensitivity = false;
  fs::path options_file;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "error: " << arg << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--shared") shared = value();
    else if (arg == "--repeat") repeat = std::max(1, std::atoi(value().c_str()));
    else if (arg == "--only") only = value();
    else if (arg == "--sensitivity") sensitivity = true;
    else if (arg == "--options") options_file = value();
    else {
      std::cerr << "usage: subslam_system_bench [--shared DIR] [--repeat N] [--only NAME] [--sensitivity]"
                   " [--options FILE]\n";
      return 2;
    }
  }
  try {
    const auto vocabulary = std::make_shared<const Vocabulary>(Vocabulary::load(default_vocabulary_path()));
    const fs::path sequences = shared / "sequences";
    const std::vector<BenchSequence> entries = {
        {"tum_fr3_cabinet_sub58", DatasetKind::tum, fs::path(SUBSLAM_REPO_DATA_DIR) / "tum_fr3_cabinet_sub58"},
        {"kitti_07_first160", DatasetKind::kitti, sequences / "kitti_07_first160"},
        {"rendered_room_loop", DatasetKind::tum, sequences / "rendered_room_loop"},
        {"euroc_v101_first20", DatasetKind::euroc, sequences / "euroc_v101_first20"},
        {"tum_fr1_rpy", DatasetKind::tum, sequences / "tum_fr1_rpy"},
    };
    SystemOptions base;
    if (!options_file.empty()) load_system_options(options_file, base);
    std::vector<Configuration> configurations(4, Configuration{"", base});
    configurations[0].name = "default";
    configurations[1].name = "synchronous";
    configurations[1].options.synchronous = true;
    configurations[2].name = "no_refinement";
    configurations[2].options.local_refinement_window = 0;
    configurations[3].name = "unit";
    configurations[3].options.edge_scale = EdgeScale::unit;
    if (sensitivity) configurations = sensitivity_configurations(base);
    for (const BenchSequence& entry : entries) {
      if (!only.empty() && entry.name != only) continue;
      const std::optional<LoadedSequence> sequence = load(entry);
      if (!sequence) continue;
      std::vector<double> ates, collapse_ratios, rotation_errors;
      for (const Configuration& configuration : configurations)
        if (const auto figures = run(*sequence, configuration, vocabulary, sensitivity ? 1 : repeat)) {
          ates.push_back(figures->ate_rmse);
          collapse_ratios.push_back(figures->ate_collapse_ratio);
          rotation_errors.push_back(figures->rotation_rmse_deg);
        }
      if (!sensitivity && !sequence->images.empty()) run_flow_odometry(*sequence);
      if (sensitivity && !ates.empty())
        std::cout << "{\"name\":\"system_sensitivity\",\"sequence\":\"" << sequence->name
                  << "\",\"runs\":" << ates.size() << ",\"ate_median\":" << quantile(ates, 0.5)
                  << ",\"ate_min\":" << quantile(ates, 0.0) << ",\"ate_max\":" << quantile(ates, 1.0)
                  << ",\"ate_collapse_ratio_median\":" << quantile(collapse_ratios, 0.5)
                  << ",\"rotation_rmse_deg_median\":" << quantile(rotation_errors, 0.5) << "}" << std::endl;
    }
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
