#pragma once
// Renders a Scene for any camera pose by casting one ray per pixel (so distortion, occlusion
// and any plane layout come for free), with the exact depth as ground truth. Switches for the
// hard cases a SLAM front-end meets: flat surfaces (a lost segment), motion blur, a brightness
// change, sensor noise and occluders in front of the camera.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/sim/scene.hpp"

namespace subslam::sim {

struct RenderOptions {
  double gain = 1.0;         ///< brightness change: value · gain + bias
  double bias = 0.0;
  double noise_sigma = 0.0;  ///< Gaussian sensor noise (gray levels)
  std::uint64_t noise_seed = 0;
  bool textureless = false;  ///< every surface flat: nothing to track (forces a lost frame)
  /// Motion blur: when set, the image averages `blur_samples` poses from this one to the pose
  /// rendered (as a shutter open during the motion).
  std::optional<SE3> blur_from;
  int blur_samples = 8;
  /// Extra planes drawn with the scene (textures from the scene), e.g. panel_in_front().
  std::vector<Plane> occluders;

  void validate() const {
    if (!std::isfinite(gain) || !std::isfinite(bias) || !(noise_sigma >= 0.0) || !std::isfinite(noise_sigma))
      throw Error(ErrorKind::invalid_argument, "RenderOptions: gain, bias and noise_sigma must be finite (noise >= 0)");
    if (blur_samples < 1 || blur_samples > 256)
      throw Error(ErrorKind::invalid_argument, "RenderOptions: blur_samples must be in [1, 256]");
  }
};

/// A fronto-parallel flat panel `distance` metres in front of the camera at `T_world_cam`,
/// shifted `offset_x` metres to the camera's right: move `offset_x` over frames for a moving
/// occluder.
inline Plane panel_in_front(const SE3& T_world_cam, double distance, double width, double height,
                            double offset_x = 0.0, std::uint8_t value = 40) {
  const Matrix3 r = T_world_cam.rotation_matrix();
  Plane panel;
  panel.u_axis = r.col(0);
  panel.v_axis = r.col(1);
  panel.width = width;
  panel.height = height;
  panel.origin = T_world_cam * Vector3(offset_x - width / 2, -height / 2, distance);
  panel.flat_value = value;
  return panel;
}

class Renderer {
 public:
  explicit Renderer(Scene scene) : scene_(std::move(scene)) {}

  const Scene& scene() const { return scene_; }

  /// The gray image (CV_8UC1, camera.width()×camera.height()) seen from `T_world_cam`.
  cv::Mat render(const SE3& T_world_cam, const Camera& camera, const RenderOptions& options = {}) const {
    cv::Mat image;
    render(T_world_cam, camera, options, image, nullptr);
    return image;
  }

