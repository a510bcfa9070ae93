#include <doctest/doctest.h>

#include <string>
#include <vector>

#include <opencv2/features2d.hpp>

#include "features/test_images.hpp"
#include "subslam/features/grid_orb_detector.hpp"
#include "support/data.hpp"

using namespace subslam;

namespace {

Camera camera_for(const cv::Mat& image) {
  return Camera(500.0, 500.0, image.cols / 2.0, image.rows / 2.0, image.cols, image.rows);
}

}  // namespace

TEST_CASE("GridOrbDetector finds N features spread over the grid") {
  const cv::Mat image = test::textured_image(640, 480, 7);
  GridOrbDetector detector;
  Features features;
  detector.detect(image, camera_for(image), features);
  CHECK(features.size() == 500);
  CHECK(features.descriptors.rows == 500);
  CHECK(features.descriptors.cols == 32);
  CHECK(features.descriptors.type() == CV_8U);
  CHECK(features.undistorted.size() == 500);
  CHECK(features.normalized.size() == 500);
  CHECK(features.image_width == 640);
  CHECK(features.image_height == 480);
  std::vector<cv::KeyPoint> orb_keypoints;
  cv::ORB::create(500)->detect(image, orb_keypoints);
  const double coverage = grid_coverage(features.keypoints, 640, 480);
  const double orb_coverage = grid_coverage(orb_keypoints, 640, 480);
  MESSAGE("coverage of a 16x12 grid: GridOrbDetector " << coverage << ", cv::ORB " << orb_coverage);
  CHECK(coverage > 0.7);
  CHECK(coverage > orb_coverage);
  bool several_octaves = false;
  for (const cv::KeyPoint& kp : features.keypoints) {
    CHECK(kp.angle >= 0.0f);
    CHECK(kp.angle < 360.0f);
    several_octaves |= kp.octave > 0;
  }
  CHECK(several_octaves);
}

TEST_CASE("GridOrbDetector descriptors equal cv::ORB::compute on the same keypoints") {
  // Texture everywhere, and texture in one window only: per level, cv::ORB then describes a
  // window around the keypoints instead of the whole level.
  const cv::Mat textured = test::textured_image(640, 480, 11);
  cv::Mat clustered(480, 640, CV_8UC1, cv::Scalar(128));
  textured(cv::Rect(250, 150, 180, 140)).copyTo(clustered(cv::Rect(250, 150, 180, 140)));
  for (const auto& [image, min_rows] : {std::pair{textured, 300}, std::pair{clustered, 100}})
  for (const bool per_level : {false, true}) {
    CAPTURE(per_level);
    CAPTURE(min_rows);
    GridOrbDetector::Options options;
    options.describe_per_level = per_level;
    GridOrbDetector detector(options);
    Features features;
    detector.detect(image, camera_for(image), features);
    // OpenCV's defaults: its border (31 px) drops some of our keypoints, the rest must agree.
    std::vector<cv::KeyPoint> keypoints = features.keypoints;
    cv::Mat reference;
    cv::ORB::create()->compute(image, keypoints, reference);
    REQUIRE(reference.rows > min_rows);
    std::size_t ours = 0;
    for (int row = 0; row < reference.rows; ++row) {
      const cv::KeyPoint& kp = keypoints[static_cast<std::size_t>(row)];
      while (ours < features.size() && !(features.keypoints[ours].pt == kp.pt &&
                                         features.keypoints[ours].octave == kp.octave))
        ++ours;
      REQUIRE(ours < features.size());
      CHECK(cv::norm(reference.row(row), features.descriptors.row(static_cast<int>(ours)),
                     cv::NORM_HAMMING) == 0.0);
    }
  }
}

TEST_CASE("GridOrbDetector reuses its output and is deterministic") {
  const cv::Mat image = test::textured_image(320, 240, 3);
  GridOrbDetector detector;
  Features first, second;
  detector.detect(image, camera_for(image), first);
  detector.detect(test::textured_image(320, 240, 4), camera_for(image), second);
  detector.detect(image, camera_for(image), second);
  REQUIRE(first.size() == second.size());
  CHECK(cv::norm(first.descriptors, second.descriptors, cv::NORM_HAMMING) == 0.0);
  for (std::size_t i = 0; i < first.size(); ++i) CHECK(first.keypoints[i].pt == second.keypoints[i].pt);
}

