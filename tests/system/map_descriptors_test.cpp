// Map files keep each keyframe's descriptor type (binary of any width, or real) and refuse maps
// whose keyframes disagree, or whose descriptors are not those a detector makes.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "subslam/io/sequence.hpp"
#include "subslam/system.hpp"
#include "support/data.hpp"
#include "support/vocabulary.hpp"

using namespace subslam;

namespace {

const Map& orb_map() {
  static const Map map = [] {
    const auto vocabulary = test::default_vocabulary();
    const Sequence s = Sequence::open(DatasetKind::tum, test::repo_data("tum_fr3_cabinet_sub58"));
    SystemOptions options;
    options.synchronous = true;
    System<DefaultPolicies> slam(*s.camera(), options, BowPlaceRecognizer(vocabulary));
    for (std::size_t i = 0; i < 8; ++i) slam.process(s.load_gray(i), s.frames()[i].timestamp);
    slam.finish();
    return slam.export_map();
  }();
  return map;
}

/// The map with every keyframe's descriptors replaced by `make(old descriptors)`.
template <class Make>
Map with_descriptors(Make make) {
  Map map = orb_map();
  map.vocabulary_checksum = 0;
  for (Keyframe& kf : map.keyframes)
    if (!kf.features.empty()) kf.features.descriptors = make(kf.features.descriptors);
  return map;
}

Map round_trip(const Map& map) {
  const std::vector<std::uint8_t> bytes = serialize_map(map);
  return load_map_from_bytes(std::as_bytes(std::span(bytes)), "test.map");
}

void check_same_descriptors(const Map& a, const Map& b) {
  REQUIRE(a.keyframes.size() == b.keyframes.size());
  for (std::size_t i = 0; i < a.keyframes.size(); ++i) {
    const cv::Mat& x = a.keyframes[i].features.descriptors;
    const cv::Mat& y = b.keyframes[i].features.descriptors;
    REQUIRE(x.type() == y.type());
    REQUIRE(x.size() == y.size());
    CHECK(cv::norm(x, y, cv::NORM_INF) == 0.0);
  }
}

}  // namespace

TEST_CASE("Map files round-trip binary descriptors of any width and real descriptors") {
  const Map& orb = orb_map();
  REQUIRE(orb.descriptor_type() == DescriptorType{DescriptorKind::binary, 32});
  check_same_descriptors(orb, round_trip(orb));

  const Map brisk = with_descriptors([](const cv::Mat& d) {  // 64 bytes: two ORB rows side by side
    cv::Mat out;
    cv::hconcat(d, ~d, out);
    return out;
  });
  REQUIRE(brisk.descriptor_type() == DescriptorType{DescriptorKind::binary, 64});
  check_same_descriptors(brisk, round_trip(brisk));

  const Map akaze = with_descriptors([](const cv::Mat& d) {  // 61 bytes (AKAZE's MLDB)
    cv::Mat out;
    cv::hconcat(d, ~d, out);
    return cv::Mat(out.colRange(0, 61).clone());
  });
  check_same_descriptors(akaze, round_trip(akaze));

  const Map sift = with_descriptors([](const cv::Mat& d) {
    cv::Mat out;
    cv::hconcat(std::vector<cv::Mat>{d, d, d, d}, out);
    out.convertTo(out, CV_32F, 0.5, -0.25);
    return out;
  });
  REQUIRE(sift.descriptor_type() == DescriptorType{DescriptorKind::real, 128});
  const Map loaded = round_trip(sift);
  CHECK(loaded.descriptor_type() == DescriptorType{DescriptorKind::real, 128});
  check_same_descriptors(sift, loaded);
}

TEST_CASE("Maps whose keyframes disagree on descriptors, or that a detector cannot continue, are refused") {
  Map mixed = orb_map();
  REQUIRE(mixed.keyframes.size() >= 2);
  mixed.keyframes.back().features.descriptors.convertTo(mixed.keyframes.back().features.descriptors, CV_32F);
  CHECK(mixed.problem().find("an earlier keyframe's are 32-byte binary") != std::string::npos);
  CHECK_THROWS_AS(serialize_map(mixed), Error);

  Map doubles = orb_map();
  doubles.keyframes.front().features.descriptors.convertTo(doubles.keyframes.front().features.descriptors, CV_64F);
  CHECK(doubles.problem().find("binary (CV_8UC1) or real (CV_32FC1)") != std::string::npos);

  const Map sift = with_descriptors([](const cv::Mat& d) {
    cv::Mat out;
    d.convertTo(out, CV_32F);
    return out;
  });
  CHECK_NOTHROW(check_map_descriptors<GridOrbDetector>(orb_map(), "test"));
  try {
    check_map_descriptors<GridOrbDetector>(sift, "test");
    FAIL("expected a refusal");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("the map's descriptors are 32-float, the detector makes 32-byte binary") !=
          std::string::npos);
  }
}

TEST_CASE("A real-descriptor map with a non-finite descriptor is refused on load") {
  const Map sift = with_descriptors([](const cv::Mat& d) {
    cv::Mat out;
    d.convertTo(out, CV_32F);
    return out;
  });
  std::vector<std::uint8_t> bytes = serialize_map(sift);
  // Find the first keyframe's first descriptor value and make it NaN (then fix the checksum).
  const cv::Mat& first = sift.keyframes.front().features.descriptors;
  const auto* needle = first.ptr<std::uint8_t>(0);
  const auto at = std::search(bytes.begin() + 32, bytes.end(), needle, needle + first.cols * 4);
  REQUIRE(at != bytes.end());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&*at, &nan, 4);
  const std::uint64_t hash = detail::content_hash(bytes.data() + 32, bytes.size() - 32);
  std::memcpy(bytes.data() + 24, &hash, 8);
  try {
    (void)load_map_from_bytes(std::as_bytes(std::span(bytes)), "test.map");
    FAIL("expected a refusal");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::corrupt_data);
    CHECK(std::string(e.what()).find("not finite") != std::string::npos);
  }
}
