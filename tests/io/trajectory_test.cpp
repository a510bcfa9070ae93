// Trajectory files: TUM, KITTI and EuRoC readers, the TUM and KITTI writers, and every
// malformed input the readers must reject with the file and line.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>

#include "io/test_files.hpp"
#include "subslam/io/trajectory.hpp"
#include "support/data.hpp"

using namespace subslam;
using subslam::test::error_of;
using subslam::test::write_text;

TEST_CASE("TUM trajectory round-trips bit for bit") {
  const auto dir = test::scratch_dir("io_tum_roundtrip");
  std::vector<StampedPose> poses = test::helix_trajectory(50, 30.0, 1341841278.8427);
  poses[3].timestamp = std::nextafter(poses[3].timestamp, 1e300);  // full precision matters
  write_tum_trajectory(dir / "traj.txt", poses);
  const auto back = read_tum_trajectory(dir / "traj.txt");
  REQUIRE(back.size() == poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    CHECK(back[i].timestamp == poses[i].timestamp);
    CHECK(back[i].pose.translation() == poses[i].pose.translation());
    // The reader renormalizes the quaternion: equal to the last bits.
    CHECK((back[i].pose.so3().quaternion().coeffs() - poses[i].pose.so3().quaternion().coeffs())
              .norm() < 1e-15);
  }
  CHECK_FALSE(std::filesystem::exists(dir / "traj.txt.tmp~"));
}

TEST_CASE("TUM reader skips comments and blank lines, normalizes rounded quaternions") {
  const auto dir = test::scratch_dir("io_tum_read");
  write_text(dir / "gt.txt",
             "# ground truth\n\n1.0 1 2 3 0 0 0 1\r\n  # indented comment\n2.5\t1 2 3.5 0.7071 0 0 0.7071\n");
  const auto poses = read_tum_trajectory(dir / "gt.txt");
  REQUIRE(poses.size() == 2);
  CHECK(poses[1].timestamp == 2.5);
  CHECK(poses[1].pose.translation().z() == 3.5);
  CHECK(std::abs(poses[1].pose.so3().quaternion().norm() - 1.0) < 1e-15);
  CHECK(detect_trajectory_format(dir / "gt.txt") == TrajectoryFormat::tum);
}

TEST_CASE("Malformed trajectory files name the file and the line") {
  const auto dir = test::scratch_dir("io_trajectory_bad");
  const auto check = [&](const std::string& text, std::size_t line, const std::string& words) {
    write_text(dir / "bad.txt", text);
    const Error e = error_of([&] { (void)read_tum_trajectory(dir / "bad.txt"); });
    CHECK(e.kind() == ErrorKind::parse);
    CHECK(e.line() == line);
    CHECK(e.file() == (dir / "bad.txt").string());
    CHECK_MESSAGE(e.message().find(words) != std::string::npos, e.what());
  };
  check("1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n", 2, "expected 8 numbers");
  check("1 0 0 0 0 0 0 1\n2 0 0 nan 0 0 0 1\n", 2, "not a finite number");
  check("1 0 0 0 0 0 0 1\n2 0 0 inf 0 0 0 1\n", 2, "not a finite number");
  check("1 0 0 0 0 0 0 1\n2 0 0 1x 0 0 0 1\n", 2, "not a finite number");
  check("# c\n1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", 3, "not greater than the previous");
  check("2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", 2, "not greater than the previous");
  check("1 0 0 0 0 0 0 0\n", 1, "quaternion norm");
  check("1 0 0 0 0 0 0 1 9\n", 1, "expected 8 numbers");

  const Error missing = error_of([&] { (void)read_tum_trajectory(dir / "none.txt"); });
  CHECK(missing.kind() == ErrorKind::io);
  CHECK(missing.file() == (dir / "none.txt").string());
  const Error folder = error_of([&] { (void)read_tum_trajectory(dir); });
  CHECK(folder.kind() == ErrorKind::io);
  write_text(dir / "empty.txt", "# nothing\n");
  CHECK(read_tum_trajectory(dir / "empty.txt").empty());
  CHECK(error_of([&] { (void)read_trajectory(dir / "empty.txt"); }).kind() == ErrorKind::parse);
}