TEST_CASE("GridOrbDetector spreads features into low-contrast cells") {
  // Left half strong texture, right half a faint one: the lowered threshold must find the right.
  cv::Mat image = test::textured_image(640, 480, 5);
  cv::Mat right = image(cv::Rect(320, 0, 320, 480));
  right.convertTo(right, CV_8U, 0.08, 118);
  GridOrbDetector detector;
  Features features;
  detector.detect(image, camera_for(image), features);
  int on_right = 0;
  for (const cv::KeyPoint& kp : features.keypoints) on_right += kp.pt.x > 340;
  MESSAGE("features on the faint half: " << on_right);
  CHECK(on_right > 150);
}

TEST_CASE("GridOrbDetector undistorts keypoints through the camera") {
  const cv::Mat image = test::textured_image(640, 480, 9);
  const Camera camera(458.0, 457.0, 367.0, 248.0, 640, 480, Distortion{-0.28, 0.07, 0.0002, 0.00002, 0.0});
  GridOrbDetector detector;
  Features features;
  detector.detect(image, camera, features);
  REQUIRE(!features.empty());
  for (std::size_t i = 0; i < features.size(); ++i) {
    const Vector2 pixel(features.keypoints[i].pt.x, features.keypoints[i].pt.y);
    const Vector2 back = camera.project(Vector3(features.normalized[i].x(), features.normalized[i].y(), 1.0));
    CHECK((back - pixel).norm() < 1e-6);
    CHECK((camera.normalized_to_pixel(features.normalized[i]) - features.undistorted[i]).norm() < 1e-9);
  }
}

TEST_CASE("GridOrbDetector on a flat image finds nothing and says so by an empty result") {
  const cv::Mat image(480, 640, CV_8UC1, cv::Scalar(90));
  GridOrbDetector detector;
  Features features;
  detector.detect(image, camera_for(image), features);
  CHECK(features.empty());
  CHECK(features.descriptors.rows == 0);
  CHECK(features.image_width == 640);
}

TEST_CASE("GridOrbDetector rejects bad input with a clear error") {
  GridOrbDetector detector;
  Features features;
  const Camera camera(500.0, 500.0, 320.0, 240.0, 640, 480);
  auto message_of = [&](const cv::Mat& image) {
    try {
      detector.detect(image, camera, features);
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::invalid_argument);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message_of(cv::Mat()).find("empty") != std::string::npos);
  CHECK(message_of(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0))).find("CV_8UC3") != std::string::npos);
  CHECK(message_of(cv::Mat(480, 640, CV_16UC1, cv::Scalar::all(0))).find("CV_16UC1") != std::string::npos);
  CHECK(message_of(cv::Mat(240, 320, CV_8UC1, cv::Scalar::all(0))).find("320x240") != std::string::npos);

  GridOrbDetector::Options bad;
  bad.scale_factor = 1.0;
  CHECK_THROWS_AS(GridOrbDetector{bad}, Error);
  bad = {};
  bad.min_fast_threshold = 30;
  CHECK_THROWS_WITH_AS(GridOrbDetector{bad}, doctest::Contains("min_fast_threshold"), Error);
  bad = {};
  bad.border = 4;
  CHECK_THROWS_AS(GridOrbDetector{bad}, Error);
}

TEST_CASE("GridOrbDetector covers more of a real image than cv::ORB") {
  const auto root = test::shared_data("sequences/tum_fr3_cabinet_sub58");
  if (!root) return;
  const auto frame = test::tum_frame(*root, 0);
  REQUIRE(frame);
  GridOrbDetector detector;
  Features features;
  detector.detect(frame->gray, Camera(535.4, 539.2, 320.1, 247.6, 640, 480), features);
  std::vector<cv::KeyPoint> orb_keypoints;
  cv::Mat orb_descriptors;
  cv::ORB::create(500)->detectAndCompute(frame->gray, cv::noArray(), orb_keypoints, orb_descriptors);
  const double ours = grid_coverage(features.keypoints, 640, 480);
  const double theirs = grid_coverage(orb_keypoints, 640, 480);
  MESSAGE("coverage: GridOrbDetector " << ours << ", cv::ORB " << theirs);
  CHECK(features.size() >= 400);
  CHECK(ours > theirs);
}
