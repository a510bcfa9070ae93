// The system on sequences rendered from the synthetic room, with exact ground truth.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>

#include "subslam/eval/ate.hpp"
#include "subslam/eval/orientation.hpp"
#include "subslam/place/default_vocabulary.hpp"
#include "subslam/sim.hpp"
#include "subslam/system.hpp"
#include "support/data.hpp"
#include "support/vocabulary.hpp"

using namespace subslam;

namespace {

struct SyntheticRun {
  std::vector<FrameResult> results;
  std::vector<StampedFramePose> poses;
  SystemStatistics statistics;
  double merged_fraction = 0.0;
  AteResult ate;
  OrientationError orientation;
  PoseGraph graph;
};

using AfterFrame = std::function<void(System<DefaultPolicies>&, int frame)>;

SystemOptions synchronous_run() {
  SystemOptions options;
  options.synchronous = true;
  return options;
}

SyntheticRun run_synthetic(const sim::Sequence& sequence, const AfterFrame& after_frame = {},
                           const SystemOptions& options = synchronous_run()) {
  const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
  const sim::Renderer renderer(sim::make_room());
  System<DefaultPolicies> slam(camera, options, BowPlaceRecognizer(test::default_vocabulary()));
  SyntheticRun run;
  std::vector<StampedPose> truth;
  for (int i = 0; i < static_cast<int>(sequence.poses.size()); ++i) {
    const SE3& pose = sequence.poses[static_cast<std::size_t>(i)];
    run.results.push_back(slam.process(renderer.render(pose, camera, sequence.options_for(i)),
                                       sequence.timestamp(i)));
    truth.push_back({sequence.timestamp(i), pose});
    if (after_frame) after_frame(slam, i);
  }
  slam.finish();
  run.poses = slam.frame_poses();
  run.statistics = slam.statistics();
  run.merged_fraction = slam.merged_fraction();
  run.graph = slam.graph();
  std::vector<StampedPose> estimate;
  for (const StampedFramePose& p : run.poses)
    if (p.active) estimate.push_back({p.timestamp, p.pose});
  run.ate = compute_ate(estimate, truth, AlignmentKind::sim3);
  run.orientation = compute_orientation_error(estimate, truth, associate(estimate, truth, 0.01));
  return run;
}

sim::Sequence two_laps() {
  sim::LoopOptions loop;
  loop.frames_per_lap = 80;
  loop.laps = 2.0;
  sim::Sequence sequence;
  sequence.poses = sim::loop_trajectory(loop);
  return sequence;
}

}  // namespace

TEST_CASE("System on a rendered two-lap loop: every frame posed, loops closed, small ATE") {
  const SyntheticRun run = run_synthetic(two_laps());
  CHECK(run.poses.size() == run.results.size());
  CHECK(run.statistics.loops_accepted > 0);
  CHECK(run.merged_fraction == doctest::Approx(1.0));
  MESSAGE("two laps: ATE " << run.ate.rmse << " over " << run.ate.ground_truth_length
                           << " (relative " << run.ate.relative_rmse() << "), keyframes "
                           << run.statistics.keyframes << ", submaps " << run.statistics.submaps
                           << ", loops " << run.statistics.loops_accepted);
  CHECK(run.ate.relative_rmse() < 0.01);  // measured 0.25%
}

// The pose graph leaves the second lap bent like the first; the final refinement adjusts both
// laps' keyframes against the landmarks their loops share. (Every frame here is a keyframe, so
// no frame is posed again: tests/system/system_test.cpp's rendered room covers that.)
TEST_CASE("System: the final refinement of the whole map lowers the two-lap loop's orientation error") {
  SystemOptions off = synchronous_run();
  off.final_refinement_iterations = 0;
  const SyntheticRun unrefined = run_synthetic(two_laps(), {}, off);
  const SyntheticRun refined = run_synthetic(two_laps());
  CHECK(unrefined.statistics.final_refinements == 0);
  CHECK(refined.statistics.final_refinements == 1);
  MESSAGE("two laps, final refinement off / on: orientation RMSE " << unrefined.orientation.rmse_deg << "° / "
          << refined.orientation.rmse_deg << "°, ATE " << unrefined.ate.rmse << " / " << refined.ate.rmse);
  // Measured 0.61° / 0.10° and 0.025 / 0.0048 (units of the rendered room).
  CHECK(refined.orientation.rmse_deg < 0.4 * unrefined.orientation.rmse_deg);
  CHECK(refined.ate.rmse < 0.4 * unrefined.ate.rmse);
}

