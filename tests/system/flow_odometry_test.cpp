// Optical-flow odometry: rendered sequences with exact ground truth, a lost stretch, bad input,
// and the TUM fr3 cabinet (skipped when the shared data is absent).
#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <vector>

#include "subslam/eval/ate.hpp"
#include "subslam/io/sequence.hpp"
#include "subslam/sim.hpp"
#include "subslam/system/flow_odometry.hpp"
#include "support/data.hpp"

using namespace subslam;

namespace flow_odometry_test {

/// ATE (Sim3) of each segment with at least `min_frames` posed frames, keyed by segment.
std::map<std::size_t, AteResult> segment_ate(const FlowOdometry& vo, std::span<const StampedPose> truth,
                                             std::size_t min_frames) {
  std::map<std::size_t, AteResult> out;
  for (const FlowSegment& segment : vo.segments()) {
    if (segment.frames.size() < min_frames) continue;
    std::vector<StampedPose> estimate;
    for (const std::size_t k : segment.frames) estimate.push_back({truth[k].timestamp, vo.pose(k)});
    out[segment.id] = compute_ate(estimate, truth, AlignmentKind::sim3);
  }
  return out;
}

/// Views along part of an outward-looking ellipse in the rendered room (0.11 m, 3.6° a frame).
std::vector<SE3> arc(double laps) {
  sim::LoopOptions loop;
  loop.frames_per_lap = 100;
  loop.laps = laps;
  return sim::loop_trajectory(loop);
}

std::vector<StampedPose> stamped(const std::vector<SE3>& poses) {
  std::vector<StampedPose> out;
  for (std::size_t k = 0; k < poses.size(); ++k) out.push_back({0.1 * static_cast<double>(k), poses[k]});
  return out;
}

}  // namespace flow_odometry_test

using namespace flow_odometry_test;

TEST_CASE("FlowOdometry: a rendered arc is posed in one segment within 1% of its length") {
  const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
  const sim::Renderer renderer(sim::make_room());
  const std::vector<SE3> poses = arc(0.4);
  const std::vector<StampedPose> truth = stamped(poses);
  FlowOdometry vo(camera);
  std::size_t tracked = 0;
  for (const SE3& pose : poses) {
    const FlowFrameResult r = vo.process(renderer.render(pose, camera));
    tracked += r.status == FlowFrameStatus::tracked ? 1 : 0;
    CHECK(r.status != FlowFrameStatus::lost);
  }
  const auto ate = segment_ate(vo, truth, 4);
  REQUIRE(ate.size() == 1);
  const AteResult& r = ate.begin()->second;
  MESSAGE("rendered arc: " << tracked << " of " << poses.size() << " frames tracked by PnP, "
          << r.count << " posed, ATE " << r.rmse << " m over " << r.ground_truth_length << " m");
  CHECK(r.count == poses.size());
  CHECK(r.rmse < 0.01 * r.ground_truth_length);
  // Relative rotations, which the Sim(3) alignment cannot hide.
  double worst_deg = 0.0;
  for (std::size_t k = 1; k < poses.size(); ++k) {
    const SE3 estimated = vo.pose(k - 1).inverse() * vo.pose(k);
    const SE3 expected = poses[k - 1].inverse() * poses[k];
    worst_deg = std::max(worst_deg, (estimated.so3().inverse() * expected.so3()).log().norm() * 180.0 / 3.14159265358979323846);
  }
  MESSAGE("worst relative rotation error " << worst_deg << " deg");
  CHECK(worst_deg < 0.3);
}