  /// Into `image` (reused); `depth` (optional, CV_64FC1) gets each pixel's depth along the
  /// camera's z axis, +infinity where no surface is hit.
  void render(const SE3& T_world_cam, const Camera& camera, const RenderOptions& options,
              cv::Mat& image, cv::Mat* depth) const {
    options.validate();
    if (!T_world_cam.translation().allFinite())
      throw Error(ErrorKind::invalid_argument, "Renderer::render: the pose is not finite");
    const int samples = options.blur_from ? options.blur_samples : 1;
    accumulator_.create(camera.height(), camera.width(), CV_64FC1);
    accumulator_.setTo(0.0);
    if (depth != nullptr) depth->create(camera.height(), camera.width(), CV_64FC1);
    const Vector6 motion = options.blur_from ? options.blur_from->between(T_world_cam).log() : Vector6::Zero();
    for (int k = 0; k < samples; ++k) {
      // Poses spread over the shutter time, ending at T_world_cam.
      const SE3 pose = options.blur_from
                           ? *options.blur_from * SE3::exp(motion * (samples == 1 ? 1.0 : double(k + 1) / samples))
                           : T_world_cam;
      cast(pose, camera, options, k == samples - 1 ? depth : nullptr);
    }
    image.create(camera.height(), camera.width(), CV_8UC1);
    std::mt19937_64 rng(options.noise_seed);
    std::normal_distribution<double> noise(0.0, options.noise_sigma > 0.0 ? options.noise_sigma : 1.0);
    for (int y = 0; y < image.rows; ++y) {
      const double* in = accumulator_.ptr<double>(y);
      std::uint8_t* out = image.ptr<std::uint8_t>(y);
      for (int x = 0; x < image.cols; ++x) {
        double v = in[x] / samples * options.gain + options.bias;
        if (options.noise_sigma > 0.0) v += noise(rng);
        out[x] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
    }
  }

 private:
  // Adds one pose's intensities to accumulator_.
  void cast(const SE3& pose, const Camera& camera, const RenderOptions& options, cv::Mat* depth) const {
    const Matrix3 r = pose.rotation_matrix();
    const Vector3 centre = pose.translation();
    const double pixel_angle = 1.0 / std::sqrt(camera.fx() * camera.fy());
    const std::size_t count = scene_.planes().size() + options.occluders.size();
    for (int y = 0; y < camera.height(); ++y) {
      double* acc = accumulator_.ptr<double>(y);
      double* z_out = depth != nullptr ? depth->ptr<double>(y) : nullptr;
      for (int x = 0; x < camera.width(); ++x) {
        const Vector3 ray_cam = camera.unproject(Vector2(x, y));  // z = 1
        const Vector3 ray = r * ray_cam;
        double best_t = std::numeric_limits<double>::infinity();
        const Plane* hit = nullptr;
        double hit_s = 0.0, hit_q = 0.0;
        for (std::size_t p = 0; p < count; ++p) {
          const Plane& plane = p < scene_.planes().size() ? scene_.planes()[p]
                                                          : options.occluders[p - scene_.planes().size()];
          const Vector3 n = plane.normal();
          const double denom = n.dot(ray);
          if (std::abs(denom) < 1e-12) continue;
          const double t = n.dot(plane.origin - centre) / denom;
          if (!(t > 1e-6) || t >= best_t) continue;
          const Vector3 local = centre + t * ray - plane.origin;
          const double s = local.dot(plane.u_axis), q = local.dot(plane.v_axis);
          if (s < 0.0 || q < 0.0 || s > plane.width || q > plane.height) continue;
          best_t = t;
          hit = &plane;
          hit_s = s;
          hit_q = q;
        }
        if (z_out != nullptr) z_out[x] = best_t;  // ray_cam.z() == 1: t is the depth
        if (hit == nullptr) continue;             // black outside every surface
        if (hit->texture < 0 || options.textureless) {
          acc[x] += hit->flat_value;
          continue;
        }
        // Footprint of the pixel on the surface, in texels, picks the mip level.
        const double cos_incidence = std::abs(hit->normal().dot(ray)) / ray.norm();
        const double footprint = best_t * ray.norm() * pixel_angle * hit->texels_per_meter /
                                 std::max(cos_incidence, 0.2);
        const std::vector<cv::Mat>& levels = scene_.texture_levels(hit->texture);
        const int level = std::clamp(static_cast<int>(std::floor(std::log2(std::max(footprint, 1.0)))), 0,
                                     static_cast<int>(levels.size()) - 1);
        const double scale = hit->texels_per_meter / std::pow(2.0, level);
        acc[x] += bilinear(levels[static_cast<std::size_t>(level)], hit_s * scale - 0.5, hit_q * scale - 0.5);
      }
    }
  }

  // Bilinear lookup with wrap-around (textures tile on planes larger than they are).
  static double bilinear(const cv::Mat& texture, double u, double v) {
    const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
    const double fx = u - x0, fy = v - y0;
    auto at = [&](int x, int y) {
      x %= texture.cols;
      y %= texture.rows;
      if (x < 0) x += texture.cols;
      if (y < 0) y += texture.rows;
      return static_cast<double>(texture.at<std::uint8_t>(y, x));
    };
    return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
           fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
  }

  Scene scene_;
  mutable cv::Mat accumulator_;  // scratch: a Renderer is not for concurrent use
};

}  // namespace subslam::sim
