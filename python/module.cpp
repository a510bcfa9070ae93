// The Python module `subslam._subslam`: the exception, SE3, Camera and SystemOptions here; the
// System, the solver and the evaluation in their own translation units, so that a build with
// two jobs compiles them side by side.

#include <cmath>
#include <sstream>

#include "bindings.hpp"
#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/io/camera_yaml.hpp"
#include "subslam/system/options.hpp"
#include "subslam/system/options_yaml.hpp"
#include "subslam/version.hpp"

namespace subslam::python {

std::vector<StampedPose> stamped_poses(const py::array_t<double, py::array::c_style | py::array::forcecast>& rows) {
  if (rows.ndim() != 2 || rows.shape(1) != 8)
    throw Error(ErrorKind::invalid_argument,
                "poses must be an N×8 array [t, tx, ty, tz, qx, qy, qz, qw]");
  const auto r = rows.unchecked<2>();
  std::vector<StampedPose> out(static_cast<std::size_t>(rows.shape(0)));
  for (py::ssize_t i = 0; i < rows.shape(0); ++i) {
    const Eigen::Quaterniond q(r(i, 7), r(i, 4), r(i, 5), r(i, 6));
    if (!(q.norm() > 0.0) || !std::isfinite(q.norm()))
      throw Error(ErrorKind::invalid_argument,
                  "pose row " + std::to_string(i) + " has a quaternion of zero or non-finite norm");
    out[static_cast<std::size_t>(i)] = {r(i, 0), SE3(q.normalized(), Vector3(r(i, 1), r(i, 2), r(i, 3)))};
  }
  return out;
}

cv::Mat image_view(const py::array& image, py::array& keep, const char* what) {
  if (!py::isinstance<py::array_t<std::uint8_t>>(image))
    throw py::value_error(std::string(what) + ": the image must be a uint8 array, got dtype " +
                          py::str(image.dtype()).cast<std::string>());
  const bool gray = image.ndim() == 2;
  if (!gray && !(image.ndim() == 3 && image.shape(2) == 3))
    throw py::value_error(std::string(what) + ": the image must be H×W (gray) or H×W×3 (BGR), got " +
                          py::str(py::cast(std::vector<py::ssize_t>(image.shape(), image.shape() + image.ndim())))
                              .cast<std::string>());
  keep = py::array_t<std::uint8_t, py::array::c_style>::ensure(image);
  if (!keep) throw py::error_already_set();
  const int rows = static_cast<int>(keep.shape(0)), cols = static_cast<int>(keep.shape(1));
  return cv::Mat(rows, cols, gray ? CV_8UC1 : CV_8UC3, const_cast<void*>(keep.data()));
}

namespace {

SE3 se3_from_matrix(const Matrix4& m) {
  if (!m.allFinite()) throw py::value_error("SE3: the matrix is not finite");
  if (!m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)))
    throw py::value_error("SE3: the last row of a 4×4 pose must be [0, 0, 0, 1]");
  return SE3::from_matrix(m);
}

std::string camera_repr(const Camera& c) {
  std::ostringstream out;
  out.precision(10);
  const Distortion& d = c.distortion();
  out << "Camera(fx=" << c.fx() << ", fy=" << c.fy() << ", cx=" << c.cx() << ", cy=" << c.cy()
      << ", width=" << c.width() << ", height=" << c.height();
  if (c.has_distortion())
    out << ", k1=" << d.k1 << ", k2=" << d.k2 << ", p1=" << d.p1 << ", p2=" << d.p2 << ", k3=" << d.k3;
  out << ')';
  return out.str();
}

// Every SystemOptions field, for the attributes, the keyword constructor and the repr.
#define SUBSLAM_PY_OPTIONS(X)                                                                    \
  X(keyframe_min_rotation_deg) X(keyframe_min_parallax_deg) X(keyframe_min_descriptor_distance)  \
  X(keyframe_min_inlier_share) X(tracking_min_inliers) X(loop_min_inliers) X(loop_candidates)    \
  X(loop_min_index_gap) X(promote_last_tracked_frame) X(keyframe_strict_on_two_view)           \
  X(recovery_keyframes) X(pnp_min_inliers)                                                       \
  X(pnp_reprojection_px) X(triangulation_min_parallax_deg) X(edge_scale) X(information_scale)    \
  X(switch_prior_information) X(min_scale_points) X(local_refinement_window)                     \
  X(local_refinement_iterations) X(final_refinement_iterations) X(correct_scale_drift)          \
  X(scale_drift_tolerance)                                                                       \
  X(scale_drift_loop_weight) X(local_map_keyframes) X(map_min_inliers) X(map_search_radius_px)   \
  X(map_distance_factor) X(map_ratio) X(map_cull_found_share) X(regular_optimization_edges)      \
  X(regular_iterations) X(free_time_iterations) X(final_iterations) X(switch_off_threshold)      \
  X(end_condition_count) X(synchronous) X(keep_keyframe_images)

