// subslam_evaluate: absolute trajectory error of an estimate against a ground truth.
//
//   subslam_evaluate --gt groundtruth.txt --est trajectory.txt [--align sim3|se3|none]
//                    [--max-dt 0.02] [--plot traj.png] [--title TEXT]
//   subslam_evaluate --dataset kitti PATH --est trajectory.txt ...
//
// Both files may be TUM (`timestamp tx ty tz qx qy qz qw`), KITTI (12 numbers per line, stamped
// with the line index, or with `--gt-times times.txt`) or EuRoC csv; the format is detected.
// `--dataset KIND PATH` takes the ground truth from a dataset folder instead, as `Sequence`
// reads it (KITTI poses stamped by times.txt, EuRoC moved from the body to cam0 by T_BS).
// Prints one JSON line:
//   {"ate_rmse":..,"ate_mean":..,"ate_median":..,"ate_max":..,"count":..,"estimate_poses":..,
//    "ground_truth_poses":..,"align":"sim3","scale":..,"ground_truth_length":..,"relative_rmse":..,
//    "ate_scale":..,"ate_collapse_rmse":..,"ate_collapse_ratio":..,"extent_ratio":..,
//    "rotation_rmse_deg":..,"rpe_translation_rmse":..,"rpe_rotation_rmse_deg":..}
// (docs/benchmarks.md, "Reading the figures"); a readable summary on stderr, and a warning
// there when the ATE is above half the collapse baseline.
// Exit status 0 on success, 1 on an error (message on stderr), 2 on a usage error.

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "subslam/eval.hpp"
#include "subslam/io.hpp"

namespace {

constexpr const char* usage =
    "usage: subslam_evaluate (--gt FILE [--gt-times FILE] | --dataset tum|euroc|kitti|folder PATH)\n"
    "                        --est FILE [--align sim3|se3|none] [--max-dt SECONDS]\n"
    "                        [--plot PNG] [--title TEXT]\n"
    "  --gt, --est  trajectories: TUM, KITTI (index-stamped) or EuRoC csv, detected\n"
    "  --gt-times   timestamps (one per line, KITTI times.txt) for a KITTI-format --gt\n"
    "  --dataset    the ground truth of a dataset folder (EuRoC: of cam0, not the body)\n"
    "  --align      alignment of the estimate onto the ground truth (default sim3: monocular)\n"
    "  --max-dt     largest timestamp difference of an associated pair (default 0.02 s)\n"
    "  --plot       write a top-view plot of both trajectories (estimate aligned)\n";

struct Arguments {
  std::string gt, gt_times, dataset_path, est, plot, title;
  std::optional<subslam::DatasetKind> dataset;
  subslam::AlignmentKind align = subslam::AlignmentKind::sim3;
  double max_dt = 0.02;
};

[[noreturn]] void usage_error(const std::string& message) {
  std::cerr << "subslam_evaluate: " << message << "\n" << usage;
  std::exit(2);
}

Arguments parse(int argc, char** argv) {
  Arguments a;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << usage;
      std::exit(0);
    }
    if (i + 1 >= argc) usage_error(std::string("missing value after ").append(arg));
    const std::string value = argv[++i];
    if (arg == "--gt") {
      a.gt = value;
    } else if (arg == "--gt-times") {
      a.gt_times = value;
    } else if (arg == "--dataset") {
      try {
        a.dataset = subslam::parse_dataset_kind(value);
      } catch (const subslam::Error& e) {
        usage_error(e.what());
      }
      if (i + 1 >= argc) usage_error("--dataset needs a kind and a folder");
      a.dataset_path = argv[++i];
    } else if (arg == "--est") {
      a.est = value;
    } else if (arg == "--plot") {
      a.plot = value;
    } else if (arg == "--title") {
      a.title = value;
    } else if (arg == "--align") {
      try {
        a.align = subslam::parse_alignment_kind(value);
      } catch (const subslam::Error& e) {
        usage_error(e.what());
      }
    } else if (arg == "--max-dt") {
      const auto v = subslam::detail::to_finite_double(value);
      if (!v || *v < 0.0) usage_error("--max-dt needs a number >= 0, got '" + value + "'");
      a.max_dt = *v;
    } else {
      usage_error(std::string("unknown option ").append(arg));
    }
  }
  if (a.est.empty()) usage_error("--est is required");
  if (a.gt.empty() == !a.dataset) usage_error("give one of --gt and --dataset");
  if (!a.gt_times.empty() && a.gt.empty()) usage_error("--gt-times goes with --gt");
  return a;
}

std::string number(double v) {
  std::string s;
  subslam::detail::append_double(s, v);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  const Arguments args = parse(argc, argv);
  try {
    std::vector<subslam::StampedPose> gt;
    if (args.dataset) {
      gt = subslam::Sequence::open(*args.dataset, args.dataset_path).ground_truth();
      if (gt.empty())
        throw subslam::Error(subslam::ErrorKind::io, args.dataset_path, "no ground truth found");
    } else if (!args.gt_times.empty()) {
      gt = subslam::read_kitti_trajectory(args.gt, subslam::read_timestamps(args.gt_times));
    } else {
      gt = subslam::read_trajectory(args.gt);
    }
    const auto est = subslam::read_trajectory(args.est);
    const subslam::TrajectoryReport report = subslam::evaluate_trajectory(est, gt, args.align, args.max_dt);
    const subslam::AteResult& ate = report.ate;
    if (2 * ate.count < est.size())
      std::cerr << "subslam_evaluate: warning: only " << ate.count << " of " << est.size()
                << " estimated poses have a ground-truth pose within " << args.max_dt
                << " s: do the two files share a time base? (KITTI-format files are stamped "
                   "0, 1, 2, ... unless --gt-times is given)\n";

    std::cout << "{\"ate_rmse\":" << number(ate.rmse) << ",\"ate_mean\":" << number(ate.mean)
              << ",\"ate_median\":" << number(ate.median) << ",\"ate_max\":" << number(ate.max)
              << ",\"count\":" << ate.count << ",\"estimate_poses\":" << est.size()
              << ",\"ground_truth_poses\":" << gt.size() << ",\"align\":\""
              << subslam::to_string(args.align) << "\",\"scale\":" << number(ate.alignment.scale)
              << ",\"ground_truth_length\":" << number(ate.ground_truth_length)
              << ",\"relative_rmse\":" << number(ate.relative_rmse()) << report.json_fields()
              << "}" << std::endl;  // flushed: the summary on stderr comes after it
    std::cerr << report.summary() << '\n';
    if (report.warning()) std::cerr << "subslam_evaluate: warning: " << *report.warning() << '\n';

    if (!args.plot.empty()) {
      subslam::PlotInput plot;
      for (const auto& p : subslam::apply_alignment(est, ate.alignment))
        plot.estimate.push_back(p.pose.translation());
      for (const auto& p : gt) plot.ground_truth.push_back(p.pose.translation());
      char title[96];
      std::snprintf(title, sizeof(title), "ATE RMSE %.4g (%s alignment, %zu poses)", ate.rmse,
                    std::string(subslam::to_string(args.align)).c_str(), ate.count);
      plot.title = args.title.empty() ? std::string(title) : args.title;
      subslam::plot_trajectories(args.plot, plot);
    }
  } catch (const subslam::Error& e) {
    std::cerr << "subslam_evaluate: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
