// The whole system on real sequences: the bundled TUM cabinet subset (always present) and the
// shared KITTI / rendered sequences (skipped when absent).
#include <doctest/doctest.h>

#include <memory>
#include <unordered_map>

#include "subslam/eval/ate.hpp"
#include "subslam/eval/orientation.hpp"
#include "subslam/io/sequence.hpp"
#include "subslam/place/default_vocabulary.hpp"
#include "subslam/system.hpp"
#include "support/data.hpp"
#include "support/vocabulary.hpp"

using namespace subslam;

namespace {

struct RunResult {
  std::vector<StampedFramePose> poses;
  SystemStatistics statistics;
  double merged_fraction = 0.0;
  std::optional<AteResult> ate;
  // The exported map's active keyframes: distinct landmarks, the features observing one, and
  // the landmarks that three keyframes or more observe.
  std::size_t map_landmarks = 0;
  std::size_t map_observations = 0;
  std::size_t landmarks_seen_thrice = 0;
};

/// Runs the frames of `sequence` (the first `max_frames`; with `drop_every` k > 0, all but every
/// k-th), ATE over the frames it was given.
RunResult run(const Sequence& sequence, SystemOptions options, std::size_t max_frames = 100000,
              std::size_t drop_every = 0, GridOrbDetector detector = GridOrbDetector()) {
  System<DefaultPolicies> slam(*sequence.camera(), options, BowPlaceRecognizer(test::default_vocabulary()),
                               std::move(detector));
  const std::size_t n = std::min(max_frames, sequence.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (drop_every > 0 && i % drop_every == drop_every - 1) continue;
    const FrameResult result = slam.process(sequence.load_gray(i), sequence.frames()[i].timestamp);
    REQUIRE(result.status != FrameStatus::invalid_input);
  }
  slam.finish();
  RunResult out;
  out.poses = slam.frame_poses();
  out.statistics = slam.statistics();
  out.merged_fraction = slam.merged_fraction();
  const Map map = slam.export_map();
  std::unordered_map<LandmarkId, std::size_t> seers;
  for (const Keyframe& kf : map.keyframes) {
    if (!map.graph.vertex(kf.vertex).active) continue;
    for (LandmarkId id : kf.landmarks)
      if (id != invalid_id<LandmarkId>) {
        ++seers[id];
        ++out.map_observations;
      }
  }
  out.map_landmarks = seers.size();
  for (const auto& [id, n] : seers) out.landmarks_seen_thrice += n >= 3 ? 1 : 0;
  std::vector<StampedPose> estimate;
  for (const StampedFramePose& p : out.poses)
    if (p.active) estimate.push_back({p.timestamp, p.pose});
  if (!sequence.ground_truth().empty() && estimate.size() >= 3)
    out.ate = compute_ate(estimate, sequence.ground_truth(), AlignmentKind::sim3);
  return out;
}

SystemOptions synchronous() {
  SystemOptions options;
  options.synchronous = true;
  return options;
}

}  // namespace

TEST_CASE("System: every frame of the bundled cabinet sequence gets a pose, deterministically") {
  const Sequence sequence =
      Sequence::open(DatasetKind::tum, test::repo_data("tum_fr3_cabinet_sub58"));
  const RunResult first = run(sequence, synchronous());
  CHECK(first.poses.size() == sequence.size());  // tracking percentage 100%
  CHECK(first.statistics.keyframes >= 2);
  CHECK(first.statistics.submaps >= 1);
  for (const StampedFramePose& p : first.poses) CHECK(p.pose.is_finite());

  const RunResult second = run(sequence, synchronous());
  REQUIRE(second.poses.size() == first.poses.size());
  bool identical = true;
  for (std::size_t i = 0; i < first.poses.size(); ++i)
    identical = identical && first.poses[i].pose.matrix() == second.poses[i].pose.matrix() &&
                first.poses[i].submap == second.poses[i].submap;
  CHECK(identical);
  CHECK(first.statistics.loops_accepted == second.statistics.loops_accepted);
}