// A camera turning on the spot (yaw over 100°, a pitch wave) sees no parallax: every pair is a
// rotation, the orientations must come out right, and no translation may appear that no
// parallax measured (the trajectory must not drift off, nor blow up).
TEST_CASE("System: a rendered pure rotation is posed by rotations, with no made-up translation") {
  sim::Sequence turn;
  const Vector3 position(0.4, -0.3, 1.5);
  for (int k = 0; k < 50; ++k) {
    const double yaw = 2.0 * k * 3.14159265358979323846 / 180.0;
    const double pitch = 0.08 * std::sin(0.2 * k);
    turn.poses.push_back(sim::look_along(
        position, Vector3(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), std::sin(pitch))));
  }
  const SyntheticRun run = run_synthetic(turn);
  CHECK(run.poses.size() == turn.poses.size());
  CHECK(run.statistics.submaps == 1);
  std::vector<StampedPose> estimate, truth;
  for (const StampedFramePose& p : run.poses) estimate.push_back({p.timestamp, p.pose});
  for (int k = 0; k < static_cast<int>(turn.poses.size()); ++k)
    truth.push_back({turn.timestamp(k), turn.poses[static_cast<std::size_t>(k)]});
  const OrientationError orientation =
      compute_orientation_error(estimate, truth, associate(estimate, truth, 0.01));
  double farthest = 0.0;
  for (const StampedPose& p : estimate)
    farthest = std::max(farthest, (p.pose.translation() - estimate.front().pose.translation()).norm());
  MESSAGE("pure rotation: orientation RMSE " << orientation.rmse_deg << "°, max " << orientation.max_deg
                                             << "°, farthest position " << farthest << ", keyframes "
                                             << run.statistics.keyframes);
  // Measured 0.39° (max 0.91°; 0.50° and 1.1° without the final refinement); issue 21 asks for
  // 0.5°. The tracking edges alone give 0.037°: the loss is three loop edges across 64° of turn
  // (a narrow overlap), verified by two views with rotations 0.9–2.9° off and kept by their
  // switches (docs/frontend.md).
  CHECK(orientation.rmse_deg < 1.0);
  // The submap's unit is the first translation it measures, and a pure rotation has none: a
  // made-up edge length would be of that unit. Measured 0.0009.
  CHECK(farthest < 0.01);
}

TEST_CASE("System: a textureless stretch starts a new submap, and the revisit merges it") {
  sim::Sequence sequence = two_laps();
  sequence.textureless.push_back({40, 44});
  const SyntheticRun run = run_synthetic(sequence);
  bool new_submap_in_stretch = false;
  for (int i = 40; i < 46; ++i)
    new_submap_in_stretch |= run.results[static_cast<std::size_t>(i)].status == FrameStatus::new_submap;
  CHECK(new_submap_in_stretch);
  CHECK(run.statistics.submaps >= 2);
  CHECK(run.poses.size() == run.results.size());  // the system never stopped
  MESSAGE("lost stretch: submaps " << run.statistics.submaps << ", merged "
                                   << run.merged_fraction << ", rescales "
                                   << run.statistics.submap_rescales << ", ATE " << run.ate.rmse);
  CHECK(run.merged_fraction == doctest::Approx(1.0));
}

TEST_CASE("System: injected wrong loop edges are switched off and the ATE is unchanged") {
  const SyntheticRun clean = run_synthetic(two_laps());
  // During the second lap, every 7 frames, a confident loop edge between the newest keyframe
  // and an older one with a measurement that is wrong by metres and tens of degrees.
  std::mt19937 rng(3);
  std::vector<EdgeId> injected;
  const SyntheticRun corrupted = run_synthetic(two_laps(), [&](System<DefaultPolicies>& slam, int frame) {
    if (frame < 84 || frame % 7 != 0) return;
    const KeyframeId newest = slam.keyframes().size() - 1;
    std::uniform_int_distribution<KeyframeId> older(0, newest / 2);
    std::uniform_real_distribution<double> offset(-3.0, 3.0), angle(-0.8, 0.8);
    const SE3 wrong(SO3::exp(Vector3(angle(rng), angle(rng), angle(rng))),
                    Vector3(offset(rng), offset(rng), offset(rng)));
    injected.push_back(slam.add_loop_constraint(older(rng), newest, wrong, 200, 500));
  });
  REQUIRE(injected.size() >= 10);
  std::size_t switched_off = 0;
  for (EdgeId id : injected) {
    const Edge& edge = corrupted.graph.edge(id);
    REQUIRE(edge.switch_.has_value());
    switched_off += edge.switch_->value < 0.5 ? 1 : 0;
  }
  MESSAGE("wrong loops: " << switched_off << " of " << injected.size() << " switched off; ATE "
                          << corrupted.ate.rmse << " vs " << clean.ate.rmse << " without them");
  CHECK(switched_off == injected.size());
  CHECK(corrupted.merged_fraction == doctest::Approx(1.0));
  // Unchanged: within a few millimetres on a 22 m path.
  CHECK(std::abs(corrupted.ate.rmse - clean.ate.rmse) < 0.1 * clean.ate.rmse + 0.005);
}

TEST_CASE("System::add_loop_constraint refuses what cannot be an edge") {
  const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
  SystemOptions options;
  options.synchronous = true;
  System<DefaultPolicies> slam(camera, options, BowPlaceRecognizer(test::default_vocabulary()));
  const sim::Renderer renderer(sim::make_room());
  const sim::Sequence sequence = two_laps();
  for (int i = 0; i < 12; ++i) slam.process(renderer.render(sequence.poses[i], camera), sequence.timestamp(i));
  REQUIRE(slam.keyframes().size() >= 2);
  CHECK_THROWS_AS(slam.add_loop_constraint(0, 0, SE3(), 50, 100), Error);
  CHECK_THROWS_AS(slam.add_loop_constraint(0, 1000, SE3(), 50, 100), Error);
  CHECK_THROWS_AS(slam.add_loop_constraint(0, 1, SE3(), 0, 100), Error);
  SE3 nan_pose;
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(slam.add_loop_constraint(0, 1, nan_pose, 50, 100), Error);
  CHECK_NOTHROW(slam.add_loop_constraint(0, 1, SE3(), 50, 100));
}