TEST_CASE("Writing into a missing folder is an Error and leaves nothing behind") {
  const auto dir = test::scratch_dir("io_write_bad");
  const auto poses = test::helix_trajectory(3);
  const Error e = error_of([&] { write_tum_trajectory(dir / "no" / "such" / "t.txt", poses); });
  CHECK(e.kind() == ErrorKind::io);
  // An existing file is replaced whole.
  write_text(dir / "t.txt", "old\n");
  write_tum_trajectory(dir / "t.txt", poses);
  CHECK(read_tum_trajectory(dir / "t.txt").size() == 3);
}

TEST_CASE("KITTI poses: read, write, stamp, reject") {
  const auto dir = test::scratch_dir("io_kitti_poses");
  const auto poses = test::helix_trajectory(20);
  write_kitti_poses(dir / "00.txt", poses);
  CHECK(detect_trajectory_format(dir / "00.txt") == TrajectoryFormat::kitti);
  const auto back = read_kitti_poses(dir / "00.txt");
  REQUIRE(back.size() == poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    CHECK((back[i].translation() - poses[i].pose.translation()).norm() < 1e-15);
    CHECK((back[i].rotation_matrix() - poses[i].pose.rotation_matrix()).norm() < 1e-14);
  }
  const auto indexed = read_trajectory(dir / "00.txt");
  CHECK(indexed[7].timestamp == 7.0);
  std::vector<double> times(20);
  for (std::size_t i = 0; i < 20; ++i) times[i] = 0.1 * static_cast<double>(i);
  CHECK(read_kitti_trajectory(dir / "00.txt", times)[5].timestamp == times[5]);
  times.pop_back();
  CHECK(error_of([&] { (void)read_kitti_trajectory(dir / "00.txt", times); }).kind() == ErrorKind::parse);

  write_text(dir / "short.txt", "1 0 0 0 0 1 0 0 0 0 1\n");
  CHECK(error_of([&] { (void)read_kitti_poses(dir / "short.txt"); }).message().find("expected 12") != std::string::npos);
  write_text(dir / "skew.txt", "1 0 0 0 0 1 0 0 0 0 -1 0\n");
  CHECK(error_of([&] { (void)read_kitti_poses(dir / "skew.txt"); }).message().find("not a rotation") != std::string::npos);
  write_text(dir / "nan.txt", "1 0 0 0 0 1 0 0 0 0 1 nan\n");
  CHECK(error_of([&] { (void)read_kitti_poses(dir / "nan.txt"); }).line() == 1);

  write_text(dir / "times.txt", "0\n0.1\n0.1\n");
  CHECK(error_of([&] { (void)read_timestamps(dir / "times.txt"); }).line() == 3);
}

TEST_CASE("EuRoC ground-truth csv") {
  const auto dir = test::scratch_dir("io_euroc_csv");
  write_text(dir / "data.csv",
             "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
             "1403715273262142976,0.5,1,2,0,1,0,0,9,9,9\n"
             "1403715273312143104, 0.6, 1, 2, 1, 0, 0, 0\n");
  CHECK(detect_trajectory_format(dir / "data.csv") == TrajectoryFormat::euroc);
  const auto poses = read_euroc_trajectory(dir / "data.csv");
  REQUIRE(poses.size() == 2);
  CHECK(poses[0].timestamp == doctest::Approx(1403715273.262142976).epsilon(1e-15));
  CHECK(poses[1].timestamp - poses[0].timestamp == doctest::Approx(0.050000128).epsilon(1e-6));
  CHECK(poses[0].pose.so3().quaternion().x() == doctest::Approx(1.0));  // w first in the csv
  write_text(dir / "bad.csv", "1403715273262142976,0.5,1,2,0,1,0\n");
  CHECK(error_of([&] { (void)read_euroc_trajectory(dir / "bad.csv"); }).line() == 1);
  write_text(dir / "bad2.csv", "14037152732.5,0.5,1,2,0,1,0,0\n");
  CHECK(error_of([&] { (void)read_euroc_trajectory(dir / "bad2.csv"); }).message().find("not an integer") != std::string::npos);
}

TEST_CASE("Shared data: TUM ground truth and KITTI poses parse") {
  if (auto p = test::shared_data("sequences/tum_fr3_cabinet_sub58/groundtruth.txt")) {
    const auto gt = read_trajectory(*p);
    CHECK(gt.size() == 58);
  }
  if (auto p = test::shared_data("sequences/kitti_07_first160/poses/07.txt")) {
    const auto poses = read_kitti_poses(*p);
    REQUIRE(poses.size() == 160);
    CHECK(poses.front().translation().norm() < 1e-9);
    CHECK(poses.back().translation().norm() > 50.0);
  }
}
