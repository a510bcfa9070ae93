#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "subslam/features/grid_orb_detector.hpp"
#include "subslam/features/hamming_matcher.hpp"
#include "subslam/features/two_view.hpp"
#include "subslam/sim.hpp"

using namespace subslam;

namespace {

const Camera kCamera(500.0, 500.0, 319.5, 239.5, 640, 480);
constexpr double kDeg = 180.0 / 3.14159265358979323846;

double mean_gradient(const cv::Mat& image) {
  cv::Mat gx, gy;
  cv::Sobel(image, gx, CV_64F, 1, 0);
  cv::Sobel(image, gy, CV_64F, 0, 1);
  return cv::mean(cv::abs(gx) + cv::abs(gy))[0];
}

}  // namespace

TEST_CASE("Renderer: depth is exact and images are textured") {
  const sim::Renderer renderer(sim::make_room());
  // At the room centre looking along +y: the wall y = +3 is 3 m away.
  const SE3 pose = sim::look_along(Vector3(0, 0, 1.5), Vector3::UnitY());
  cv::Mat image, depth;
  renderer.render(pose, kCamera, {}, image, &depth);
  REQUIRE(image.type() == CV_8UC1);
  CHECK(image.cols == 640);
  CHECK(depth.at<double>(240, 320) == doctest::Approx(3.0).epsilon(1e-9));
  // A pixel off-centre: depth along z stays 3 on the fronto-parallel wall.
  CHECK(depth.at<double>(100, 500) == doctest::Approx(3.0).epsilon(1e-9));
  CHECK(mean_gradient(image) > 20.0);
  // Deterministic.
  CHECK(cv::norm(image, renderer.render(pose, kCamera), cv::NORM_INF) == 0.0);
}

TEST_CASE("Renderer: a rendered pair gives the true relative pose through the front-end") {
  const sim::Renderer renderer(sim::make_room());
  const SE3 a = sim::look_along(Vector3(-0.5, -0.5, 1.4), Vector3(0.3, 1.0, 0.0));
  const SE3 b = sim::look_along(Vector3(0.2, -0.3, 1.5), Vector3(0.1, 1.0, 0.05));
  GridOrbDetector detector;
  HammingMatcher matcher;
  TwoView two_view;
  Features fa, fb;
  detector.detect(renderer.render(a, kCamera), kCamera, fa);
  detector.detect(renderer.render(b, kCamera), kCamera, fb);
  std::vector<Match> matches;
  matcher.match(fa, fb, matches);
  const TwoViewResult result = two_view.estimate(fa, fb, matches, kCamera);
  REQUIRE(result.ok);
  const SE3 truth = a.inverse() * b;
  const double r_err = (result.relative.pose.so3().inverse() * truth.so3()).log().norm() * kDeg;
  const double t_err =
      std::acos(std::clamp(result.relative.pose.translation().dot(truth.translation().normalized()), -1.0, 1.0)) * kDeg;
  MESSAGE(matches.size() << " matches, s " << result.relative.inlier_count << ", model "
                         << to_string(result.relative.model) << ", rotation error " << r_err
                         << "°, direction error " << t_err << "°");
  CHECK(r_err < 0.2);
  CHECK(t_err < 2.0);
}

TEST_CASE("Renderer switches: textureless, brightness, blur, occluder, noise") {
  const sim::Renderer renderer(sim::make_room());
  const SE3 pose = sim::look_along(Vector3(0.5, 0.0, 1.5), Vector3(1.0, 0.4, 0.0));
  const cv::Mat plain = renderer.render(pose, kCamera);

  sim::RenderOptions flat;
  flat.textureless = true;
  GridOrbDetector detector;
  Features features;
  detector.detect(renderer.render(pose, kCamera, flat), kCamera, features);
  CHECK(features.size() < 20);  // only the room's corners remain

  sim::RenderOptions bright;
  bright.gain = 1.3;
  bright.bias = 10;
  CHECK(cv::mean(renderer.render(pose, kCamera, bright))[0] > cv::mean(plain)[0] * 1.2);

  sim::RenderOptions blur;
  blur.blur_from = pose * SE3(SO3::exp(Vector3(0, 0.05, 0)), Vector3(0.05, 0, 0));
  CHECK(mean_gradient(renderer.render(pose, kCamera, blur)) < 0.7 * mean_gradient(plain));

  sim::RenderOptions occluded;
  occluded.occluders.push_back(sim::panel_in_front(pose, 0.5, 0.4, 0.4, 0.0, 17));
  cv::Mat depth, image;
  renderer.render(pose, kCamera, occluded, image, &depth);
  CHECK(image.at<std::uint8_t>(240, 320) == 17);
  CHECK(depth.at<double>(240, 320) == doctest::Approx(0.5));

  sim::RenderOptions noisy;
  noisy.noise_sigma = 3.0;
  noisy.noise_seed = 4;
  const double difference = cv::norm(renderer.render(pose, kCamera, noisy), plain, cv::NORM_L2) /
                            std::sqrt(640.0 * 480.0);
  CHECK(difference == doctest::Approx(3.0).epsilon(0.15));
}

