// subslam_flow_odometry: FlowOdometry (optical-flow tracks, PnP, windowed bundle adjustment) on
// an image sequence, without keyframes or loops: trajectory file, plot by segment, ATE.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/args.hpp"
#include "common/run_support.hpp"
#include "subslam/subslam.hpp"

using namespace subslam;

namespace {

const std::string usage =
    "usage: subslam_flow_odometry --dataset tum|euroc|kitti|folder PATH [--config YAML]\n"
    "       [--output traj.txt] [--plot traj.png] [--fps F (folder)] [--max-frames N]\n"
    "       [--progress N] [--quiet] [--json]\n"
    "Runs the optical-flow odometry alone (no keyframes, no loop closure). A frame it cannot\n"
    "pose starts a new segment at the origin, with a scale of its own. --output writes every\n"
    "posed frame (TUM format; each segment in its own frame); --plot draws each segment aligned\n"
    "to the ground truth on its own (Sim3, colored by segment, ground truth in gray). A final\n"
    "JSON line reports frames, posed_percentage, segments, longest_segment_frames, fps and, with\n"
    "ground truth, ate_rmse and ate_relative of the longest segment.";

}  // namespace

int main(int argc, char** argv) {
  subslam::use_single_threaded_blas_unless_set();
  examples::Args args(argc, argv, usage,
                      {"--dataset", "--config", "--output", "--plot", "--fps", "--max-frames", "--progress"},
                      {"--quiet", "--json"});
  if (args.positional().size() != 1) args.fail("expected exactly one dataset PATH");
  try {
    const examples::RunSetup setup = examples::prepare_run(args, /*with_vocabulary=*/false);
    const Sequence& sequence = setup.source.sequence();
    FlowOdometry odometry(setup.camera);
    const std::size_t frames = examples::frame_limit(args, sequence.size());
    const auto progress_every = static_cast<std::size_t>(args.number("--progress", frames >= 200 ? 50 : 10));
    std::vector<double> timestamps;
    const auto started = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < frames; ++i) {
      odometry.process(sequence.load_gray(i));
      timestamps.push_back(sequence.frames()[i].timestamp);
      if (!args.flag("--quiet") && ((i + 1) % progress_every == 0 || i + 1 == frames)) {
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        std::fprintf(stderr, "[%zu/%zu] %.1f fps, segment %zu, %s\n", i + 1, frames,
                     static_cast<double>(i + 1) / seconds, odometry.segment(i),
                     std::string(to_string(odometry.status(i))).c_str());
      }
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

    const std::vector<FlowSegment> segments = odometry.segments();
    std::vector<StampedPose> posed;
    for (const FlowSegment& segment : segments)
      for (const std::size_t k : segment.frames) posed.push_back({timestamps[k], odometry.pose(k)});
    if (auto out = args.get("--output")) write_tum_trajectory(*out, posed);

    const std::vector<StampedPose>& truth = sequence.ground_truth();
    std::optional<AteResult> longest_ate;
    std::size_t longest = 0;
    PlotInput plot;
    plot.group_label = "segment";
    for (const FlowSegment& segment : segments) {
      std::vector<StampedPose> estimate;
      for (const std::size_t k : segment.frames) estimate.push_back({timestamps[k], odometry.pose(k)});
      std::optional<AteResult> ate;
      if (!truth.empty() && estimate.size() >= 3) {
        try {
          ate = compute_ate(estimate, truth, AlignmentKind::sim3);
        } catch (const Error& e) {
          std::cerr << "warning: no ATE for segment " << segment.id << ": " << e.what() << '\n';
        }
      }
      if (estimate.size() > longest) {
        longest = estimate.size();
        longest_ate = ate;
      }
      // Without ground truth every segment is drawn in its own frame; with it, each segment
      // aligned on its own, and one too short to align is left out rather than drawn unaligned.
      if (!truth.empty() && !ate) continue;
      const Alignment alignment = ate ? ate->alignment : Alignment{};
      for (const StampedPose& p : estimate) {
        plot.estimate.push_back(alignment.apply(p.pose.translation()));
        plot.submap.push_back(static_cast<int>(segment.id));
      }
    }
    if (auto png = args.get("--plot")) {
      if (plot.estimate.empty()) throw Error(ErrorKind::invalid_argument, *png, "no frame was posed: nothing to plot");
      for (const StampedPose& p : truth) plot.ground_truth.push_back(p.pose.translation());
      plot.title = sequence.name() + " flow odometry" +
                   (longest_ate ? ", longest segment ATE (Sim3) " + std::to_string(longest_ate->rmse) : std::string());
      plot_trajectories(*png, plot);
    }

    std::ostringstream json;
    json.precision(6);
    json << "{\"dataset\":\"" << sequence.name() << "\",\"frames\":" << frames
         << ",\"posed_percentage\":" << tracking_percentage(posed.size(), frames)
         << ",\"segments\":" << (frames > 0 ? odometry.segment(frames - 1) + 1 : 0)
         << ",\"longest_segment_frames\":" << longest
         << ",\"fps\":" << (seconds > 0 ? static_cast<double>(frames) / seconds : 0.0);
    if (longest_ate) json << ",\"ate_rmse\":" << longest_ate->rmse << ",\"ate_relative\":" << longest_ate->relative_rmse();
    json << '}';
    if (!args.flag("--json"))
      std::cout << "frames " << frames << ", posed " << posed.size() << ", segments " << segments.size()
                << ", longest " << longest << (longest_ate ? ", its ATE (Sim3) " + std::to_string(longest_ate->rmse) : "")
                << '\n';
    std::cout << json.str() << '\n';
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
