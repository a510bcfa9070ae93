#pragma once
// What the sequence-running examples share: opening the dataset, video or camera, the camera
// model, options and vocabulary from the command line; progress lines; trajectory files, ATE,
// plot and the final JSON line.

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/args.hpp"
#include "common/interrupt.hpp"
#include "common/run_viewer.hpp"
#include "subslam/subslam.hpp"

namespace subslam::examples {

/// The options and flags every sequence-running example takes (see run_usage).
inline std::set<std::string> run_options() {
  return {"--dataset", "--config", "--vocabulary", "--output", "--output-keyframes", "--plot",
          "--fps", "--max-frames", "--progress", "--edge-scale", "--gt", "--viewer"};
}
inline std::set<std::string> run_flags() { return {"--synchronous", "--quiet", "--verbose", "--json"}; }

/// The usage lines of run_options() and run_flags(), after the program's name.
inline constexpr const char* run_usage =
    "--dataset tum|euroc|kitti|folder PATH [--config YAML] [--vocabulary FILE]\n"
    "       | --dataset video FILE --config YAML | --dataset camera INDEX --config YAML\n"
    "       [--output traj.txt] [--output-keyframes kf.txt] [--plot traj.png] [--viewer map.html]\n"
    "       [--gt TUM_FILE] [--fps F (folder; video without frame times)] [--max-frames N]\n"
    "       [--progress N] [--edge-scale unit|propagated] [--synchronous] [--quiet] [--verbose] [--json]\n"
    "A video or camera run stops at the end of the stream or at Ctrl-C, and still finishes:\n"
    "final optimization, every output file.\n";

/// Where a run's frames come from, taken one at a time by next(): a dataset's Sequence (a frame
/// list, decoded by index) or a video file or camera (frames as they come).
class RunSource {
 public:
  explicit RunSource(Sequence sequence)
      : name_(sequence.name()), ground_truth_(sequence.ground_truth()), sequence_(std::move(sequence)) {}
  RunSource(VideoSource video, std::string name)
      : name_(std::move(name)), video_(std::move(video)) {}

  const std::string& name() const { return name_; }
  /// The dataset's, or what --gt gave (a stream has none of its own).
  const std::vector<StampedPose>& ground_truth() const { return ground_truth_; }
  void set_ground_truth(std::vector<StampedPose> ground_truth) { ground_truth_ = std::move(ground_truth); }
  /// The number of frames when known in advance (a dataset's); nothing for a stream.
  std::optional<std::size_t> size() const {
    return sequence_ ? std::optional<std::size_t>(sequence_->size()) : std::nullopt;
  }
  bool streams() const { return video_.has_value(); }

  /// The frame list, for the tools that pick frames by index; Error(invalid_argument) for a stream.
  const Sequence& sequence() const {
    if (!sequence_)
      throw Error(ErrorKind::invalid_argument, name_,
                  "this tool needs a dataset with a frame list, not a video or camera stream");
    return *sequence_;
  }

  /// The next frame; nothing at the end. A dataset frame that cannot be loaded is an Error, after
  /// which next() goes on with the frame after it.
  std::optional<LoadedFrame> next() {
    if (video_) return video_->next();
    if (next_index_ >= sequence_->size()) return std::nullopt;
    const std::size_t index = next_index_++;
    return LoadedFrame{index, sequence_->frames()[index].timestamp, sequence_->load_gray(index)};
  }