void bind_options(py::module_& m) {
  py::enum_<EdgeScale>(m, "EdgeScale", "How the translation of an edge is scaled.")
      .value("unit", EdgeScale::unit)
      .value("propagated", EdgeScale::propagated);

  py::class_<SystemOptions> options(m, "SystemOptions",
                                    "Options of the SLAM system (docs/system.md); every C++ field is an "
                                    "attribute. SystemOptions(**fields) validates.");
  options.def(py::init([](const py::kwargs& fields) {
                py::object o = py::cast(SystemOptions{});
                for (const auto& [key, value] : fields) {
                  if (!py::hasattr(o, key))
                    throw py::type_error("SystemOptions: unknown option '" + py::str(key).cast<std::string>() + "'");
                  py::setattr(o, key, value);
                }
                SystemOptions out = o.cast<SystemOptions>();
                out.validate();
                return out;
              }),
              "Options with the given fields changed from their defaults; raises subslam.Error "
              "naming the first field out of its domain.");
#define SUBSLAM_PY_FIELD(name) options.def_readwrite(#name, &SystemOptions::name);
  SUBSLAM_PY_OPTIONS(SUBSLAM_PY_FIELD)
#undef SUBSLAM_PY_FIELD
  options.attr("fields") = py::tuple(py::cast(std::vector<std::string>{
#define SUBSLAM_PY_NAME(name) #name,
      SUBSLAM_PY_OPTIONS(SUBSLAM_PY_NAME)
#undef SUBSLAM_PY_NAME
  }));
  options
      .def("validate", &SystemOptions::validate,
           "Raises subslam.Error(kind invalid_argument) naming the first option out of its domain.")
      .def_static(
          "from_yaml",
          [](const std::filesystem::path& path, std::optional<SystemOptions> base) {
            SystemOptions out = base.value_or(SystemOptions{});
            load_system_options(path, out);
            out.validate();
            return out;
          },
          py::arg("path"), py::arg("base") = py::none(),
          "The `System.<name>` keys of a YAML file over `base` (default options when None); "
          "unknown keys, bad values and a missing file raise subslam.Error.")
      .def("__copy__", [](const SystemOptions& o) { return o; })
      .def("__deepcopy__", [](const SystemOptions& o, const py::dict&) { return o; })
      .def("__repr__", [](const SystemOptions& o) {
        const py::object self = py::cast(o);
        std::string out = "SystemOptions(";
        const char* sep = "";
        for (const py::handle name : py::tuple(self.attr("fields"))) {
          out += sep + name.cast<std::string>() + "=" + py::repr(self.attr(name)).cast<std::string>();
          sep = ", ";
        }
        return out + ")";
      });
}