TEST_CASE("System: the worker thread (free-time optimization) gives every frame a pose") {
  const Sequence sequence =
      Sequence::open(DatasetKind::tum, test::repo_data("tum_fr3_cabinet_sub58"));
  SystemOptions options;
  options.synchronous = false;
  const RunResult result = run(sequence, options);
  CHECK(result.poses.size() == sequence.size());
  for (const StampedFramePose& p : result.poses) CHECK(p.pose.is_finite());
}

TEST_CASE("System: bad input is refused with a status and changes nothing") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  SystemOptions options = synchronous();
  System<DefaultPolicies> slam(camera, options, BowPlaceRecognizer(test::default_vocabulary()));
  const Sequence sequence =
      Sequence::open(DatasetKind::tum, test::repo_data("tum_fr3_cabinet_sub58"));
  const cv::Mat good = sequence.load_gray(0);
  CHECK(slam.process(good, 1.0).status == FrameStatus::first_frame);

  const FrameResult empty = slam.process(cv::Mat(), 2.0);
  CHECK(empty.status == FrameStatus::invalid_input);
  CHECK(std::string(empty.message).find("empty") != std::string::npos);
  CHECK(slam.process(cv::Mat(240, 320, CV_8UC1, cv::Scalar(0)), 2.0).status ==
        FrameStatus::invalid_input);
  CHECK(slam.process(cv::Mat(480, 640, CV_16UC1, cv::Scalar(0)), 2.0).status ==
        FrameStatus::invalid_input);
  const FrameResult backwards = slam.process(good, 0.5);
  CHECK(backwards.status == FrameStatus::invalid_input);
  CHECK(std::string(backwards.message).find("timestamp") != std::string::npos);
  CHECK(slam.process(good, std::nan("")).status == FrameStatus::invalid_input);
  CHECK(slam.statistics().frames == 1);
  CHECK(slam.statistics().invalid_frames == 5);
  CHECK(slam.frame_poses().size() == 1);

  cv::Mat color;
  cv::cvtColor(sequence.load_gray(1), color, cv::COLOR_GRAY2BGR);
  CHECK(slam.process(color, 2.0).status != FrameStatus::invalid_input);
}

TEST_CASE("System: options are validated at construction") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  SystemOptions options;
  options.loop_candidates = 3;
  options.tracking_min_inliers = 4;
  CHECK_THROWS_WITH_AS(System<DefaultPolicies>(camera, options, BowPlaceRecognizer(test::default_vocabulary())),
                       doctest::Contains("tracking_min_inliers"), Error);
}

TEST_CASE("System: KITTI 07, first 160 frames (shared data)") {
  const auto path = test::shared_data("sequences/kitti_07_first160");
  if (!path) return;
  const Sequence sequence = Sequence::open(DatasetKind::kitti, *path);
  // The default, and the former keyframe rule that docs/system.md gives for driving data.
  for (const bool strict_on_two_view : {true, false}) {
    SystemOptions options = synchronous();
    options.keyframe_strict_on_two_view = strict_on_two_view;
    const RunResult result = run(sequence, options);
    CHECK(result.poses.size() == sequence.size());
    REQUIRE(result.ate.has_value());
    MESSAGE("KITTI 07/160 propagated, keyframe_strict_on_two_view " << strict_on_two_view << ": ATE "
            << result.ate->rmse << " m, keyframes " << result.statistics.keyframes << ", submaps "
            << result.statistics.submaps);
    // Measured 0.534 m with the default (44 keyframes) and 0.282 m with the former rule (31):
    // PnP on KITTI's few points per keyframe is below the strict s on most frames, and the
    // default makes keyframes of them (docs/benchmarks.md, "Keyframes while PnP thins out").
    CHECK(result.ate->rmse <= (strict_on_two_view ? 0.65 : 0.4));
    CHECK(result.statistics.submaps == 1);
    CHECK(result.merged_fraction == doctest::Approx(1.0));
  }
}

