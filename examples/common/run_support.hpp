#pragma once
// What the sequence-running examples share: opening the dataset, camera, options and vocabulary
// from the command line; progress lines; trajectory files, ATE, plot and the final JSON line.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/args.hpp"
#include "common/run_viewer.hpp"
#include "subslam/subslam.hpp"

namespace subslam::examples {

/// The options and flags every sequence-running example takes (see run_usage).
inline std::set<std::string> run_options() {
  return {"--dataset", "--config", "--vocabulary", "--output", "--output-keyframes", "--plot",
          "--fps", "--max-frames", "--progress", "--edge-scale", "--viewer"};
}
inline std::set<std::string> run_flags() { return {"--synchronous", "--quiet", "--verbose", "--json"}; }

/// The usage lines of run_options() and run_flags(), after the program's name.
inline constexpr const char* run_usage =
    "--dataset tum|euroc|kitti|folder PATH [--config YAML] [--vocabulary FILE]\n"
    "       [--output traj.txt] [--output-keyframes kf.txt] [--plot traj.png] [--viewer map.html]\n"
    "       [--fps F (folder)] [--max-frames N] [--progress N] [--edge-scale unit|propagated]\n"
    "       [--synchronous] [--quiet] [--verbose] [--json]\n";

struct RunSetup {
  Sequence sequence;
  Camera camera;
  SystemOptions options;
  std::shared_ptr<const Vocabulary> vocabulary;
};

/// The vocabulary given by --vocabulary, else the default one shipped in data/.
inline std::shared_ptr<const Vocabulary> load_vocabulary(const Args& args) {
  const std::filesystem::path path =
      args.get("--vocabulary") ? std::filesystem::path(*args.get("--vocabulary"))
                               : default_vocabulary_path();
  return std::make_shared<const Vocabulary>(Vocabulary::load(path));
}

/// The sequence, camera and options of the command line, and the vocabulary unless
/// `with_vocabulary` is false (a policy that brings its own).
inline RunSetup prepare_run(const Args& args, bool with_vocabulary = true) {
  const DatasetKind kind = parse_dataset_kind(args.required("--dataset"));
  std::optional<std::filesystem::path> config;
  if (auto c = args.get("--config")) config = *c;
  Sequence sequence =
      Sequence::open(kind, args.positional().front(), config, args.number("--fps", 30.0));
  if (sequence.size() == 0)
    throw Error(ErrorKind::invalid_argument, args.positional().front(), "the sequence has no frames");
  const std::optional<Camera> camera = sequence.camera();
  if (!camera)
    throw Error(ErrorKind::invalid_argument, args.positional().front(),
                "no camera calibration found: pass --config with ORB-SLAM-style Camera.* keys");
  SystemOptions options;
  if (config) load_system_options(*config, options);
  if (auto scale = args.get("--edge-scale")) {
    if (*scale == "unit") options.edge_scale = EdgeScale::unit;
    else if (*scale == "propagated") options.edge_scale = EdgeScale::propagated;
    else args.fail("--edge-scale must be unit or propagated");
  }
  if (args.flag("--synchronous")) options.synchronous = true;
  options.validate();
  return RunSetup{std::move(sequence), *camera, options,
                  with_vocabulary ? load_vocabulary(args) : nullptr};
}

inline std::size_t frame_limit(const Args& args, std::size_t size) {
  const double limit = args.number("--max-frames", static_cast<double>(size));
  if (!(limit >= 1.0)) args.fail("--max-frames must be at least 1");
  return std::min(size, static_cast<std::size_t>(limit));
}

template <typename SystemType>
void print_progress(const SystemType& slam, std::size_t done, std::size_t total,
                    std::chrono::steady_clock::time_point started) {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const SystemStatistics& s = slam.statistics();
  std::fprintf(stderr, "[%zu/%zu] %.1f fps, keyframes %zu, submaps %zu, loops %zu/%zu\n", done,
               total, seconds > 0 ? static_cast<double>(done) / seconds : 0.0, s.keyframes,
               s.submaps, s.loops_accepted, s.loops_tried);
}

struct RunCounts {
  std::size_t frames = 0;      ///< frames fed (readable or not)
  std::size_t unreadable = 0;  ///< skipped with a warning
  double seconds = 0.0;        ///< processing and the final optimization
};

/// Feeds the sequence (up to --max-frames) to `slam` with progress lines, then finishes it.
template <typename SystemType>
RunCounts run_sequence(const Args& args, SystemType& slam, const Sequence& sequence) {
  RunCounts counts;
  counts.frames = frame_limit(args, sequence.size());
  const std::size_t progress_every =
      static_cast<std::size_t>(args.number("--progress", counts.frames >= 200 ? 50 : 10));
  const bool quiet = args.flag("--quiet");
  const auto started = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < counts.frames; ++i) {
    cv::Mat image;
    try {
      image = sequence.load_gray(i);
    } catch (const Error& e) {
      ++counts.unreadable;
      std::cerr << "warning: skipping frame " << i << ": " << e.what() << '\n';
      continue;
    }
    slam.process(image, sequence.frames()[i].timestamp);
    if (!quiet && ((i + 1) % progress_every == 0 || i + 1 == counts.frames))
      print_progress(slam, i + 1, counts.frames, started);
  }
  slam.finish();
  counts.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return counts;
}

