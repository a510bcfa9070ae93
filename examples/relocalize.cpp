// subslam_relocalize: localizes independent images against a fixed map (the paper's "kidnapped"
// experiment), either a saved map or one built here from part of the sequence.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "common/args.hpp"
#include "common/run_support.hpp"
#include "subslam/subslam.hpp"

using namespace subslam;

namespace {

const char* usage =
    "usage: subslam_relocalize --map FILE --dataset tum|euroc|kitti|folder PATH [options]\n"
    "       subslam_relocalize --dataset KIND PATH (--split 0.8 | --holdout-every 5) [options]\n"
    "options: [--config YAML] [--vocabulary FILE] [--candidates K] [--save-map FILE]\n"
    "         [--output reloc.txt] [--plot reloc.png] [--viewer map.html] [--fps F]\n"
    "         [--edge-scale unit|propagated] [--progress N] [--synchronous] [--quiet] [--json]\n"
    "With --map, every frame of the sequence is localized in the saved map. With --split F the\n"
    "map is built from the first F of the frames, with --holdout-every N from all frames but\n"
    "every N-th; the map is then fixed and the other frames are localized as independent images\n"
    "(no tracking, loop edges only). --save-map writes the map that was built; --viewer writes\n"
    "it as one HTML page with the relocalized poses as a layer (docs/viewer.md). Errors against\n"
    "ground truth use the map's own Sim(3) alignment. A final JSON line reports\n"
    "relocalized_percentage, ate_rmse_relocalized, map_ate_rmse, frames_built,\n"
    "frames_relocalized and ms_per_image.";

std::vector<StampedPose> map_trajectory(const Map& map) {
  std::vector<StampedPose> out;
  for (const MapFrame& f : map.frames)
    if (map.keyframe_active(f.reference)) out.push_back({f.timestamp, map.frame_pose(f)});
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  subslam::use_single_threaded_blas_unless_set();
  examples::Args args(argc, argv, usage,
                      {"--map", "--dataset", "--config", "--vocabulary", "--split", "--holdout-every",
                       "--candidates", "--save-map", "--output", "--plot", "--viewer", "--fps", "--edge-scale",
                       "--progress"},
                      {"--synchronous", "--quiet", "--json"});
  if (args.positional().size() != 1) args.fail("expected exactly one dataset PATH");
  const bool saved_map = args.get("--map").has_value();
  const bool split = args.get("--split").has_value();
  const bool holdout = args.get("--holdout-every").has_value();
  if (int(saved_map) + int(split) + int(holdout) != 1)
    args.fail("give exactly one of --map, --split and --holdout-every");
  const double split_share = args.number("--split", 0.8);
  const double every = args.number("--holdout-every", 5);
  if (split && !(split_share > 0.0 && split_share < 1.0)) args.fail("--split must be in (0, 1)");
  if (holdout && !(every >= 2.0 && every == std::floor(every))) args.fail("--holdout-every must be an integer >= 2");
  const bool quiet = args.flag("--quiet");

  try {
    const examples::RunSetup setup = examples::prepare_run(args);
    const Sequence& sequence = setup.source.sequence();
    const std::size_t n = sequence.size();
    std::vector<char> build(n, 0);  // frames that build the map
    if (split) {
      for (std::size_t i = 0; i < static_cast<std::size_t>(split_share * static_cast<double>(n)); ++i) build[i] = 1;
    } else if (holdout) {
      const auto k = static_cast<std::size_t>(every);
      for (std::size_t i = 0; i < n; ++i) build[i] = i % k != k - 1;
    }
    std::size_t frames_built = 0;
    std::shared_ptr<Map> map;
    const auto started = std::chrono::steady_clock::now();
    if (saved_map) {
      map = std::make_shared<Map>(load_map(*args.get("--map"), *setup.vocabulary));
      if (map->camera.width() != setup.camera.width() || map->camera.height() != setup.camera.height())
        throw Error(ErrorKind::invalid_argument, *args.get("--map"),
                    "the map's camera has another image size than the sequence's");
    } else {
      System<DefaultPolicies> slam(setup.camera, setup.options, BowPlaceRecognizer(setup.vocabulary));
      const std::size_t to_build = static_cast<std::size_t>(std::count(build.begin(), build.end(), 1));
      const auto every_progress = static_cast<std::size_t>(args.number("--progress", to_build >= 200 ? 50 : 10));
      for (std::size_t i = 0; i < n; ++i) {
        if (!build[i]) continue;
        slam.process(sequence.load_gray(i), sequence.frames()[i].timestamp);
        ++frames_built;
        if (!quiet && (frames_built % every_progress == 0 || frames_built == to_build))
          examples::print_progress(slam, frames_built, to_build, started);
      }
      slam.finish();
      map = std::make_shared<Map>(slam.export_map());
      if (auto out = args.get("--save-map")) save_map(*out, *map);
    }
    map->fix_all();
    if (!quiet)
      std::fprintf(stderr, "map: %zu keyframes, %zu submaps, %zu edges\n", map->keyframes.size(),
                   map->graph.submap_count(), map->graph.edge_count());

    // The map's own alignment onto the ground truth (when its frames have some).
    std::optional<AteResult> map_ate;
    const std::vector<StampedPose>& truth = sequence.ground_truth();
    const std::vector<StampedPose> mapped = map_trajectory(*map);
    if (!truth.empty() && mapped.size() >= 3) {
      try {
        map_ate = compute_ate(mapped, truth, AlignmentKind::sim3);
      } catch (const Error& e) {
        std::cerr << "warning: no map ATE (" << e.what() << "): errors are not evaluated\n";
      }
    }

    RelocalizerOptions reloc_options;
    reloc_options.candidates = static_cast<std::size_t>(args.number("--candidates", static_cast<double>(reloc_options.candidates)));
    Relocalizer<DefaultPolicies> relocalizer(map, BowPlaceRecognizer(setup.vocabulary), reloc_options);
    std::vector<StampedPose> relocalized;
    std::size_t queried = 0;
    double localize_seconds = 0.0;
    const std::size_t to_query = static_cast<std::size_t>(std::count(build.begin(), build.end(), 0));
    const auto every_progress = static_cast<std::size_t>(args.number("--progress", to_query >= 200 ? 50 : 10));
    for (std::size_t i = 0; i < n; ++i) {
      if (build[i]) continue;
      const cv::Mat image = sequence.load_gray(i);
      const auto t0 = std::chrono::steady_clock::now();
      const Relocalization r = relocalizer.localize(image);
      localize_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++queried;
      if (r) relocalized.push_back({sequence.frames()[i].timestamp, r.pose});
      if (!quiet && (queried % every_progress == 0 || queried == to_query))
        std::fprintf(stderr, "[relocalize %zu/%zu] %zu localized, %.1f ms/image\n", queried, to_query,
                     relocalized.size(), 1000.0 * localize_seconds / static_cast<double>(queried));
    }
    if (auto out = args.get("--output")) write_tum_trajectory(*out, relocalized);

    // Relocalized frames against the ground truth under the map's alignment (not re-aligned).
    std::optional<double> reloc_rmse;
    std::vector<std::pair<Vector3, Vector3>> errors;  // aligned estimate, truth
    if (map_ate && !relocalized.empty()) {
      const std::vector<TimestampMatch> matches = associate(relocalized, truth, 0.02);
      double sum_sq = 0.0;
      for (const TimestampMatch& m : matches) {
        const Vector3 p = map_ate->alignment.apply(relocalized[m.estimate].pose.translation());
        const Vector3 q = truth[m.ground_truth].pose.translation();
        errors.emplace_back(p, q);
        sum_sq += (p - q).squaredNorm();
      }
      if (!matches.empty()) reloc_rmse = std::sqrt(sum_sq / static_cast<double>(matches.size()));
    }

    if (auto png = args.get("--plot")) {
      PlotInput plot;
      const Alignment alignment = map_ate ? map_ate->alignment : Alignment{};
      // In time order, so that relocalized frames between mapped ones show as dots and a run of
      // them (--split) as a line.
      struct Point {
        double timestamp;
        Vector3 position;
        int color;
      };
      std::vector<Point> points;
      for (const MapFrame& f : map->frames)
        if (map->keyframe_active(f.reference))
          points.push_back({f.timestamp, alignment.apply(map->frame_pose(f).translation()),
                            static_cast<int>(map->keyframes[f.reference].submap)});
      const int relocalized_color = static_cast<int>(map->graph.submap_count());
      for (const StampedPose& p : relocalized)
        points.push_back({p.timestamp, alignment.apply(p.pose.translation()), relocalized_color});
      std::stable_sort(points.begin(), points.end(),
                       [](const Point& a, const Point& b) { return a.timestamp < b.timestamp; });
      for (const Point& p : points) {
        plot.estimate.push_back(p.position);
        plot.submap.push_back(p.color);
      }
      for (const auto& [p, q] : errors) plot.loops.push_back({p, q, true});
      for (const StampedPose& p : truth) plot.ground_truth.push_back(p.pose.translation());
      plot.title = sequence.name() + " relocalized " + std::to_string(relocalized.size()) + "/" +
                   std::to_string(queried) + (reloc_rmse ? ", RMSE " + std::to_string(*reloc_rmse) : "") +
                   " (relocalized: \"submap " + std::to_string(relocalized_color) +
                   "\", black: error to the truth)";
      plot_trajectories(*png, plot);
    }
    if (auto html = args.get("--viewer")) {
      ViewerInput view = examples::run_viewer_input(*map, truth, map_ate ? &*map_ate : nullptr, sequence.name());
      const Alignment alignment = map_ate ? map_ate->alignment : Alignment{};
      for (const StampedPose& p : relocalized) view.queries.push_back(alignment.apply(p.pose));
      view.figures.push_back({"relocalized", std::to_string(relocalized.size()) + " of " + std::to_string(queried)});
      examples::write_run_viewer(*html, view, quiet);
    }

    const double percentage = queried > 0 ? 100.0 * static_cast<double>(relocalized.size()) / static_cast<double>(queried) : 0.0;
    std::ostringstream json;
    json.precision(6);
    json << "{\"dataset\":\"" << sequence.name() << "\",\"mode\":\""
         << (saved_map ? "map" : split ? "split" : "holdout") << "\",\"frames_built\":" << frames_built
         << ",\"map_keyframes\":" << map->keyframes.size() << ",\"map_submaps\":" << map->graph.submap_count()
         << ",\"frames_queried\":" << queried << ",\"frames_relocalized\":" << relocalized.size()
         << ",\"relocalized_percentage\":" << percentage
         << ",\"ms_per_image\":" << (queried > 0 ? 1000.0 * localize_seconds / static_cast<double>(queried) : 0.0);
    if (map_ate) json << ",\"map_ate_rmse\":" << map_ate->rmse;
    if (reloc_rmse) json << ",\"ate_rmse_relocalized\":" << *reloc_rmse;
    json << ",\"edge_scale\":\"" << (map->options.edge_scale == EdgeScale::unit ? "unit" : "propagated") << "\"}";
    if (!args.flag("--json")) {
      std::cout << "relocalized " << relocalized.size() << " of " << queried << " frames (" << percentage << "%)";
      if (reloc_rmse && map_ate) std::cout << ", RMSE " << *reloc_rmse << " on a map of RMSE " << map_ate->rmse;
      std::cout << '\n';
    }
    std::cout << json.str() << '\n';
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
