#pragma once
// EuRoC MAV / ASL layout (Burri et al., IJRR 2016): `mav0/cam0/data.csv` lists `ns,filename`
// (images in `mav0/cam0/data/`), `mav0/cam0/sensor.yaml` holds the intrinsics, the
// radial-tangential distortion and T_BS (cam0 in the body frame), and
// `mav0/state_groundtruth_estimate0/data.csv` the body (IMU) poses at 200 Hz. The ground truth
// is returned for the camera: T_world_cam = T_world_body · T_BS.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "subslam/core/log.hpp"
#include "subslam/io/sequence_data.hpp"
#include "subslam/io/text.hpp"
#include "subslam/io/trajectory.hpp"
#include "subslam/io/yaml_config.hpp"

namespace subslam {

struct EurocCamera {
  Camera camera;
  SE3 body_to_camera;  ///< T_BS: the camera's pose in the body frame (p_B = T_BS·p_S)
  std::optional<double> fps;
};

/// Reads an ASL `sensor.yaml` of a pinhole, radial-tangential camera.
inline EurocCamera read_euroc_sensor_yaml(const std::filesystem::path& file) {
  const YamlConfig yaml(file);
  const std::string model = yaml.get_string("camera_model", "pinhole");
  if (model != "pinhole") yaml.fail("camera_model", "only 'pinhole' is supported, got '" + model + "'");
  const std::string distortion = yaml.get_string("distortion_model", "radial-tangential");
  if (distortion != "radial-tangential" && distortion != "radtan")
    yaml.fail("distortion_model", "only 'radial-tangential' is supported, got '" + distortion + "'");
  const std::vector<double> k = yaml.get_doubles("intrinsics", 4);
  const std::vector<double> size = yaml.get_doubles("resolution", 2);
  const std::vector<double> dc = yaml.get_doubles("distortion_coefficients");
  if (dc.size() != 4 && dc.size() != 5)
    yaml.fail("distortion_coefficients", "expected 4 or 5 numbers (k1 k2 p1 p2 [k3])");
  Distortion d{dc[0], dc[1], dc[2], dc[3], dc.size() == 5 ? dc[4] : 0.0};

  const YamlNode& t_bs = yaml.node("T_BS");
  if (t_bs.empty()) yaml.fail("T_BS", "missing");
  const std::vector<double> m = yaml.to_doubles(yaml.child(t_bs, "T_BS", "data"), "T_BS.data", 16);
  Matrix4 t;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) t(r, c) = m[static_cast<std::size_t>(4 * r + c)];
  const Matrix3 rot = t.topLeftCorner<3, 3>();
  if (!((rot.transpose() * rot - Matrix3::Identity()).norm() < 1e-2) || !(rot.determinant() > 0.0))
    yaml.fail("T_BS", "the rotation block is not a rotation matrix");

  try {
    EurocCamera out{Camera(k[0], k[1], k[2], k[3], static_cast<int>(size[0]),
                           static_cast<int>(size[1]), d),
                    SE3::from_matrix(t), std::nullopt};
    if (yaml.has("rate_hz")) out.fps = yaml.get_double("rate_hz");
    return out;
  } catch (const Error& e) {
    throw Error(ErrorKind::parse, file.string(), e.message());
  }
}

namespace detail {

/// The `mav0` folder of an EuRoC sequence given as the sequence folder or as `mav0` itself.
inline std::filesystem::path find_euroc_mav0(const std::filesystem::path& folder) {
  require_folder(folder, "EuRoC sequence");
  std::error_code ec;
  if (std::filesystem::is_directory(folder / "mav0" / "cam0", ec)) return folder / "mav0";
  if (std::filesystem::is_directory(folder / "cam0", ec)) return folder;
  throw Error(ErrorKind::io, folder.string(), "no mav0/cam0 folder: not an EuRoC/ASL sequence");
}

}  // namespace detail

/// The frames of an ASL camera csv (`#timestamp [ns],filename`), images in `data_folder`.
inline std::vector<SequenceFrame> read_euroc_image_list(const std::filesystem::path& csv,
                                                        const std::filesystem::path& data_folder) {
  detail::LineReader reader(csv);
  std::vector<SequenceFrame> frames;
  std::vector<std::string_view> fields;
  std::string_view line;
  while (reader.next(line)) {
    detail::split_fields(line, ",", fields);
    if (fields.size() < 2)
      reader.fail("expected 'timestamp [ns],filename', found " + std::to_string(fields.size()) + " field(s)");
    const double t =
        detail::seconds_from_nanoseconds(detail::parse_int64(reader, fields[0], "timestamp [ns]"));
    detail::check_increasing(reader, frames.empty() ? 0.0 : frames.back().timestamp, t, frames.empty());
    const std::filesystem::path image = data_folder / std::string(fields[1]);
    if (!detail::is_file(image)) reader.fail("image " + image.string() + " not found");
    frames.push_back({t, image});
  }
  if (frames.empty()) throw Error(ErrorKind::parse, csv.string(), "lists no images");
  return frames;
}

/// An EuRoC/ASL sequence (the folder holding `mav0`, or `mav0` itself), camera cam0.
inline SequenceData read_euroc_sequence(const std::filesystem::path& folder) {
  const std::filesystem::path mav0 = detail::find_euroc_mav0(folder);
  const std::filesystem::path cam0 = mav0 / "cam0";
  SequenceData data;
  data.root = mav0.parent_path();
  data.name = detail::folder_name(folder.filename() == "mav0" ? mav0.parent_path() : folder);
  const auto csv = cam0 / "data.csv";
  if (!detail::is_file(csv)) throw Error(ErrorKind::io, csv.string(), "EuRoC image list not found");
  data.frames = read_euroc_image_list(csv, cam0 / "data");

  std::optional<SE3> body_to_camera;
  if (const auto sensor = cam0 / "sensor.yaml"; detail::is_file(sensor)) {
    const EurocCamera cam = read_euroc_sensor_yaml(sensor);
    data.camera = cam.camera;
    data.fps = cam.fps;
    body_to_camera = cam.body_to_camera;
  }
  if (const auto gt = mav0 / "state_groundtruth_estimate0" / "data.csv"; detail::is_file(gt)) {
    data.ground_truth = read_euroc_trajectory(gt);
    if (body_to_camera) {
      for (StampedPose& p : data.ground_truth) p.pose = p.pose * *body_to_camera;
    } else {
      log_message(LogLevel::warning, gt.string(),
                  ": no cam0/sensor.yaml, so the ground truth stays in the body frame");
    }
  }
  return data;
}

}  // namespace subslam
