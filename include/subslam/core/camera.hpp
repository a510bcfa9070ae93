#pragma once
// Pinhole camera with radial-tangential distortion (OpenCV's k1 k2 p1 p2 k3 model).
//
// Pixels are (u, v) with the origin at the centre of the top-left pixel, as in OpenCV.
// "Normalized" coordinates are (x, y) on the z = 1 plane of the camera frame, before
// distortion; the camera frame has z forward, x right, y down.

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/LU>

#include "subslam/core/error.hpp"
#include "subslam/core/types.hpp"

namespace subslam {

struct Distortion {
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;

  bool is_zero() const { return k1 == 0.0 && k2 == 0.0 && p1 == 0.0 && p2 == 0.0 && k3 == 0.0; }
  bool is_finite() const {
    return std::isfinite(k1) && std::isfinite(k2) && std::isfinite(p1) && std::isfinite(p2) &&
           std::isfinite(k3);
  }
};

class Camera {
 public:
  /// Throws Error(invalid_argument) for non-finite or non-positive focal lengths, an image size
  /// that is not positive, or a principal point that is not finite.
  Camera(double fx, double fy, double cx, double cy, int width, int height,
         Distortion distortion = {})
      : fx_(fx), fy_(fy), cx_(cx), cy_(cy), width_(width), height_(height), d_(distortion) {
    validate();
  }

  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const Distortion& distortion() const { return d_; }
  bool has_distortion() const { return !d_.is_zero(); }

  Matrix3 K() const {
    Matrix3 k;
    k << fx_, 0.0, cx_, 0.0, fy_, cy_, 0.0, 0.0, 1.0;
    return k;
  }

  /// True when `pixel` lies inside the image, at least `border` pixels from its edge.
  bool contains(const Vector2& pixel, double border = 0.0) const {
    return pixel.x() >= border - 0.5 && pixel.y() >= border - 0.5 &&
           pixel.x() <= width_ - 0.5 - border && pixel.y() <= height_ - 0.5 - border;
  }

  /// Applies the distortion model to normalized coordinates.
  Vector2 distort(const Vector2& xy) const {
    const double x = xy.x(), y = xy.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d_.k1 + r2 * (d_.k2 + r2 * d_.k3));
    return {x * radial + 2.0 * d_.p1 * x * y + d_.p2 * (r2 + 2.0 * x * x),
            y * radial + d_.p1 * (r2 + 2.0 * y * y) + 2.0 * d_.p2 * x * y};
  }

  /// Pixel of a point in the camera frame. The point must be in front (z > 0); see
  /// `project_if_visible` for a checked version.
  Vector2 project(const Vector3& p) const {
    return normalized_to_pixel(distort({p.x() / p.z(), p.y() / p.z()}));
  }

  /// The pixel when the point is in front of the camera and inside the image, else nothing.
  std::optional<Vector2> project_if_visible(const Vector3& p, double border = 0.0) const {
    if (!(p.z() > 0.0)) return std::nullopt;
    const Vector2 uv = project(p);
    if (!uv.allFinite() || !contains(uv, border)) return std::nullopt;
    return uv;
  }

  /// Undistorted normalized coordinates of a pixel (Newton's method on the distortion model).
  Vector2 pixel_to_normalized(const Vector2& pixel) const {
    const Vector2 target((pixel.x() - cx_) / fx_, (pixel.y() - cy_) / fy_);
    if (d_.is_zero()) return target;
    Vector2 xy = target;
    for (int iteration = 0; iteration < 30; ++iteration) {
      const Vector2 residual = distort(xy) - target;
      if (residual.squaredNorm() < 1e-30) break;
      const Eigen::Matrix2d j = distortion_jacobian(xy);
      const double det = j.determinant();
      if (!(std::abs(det) > 1e-12)) break;  // past the model's fold: keep the best estimate
      xy -= j.inverse() * residual;
    }
    return xy;
  }

  /// Ray through a pixel, with z = 1 (undistorted normalized coordinates, homogeneous).
  Vector3 unproject(const Vector2& pixel) const {
    const Vector2 xy = pixel_to_normalized(pixel);
    return {xy.x(), xy.y(), 1.0};
  }

  /// Unit-length bearing through a pixel.
  Vector3 bearing(const Vector2& pixel) const { return unproject(pixel).normalized(); }

  /// Where `pixel` would be seen by the same camera without distortion (same K).
  Vector2 undistort_pixel(const Vector2& pixel) const {
    return d_.is_zero() ? pixel : normalized_to_pixel(pixel_to_normalized(pixel));
  }

  /// Batch version of `undistort_pixel`, writing into `out` (resized) so buffers can be reused.
  void undistort_pixels(std::span<const Vector2> pixels, std::vector<Vector2>& out) const {
    out.resize(pixels.size());
    std::transform(pixels.begin(), pixels.end(), out.begin(),
                   [this](const Vector2& p) { return undistort_pixel(p); });
  }

  Vector2 normalized_to_pixel(const Vector2& xy) const {
    return {fx_ * xy.x() + cx_, fy_ * xy.y() + cy_};
  }

  /// The same camera for an image scaled by `factor` (e.g. a pyramid level).
  Camera scaled(double factor) const {
    if (!(factor > 0.0) || !std::isfinite(factor))
      throw Error(ErrorKind::invalid_argument, "Camera::scaled: factor must be positive");
    // Pixel centres move as (u + 0.5)·f − 0.5.
    return Camera(fx_ * factor, fy_ * factor, (cx_ + 0.5) * factor - 0.5,
                  (cy_ + 0.5) * factor - 0.5,
                  std::max(1, static_cast<int>(std::lround(width_ * factor))),
                  std::max(1, static_cast<int>(std::lround(height_ * factor))), d_);
  }

  /// d distort / d(x, y).
  Eigen::Matrix2d distortion_jacobian(const Vector2& xy) const {
    const double x = xy.x(), y = xy.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d_.k1 + r2 * (d_.k2 + r2 * d_.k3));
    const double dradial = 2.0 * d_.k1 + r2 * (4.0 * d_.k2 + 6.0 * d_.k3 * r2);
    Eigen::Matrix2d j;
    j(0, 0) = radial + dradial * x * x + 2.0 * d_.p1 * y + 6.0 * d_.p2 * x;
    j(0, 1) = dradial * x * y + 2.0 * d_.p1 * x + 2.0 * d_.p2 * y;
    j(1, 0) = dradial * x * y + 2.0 * d_.p1 * x + 2.0 * d_.p2 * y;
    j(1, 1) = radial + dradial * y * y + 6.0 * d_.p1 * y + 2.0 * d_.p2 * x;
    return j;
  }

 private:
  void validate() const {
    auto fail = [](const std::string& what) {
      throw Error(ErrorKind::invalid_argument, "Camera: " + what);
    };
    if (!(std::isfinite(fx_) && fx_ > 0.0)) fail("fx must be finite and positive, got " + std::to_string(fx_));
    if (!(std::isfinite(fy_) && fy_ > 0.0)) fail("fy must be finite and positive, got " + std::to_string(fy_));
    if (!std::isfinite(cx_) || !std::isfinite(cy_)) fail("principal point must be finite");
    if (width_ <= 0 || height_ <= 0)
      fail("image size must be positive, got " + std::to_string(width_) + "x" + std::to_string(height_));
    if (!d_.is_finite()) fail("distortion coefficients must be finite");
  }

  double fx_, fy_, cx_, cy_;
  int width_, height_;
  Distortion d_;
};

}  // namespace subslam
