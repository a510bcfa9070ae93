#pragma once
// Least-squares similarity (or rigid) alignment of two point sets, Umeyama, "Least-squares
// estimation of transformation parameters between two point patterns", IEEE PAMI 13(4), 1991:
// the s, R, t minimizing Σ |dst_i − (s·R·src_i + t)|², from the SVD of the cross-covariance,
// with the reflection fix of eq. (39)–(40) and the scale of eq. (42).

#include <span>
#include <string>

#include <Eigen/SVD>

#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"

namespace subslam {

/// p ↦ scale·R·p + t, with transform = (R, t).
struct Alignment {
  double scale = 1.0;
  SE3 transform;

  Vector3 apply(const Vector3& p) const {
    return scale * (transform.so3() * p) + transform.translation();
  }
  /// The camera-to-world pose `pose` moved by the alignment (its orientation rotated, its
  /// position mapped; the scale does not apply to an orientation).
  SE3 apply(const SE3& pose) const {
    return SE3(transform.so3() * pose.so3(), apply(pose.translation()));
  }
};

/// Needs at least 3 point pairs of equal count and finite coordinates; `with_scale` also needs
/// source points that do not all coincide. Otherwise an Error(invalid_argument / numeric).
inline Alignment align_umeyama(std::span<const Vector3> src, std::span<const Vector3> dst,
                               bool with_scale) {
  if (src.size() != dst.size())
    throw Error(ErrorKind::invalid_argument, "align_umeyama: " + std::to_string(src.size()) +
                                                 " source but " + std::to_string(dst.size()) +
                                                 " destination points");
  if (src.size() < 3)
    throw Error(ErrorKind::invalid_argument, "align_umeyama: needs at least 3 point pairs, got " +
                                                 std::to_string(src.size()));
  const double n = static_cast<double>(src.size());
  Vector3 mean_src = Vector3::Zero(), mean_dst = Vector3::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) {
    if (!src[i].allFinite() || !dst[i].allFinite())
      throw Error(ErrorKind::invalid_argument,
                  "align_umeyama: point " + std::to_string(i) + " is not finite");
    mean_src += src[i];
    mean_dst += dst[i];
  }
  mean_src /= n;
  mean_dst /= n;
  Matrix3 covariance = Matrix3::Zero();
  double variance_src = 0.0;
  for (std::size_t i = 0; i < src.size(); ++i) {
    const Vector3 a = src[i] - mean_src;
    covariance += (dst[i] - mean_dst) * a.transpose();
    variance_src += a.squaredNorm();
  }
  covariance /= n;
  variance_src /= n;

  const Eigen::JacobiSVD<Matrix3> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vector3 s = Vector3::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2) = -1.0;
  const Matrix3 r = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();

  double scale = 1.0;
  if (with_scale) {
    if (!(variance_src > 1e-300))
      throw Error(ErrorKind::numeric, "align_umeyama: the source points coincide, scale is undefined");
    scale = svd.singularValues().dot(s) / variance_src;
  }
  Alignment out;
  out.scale = scale;
  out.transform = SE3(r, mean_dst - scale * r * mean_src);
  return out;
}

}  // namespace subslam