void bind_se3(py::module_& m) {
  py::class_<SE3>(m, "SE3",
                  "A rigid transform (rotation and translation). `a @ b` composes, `T @ p` maps a "
                  "point (3,) or points (N, 3); matrix() is the 4×4 homogeneous form.")
      .def(py::init<>(), "The identity.")
      .def(py::init(&se3_from_matrix), py::arg("matrix"),
           "From a 4×4 homogeneous matrix (the rotation block is projected onto SO(3)).")
      .def(py::init([](const Matrix3& rotation, const Vector3& translation) {
             if (!rotation.allFinite() || !translation.allFinite()) throw py::value_error("SE3: not finite");
             return SE3(rotation, translation);
           }),
           py::arg("rotation"), py::arg("translation"))
      .def_static(
          "from_quaternion",
          [](const Eigen::Vector4d& xyzw, const Vector3& translation) {
            const Eigen::Quaterniond q(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
            if (!(q.norm() > 0.0) || !std::isfinite(q.norm()) || !translation.allFinite())
              throw py::value_error("SE3.from_quaternion: need a finite quaternion of non-zero norm");
            return SE3(q.normalized(), translation);
          },
          py::arg("xyzw"), py::arg("translation"), "From a quaternion [qx, qy, qz, qw] and a translation.")
      .def_static("identity", &SE3::identity)
      .def_static(
          "exp", [](const Vector6& xi) { return SE3::exp(xi); }, py::arg("xi"),
          "exp of the tangent vector xi = [translation part; rotation part].")
      .def("log", [](const SE3& t) { return t.log(); }, "The tangent vector [υ; ω], the inverse of exp.")
      .def("inverse", [](const SE3& t) { return t.inverse(); })
      .def("compose", [](const SE3& a, const SE3& b) { return a.compose(b); }, py::arg("other"))
      .def("between", [](const SE3& a, const SE3& b) { return a.between(b); }, py::arg("other"),
           "a⁻¹ · b.")
      .def("__matmul__", [](const SE3& a, const SE3& b) { return a * b; }, py::is_operator())
      .def(
          "__matmul__",
          [](const SE3& a, const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& points)
              -> Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> {
            return (points * a.rotation_matrix().transpose()).rowwise() + a.translation().transpose();
          },
          py::is_operator())
      .def("act", [](const SE3& a, const Vector3& p) -> Vector3 { return a * p; }, py::arg("point"))
      .def("matrix", &SE3::matrix, "The 4×4 homogeneous matrix.")
      .def("adjoint", &SE3::adjoint)
      .def_property_readonly("rotation", &SE3::rotation_matrix, "3×3 rotation matrix.")
      .def_property_readonly("translation", [](const SE3& t) -> Vector3 { return t.translation(); })
      .def_property_readonly(
          "quaternion",
          [](const SE3& t) {
            const Eigen::Quaterniond& q = t.quaternion();
            return Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
          },
          "[qx, qy, qz, qw], as a TUM file orders it.")
      .def("__array__", [](const SE3& t, const py::object&) { return Matrix4(t.matrix()); },
           py::arg("dtype") = py::none())
      .def("__copy__", [](const SE3& t) { return t; })
      .def("__deepcopy__", [](const SE3& t, const py::dict&) { return t; })
      .def(py::pickle([](const SE3& t) { return Matrix4(t.matrix()); },
                      [](const Matrix4& m) { return se3_from_matrix(m); }))
      .def("__repr__", [](const SE3& t) {
        std::ostringstream out;
        out.precision(6);
        const Eigen::Quaterniond& q = t.quaternion();
        out << "SE3(t=[" << t.translation().x() << ", " << t.translation().y() << ", "
            << t.translation().z() << "], q=[" << q.x() << ", " << q.y() << ", " << q.z() << ", "
            << q.w() << "])";
        return out.str();
      });
}

void bind_camera(py::module_& m) {
  py::class_<Camera>(m, "Camera", "Pinhole camera with radial-tangential distortion (OpenCV's k1 k2 p1 p2 k3).")
      .def(py::init([](double fx, double fy, double cx, double cy, int width, int height, double k1,
                       double k2, double p1, double p2, double k3) {
             return Camera(fx, fy, cx, cy, width, height, Distortion{k1, k2, p1, p2, k3});
           }),
           py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"), py::arg("width"),
           py::arg("height"), py::kw_only(), py::arg("k1") = 0.0, py::arg("k2") = 0.0,
           py::arg("p1") = 0.0, py::arg("p2") = 0.0, py::arg("k3") = 0.0,
           "Raises subslam.Error for focal lengths or an image size that are not positive.")
      .def_static(
          "from_yaml", [](const std::filesystem::path& path) { return load_camera_settings(path).camera; },
          py::arg("path"), "From the ORB-SLAM-style `Camera.*` keys of a YAML file.")
      .def(
          "to_yaml",
          [](const Camera& c, const std::filesystem::path& path, std::optional<double> fps) {
            write_camera_yaml(path, c, fps);
          },
          py::arg("path"), py::arg("fps") = py::none())
      .def_property_readonly("fx", &Camera::fx)
      .def_property_readonly("fy", &Camera::fy)
      .def_property_readonly("cx", &Camera::cx)
      .def_property_readonly("cy", &Camera::cy)
      .def_property_readonly("width", &Camera::width)
      .def_property_readonly("height", &Camera::height)
      .def_property_readonly("K", &Camera::K, "3×3 intrinsic matrix.")
      .def_property_readonly(
          "distortion",
          [](const Camera& c) {
            const Distortion& d = c.distortion();
            return py::make_tuple(d.k1, d.k2, d.p1, d.p2, d.k3);
          },
          "(k1, k2, p1, p2, k3).")
      .def("project", &Camera::project_if_visible, py::arg("point"), py::arg("border") = 0.0,
           "Pixel (u, v) of a camera-frame point, or None when it is behind or outside the image.")
      .def("unproject", &Camera::unproject, py::arg("pixel"), "The ray [x, y, 1] through a pixel (undistorted).")
      .def("scaled", &Camera::scaled, py::arg("factor"))
      .def("__repr__", &camera_repr);
}

}  // namespace

}  // namespace subslam::python

PYBIND11_MODULE(_subslam, m) {
  namespace py = pybind11;
  using namespace subslam;
  m.doc() = "subslam: monocular visual SLAM on a submap pose graph (the compiled part of the package).";
  m.attr("__version__") = std::to_string(version_major) + "." + std::to_string(version_minor) + "." +
                          std::to_string(version_patch);

  // One class for every C++ subslam::Error, with the C++ message as its text and the kind,
  // file and line as attributes; a RuntimeError, so that generic handlers still catch it.
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      py::object instance = py::reinterpret_borrow<py::object>(error.ptr())(e.what());
      instance.attr("kind") = std::string(to_string(e.kind()));
      instance.attr("file") = e.file();
      instance.attr("line") = e.line();
      instance.attr("message") = e.message();
      PyErr_SetObject(error.ptr(), instance.ptr());
    }
  });

  python::bind_se3(m);
  python::bind_camera(m);
  python::bind_options(m);
  python::bind_system(m);
  python::bind_solver(m);
  python::bind_eval(m);
}
