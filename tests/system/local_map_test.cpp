#include "subslam/system/local_map.hpp"

#include <doctest/doctest.h>

#include <limits>
#include <vector>

using namespace subslam;

namespace {

Keyframe keyframe(KeyframeId id, std::size_t features) {
  Keyframe kf;
  kf.id = id;
  kf.features.descriptors.create(static_cast<int>(features), 32, CV_8UC1);
  for (std::size_t f = 0; f < features; ++f)
    kf.features.descriptors.row(static_cast<int>(f)).setTo(cv::Scalar(static_cast<double>(10 * id + f)));
  kf.points.assign(features, Vector3::Constant(std::numeric_limits<double>::quiet_NaN()));
  kf.landmarks.assign(features, invalid_id<LandmarkId>);
  return kf;
}

}  // namespace

TEST_CASE("build_local_map holds each landmark once, from its newest keyframe with a point") {
  // Three keyframes (newest first); landmark 7 is seen by all, 8 by the newest without a point
  // and by the oldest with one, 9 by the middle one only, 10 by nobody with a point.
  Keyframe newest = keyframe(5, 3), middle = keyframe(4, 3), oldest = keyframe(3, 3);
  newest.landmarks = {7, 8, 10};
  newest.points[0] = Vector3(0.0, 0.0, 2.0);
  middle.landmarks = {9, 7, invalid_id<LandmarkId>};
  middle.points[0] = Vector3(1.0, 0.0, 4.0);
  middle.points[1] = Vector3(5.0, 5.0, 5.0);  // a stale copy of 7: the newest one wins
  oldest.landmarks = {8, invalid_id<LandmarkId>, 7};
  oldest.points[0] = Vector3(0.0, 1.0, 3.0);
  oldest.points[2] = Vector3(9.0, 9.0, 9.0);
  const std::vector<const Keyframe*> keyframes{&newest, &middle, &oldest};
  const std::vector<SE3> poses{SE3(SO3(), Vector3(1.0, 0.0, 0.0)), SE3(SO3(), Vector3(0.0, 2.0, 0.0)),
                               SE3(SO3::exp(Vector3(0.0, 0.0, 1.5707963267948966)), Vector3::Zero())};
  LocalMap map;
  std::unordered_map<LandmarkId, std::size_t> index;
  build_local_map(keyframes, poses, map, index);

  REQUIRE(map.size() == 3);
  REQUIRE(index.count(7) == 1);
  REQUIRE(index.count(8) == 1);
  REQUIRE(index.count(9) == 1);
  CHECK(index.count(10) == 0);
  const std::size_t l7 = index.at(7), l8 = index.at(8), l9 = index.at(9);
  CHECK(map.ids[l7] == 7);
  CHECK((map.positions[l7] - Vector3(1.0, 0.0, 2.0)).norm() < 1e-12);
  CHECK(map.views[l7] == 3);
  CHECK(map.source_keyframe[l7] == 5);
  CHECK(map.descriptors.at<std::uint8_t>(static_cast<int>(l7), 0) == 50);
  // 8: from the oldest keyframe (the newest has no point), turned by its pose.
  CHECK((map.positions[l8] - Vector3(-1.0, 0.0, 3.0)).norm() < 1e-12);
  CHECK(map.views[l8] == 2);
  CHECK(map.source_keyframe[l8] == 3);
  CHECK(map.descriptors.at<std::uint8_t>(static_cast<int>(l8), 0) == 30);
  CHECK((map.positions[l9] - Vector3(1.0, 2.0, 4.0)).norm() < 1e-12);
  CHECK(map.views[l9] == 1);
}

TEST_CASE("build_local_map of keyframes without points is empty") {
  Keyframe a = keyframe(0, 4), b = keyframe(1, 0);
  a.landmarks = {1, 2, 3, 4};
  const std::vector<const Keyframe*> keyframes{&b, &a};
  const std::vector<SE3> poses(2);
  LocalMap map;
  std::unordered_map<LandmarkId, std::size_t> index;
  build_local_map(keyframes, poses, map, index);
  CHECK(map.size() == 0);
  CHECK(map.descriptors.empty());
}

TEST_CASE("LandmarkTally: rarely found only once it was expected often enough") {
  LandmarkTally tally;
  tally.visible = 7;
  tally.found = 0;
  CHECK_FALSE(tally.rarely_found(8, 0.25));
  tally.visible = 8;
  CHECK(tally.rarely_found(8, 0.25));
  tally.found = 2;
  CHECK_FALSE(tally.rarely_found(8, 0.25));
}
