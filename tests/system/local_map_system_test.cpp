// The local map on a rendered sequence: landmarks that stay in view are one landmark across the
// keyframes that see them, and their observations are of one point of the scene.
#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <set>
#include <vector>

#include "subslam/place/default_vocabulary.hpp"
#include "subslam/sim.hpp"
#include "subslam/system.hpp"
#include "support/vocabulary.hpp"

using namespace subslam;

TEST_CASE("System: a landmark re-observed over 20 frames is one landmark, its observations one point") {
  const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
  const sim::Renderer renderer(sim::make_room());
  sim::LoopOptions loop;
  loop.frames_per_lap = 240;  // 1.5° of turn per frame
  loop.laps = 0.25;
  sim::Sequence sequence;
  sequence.poses = sim::loop_trajectory(loop);
  SystemOptions options;
  options.synchronous = true;
  options.local_map_keyframes = 10;
  System<DefaultPolicies> slam(camera, options, BowPlaceRecognizer(test::default_vocabulary()));
  for (int i = 0; i < static_cast<int>(sequence.poses.size()); ++i)
    slam.process(renderer.render(sequence.poses[static_cast<std::size_t>(i)], camera), sequence.timestamp(i));
  slam.finish();
  const std::vector<Keyframe> keyframes = slam.keyframes();

  struct Observation {
    FrameId frame;
    Vector2 normalized;
  };
  std::map<LandmarkId, std::vector<Observation>> observations;
  for (const Keyframe& kf : keyframes) {
    std::set<LandmarkId> seen;
    for (std::size_t f = 0; f < kf.landmarks.size(); ++f) {
      if (kf.landmarks[f] == invalid_id<LandmarkId>) continue;
      CHECK_MESSAGE(seen.insert(kf.landmarks[f]).second, "keyframe ", kf.id, " sees landmark ",
                    kf.landmarks[f], " twice");
      observations[kf.landmarks[f]].push_back({kf.frame, kf.features.normalized[f]});
    }
  }

  // Landmarks whose keyframes span 20 frames or more, triangulated from the true poses: every
  // observation must lie on the point the others agree on.
  std::size_t long_lived = 0, consistent = 0;
  for (const auto& [id, seen] : observations) {
    const auto [first, last] = std::minmax_element(
        seen.begin(), seen.end(), [](const Observation& a, const Observation& b) { return a.frame < b.frame; });
    if (last->frame - first->frame < 20) continue;
    ++long_lived;
    Matrix3 a = Matrix3::Zero();
    Vector3 b = Vector3::Zero();
    for (const Observation& o : seen) {
      const SE3& pose = sequence.poses[o.frame];
      const Vector3 direction = (pose.so3() * Vector3(o.normalized.x(), o.normalized.y(), 1.0)).normalized();
      const Matrix3 project = Matrix3::Identity() - direction * direction.transpose();
      a += project;
      b += project * pose.translation();
    }
    const Vector3 point = a.ldlt().solve(b);
    double worst_px = 0.0;
    for (const Observation& o : seen) {
      const Vector3 in_camera = sequence.poses[o.frame].inverse() * point;
      worst_px = std::max(worst_px, in_camera.z() > 0.0
                                        ? 400.0 * (in_camera.head<2>() / in_camera.z() - o.normalized).norm()
                                        : 1e9);
    }
    consistent += worst_px < 3.0 ? 1 : 0;
  }
  MESSAGE("landmarks over 20+ frames: " << long_lived << ", of one point (within 3 px) " << consistent
                                        << "; keyframes " << keyframes.size());
  CHECK(long_lived >= 20);
  CHECK(consistent >= long_lived * 95 / 100);
}