TEST_CASE("FlowOdometry: where PnP is refused, the flow to the previous frame and the points pose the frame") {
  const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
  const sim::Renderer renderer(sim::make_room());
  const std::vector<SE3> poses = arc(0.3);
  const std::vector<StampedPose> truth = stamped(poses);
  FlowOdometryOptions options;
  options.pnp_min_inliers = 100000;  // no frame has that many points: every step is the fallback's
  auto run = [&](bool fallback, std::size_t& recovered, std::size_t& lost) {
    options.two_view_fallback = fallback;
    FlowOdometry vo(camera, options);
    recovered = lost = 0;
    for (const SE3& pose : poses) {
      const FlowFrameStatus status = vo.process(renderer.render(pose, camera)).status;
      recovered += status == FlowFrameStatus::recovered;
      lost += status == FlowFrameStatus::lost;
    }
    return segment_ate(vo, truth, 4);
  };
  std::size_t recovered = 0, lost = 0;
  const auto ate = run(true, recovered, lost);
  std::size_t recovered_without = 0, lost_without = 0;
  run(false, recovered_without, lost_without);
  MESSAGE("fallback only: " << recovered << " of " << poses.size() << " frames recovered, " << lost << " lost ("
                            << lost_without << " without the fallback)");
  // The room's walls are planes: where two essential matrices fit the flow and the points
  // disagree with the one RANSAC found, the frame is refused rather than posed wrong.
  CHECK(2 * recovered >= poses.size());
  CHECK(recovered_without == 0);
  CHECK(lost < lost_without);
  REQUIRE(!ate.empty());
  for (const auto& [segment, r] : ate) {
    MESSAGE("segment " << segment << ": " << r.count << " frames, ATE " << r.rmse << " m over " << r.ground_truth_length << " m");
    CHECK(r.rmse < 0.01 * r.ground_truth_length);
  }
}

TEST_CASE("FlowOdometry: textureless frames lose the track, and a new segment starts after them") {
  const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
  const sim::Renderer renderer(sim::make_room());
  const std::vector<SE3> poses = arc(0.45);
  FlowOdometry vo(camera);
  std::vector<FlowFrameResult> results;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    sim::RenderOptions options;
    options.textureless = k >= 15 && k < 18;
    results.push_back(vo.process(renderer.render(poses[k], camera, options)));
  }
  // Each textureless frame, and the first textured one after them (nothing tracked into it),
  // is lost: the origin of a new segment, never a pose made up from the old one.
  for (std::size_t k = 15; k <= 18; ++k) {
    CHECK(results[k].status == FlowFrameStatus::lost);
    CHECK(results[k].segment == k - 14);
  }
  const auto ate = segment_ate(vo, stamped(poses), 8);
  REQUIRE(ate.size() == 2);
  CHECK(ate.begin()->first == 0);
  CHECK(ate.rbegin()->first == 4);
  CHECK(ate.rbegin()->second.count == poses.size() - 18);
  for (const auto& [segment, r] : ate) {
    MESSAGE("segment " << segment << ": " << r.count << " frames, ATE " << r.rmse << " m over "
                       << r.ground_truth_length << " m");
    CHECK(r.rmse < 0.01 * r.ground_truth_length);
  }
  CHECK(results.back().status == FlowFrameStatus::tracked);
}

TEST_CASE("FlowOdometry: bad input and bad options give clear errors") {
  const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
  FlowOdometry vo(camera);
  CHECK_THROWS_WITH_AS(vo.process(cv::Mat()), doctest::Contains("empty image"), Error);
  CHECK_THROWS_WITH_AS(vo.process(cv::Mat(240, 320, CV_8UC1, cv::Scalar(0))), doctest::Contains("320x240"), Error);
  CHECK_THROWS_WITH_AS(vo.process(cv::Mat(480, 640, CV_16UC1, cv::Scalar(0))), doctest::Contains("8-bit"), Error);
  CHECK(vo.frame_count() == 0);
  FlowOdometryOptions options;
  options.flow_window = 20;
  CHECK_THROWS_WITH_AS(FlowOdometry(camera, options), doctest::Contains("flow_window"), Error);
  options = {};
  options.window = 1;
  CHECK_THROWS_WITH_AS(FlowOdometry(camera, options), doctest::Contains("window"), Error);
  // A black frame is a first frame with no tracks, then a loss: never a made-up pose.
  const FlowFrameResult first = vo.process(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)));
  CHECK(first.status == FlowFrameStatus::first_frame);
  CHECK(first.tracks == 0);
  const FlowFrameResult second = vo.process(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)));
  CHECK(second.status == FlowFrameStatus::lost);
}