// With the detection pyramid built as the descriptors' (slightly different keypoints), KITTI
// keyframe 6 gets only 38 points: the next frames are tracked from it first by PnP, then too
// close for two views with too few points for PnP. Those frames once kept the keyframe's pose
// and a later one was lost to every keyframe (two submaps, 2.4 m); then the PnP-posed frame kept
// before became the keyframe that tracked on (0.76 m). A pair that neither parallax nor a turn
// explains is now not posed from two views at all: measured 0.076 m over these 40 frames
// (9.7 m of path).
TEST_CASE("System: KITTI 07 with other keypoints keeps one submap (shared data)") {
  const auto path = test::shared_data("sequences/kitti_07_first160");
  if (!path) return;
  const Sequence sequence = Sequence::open(DatasetKind::kitti, *path);
  GridOrbDetector::Options detector;
  detector.describe_per_level = true;
  const RunResult result = run(sequence, synchronous(), 40, 0, GridOrbDetector(detector));
  REQUIRE(result.ate.has_value());
  MESSAGE("KITTI 07/40, describe_per_level: ATE " << result.ate->rmse << " m, keyframes "
                                                  << result.statistics.keyframes << ", promoted "
                                                  << result.statistics.promoted_frames);
  CHECK(result.statistics.submaps == 1);
  CHECK(result.ate->rmse < 0.3);
}

// fr1_rpy starts with a fast hand-held turn: the first pairs' F puts most points behind a view
// (degenerate) while a rotation explains them, and later pairs neither parallax nor a turn
// explains. Each of the first five frames once began a submap of its own (60 frames: 5 submaps,
// 93 % tracked). Now the start is posed by the turn until a pair triangulates, and a frame no
// pair explains hands over to the last tracked one: measured 1 submap, every frame tracked,
// 6 frames promoted, orientation RMSE 1.54° (1.84° with the frames posed by a turn given a
// rotation interpolated between keyframes instead of their turn).
TEST_CASE("System: the fast turn at the start of TUM fr1_rpy is tracked in one submap (shared data)") {
  const auto path = test::shared_data("sequences/tum_fr1_rpy");
  if (!path) return;
  const Sequence sequence = Sequence::open(DatasetKind::tum, *path);
  const RunResult result = run(sequence, synchronous(), 60);
  REQUIRE(result.ate.has_value());
  std::vector<StampedPose> estimate;
  for (const StampedFramePose& p : result.poses) estimate.push_back({p.timestamp, p.pose});
  const OrientationError orientation = compute_orientation_error(
      estimate, sequence.ground_truth(), associate(estimate, sequence.ground_truth(), 0.02));
  MESSAGE("fr1_rpy/60: submaps " << result.statistics.submaps << ", promoted " << result.statistics.promoted_frames
                                 << ", ATE " << result.ate->rmse << " m, orientation RMSE " << orientation.rmse_deg
                                 << "°");
  CHECK(result.poses.size() == 60);
  CHECK(result.statistics.submaps == 1);
  CHECK(result.statistics.promoted_frames >= 1);
  CHECK(orientation.rmse_deg < 2.0);
}