 private:
  std::string name_;
  std::vector<StampedPose> ground_truth_;
  std::optional<Sequence> sequence_;
  std::optional<VideoSource> video_;
  std::size_t next_index_ = 0;
};

struct RunSetup {
  RunSource source;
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

/// A video file or a camera (--dataset video|camera), whose calibration only --config gives.
inline std::pair<RunSource, Camera> open_stream(const Args& args, DatasetKind kind,
                                                const std::optional<std::filesystem::path>& config) {
  const std::string& path = args.positional().front();
  if (!config)
    throw Error(ErrorKind::invalid_argument, path,
                "a " + std::string(to_string(kind)) +
                    " has no calibration: pass --config YAML with ORB-SLAM-style Camera.* keys");
  const CameraSettings settings = load_camera_settings(*config);
  const cv::Size size(settings.camera.width(), settings.camera.height());
  if (kind == DatasetKind::video) {
    VideoSource video = VideoSource::open_file(path, size, args.number("--fps", settings.fps.value_or(30.0)));
    return {RunSource(std::move(video), std::filesystem::path(path).stem().string()), settings.camera};
  }
  int index = -1;
  const char* const end = path.data() + path.size();
  const auto [parsed_to, error] = std::from_chars(path.data(), end, index);
  if (error != std::errc() || parsed_to != end || index < 0)
    args.fail("--dataset camera takes the camera's INDEX (0, 1, ...)");
  VideoSource camera = VideoSource::open_camera(index, size);
  std::string name = camera.name();
  return {RunSource(std::move(camera), std::move(name)), settings.camera};
}

/// The frame source, camera and options of the command line, and the vocabulary unless
/// `with_vocabulary` is false (a policy that brings its own).
inline RunSetup prepare_run(const Args& args, bool with_vocabulary = true) {
  const DatasetKind kind = parse_dataset_kind(args.required("--dataset"));
  std::optional<std::filesystem::path> config;
  if (auto c = args.get("--config")) config = *c;
  std::optional<RunSource> source;
  std::optional<Camera> camera;
  if (kind == DatasetKind::video || kind == DatasetKind::camera) {
    std::tie(source, camera) = open_stream(args, kind, config);
  } else {
    Sequence sequence =
        Sequence::open(kind, args.positional().front(), config, args.number("--fps", 30.0));
    if (sequence.size() == 0)
      throw Error(ErrorKind::invalid_argument, args.positional().front(), "the sequence has no frames");
    camera = sequence.camera();
    if (!camera)
      throw Error(ErrorKind::invalid_argument, args.positional().front(),
                  "no camera calibration found: pass --config with ORB-SLAM-style Camera.* keys");
    source.emplace(std::move(sequence));
  }
  if (auto gt = args.get("--gt")) source->set_ground_truth(read_tum_trajectory(*gt));
  SystemOptions options;
  if (config) load_system_options(*config, options);
  if (auto scale = args.get("--edge-scale")) {
    if (*scale == "unit") options.edge_scale = EdgeScale::unit;
    else if (*scale == "propagated") options.edge_scale = EdgeScale::propagated;
    else args.fail("--edge-scale must be unit or propagated");
  }
  if (args.flag("--synchronous")) options.synchronous = true;
  options.validate();
  return RunSetup{std::move(*source), *camera, options,
                  with_vocabulary ? load_vocabulary(args) : nullptr};
}

/// min(size, --max-frames); `size` may be the largest size_t (a stream's unknown length).
inline std::size_t frame_limit(const Args& args, std::size_t size) {
  const double limit = args.number("--max-frames", static_cast<double>(size));
  if (!(limit >= 1.0)) args.fail("--max-frames must be at least 1");
  // Compared as doubles first: converting a double at or above 2^64 to size_t is undefined.
  return limit >= static_cast<double>(size) ? size : static_cast<std::size_t>(limit);
}

/// `total` is nothing for a stream, whose length is unknown.
template <typename SystemType>
void print_progress(const SystemType& slam, std::size_t done, std::optional<std::size_t> total,
                    std::chrono::steady_clock::time_point started) {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const SystemStatistics& s = slam.statistics();
  const std::string of_total = total ? "/" + std::to_string(*total) : std::string();
  std::fprintf(stderr, "[%zu%s] %.1f fps, keyframes %zu, submaps %zu, loops %zu/%zu\n", done,
               of_total.c_str(), seconds > 0 ? static_cast<double>(done) / seconds : 0.0,
               s.keyframes, s.submaps, s.loops_accepted, s.loops_tried);
}

struct RunCounts {
  std::size_t frames = 0;      ///< frames fed (readable or not)
  std::size_t unreadable = 0;  ///< skipped with a warning
  double seconds = 0.0;        ///< processing and the final optimization
  double finish_seconds = 0.0; ///< of `seconds`, the final optimization and refinement (finish())
};

/// Feeds the source's frames (up to --max-frames) to `slam` with progress lines, then finishes
/// it. A stream also stops at the first Ctrl-C.
template <typename SystemType>
RunCounts run_sequence(const Args& args, SystemType& slam, RunSource& source) {
  RunCounts counts;
  const std::size_t limit =
      frame_limit(args, source.size().value_or(std::numeric_limits<std::size_t>::max()));
  const std::optional<std::size_t> total =
      limit == std::numeric_limits<std::size_t>::max() ? std::nullopt : std::optional<std::size_t>(limit);
  const std::size_t progress_every =
      static_cast<std::size_t>(args.number("--progress", total && *total < 200 ? 10 : 50));
  const bool quiet = args.flag("--quiet");
  if (source.streams()) stop_on_interrupt();
  const auto started = std::chrono::steady_clock::now();
  while (counts.frames < limit && !interrupt_requested()) {
    std::optional<LoadedFrame> frame;
    try {
      frame = source.next();
    } catch (const Error& e) {
      ++counts.unreadable;
      std::cerr << "warning: skipping frame " << counts.frames++ << ": " << e.what() << '\n';
      continue;
    }
    if (!frame) break;
    ++counts.frames;
    slam.process(frame->image, frame->timestamp);
    if (!quiet && (counts.frames % progress_every == 0 || counts.frames == limit))
      print_progress(slam, counts.frames, total, started);
  }
  if (interrupt_requested())
    std::cerr << "interrupted after " << counts.frames << " frames: finishing the run\n";
  const auto finishing = std::chrono::steady_clock::now();
  slam.finish();
  const auto finished = std::chrono::steady_clock::now();
  counts.seconds = std::chrono::duration<double>(finished - started).count();
  counts.finish_seconds = std::chrono::duration<double>(finished - finishing).count();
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
void report_run(const Args& args, const SystemType& slam, const RunSource& source,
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
  const std::vector<StampedPose>& truth = source.ground_truth();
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
      title << source.name() << "  ATE (Sim3) " << ate->rmse << ", " << ate->collapse_ratio()
            << " of collapse, scale " << ate->alignment.scale << ", orientation "
            << report->orientation.rmse_deg << " deg";
      plot.title = title.str();
    } else {
      plot.title = source.name();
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
                            e.is_on(slam.options().switch_off_threshold)});
    }
    plot_trajectories(*png, plot);
  }
  if (auto html = args.get("--viewer"))
    write_run_viewer(*html, run_viewer_input(slam.export_map(), truth, ate, source.name()), args.flag("--quiet"));

  const double fps = seconds > 0 ? static_cast<double>(frames_fed) / seconds : 0.0;
  // The rate the frames were taken at while they came (a live camera's view), beside the
  // whole run's, which also holds finish()'s final optimization and refinement.
  const double streaming = seconds - counts.finish_seconds;
  const double frame_fps = streaming > 0 ? static_cast<double>(frames_fed) / streaming : 0.0;
  std::ostringstream json;
  json.precision(6);
  json << "{\"dataset\":\"" << source.name() << "\",\"frames\":" << frames_fed
       << ",\"unreadable_frames\":" << unreadable << ",\"keyframes\":" << stats.keyframes
       << ",\"submaps\":" << stats.submaps << ",\"merged_fraction\":" << slam.merged_fraction()
       << ",\"tracking_percentage\":" << tracking_percentage << ",\"posed_percentage\":" << posed_percentage
       << ",\"loops_accepted\":" << stats.loops_accepted << ",\"loops_tried\":" << stats.loops_tried
       << ",\"fps\":" << fps << ",\"frame_fps\":" << frame_fps
       << ",\"seconds\":" << seconds << ",\"finish_seconds\":" << counts.finish_seconds;
  if (ate) json << ",\"ate_rmse\":" << ate->rmse << ",\"ate_count\":" << ate->count << report->json_fields();
  json << ",\"edge_scale\":\""
       << (slam.options().edge_scale == EdgeScale::unit ? "unit" : "propagated") << '"'
       << extra_json << '}';
  if (args.flag("--json")) {
    std::cout << json.str() << '\n';
  } else {
    std::cout << "frames " << frames_fed << ", keyframes " << stats.keyframes << ", submaps "
              << stats.submaps << ", merged " << 100.0 * slam.merged_fraction() << "%, tracking "
              << tracking_percentage << "%, " << fps << " fps (" << frame_fps << " while the frames came, "
              << counts.finish_seconds << " s to finish)\n";
    if (report) std::cout << report->summary() << '\n';
    std::cout << json.str() << '\n';
  }
}

}  // namespace subslam::examples