TEST_CASE("FlowOdometry: the TUM fr3 cabinet is posed, most of it in one segment") {
  const auto folder = test::shared_data("sequences/tum_fr3_cabinet_sub58");
  if (!folder) return;
  const Sequence sequence = Sequence::open(DatasetKind::tum, *folder);
  REQUIRE(sequence.size() == 58);
  const Camera camera(535.4, 539.2, 320.1, 247.6, 640, 480);  // fr3, as examples/config/tum_fr3.yaml
  FlowOdometry vo(camera);
  std::size_t recovered = 0;
  for (std::size_t k = 0; k < sequence.size(); ++k)
    recovered += vo.process(sequence.load_gray(k)).status == FlowFrameStatus::recovered ? 1 : 0;
  const std::vector<FlowSegment> segments = vo.segments();
  const FlowSegment& longest = *std::max_element(segments.begin(), segments.end(), [](const auto& a, const auto& b) {
    return a.frames.size() < b.frames.size();
  });
  std::size_t posed = 0;
  for (const FlowSegment& segment : segments) posed += segment.frames.size();
  std::vector<StampedPose> estimate;
  for (const std::size_t k : longest.frames) estimate.push_back({sequence.frames()[k].timestamp, vo.pose(k)});
  const AteResult all = compute_ate(estimate, sequence.ground_truth(), AlignmentKind::sim3);
  MESSAGE("cabinet: " << posed << " of 58 frames posed in " << segments.size() << " segments, the longest " << all.count << " frames ("
                      << recovered << " posed by the two-view fallback), ATE " << all.rmse << " m over "
                      << all.ground_truth_length << " m");
  // The descriptor front-end poses single pairs only (docs/system.md). The frames after the
  // longest segment see a bare box on a white floor, where the flow's steps are off by degrees.
  CHECK(posed >= 55);
  CHECK(all.count >= 38);
  CHECK(all.rmse < 0.04 * all.ground_truth_length);
}

TEST_CASE("FlowOdometry: on KITTI 07 the frames before the initializing one are adjusted with it") {
  // Driving forward, the essential matrix reaches its parallax only about 30 frames after the
  // segment's first frame, and few of that frame's tracks are left to triangulate: the frames
  // between, posed by PnP on those few points, were off by up to 0.8° a step and their step
  // lengths by a factor of 4 until the start adjusted all of them.
  const auto folder = test::shared_data("sequences/kitti_07_first160");
  if (!folder) return;
  const Sequence sequence = Sequence::open(DatasetKind::kitti, *folder);
  REQUIRE(sequence.camera());
  FlowOdometry vo(*sequence.camera());
  std::size_t initialized_at = 0;
  for (std::size_t k = 0; k < 40 && initialized_at == 0; ++k)
    if (vo.process(sequence.load_gray(k)).status == FlowFrameStatus::initialized) initialized_at = k;
  REQUIRE(initialized_at > 10);  // otherwise this case does not test what it says
  const std::span<const StampedPose> truth = sequence.ground_truth();
  std::vector<double> ratios;
  double worst_rotation_deg = 0.0;
  for (std::size_t k = 1; k <= initialized_at; ++k) {
    REQUIRE(vo.posed(k - 1));
    REQUIRE(vo.posed(k));
    const SE3 step = vo.pose(k - 1).inverse() * vo.pose(k);
    const SE3 true_step = truth[k - 1].pose.inverse() * truth[k].pose;
    worst_rotation_deg = std::max(worst_rotation_deg, (step.so3().inverse() * true_step.so3()).log().norm() * 180.0 / 3.14159265358979);
    ratios.push_back(step.translation().norm() / true_step.translation().norm());
  }
  const auto [low, high] = std::minmax_element(ratios.begin(), ratios.end());
  MESSAGE("KITTI 07: initialized at frame " << initialized_at << ", worst step rotation error " << worst_rotation_deg
                                            << "°, step length over the truth's from " << *low << " to " << *high);
  CHECK(worst_rotation_deg < 0.3);
  CHECK(*high < 1.5 * *low);  // one scale for the whole start
}
