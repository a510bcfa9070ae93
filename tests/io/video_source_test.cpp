// VideoSource on MJPG AVI files written here from rendered frames (MJPG needs no external
// codec): frames, sizes and timestamps read back, and the errors of a missing file, a file
// that is not a video and a truncated video. Also leaves `room.avi` with its camera and ground
// truth in the scratch folder for the examples' end-to-end run (fixture room_video).
#include <doctest/doctest.h>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io/test_files.hpp"
#include "subslam/io/camera_yaml.hpp"
#include "subslam/io/trajectory.hpp"
#include "subslam/io/video_source.hpp"
#include "subslam/sim/renderer.hpp"
#include "subslam/sim/trajectory.hpp"
#include "support/data.hpp"

using namespace subslam;
using subslam::test::error_of;

namespace {

constexpr double kFps = 10.0;
constexpr int kFrames = 30;
const Camera kCamera(400.0, 400.0, 319.5, 239.5, 640, 480);

/// The first kFrames poses of the simulator's room loop, rendered and written in color (BGR),
/// as a camera would deliver them, to `file`; returns the poses stamped i / kFps.
std::vector<StampedPose> write_room_video(const std::filesystem::path& file) {
  const sim::Renderer renderer(sim::make_room());
  const std::vector<SE3> poses = sim::loop_trajectory();
  cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), kFps,
                         cv::Size(kCamera.width(), kCamera.height()));
  REQUIRE(writer.isOpened());
  std::vector<StampedPose> truth;
  for (int i = 0; i < kFrames; ++i) {
    const SE3& pose = poses[static_cast<std::size_t>(i)];
    cv::Mat color;
    cv::cvtColor(renderer.render(pose, kCamera), color, cv::COLOR_GRAY2BGR);
    writer.write(color);
    truth.push_back({i / kFps, pose});
  }
  writer.release();
  return truth;
}

/// room.avi (written once per test run) with room_camera.yaml and room_groundtruth.txt next to it.
const std::filesystem::path& room_video() {
  static const std::filesystem::path file = [] {
    const std::filesystem::path dir = test::scratch_dir("video");
    const std::filesystem::path video = dir / "room.avi";
    write_tum_trajectory(dir / "room_groundtruth.txt", write_room_video(video));
    write_camera_yaml(dir / "room_camera.yaml", kCamera, kFps);
    return video;
  }();
  return file;
}

std::vector<LoadedFrame> read_all(VideoSource& source) {
  std::vector<LoadedFrame> frames;
  while (auto frame = source.next()) frames.push_back(std::move(*frame));
  return frames;
}

}  // namespace

TEST_CASE("VideoSource reads back an MJPG AVI: every frame, gray, its size, stamped i / fps") {
  VideoSource source = VideoSource::open_file(room_video(), cv::Size(640, 480));
  CHECK(source.name() == room_video().string());
  CHECK_FALSE(source.live());
  REQUIRE(source.fps());
  CHECK(*source.fps() == doctest::Approx(kFps));
  CHECK(source.announced_frames() == std::size_t{kFrames});
  const std::vector<LoadedFrame> frames = read_all(source);
  REQUIRE(frames.size() == std::size_t{kFrames});
  for (std::size_t i = 0; i < frames.size(); ++i) {
    CHECK(frames[i].index == i);
    CHECK(frames[i].image.type() == CV_8UC1);
    CHECK(frames[i].image.size() == cv::Size(640, 480));
    CHECK(frames[i].timestamp == doctest::Approx(static_cast<double>(i) / kFps).epsilon(1e-9));
  }
  CHECK_FALSE(source.ended_early());
  CHECK_FALSE(source.next());
}

TEST_CASE("VideoSource: JPEG re-encoding keeps the rendered image within a few gray levels") {
  VideoSource source = VideoSource::open_file(room_video());
  const cv::Mat decoded = source.next().value().image;
  const cv::Mat rendered = sim::Renderer(sim::make_room()).render(sim::loop_trajectory().front(), kCamera);
  CHECK(cv::norm(decoded, rendered, cv::NORM_L1) / static_cast<double>(rendered.total()) < 4.0);
}

TEST_CASE("VideoSource: frames of another size than the camera's are an Error naming the file") {
  const Error e = error_of([] { (void)VideoSource::open_file(room_video(), cv::Size(320, 240)); });
  CHECK(e.kind() == ErrorKind::invalid_argument);
  CHECK(std::string(e.what()).find("room.avi") != std::string::npos);
  CHECK(std::string(e.what()).find("640x480 but the camera expects 320x240") != std::string::npos);
}

TEST_CASE("VideoSource: a missing file and a file that is not a video are Errors naming the file") {
  const std::filesystem::path missing = test::scratch_dir("video_missing") / "none.avi";
  const Error not_found = error_of([&] { (void)VideoSource::open_file(missing); });
  CHECK(not_found.kind() == ErrorKind::io);
  CHECK(std::string(not_found.what()).find("none.avi: video file not found") != std::string::npos);

  const std::filesystem::path text = test::scratch_dir("video_text") / "notes.avi";
  test::write_text(text, "these are notes, not a video\n");
  const Error not_video = error_of([&] { (void)VideoSource::open_file(text); });
  CHECK(not_video.kind() == ErrorKind::parse);
  CHECK(std::string(not_video.what()).find("notes.avi") != std::string::npos);

  CHECK_THROWS_AS((void)VideoSource::open_file(room_video(), {}, 0.0), Error);
}

TEST_CASE("VideoSource: a truncated video gives the frames that decode, then ends with a warning") {
  const std::vector<char> bytes = test::read_bytes(room_video());
  const std::filesystem::path half = test::scratch_dir("video_truncated") / "half.avi";
  test::write_text(half, std::string(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() / 2)));
  VideoSource source = VideoSource::open_file(half, cv::Size(640, 480));
  const std::vector<LoadedFrame> frames = read_all(source);
  CHECK(frames.size() >= 1);
  CHECK(frames.size() < std::size_t{kFrames});
  CHECK(source.ended_early());
  CHECK_FALSE(source.next());
}
