// The system on sequences rendered from the synthetic room, with exact ground truth.
#include <doctest/doctest.h>

#include <memory>

#include "subslam/eval/ate.hpp"
#include "subslam/place/default_vocabulary.hpp"
#include "subslam/sim.hpp"
#include "subslam/system.hpp"
#include "support/data.hpp"

using namespace subslam;

namespace {

struct SyntheticRun {
  std::vector<FrameResult> results;
  std::vector<StampedFramePose> poses;
  SystemStatistics statistics;
  double merged_fraction = 0.0;
  AteResult ate;
};

SyntheticRun run_synthetic(const sim::Sequence& sequence) {
  const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
  const sim::Renderer renderer(sim::make_room());
  static const auto vocabulary = std::make_shared<const Vocabulary>(
      Vocabulary::load(test::repo_data("vocabulary/orb_k10_l5.ssvoc")));
  SystemOptions options;
  options.synchronous = true;
  System<DefaultPolicies> slam(camera, options, BowPlaceRecognizer(vocabulary));
  SyntheticRun run;
  std::vector<StampedPose> truth;
  for (int i = 0; i < static_cast<int>(sequence.poses.size()); ++i) {
    const SE3& pose = sequence.poses[static_cast<std::size_t>(i)];
    run.results.push_back(slam.process(renderer.render(pose, camera, sequence.options_for(i)),
                                       sequence.timestamp(i)));
    truth.push_back({sequence.timestamp(i), pose});
  }
  slam.finish();
  run.poses = slam.frame_poses();
  run.statistics = slam.statistics();
  run.merged_fraction = slam.merged_fraction();
  std::vector<StampedPose> estimate;
  for (const StampedFramePose& p : run.poses)
    if (p.active) estimate.push_back({p.timestamp, p.pose});
  run.ate = compute_ate(estimate, truth, AlignmentKind::sim3);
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
