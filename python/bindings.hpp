#pragma once
// What the translation units of the Python module share: the conversions between subslam's
// value types and numpy arrays, and the image view that `System.process` and the Relocalizer
// read without a copy.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "subslam/core/se3.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam::python {

namespace py = pybind11;

void bind_core(py::module_& m);
void bind_system(py::module_& m);
void bind_solver(py::module_& m);
void bind_eval(py::module_& m);

/// Poses as the N×8 rows [t, tx, ty, tz, qx, qy, qz, qw] of a TUM trajectory file.
inline py::array_t<double> tum_rows(std::span<const StampedPose> poses) {
  py::array_t<double> out({static_cast<py::ssize_t>(poses.size()), py::ssize_t{8}});
  auto rows = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto r = static_cast<py::ssize_t>(i);
    const Vector3& t = poses[i].pose.translation();
    const Eigen::Quaterniond& q = poses[i].pose.quaternion();
    const double values[8] = {poses[i].timestamp, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
    for (py::ssize_t c = 0; c < 8; ++c) rows(r, c) = values[c];
  }
  return out;
}

/// The inverse of tum_rows; Error(invalid_argument) unless the array is N×8 and every
/// quaternion has a positive norm.
std::vector<StampedPose> stamped_poses(const py::array_t<double, py::array::c_style | py::array::forcecast>& rows);

/// A cv::Mat over a numpy image's memory: uint8, H×W or H×W×3 (BGR), C-contiguous rows. A
/// non-contiguous array is copied once (into `keep`); any other dtype or shape is a ValueError
/// naming what was given, since converting e.g. a float image in [0, 1] would feed garbage.
cv::Mat image_view(const py::array& image, py::array& keep, const char* what);

}  // namespace subslam::python