inline std::vector<StampedPose> to_stamped(const std::vector<StampedFramePose>& poses,
                                           bool active_only) {
  std::vector<StampedPose> out;
  out.reserve(poses.size());
  for (const StampedFramePose& p : poses)
    if (!active_only || p.active) out.push_back({p.timestamp, p.pose});
  return out;
}

/// The merged component of each active pose of `frame_poses` (as to_stamped(.., true) keeps
/// them), named by the smallest submap id in it: the pieces an unmerged run's estimate falls
/// into, each in a frame and scale of its own.
template <typename SystemType>
std::vector<std::size_t> component_labels(const SystemType& slam,
                                          const std::vector<StampedFramePose>& frame_poses) {
  const std::vector<StampedFramePose> keyframes = slam.keyframe_poses();
  const std::vector<std::size_t> keyframe_component = slam.keyframe_components();
  std::map<std::size_t, std::size_t> first_submap_of_component;
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    if (!keyframes[k].active) continue;
    const auto [it, inserted] = first_submap_of_component.try_emplace(keyframe_component[k], keyframes[k].submap);
    it->second = std::min<std::size_t>(it->second, keyframes[k].submap);
  }
  std::map<std::size_t, std::size_t> component_of_submap;
  for (std::size_t k = 0; k < keyframes.size(); ++k)
    if (keyframes[k].active)
      component_of_submap[keyframes[k].submap] = first_submap_of_component[keyframe_component[k]];
  std::vector<std::size_t> labels;
  for (const StampedFramePose& p : frame_poses)
    if (p.active) labels.push_back(component_of_submap.at(p.submap));
  return labels;
}

