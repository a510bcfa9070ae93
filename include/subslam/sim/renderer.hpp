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
  struct PlaneRay {
    const Plane* plane;
    Vector3 normal;
    double offset;  // normal · (origin − camera centre)
  };

  // Rays (z = 1, camera frame) of every pixel, computed once per camera.
  void prepare_rays(const Camera& camera) const {
    const bool same = ray_camera_ && ray_camera_->fx() == camera.fx() && ray_camera_->fy() == camera.fy() &&
                      ray_camera_->cx() == camera.cx() && ray_camera_->cy() == camera.cy() &&
                      ray_camera_->width() == camera.width() && ray_camera_->height() == camera.height() &&
                      ray_camera_->distortion().k1 == camera.distortion().k1 &&
                      ray_camera_->distortion().k2 == camera.distortion().k2 &&
                      ray_camera_->distortion().k3 == camera.distortion().k3 &&
                      ray_camera_->distortion().p1 == camera.distortion().p1 &&
                      ray_camera_->distortion().p2 == camera.distortion().p2;
    if (same) return;
    rays_.resize(static_cast<std::size_t>(camera.width()) * static_cast<std::size_t>(camera.height()));
    for (int y = 0; y < camera.height(); ++y)
      for (int x = 0; x < camera.width(); ++x)
        rays_[static_cast<std::size_t>(y) * static_cast<std::size_t>(camera.width()) + static_cast<std::size_t>(x)] =
            camera.unproject(Vector2(x, y));
    ray_camera_ = camera;
  }

  // Adds one pose's intensities to accumulator_.
  void cast(const SE3& pose, const Camera& camera, const RenderOptions& options, cv::Mat* depth) const {
    prepare_rays(camera);
    const Matrix3 r = pose.rotation_matrix();
    const Vector3 centre = pose.translation();
    const double pixel_angle = 1.0 / std::sqrt(camera.fx() * camera.fy());
    planes_.clear();
    for (const std::vector<Plane>* list : {&scene_.planes(), &options.occluders})
      for (const Plane& plane : *list) {
        const Vector3 n = plane.normal();
        planes_.push_back({&plane, n, n.dot(plane.origin - centre)});
      }
    for (int y = 0; y < camera.height(); ++y) {
      double* acc = accumulator_.ptr<double>(y);
      double* z_out = depth != nullptr ? depth->ptr<double>(y) : nullptr;
      const Vector3* row_rays = rays_.data() + static_cast<std::ptrdiff_t>(y) * camera.width();
      for (int x = 0; x < camera.width(); ++x) {
        const Vector3 ray = r * row_rays[x];  // camera ray has z = 1
        double best_t = std::numeric_limits<double>::infinity();
        const PlaneRay* hit = nullptr;
        double hit_s = 0.0, hit_q = 0.0;
        for (const PlaneRay& p : planes_) {
          const double denom = p.normal.dot(ray);
          if (std::abs(denom) < 1e-12) continue;
          const double t = p.offset / denom;
          if (!(t > 1e-6) || t >= best_t) continue;
          const Vector3 local = centre + t * ray - p.plane->origin;
          const double s = local.dot(p.plane->u_axis), q = local.dot(p.plane->v_axis);
          if (s < 0.0 || q < 0.0 || s > p.plane->width || q > p.plane->height) continue;
          best_t = t;
          hit = &p;
          hit_s = s;
          hit_q = q;
        }
        if (z_out != nullptr) z_out[x] = best_t;  // the ray's z is 1: t is the depth
        if (hit == nullptr) continue;             // black outside every surface
        const Plane& plane = *hit->plane;
        if (plane.texture < 0 || options.textureless) {
          acc[x] += plane.flat_value;
          continue;
        }
        // Footprint of the pixel on the surface, in texels, picks the mip level.
        const double ray_norm = ray.norm();
        const double cos_incidence = std::abs(hit->normal.dot(ray)) / ray_norm;
        const double footprint = best_t * ray_norm * pixel_angle * plane.texels_per_meter /
                                 std::max(cos_incidence, 0.2);
        const std::vector<cv::Mat>& levels = scene_.texture_levels(plane.texture);
        const int level = footprint < 2.0 ? 0
                                          : std::min(std::ilogb(footprint), static_cast<int>(levels.size()) - 1);
        const double scale = std::ldexp(plane.texels_per_meter, -level);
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
  // Scratch: a Renderer is not for concurrent use.
  mutable cv::Mat accumulator_;
  mutable std::vector<Vector3> rays_;
  mutable std::optional<Camera> ray_camera_;
  mutable std::vector<PlaneRay> planes_;
};

}  // namespace subslam::sim
