#include <doctest/doctest.h>

#include <opencv2/calib3d.hpp>
#include <vector>

#include "subslam/core/camera.hpp"

using namespace subslam;

namespace {

// EuRoC cam0 (radial-tangential) and a stronger, all-coefficient model.
Camera euroc_camera() {
  return Camera(458.654, 457.296, 367.215, 248.375, 752, 480,
                Distortion{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05, 0.0});
}
Camera strong_camera() {
  return Camera(500.0, 505.0, 320.5, 240.5, 640, 480, Distortion{-0.2, 0.05, 0.001, -0.0015, -0.004});
}

std::vector<Vector2> pixel_grid(const Camera& camera, int step) {
  std::vector<Vector2> pixels;
  for (int v = 0; v < camera.height(); v += step)
    for (int u = 0; u < camera.width(); u += step) pixels.emplace_back(u, v);
  pixels.emplace_back(camera.width() - 1, camera.height() - 1);
  return pixels;
}

}  // namespace

TEST_CASE("Camera: project(unproject(pixel)) round-trips to 1e-9 px over the whole image") {
  for (const Camera& camera : {euroc_camera(), strong_camera(),
                               Camera(535.4, 539.2, 320.1, 247.6, 640, 480)}) {
    double worst = 0.0;
    for (const Vector2& pixel : pixel_grid(camera, 4)) {
      for (double depth : {0.5, 3.0, 40.0}) {
        const Vector3 point = depth * camera.unproject(pixel);
        worst = std::max(worst, (camera.project(point) - pixel).norm());
      }
    }
    CHECK(worst < 1e-9);
  }
}

TEST_CASE("Camera: undistortion matches cv::undistortPoints to 1e-6 px") {
  for (const Camera& camera : {euroc_camera(), strong_camera()}) {
    const std::vector<Vector2> pixels = pixel_grid(camera, 16);
    std::vector<cv::Point2d> cv_in, cv_out;
    for (const Vector2& p : pixels) cv_in.emplace_back(p.x(), p.y());
    const cv::Matx33d k(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
    const Distortion& d = camera.distortion();
    const std::vector<double> coefficients{d.k1, d.k2, d.p1, d.p2, d.k3};
    cv::undistortPoints(cv_in, cv_out, k, coefficients, cv::noArray(), k,
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-14));
    std::vector<Vector2> ours;
    camera.undistort_pixels(pixels, ours);
    double worst = 0.0;
    for (std::size_t i = 0; i < pixels.size(); ++i)
      worst = std::max(worst, (ours[i] - Vector2(cv_out[i].x, cv_out[i].y)).norm());
    CHECK(worst < 1e-6);
  }
}

TEST_CASE("Camera: distortion Jacobian matches central differences") {
  const Camera camera = strong_camera();
  for (const Vector2& xy : {Vector2(0.1, -0.2), Vector2(-0.5, 0.4), Vector2(0.0, 0.0)}) {
    const Eigen::Matrix2d j = camera.distortion_jacobian(xy);
    constexpr double h = 1e-6;
    for (int k = 0; k < 2; ++k) {
      Vector2 d = Vector2::Zero();
      d(k) = h;
      const Vector2 numeric = (camera.distort(xy + d) - camera.distort(xy - d)) / (2.0 * h);
      CHECK((numeric - j.col(k)).norm() < 1e-8);
    }
  }
}

TEST_CASE("Camera: pinhole basics, visibility and scaling") {
  const Camera camera(500.0, 500.0, 319.5, 239.5, 640, 480);
  CHECK_FALSE(camera.has_distortion());
  CHECK((camera.project(Vector3(0.0, 0.0, 2.0)) - Vector2(319.5, 239.5)).norm() < 1e-12);
  CHECK_FALSE(camera.project_if_visible(Vector3(0.0, 0.0, -1.0)).has_value());
  CHECK_FALSE(camera.project_if_visible(Vector3(10.0, 0.0, 1.0)).has_value());
  CHECK(camera.project_if_visible(Vector3(0.1, 0.1, 1.0)).has_value());
  CHECK(camera.bearing(Vector2(100.0, 50.0)).norm() == doctest::Approx(1.0));
  const Camera half = camera.scaled(0.5);
  CHECK(half.width() == 320);
  CHECK(half.height() == 240);
  // The same ray lands on the corresponding pixel of the half-size image.
  const Vector3 p(0.3, -0.2, 2.0);
  CHECK((half.project(p) - ((camera.project(p).array() + 0.5) * 0.5 - 0.5).matrix()).norm() < 1e-12);
  CHECK(camera.K()(0, 2) == 319.5);
}

TEST_CASE("Camera: wrong intrinsics are refused with a clear error") {
  CHECK_THROWS_WITH_AS(Camera(0.0, 500.0, 320.0, 240.0, 640, 480), doctest::Contains("fx"), Error);
  CHECK_THROWS_WITH_AS(Camera(500.0, -1.0, 320.0, 240.0, 640, 480), doctest::Contains("fy"), Error);
  CHECK_THROWS_WITH_AS(Camera(500.0, 500.0, std::nan(""), 240.0, 640, 480),
                       doctest::Contains("principal point"), Error);
  CHECK_THROWS_WITH_AS(Camera(500.0, 500.0, 320.0, 240.0, 0, 480), doctest::Contains("image size"),
                       Error);
  CHECK_THROWS_WITH_AS(Camera(500.0, 500.0, 320.0, 240.0, 640, 480, Distortion{INFINITY}),
                       doctest::Contains("distortion"), Error);
  try {
    Camera(500.0, 500.0, 320.0, 240.0, -5, 480);
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::invalid_argument);
  }
}
