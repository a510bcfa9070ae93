#pragma once
// Trajectory files: TUM (`timestamp tx ty tz qx qy qz qw`), KITTI odometry poses (12 numbers, the
// row-major 3×4 [R|t] per line) and EuRoC/ASL ground-truth csv (`ns, px, py, pz, qw, qx, qy, qz,
// ...`). Every pose is camera-to-world (X = T_world_cam); for EuRoC it is the body (IMU) frame,
// see `EurocCamera::body_to_camera` for the step to cam0.
//
// Readers check every line: a short line, a non-number, NaN/inf, a quaternion far from unit
// length, a rotation block that is not a rotation, a negative timestamp or one not greater than
// the previous one is an Error(parse) naming the file and line. Writers replace the file atomically and write
// every number in its shortest round-trip form (no precision is lost).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/io/text.hpp"

namespace subslam {

struct StampedPose {
  double timestamp = 0.0;  ///< seconds
  SE3 pose;                ///< camera-to-world, X = T_world_cam
};

enum class TrajectoryFormat { tum, kitti, euroc };

namespace detail {

inline SE3 pose_from_quaternion(const LineReader& reader, const Vector3& t, double qw, double qx,
                                double qy, double qz) {
  const Eigen::Quaterniond q(qw, qx, qy, qz);
  const double norm = q.norm();
  // Files round to a few digits, so the norm is near but not at 1; far from 1 means a wrong
  // column order or garbage.
  if (!(std::abs(norm - 1.0) < 0.1))
    reader.fail("quaternion norm " + std::to_string(norm) + " is far from 1");
  return SE3(q.normalized(), t);
}

inline SE3 pose_from_rows(const LineReader& reader, const double* m) {
  Matrix3 r;
  r << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  const Vector3 t(m[3], m[7], m[11]);
  if (!((r.transpose() * r - Matrix3::Identity()).norm() < 1e-2) || !(r.determinant() > 0.0))
    reader.fail("the 3x3 block is not a rotation matrix");
  return SE3(r, t);  // projected onto SO(3): files keep only a few digits
}

inline void check_increasing(const LineReader& reader, double previous, double current,
                             bool first) {
  // Clocks of the supported datasets count from an epoch or from the first frame.
  if (current < 0.0) reader.fail("timestamp " + std::to_string(current) + " is negative");
  if (!first && !(current > previous))
    reader.fail("timestamp " + std::to_string(current) +
                " is not greater than the previous one (" + std::to_string(previous) + ")");
}

/// Seconds from EuRoC's integer nanoseconds, split so that the integer part stays exact.
inline double seconds_from_nanoseconds(std::int64_t ns) {
  return static_cast<double>(ns / 1000000000) + static_cast<double>(ns % 1000000000) * 1e-9;
}

}  // namespace detail

/// Reads a TUM trajectory file (comments '#' and blank lines skipped).
inline std::vector<StampedPose> read_tum_trajectory(const std::filesystem::path& file) {
  detail::LineReader reader(file);
  std::vector<StampedPose> poses;
  std::vector<std::string_view> fields;
  std::string_view line;
  while (reader.next(line)) {
    detail::split_fields(line, " \t", fields);
    if (fields.size() != 8)
      reader.fail("expected 8 numbers (timestamp tx ty tz qx qy qz qw), found " +
                  std::to_string(fields.size()));
    double v[8];
    for (int i = 0; i < 8; ++i)
      v[i] = detail::parse_double(reader, fields[static_cast<std::size_t>(i)],
                                  i == 0 ? "timestamp" : "pose value");
    detail::check_increasing(reader, poses.empty() ? 0.0 : poses.back().timestamp, v[0],
                             poses.empty());
    poses.push_back({v[0], detail::pose_from_quaternion(reader, Vector3(v[1], v[2], v[3]), v[7],
                                                        v[4], v[5], v[6])});
  }
  return poses;
}

namespace detail {

/// Writes `header`, then one line of space-separated numbers per pose, atomically:
/// `numbers(pose, add)` calls add(value) for each number of the line.
template <class Numbers>
void write_pose_lines(const std::filesystem::path& file, std::string_view header,
                      std::span<const StampedPose> poses, Numbers numbers) {
  write_file_atomically(file, [&](std::ostream& out) {
    out << header;
    std::string line;
    for (const StampedPose& p : poses) {
      line.clear();
      numbers(p, [&line](double value) {
        if (!line.empty()) line.push_back(' ');
        append_double(line, value);
      });
      line.push_back('\n');
      out << line;
    }
  });
}

}  // namespace detail

/// Writes `timestamp tx ty tz qx qy qz qw` per pose, atomically, with a header comment.
inline void write_tum_trajectory(const std::filesystem::path& file,
                                 std::span<const StampedPose> poses) {
  detail::write_pose_lines(file, "# timestamp tx ty tz qx qy qz qw (camera-to-world)\n", poses,
                           [](const StampedPose& p, auto add) {
                             const Eigen::Quaterniond& q = p.pose.so3().quaternion();
                             const Vector3& t = p.pose.translation();
                             for (const double value :
                                  {p.timestamp, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()})
                               add(value);
                           });
}

/// Reads a KITTI odometry pose file: one row-major 3×4 [R|t] per line (T_world_cam).
inline std::vector<SE3> read_kitti_poses(const std::filesystem::path& file) {
  detail::LineReader reader(file);
  std::vector<SE3> poses;
  std::vector<std::string_view> fields;
  std::string_view line;
  while (reader.next(line)) {
    detail::split_fields(line, " \t", fields);
    if (fields.size() != 12)
      reader.fail("expected 12 numbers (a row-major 3x4 pose), found " +
                  std::to_string(fields.size()));
    double m[12];
    for (std::size_t i = 0; i < 12; ++i) m[i] = detail::parse_double(reader, fields[i], "pose value");
    poses.push_back(detail::pose_from_rows(reader, m));
  }
  return poses;
}

/// Writes one row-major 3×4 [R|t] per pose (timestamps are not part of the format).
inline void write_kitti_poses(const std::filesystem::path& file, std::span<const StampedPose> poses) {
  detail::write_pose_lines(file, "", poses, [](const StampedPose& p, auto add) {
    const Matrix3 r = p.pose.rotation_matrix();
    const Vector3& t = p.pose.translation();
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 4; ++col) add(col < 3 ? r(row, col) : t(row));
  });
}