TEST_CASE("Renderer: textureless walls and user images") {
  sim::RoomOptions options;
  options.textureless_walls = true;
  const sim::Renderer bare(sim::make_room(options));
  const SE3 pose = sim::look_along(Vector3(0, 0, 1.5), Vector3::UnitY());  // sees only a wall
  cv::Mat depth, image;
  bare.render(pose, kCamera, {}, image, &depth);
  cv::Mat wall = image(cv::Rect(200, 150, 240, 100));
  CHECK(mean_gradient(wall) < 1.0);

  options = {};
  options.images = {cv::Mat(300, 400, CV_8UC3, cv::Scalar(10, 200, 30))};
  const sim::Renderer pictured(sim::make_room(options));
  const cv::Mat seen = pictured.render(pose, kCamera);
  // BGR (10, 200, 30) is gray 127.5 (0.114·B + 0.587·G + 0.299·R), stretched over every surface.
  CHECK(cv::mean(seen(cv::Rect(200, 150, 240, 100)))[0] == doctest::Approx(127.5).epsilon(0.02));

  options.images = {cv::Mat()};
  CHECK_THROWS_WITH_AS(sim::make_room(options), doctest::Contains("empty"), Error);
  options.images = {cv::Mat(10, 10, CV_16UC1)};
  CHECK_THROWS_AS(sim::make_room(options), Error);
  sim::RoomOptions bad;
  bad.width = -1;
  CHECK_THROWS_AS(sim::make_room(bad), Error);
  sim::RenderOptions bad_render;
  bad_render.blur_samples = 0;
  CHECK_THROWS_AS(bare.render(pose, kCamera, bad_render), Error);
}

TEST_CASE("loop_trajectory and Sequence describe whole sequences") {
  sim::LoopOptions loop;
  loop.frames_per_lap = 40;
  loop.laps = 2.0;
  const std::vector<SE3> poses = sim::loop_trajectory(loop);
  REQUIRE(poses.size() == 80);
  for (int k = 0; k < 40; ++k)
    CHECK((poses[static_cast<std::size_t>(k)].matrix() - poses[static_cast<std::size_t>(k) + 40].matrix()).norm() < 1e-9);
  // Steps are small and smooth.
  for (std::size_t k = 1; k < poses.size(); ++k)
    CHECK((poses[k - 1].translation() - poses[k].translation()).norm() < 0.4);
  // Inside the default room, looking at a wall.
  for (const SE3& pose : poses) {
    CHECK(std::abs(pose.translation().x()) < 4.0);
    CHECK(std::abs(pose.translation().y()) < 3.0);
    CHECK(std::abs(pose.rotation_matrix().col(2).z()) < 1e-9);  // optical axis horizontal
  }

  sim::Sequence sequence;
  sequence.poses = poses;
  sequence.textureless = {{10, 15}};
  sequence.occluded = {{20, 25}};
  sequence.bright = {{30, 32}};
  sequence.motion_blur = true;
  CHECK(sequence.options_for(12).textureless);
  CHECK_FALSE(sequence.options_for(15).textureless);
  CHECK(sequence.options_for(22).occluders.size() == 1);
  CHECK(sequence.options_for(31).gain > 1.0);
  CHECK(sequence.options_for(5).blur_from.has_value());
  CHECK_FALSE(sequence.options_for(0).blur_from.has_value());
  CHECK(sequence.timestamp(10) == doctest::Approx(1.0));
  CHECK_THROWS_AS(sequence.options_for(80), Error);
  CHECK_THROWS_AS(sim::look_along(Vector3::Zero(), Vector3::UnitZ()), Error);
}