TEST_CASE("System: rendered room, two laps (shared data)") {
  const auto path = test::shared_data("sequences/rendered_room_loop");
  if (!path) return;
  const Sequence sequence = Sequence::open(DatasetKind::tum, *path);
  const RunResult result = run(sequence, synchronous());
  CHECK(result.poses.size() == sequence.size());
  REQUIRE(result.ate.has_value());
  MESSAGE("rendered room: ATE " << result.ate->rmse << " m over " << result.ate->ground_truth_length
                                << " m, submaps " << result.statistics.submaps << ", loops "
                                << result.statistics.loops_accepted);
  // Measured 0.08% (0.0123 m over 14.65 m); 0.10% (0.015 m) with the final refinement's first
  // pass alone, 0.15% (0.022 m) without the final refinement, 0.65%
  // (0.095 m) with the former keyframe rule, which let no frame posed by PnP on fewer than the
  // strict s become a keyframe (docs/benchmarks.md, "Keyframes while PnP thins out"); 2.7%
  // without the local refinement.
  CHECK(result.ate->relative_rmse() < 0.002);
  CHECK(result.merged_fraction == doctest::Approx(1.0));
  // The final refinement is kept, its second pass finds landmarks by projection in the keyframes
  // that saw them without matching them (5939 observations measured), and the frames between
  // keyframes are posed again on its landmarks: orientation measured 0.28° (0.42° with the first
  // pass alone, 1.01° without the refinement, 0.55° with it but without posing the frames again;
  // docs/benchmarks.md, "Final refinement" and "Landmarks found by projection").
  CHECK(result.statistics.final_refinements == 1);
  CHECK(result.statistics.final_projected_observations > 2000);
  CHECK(result.statistics.final_reposed_frames > 50);
  std::vector<StampedPose> estimate;
  for (const StampedFramePose& p : result.poses) estimate.push_back({p.timestamp, p.pose});
  const OrientationError orientation = compute_orientation_error(
      estimate, sequence.ground_truth(), associate(estimate, sequence.ground_truth(), 0.01));
  MESSAGE("rendered room: orientation RMSE " << orientation.rmse_deg << "°, frames posed again "
                                             << result.statistics.final_reposed_frames << ", observations found by projection "
                                             << result.statistics.final_projected_observations);
  CHECK(orientation.rmse_deg < 0.4);
  // What the refinement found stays in the keyframes: a feature matched to a landmark across a
  // loop or by projection observes it in the exported map, and landmarks a loop joined are one.
  // Measured 26119 observations of 4707 landmarks (5.5 each), 4109 seen by three keyframes or
  // more; 19478 of 7497 (2.6), 2533, when the keyframes kept only the front-end's landmarks.
  MESSAGE("rendered room: map " << result.map_observations << " observations of " << result.map_landmarks
                                << " landmarks, " << result.landmarks_seen_thrice << " seen thrice or more");
  CHECK(result.statistics.final_fused_observations > 5000);
  CHECK(result.map_observations > 4 * result.map_landmarks);
  CHECK(result.landmarks_seen_thrice > 3500);
}

TEST_CASE("System: the rendered room at other frame rates keeps one scale around the loop") {
  const auto path = test::shared_data("sequences/rendered_room_loop");
  if (!path) return;
  const Sequence sequence = Sequence::open(DatasetKind::tum, *path);
  // Every 2nd frame (5 Hz): keyframes come at uneven times, so a pair that cannot measure its
  // scale must assume the speed, not the length, of the last edge. Every 5th frame dropped: lap 1
  // drifts in scale by about 1.4 and the loops of lap 2 must correct it, not be switched off.
  // Measured 0.12% and 0.11% (0.0175 m and 0.0163 m over 14.65 m; 0.63% and 0.79% before the
  // final refinement); 3.7% and 3.1% before the speed-based guess and the drift correction.
  for (const std::size_t drop_every : {std::size_t{2}, std::size_t{5}}) {
    CAPTURE(drop_every);
    const RunResult result = run(sequence, synchronous(), 100000, drop_every);
    REQUIRE(result.ate.has_value());
    MESSAGE("rendered room, one frame in " << drop_every << " dropped: ATE " << result.ate->rmse
                                       << " m, scale-drift corrections "
                                       << result.statistics.scale_drift_corrections);
    CHECK(result.ate->relative_rmse() < 0.01);
    CHECK(result.merged_fraction == doctest::Approx(1.0));
  }
}