/// Reads one number per line (KITTI `times.txt`), which must increase.
inline std::vector<double> read_timestamps(const std::filesystem::path& file) {
  detail::LineReader reader(file);
  std::vector<double> times;
  std::vector<std::string_view> fields;
  std::string_view line;
  while (reader.next(line)) {
    detail::split_fields(line, " \t", fields);
    if (fields.size() != 1)
      reader.fail("expected one timestamp per line, found " + std::to_string(fields.size()) +
                  " fields");
    const double t = detail::parse_double(reader, fields[0], "timestamp");
    detail::check_increasing(reader, times.empty() ? 0.0 : times.back(), t, times.empty());
    times.push_back(t);
  }
  return times;
}

/// KITTI poses stamped with `timestamps` (one per pose, else an Error), or with the pose index
/// (0, 1, 2, ...) when `timestamps` is empty.
inline std::vector<StampedPose> read_kitti_trajectory(const std::filesystem::path& file,
                                                      std::span<const double> timestamps = {}) {
  const std::vector<SE3> poses = read_kitti_poses(file);
  if (!timestamps.empty() && timestamps.size() != poses.size())
    throw Error(ErrorKind::parse, file.string(),
                "has " + std::to_string(poses.size()) + " poses but " +
                    std::to_string(timestamps.size()) + " timestamps were given");
  std::vector<StampedPose> out(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i)
    out[i] = {timestamps.empty() ? static_cast<double>(i) : timestamps[i], poses[i]};
  return out;
}

/// Reads an EuRoC/ASL ground-truth csv (`#timestamp [ns], px, py, pz, qw, qx, qy, qz, ...`):
/// T_world_body, seconds.
inline std::vector<StampedPose> read_euroc_trajectory(const std::filesystem::path& file) {
  detail::LineReader reader(file);
  std::vector<StampedPose> poses;
  std::vector<std::string_view> fields;
  std::string_view line;
  while (reader.next(line)) {
    detail::split_fields(line, ",", fields);
    if (fields.size() < 8)
      reader.fail("expected at least 8 fields (ns, px, py, pz, qw, qx, qy, qz), found " +
                  std::to_string(fields.size()));
    const double t =
        detail::seconds_from_nanoseconds(detail::parse_int64(reader, fields[0], "timestamp [ns]"));
    double v[7];
    for (std::size_t i = 0; i < 7; ++i) v[i] = detail::parse_double(reader, fields[i + 1], "pose value");
    detail::check_increasing(reader, poses.empty() ? 0.0 : poses.back().timestamp, t, poses.empty());
    poses.push_back(
        {t, detail::pose_from_quaternion(reader, Vector3(v[0], v[1], v[2]), v[3], v[4], v[5], v[6])});
  }
  return poses;
}

/// Guesses the format from the first line with content: commas → EuRoC csv, 8 numbers → TUM,
/// 12 numbers → KITTI.
inline TrajectoryFormat detect_trajectory_format(const std::filesystem::path& file) {
  detail::LineReader reader(file);
  std::string_view line;
  if (!reader.next(line)) throw Error(ErrorKind::parse, file.string(), "holds no poses");
  if (line.find(',') != std::string_view::npos) return TrajectoryFormat::euroc;
  std::vector<std::string_view> fields;
  detail::split_fields(line, " \t", fields);
  if (fields.size() == 8) return TrajectoryFormat::tum;
  if (fields.size() == 12) return TrajectoryFormat::kitti;
  reader.fail("unknown trajectory format: " + std::to_string(fields.size()) +
              " fields (TUM has 8, KITTI 12, EuRoC csv uses commas)");
}

/// Any of the three formats (detected); KITTI poses are stamped with their index.
inline std::vector<StampedPose> read_trajectory(const std::filesystem::path& file) {
  switch (detect_trajectory_format(file)) {
    case TrajectoryFormat::tum: return read_tum_trajectory(file);
    case TrajectoryFormat::kitti: return read_kitti_trajectory(file);
    case TrajectoryFormat::euroc: return read_euroc_trajectory(file);
  }
  return {};
}

}  // namespace subslam
