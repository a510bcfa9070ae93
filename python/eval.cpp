// Evaluation (ATE, RPE, association), trajectory files, the plot, and the sequence readers.

#include <memory>
#include <optional>
#include <string>

#include "bindings.hpp"
#include "subslam/eval/associate.hpp"
#include "subslam/eval/ate.hpp"
#include "subslam/eval/plot.hpp"
#include "subslam/eval/rpe.hpp"
#include "subslam/eval/trajectory_report.hpp"
#include "subslam/io/sequence.hpp"
#include "subslam/io/trajectory.hpp"
#include "subslam/io/video_source.hpp"

namespace subslam::python {

namespace {

using PoseRows = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// The image as a numpy array that owns the Mat's buffer (no copy).
py::array to_numpy(cv::Mat image) {
  if (!image.isContinuous()) image = image.clone();
  auto* owned = new cv::Mat(std::move(image));
  const py::capsule free_mat(owned, [](void* p) { delete static_cast<cv::Mat*>(p); });
  std::vector<py::ssize_t> shape{owned->rows, owned->cols};
  if (owned->channels() > 1) shape.push_back(owned->channels());
  return py::array_t<std::uint8_t>(shape, owned->data, free_mat);
}

py::tuple frame_tuple(LoadedFrame frame) { return py::make_tuple(frame.timestamp, to_numpy(std::move(frame.image))); }

std::vector<Vector3> points_of(const std::optional<Points>& points) {
  std::vector<Vector3> out;
  if (points)
    for (Eigen::Index i = 0; i < points->rows(); ++i) out.emplace_back(points->row(i).transpose());
  return out;
}

AlignmentKind alignment_kind(const std::string& text) { return parse_alignment_kind(text); }

void bind_metrics(py::module_& m) {
  py::class_<Alignment>(m, "Alignment", "p ↦ scale · R·p + t, taking the estimate onto the ground truth.")
      .def_readonly("scale", &Alignment::scale)
      .def_readonly("transform", &Alignment::transform)
      .def("apply", [](const Alignment& a, const Points& p) -> Points {
             Points out(p.rows(), 3);
             for (Eigen::Index i = 0; i < p.rows(); ++i) out.row(i) = a.apply(Vector3(p.row(i).transpose())).transpose();
             return out;
           }, py::arg("points"), "Maps N×3 positions.")
      .def("apply_pose", [](const Alignment& a, const SE3& pose) { return a.apply(pose); }, py::arg("pose"));

  py::class_<AteResult>(m, "AteResult", "Absolute trajectory error after alignment.")
      .def_readonly("rmse", &AteResult::rmse)
      .def_readonly("mean", &AteResult::mean)
      .def_readonly("median", &AteResult::median)
      .def_readonly("max", &AteResult::max)
      .def_readonly("count", &AteResult::count)
      .def_readonly("alignment", &AteResult::alignment)
      .def_property_readonly("scale", [](const AteResult& a) { return a.alignment.scale; })
      .def_readonly("ground_truth_length", &AteResult::ground_truth_length)
      .def_readonly("collapse_rmse", &AteResult::collapse_rmse,
                    "The ATE of an estimate collapsed to one point: the baseline the rmse must beat.")
      .def_readonly("extent_ratio", &AteResult::extent_ratio)
      .def("collapse_ratio", &AteResult::collapse_ratio, "rmse / collapse_rmse (1 for a collapsed estimate).")
      .def("relative_rmse", &AteResult::relative_rmse)
      .def_property_readonly("errors", [](const AteResult& a) { return a.errors; });

  py::class_<RpeResult>(m, "RpeResult", "Relative pose error over pose pairs `delta` apart.")
      .def_readonly("translation_rmse", &RpeResult::translation_rmse)
      .def_readonly("translation_mean", &RpeResult::translation_mean)
      .def_readonly("rotation_rmse", &RpeResult::rotation_rmse, "Radians.")
      .def_readonly("rotation_mean", &RpeResult::rotation_mean)
      .def_readonly("count", &RpeResult::count);

  py::class_<OrientationError>(m, "OrientationError")
      .def_readonly("rmse_deg", &OrientationError::rmse_deg)
      .def_readonly("mean_deg", &OrientationError::mean_deg)
      .def_readonly("max_deg", &OrientationError::max_deg)
      .def_readonly("count", &OrientationError::count);

  py::class_<TrajectoryReport>(m, "TrajectoryReport", "ATE with what it takes to read it (eval/trajectory_report.hpp).")
      .def_readonly("ate", &TrajectoryReport::ate)
      .def_readonly("orientation", &TrajectoryReport::orientation)
      .def_readonly("rpe", &TrajectoryReport::rpe)
      .def("uninformative", &TrajectoryReport::uninformative)
      .def("warning", &TrajectoryReport::warning)
      .def("summary", &TrajectoryReport::summary)
      .def("json_fields", &TrajectoryReport::json_fields);

  m.def(
      "compute_ate",
      [](const PoseRows& estimate, const PoseRows& ground_truth, const std::string& align, double max_dt) {
        return compute_ate(stamped_poses(estimate), stamped_poses(ground_truth), alignment_kind(align), max_dt);
      },
      py::arg("estimate"), py::arg("ground_truth"), py::arg("align") = "sim3", py::arg("max_dt") = 0.02,
      "ATE of N×8 trajectories (TUM rows) after a 'sim3', 'se3' or 'none' alignment.");
  m.def(
      "evaluate_trajectory",
      [](const PoseRows& estimate, const PoseRows& ground_truth, const std::string& align, double max_dt,
         const std::vector<std::size_t>& components) {
        return evaluate_trajectory(stamped_poses(estimate), stamped_poses(ground_truth), alignment_kind(align),
                                   max_dt, components);
      },
      py::arg("estimate"), py::arg("ground_truth"), py::arg("align") = "sim3", py::arg("max_dt") = 0.02,
      py::arg("components") = std::vector<std::size_t>{},
      "ATE with scale, collapse ratio and extent, orientation error and RPE, as subslam_run reports them.");
  m.def(
      "compute_rpe",
      [](const PoseRows& estimate, const PoseRows& ground_truth, std::size_t delta, double scale, double max_dt) {
        return compute_rpe(stamped_poses(estimate), stamped_poses(ground_truth), delta, scale, max_dt);
      },
      py::arg("estimate"), py::arg("ground_truth"), py::arg("delta") = 1, py::arg("scale") = 1.0,
      py::arg("max_dt") = 0.02);
  m.def(
      "associate",
      [](const PoseRows& estimate, const PoseRows& ground_truth, double max_dt) {
        const std::vector<TimestampMatch> matches =
            associate(stamped_poses(estimate), stamped_poses(ground_truth), max_dt);
        py::array_t<std::int64_t> index({static_cast<py::ssize_t>(matches.size()), py::ssize_t{2}});
        py::array_t<double> dt(static_cast<py::ssize_t>(matches.size()));
        auto ix = index.mutable_unchecked<2>();
        for (std::size_t i = 0; i < matches.size(); ++i) {
          const auto k = static_cast<py::ssize_t>(i);
          ix(k, 0) = static_cast<std::int64_t>(matches[i].estimate);
          ix(k, 1) = static_cast<std::int64_t>(matches[i].ground_truth);
          dt.mutable_at(k) = matches[i].dt;
        }
        return py::make_tuple(index, dt);
      },
      py::arg("estimate"), py::arg("ground_truth"), py::arg("max_dt") = 0.02,
      "Timestamp association: (M×2 index pairs [estimate, ground truth], M time differences).");
}

void bind_files(py::module_& m) {
  m.def("read_trajectory", [](const std::filesystem::path& p) { return tum_rows(read_trajectory(p)); }, py::arg("path"),
        "A TUM, KITTI or EuRoC trajectory file (detected) as N×8 rows.");
  m.def("write_tum_trajectory", [](const std::filesystem::path& p, const PoseRows& poses) {
          write_tum_trajectory(p, stamped_poses(poses));
        }, py::arg("path"), py::arg("poses"), "N×8 rows as a TUM file, written atomically.");
  m.def("write_kitti_poses", [](const std::filesystem::path& p, const PoseRows& poses) {
          write_kitti_poses(p, stamped_poses(poses));
        }, py::arg("path"), py::arg("poses"));
  m.def(
      "plot_trajectories",
      [](const std::filesystem::path& png, const Points& estimate, const std::optional<Points>& ground_truth,
         const std::vector<int>& submap, const std::vector<std::tuple<Vector3, Vector3, bool>>& loops,
         const std::string& title, int width, int height) {
        PlotInput input;
        input.estimate = points_of(estimate);
        input.ground_truth = points_of(ground_truth);
        input.submap = submap;
        for (const auto& [from, to, on] : loops) input.loops.push_back({from, to, on});
        input.title = title;
        input.width = width;
        input.height = height;
        py::gil_scoped_release nogil;
        plot_trajectories(png, input);
      },
      py::arg("path"), py::arg("estimate"), py::arg("ground_truth") = py::none(),
      py::arg("submap") = std::vector<int>{}, py::arg("loops") = std::vector<std::tuple<Vector3, Vector3, bool>>{},
      py::arg("title") = "", py::arg("width") = 1000, py::arg("height") = 800,
      "Draws N×3 estimated positions (already aligned; colored by `submap` ids), the ground "
      "truth in gray and loops (from, to, on; off ones dashed) into a PNG.");
}

void bind_sequences(py::module_& m) {
  py::enum_<DatasetKind>(m, "DatasetKind")
      .value("tum", DatasetKind::tum)
      .value("euroc", DatasetKind::euroc)
      .value("kitti", DatasetKind::kitti)
      .value("folder", DatasetKind::folder)
      .value("video", DatasetKind::video)
      .value("camera", DatasetKind::camera);

  py::class_<Sequence, std::shared_ptr<Sequence>>(m, "Sequence",
                                                  "A dataset's frame list: len(), seq[i] and iteration give "
                                                  "(timestamp, uint8 gray image).")
      .def(py::init([](const std::string& kind, const std::filesystem::path& folder,
                       const std::optional<std::filesystem::path>& config, double fps) {
             py::gil_scoped_release nogil;
             return std::make_shared<Sequence>(Sequence::open(parse_dataset_kind(kind), folder, config, fps));
           }),
           py::arg("kind"), py::arg("folder"), py::arg("config") = py::none(), py::arg("fps") = 30.0,
           "Opens a 'tum', 'euroc', 'kitti' or 'folder' layout; `config` a YAML with Camera.* "
           "keys; `fps` stamps a plain folder's images.")
      .def_property_readonly("name", &Sequence::name)
      .def_property_readonly("root", &Sequence::root)
      .def_property_readonly("camera", &Sequence::camera, "The dataset's calibration, or None.")
      .def_property_readonly("fps", &Sequence::fps)
      .def_property_readonly("timestamps", [](const Sequence& s) {
        std::vector<double> t;
        for (const SequenceFrame& f : s.frames()) t.push_back(f.timestamp);
        return t;
      })
      .def_property_readonly("ground_truth", [](const Sequence& s) { return tum_rows(s.ground_truth()); },
                             "N×8 rows (empty when the dataset has none).")
      .def("__len__", &Sequence::size)
      .def(
          "__getitem__",
          [](const Sequence& s, py::ssize_t index) {
            const auto n = static_cast<py::ssize_t>(s.size());
            if (index < 0) index += n;
            if (index < 0 || index >= n) throw py::index_error("Sequence index out of range");
            const auto i = static_cast<std::size_t>(index);
            LoadedFrame frame{i, s.frames()[i].timestamp, {}};
            {
              py::gil_scoped_release nogil;
              frame.image = s.load_gray(i);
            }
            return frame_tuple(std::move(frame));
          },
          py::arg("index"), "(timestamp, H×W uint8 image); subslam.Error when the file cannot be read.");

  py::class_<VideoSource>(m, "VideoSource", "A video file read frame by frame: iterate for (timestamp, gray image).")
      .def(py::init([](const std::filesystem::path& file, std::optional<std::pair<int, int>> size, double fps) {
             std::optional<cv::Size> expected;
             if (size) expected = cv::Size(size->first, size->second);
             py::gil_scoped_release nogil;
             return VideoSource::open_file(file, expected, fps);
           }),
           py::arg("path"), py::arg("size") = py::none(), py::arg("fps") = 30.0,
           "`size` (width, height) the frames must have; `fps` stamps frames when the file has no rate.")
      .def_property_readonly("name", &VideoSource::name)
      .def_property_readonly("fps", &VideoSource::fps)
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", [](VideoSource& v) {
        std::optional<LoadedFrame> frame;
        {
          py::gil_scoped_release nogil;
          frame = v.next();
        }
        if (!frame) throw py::stop_iteration();
        return frame_tuple(std::move(*frame));
      });
}

}  // namespace

void bind_eval(py::module_& m) {
  bind_metrics(m);
  bind_files(m);
  bind_sequences(m);
}

}  // namespace subslam::python
