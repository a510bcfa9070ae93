// detail::solve_pnp, the PnP shared by the System's tracking and the relocalizer: pose recovery
// with noise and outliers, both point types, and the refusals (too few points, no consensus,
// non-finite input).
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "subslam/core/camera.hpp"
#include "subslam/system/detail/pnp.hpp"

using namespace subslam;

namespace {

const Camera kCamera(500.0, 500.0, 319.5, 239.5, 640, 480);

template <typename Point3, typename Point2>
struct Correspondences {
  std::vector<Point3> object;
  std::vector<Point2> image;
  int true_inliers = 0;
};

// Points 2–8 m in front of the camera at `camera_from_object`, their pixels with Gaussian noise,
// and a share of them replaced by uniformly random pixels.
template <typename Point3, typename Point2>
Correspondences<Point3, Point2> make_correspondences(const SE3& camera_from_object, int count,
                                                     double noise_px, double outlier_share,
                                                     std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(2.0, 8.0), px(0.0, 640.0), py(0.0, 480.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  const SE3 object_from_camera = camera_from_object.inverse();
  Correspondences<Point3, Point2> out;
  while (static_cast<int>(out.object.size()) < count) {
    const double z = depth(rng);
    const Vector3 in_camera(u(rng) * 0.6 * z, u(rng) * 0.45 * z, z);
    const Vector3 p = object_from_camera * in_camera;
    out.object.push_back(Point3(p.x(), p.y(), p.z()));
    if (unit(rng) < outlier_share) {
      out.image.push_back(Point2(px(rng), py(rng)));
    } else {
      const Vector2 pixel = kCamera.project(in_camera);
      out.image.push_back(Point2(pixel.x() + noise(rng), pixel.y() + noise(rng)));
      ++out.true_inliers;
    }
  }
  return out;
}

SE3 some_pose() {
  return SE3(SO3::exp(Vector3(0.1, -0.25, 0.05)).matrix(), Vector3(0.4, -0.2, 1.3));
}

template <typename Point3, typename Point2>
void check_recovery(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const SE3 truth = some_pose();
  const auto c = make_correspondences<Point3, Point2>(truth, 200, 0.5, 0.3, rng);
  detail::PnpScratch<Point3, Point2> scratch;
  int inliers = -1;
  const std::optional<SE3> pose = detail::solve_pnp(c.object, c.image, kCamera, detail::PnpSettings{}, scratch, inliers);
  REQUIRE(pose.has_value());
  const SE3 error = truth.inverse() * *pose;
  CHECK(error.translation().norm() < 0.01);
  CHECK(error.so3().log().norm() * 180.0 / 3.14159265358979323846 < 0.1);
  // Nearly every true correspondence is kept (3 px against 0.5 px noise), and outliers only by
  // the chance that a random pixel lands within 3 px of its point.
  CHECK(inliers >= c.true_inliers * 95 / 100);
  CHECK(inliers <= c.true_inliers + 3);
}

}  // namespace

TEST_CASE("solve_pnp recovers the pose from 200 points with 0.5 px noise and 30% outliers (float and double)") {
  check_recovery<cv::Point3f, cv::Point2f>(5);
  check_recovery<cv::Point3d, cv::Point2d>(6);
}

TEST_CASE("solve_pnp refuses too few points, no consensus and non-finite input without a pose") {
  std::mt19937_64 rng(7);
  detail::PnpScratch<cv::Point3d, cv::Point2d> scratch;
  detail::PnpSettings settings;
  int inliers = -1;

  auto few = make_correspondences<cv::Point3d, cv::Point2d>(some_pose(), settings.min_inliers - 1, 0.5, 0.0, rng);
  CHECK_FALSE(detail::solve_pnp(few.object, few.image, kCamera, settings, scratch, inliers).has_value());
  CHECK(inliers == 0);

  // Every pixel random: no pose explains 15 of them within 3 px.
  auto noise = make_correspondences<cv::Point3d, cv::Point2d>(some_pose(), 100, 0.5, 1.0, rng);
  CHECK_FALSE(detail::solve_pnp(noise.object, noise.image, kCamera, settings, scratch, inliers).has_value());
  CHECK(inliers == 0);

  auto nan = make_correspondences<cv::Point3d, cv::Point2d>(some_pose(), 100, 0.5, 0.0, rng);
  for (std::size_t i = 0; i < nan.object.size(); i += 2) nan.object[i].x = std::numeric_limits<double>::quiet_NaN();
  const std::optional<SE3> pose = detail::solve_pnp(nan.object, nan.image, kCamera, settings, scratch, inliers);
  if (pose) {
    // OpenCV may ignore the NaN points and solve from the rest; the pose must then be finite
    // and right, never garbage.
    CHECK(pose->is_finite());
    CHECK((some_pose().inverse() * *pose).translation().norm() < 0.05);
  } else {
    CHECK(inliers == 0);
  }
}