/// Writes the requested files, evaluates against ground truth when there is one, draws the
/// plot and prints the final JSON line (or a readable summary without --json); `extra_json`
/// (",\"key\":value...") goes at the end of the line.
template <typename SystemType>
void report_run(const Args& args, const SystemType& slam, const Sequence& sequence,
                const RunCounts& counts, const std::string& extra_json = {}) {
  const std::size_t frames_fed = counts.frames, unreadable = counts.unreadable;
  const double seconds = counts.seconds;
  const std::vector<StampedFramePose> frame_poses = slam.frame_poses();
  const std::vector<StampedFramePose> keyframe_poses = slam.keyframe_poses();
  if (auto out = args.get("--output")) write_tum_trajectory(*out, to_stamped(frame_poses, false));
  if (auto out = args.get("--output-keyframes"))
    write_tum_trajectory(*out, to_stamped(keyframe_poses, false));

  const SystemStatistics& stats = slam.statistics();
  // Tracked: the frame's pose hangs on a keyframe that is still in the map. A frame whose
  // keyframe was discarded (every edge of it switched off, e.g. a one-keyframe submap that never
  // merged) still has a pose in the output files, but nothing places it: it counts as posed only.
  const std::size_t in_map = static_cast<std::size_t>(
      std::count_if(frame_poses.begin(), frame_poses.end(), [](const StampedFramePose& p) { return p.active; }));
  const double tracking_percentage = subslam::tracking_percentage(in_map, frames_fed);
  const double posed_percentage = subslam::tracking_percentage(frame_poses.size(), frames_fed);
  std::optional<TrajectoryReport> report;
  const std::vector<StampedPose>& truth = sequence.ground_truth();
  const std::vector<StampedPose> estimate = to_stamped(frame_poses, true);
  if (!truth.empty() && estimate.size() >= 3) {
    try {
      report = evaluate_trajectory(estimate, truth, AlignmentKind::sim3, 0.02,
                                   component_labels(slam, frame_poses));
    } catch (const Error& e) {
      std::cerr << "warning: no ATE: " << e.what() << '\n';
    }
  }
  const AteResult* ate = report ? &report->ate : nullptr;
  if (report && report->warning()) std::cerr << "warning: " << *report->warning() << '\n';

  if (auto png = args.get("--plot")) {
    PlotInput plot;
    // The ATE alone can flatter a shrunken estimate: the title carries what it takes to read it.
    if (report) {
      std::ostringstream title;
      title.precision(3);
      title << sequence.name() << "  ATE (Sim3) " << ate->rmse << ", " << ate->collapse_ratio()
            << " of collapse, scale " << ate->alignment.scale << ", orientation "
            << report->orientation.rmse_deg << " deg";
      plot.title = title.str();
    } else {
      plot.title = sequence.name();
    }
    const Alignment alignment = ate ? ate->alignment : Alignment{};
    for (const StampedFramePose& p : frame_poses) {
      if (!p.active) continue;
      plot.estimate.push_back(alignment.apply(p.pose.translation()));
      plot.submap.push_back(static_cast<int>(p.submap));
    }
    for (const StampedPose& p : truth) plot.ground_truth.push_back(p.pose.translation());
    const PoseGraph graph = slam.graph();
    for (const Edge& e : graph.edges()) {
      if (e.kind != EdgeKind::loop) continue;
      plot.loops.push_back({alignment.apply(graph.vertex(e.from).pose.translation()),
                            alignment.apply(graph.vertex(e.to).pose.translation()),
                            !e.switch_ || e.switch_->value >= slam.options().switch_off_threshold});
    }
    plot_trajectories(*png, plot);
  }
  if (auto html = args.get("--viewer"))
    write_run_viewer(*html, run_viewer_input(slam.export_map(), truth, ate, sequence.name()), args.flag("--quiet"));

  std::ostringstream json;
  json.precision(6);
  json << "{\"dataset\":\"" << sequence.name() << "\",\"frames\":" << frames_fed
       << ",\"unreadable_frames\":" << unreadable << ",\"keyframes\":" << stats.keyframes
       << ",\"submaps\":" << stats.submaps << ",\"merged_fraction\":" << slam.merged_fraction()
       << ",\"tracking_percentage\":" << tracking_percentage << ",\"posed_percentage\":" << posed_percentage
       << ",\"loops_accepted\":" << stats.loops_accepted << ",\"loops_tried\":" << stats.loops_tried
       << ",\"fps\":" << (seconds > 0 ? static_cast<double>(frames_fed) / seconds : 0.0)
       << ",\"seconds\":" << seconds;
  if (ate) json << ",\"ate_rmse\":" << ate->rmse << ",\"ate_count\":" << ate->count << report->json_fields();
  json << ",\"edge_scale\":\""
       << (slam.options().edge_scale == EdgeScale::unit ? "unit" : "propagated") << '"'
       << extra_json << '}';
  if (args.flag("--json")) {
    std::cout << json.str() << '\n';
  } else {
    std::cout << "frames " << frames_fed << ", keyframes " << stats.keyframes << ", submaps "
              << stats.submaps << ", merged " << 100.0 * slam.merged_fraction() << "%, tracking "
              << tracking_percentage << "%";
    std::cout << '\n';
    if (report) std::cout << report->summary() << '\n';
    std::cout << json.str() << '\n';
  }
}

}  // namespace subslam::examples
