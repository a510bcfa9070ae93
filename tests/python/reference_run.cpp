// The C++ side of the Python tests and of bench/python_overhead.py:
//
//   py_reference_run render DIR FRAMES   renders FRAMES frames of the synthetic room loop into
//       DIR (PNG images, camera.yaml, groundtruth.txt), runs the System in synchronous mode on
//       the images read back from DIR and writes DIR/poses_cpp.txt: every frame pose as the 8
//       numbers of a TUM row in C99 hex floats, so that the Python run can be compared bit for bit.
//   py_reference_run video DIR FILE   writes DIR's images (as `render` left them) into FILE, an
//       MJPG video at 10 fps, for the VideoSource test (the tests have no other video writer).
//   py_reference_run time KIND PATH [CONFIG]   loads every frame of the sequence first, then
//       times System::process (synchronous mode) over them and prints one JSON line with the
//       frames and the seconds spent in process.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "subslam/subslam.hpp"

namespace fs = std::filesystem;
using namespace subslam;

namespace {

std::shared_ptr<const Vocabulary> vocabulary() {
  return std::make_shared<const Vocabulary>(Vocabulary::load(default_vocabulary_path()));
}

SystemOptions synchronous_options() {
  SystemOptions options;
  options.synchronous = true;
  return options;
}

void render(const fs::path& dir, int frames) {
  fs::create_directories(dir);
  const Camera camera(400.0, 400.0, 319.5, 239.5, 640, 480);
  const sim::Renderer renderer(sim::make_room());
  sim::LoopOptions loop;
  loop.frames_per_lap = 40;
  loop.laps = frames / 40.0;
  sim::Sequence sequence;
  sequence.poses = sim::loop_trajectory(loop);
  std::vector<StampedPose> truth;
  for (int i = 0; i < static_cast<int>(sequence.poses.size()); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", i);
    const cv::Mat image = renderer.render(sequence.poses[static_cast<std::size_t>(i)], camera, sequence.options_for(i));
    if (!cv::imwrite((dir / name).string(), image)) throw Error(ErrorKind::io, (dir / name).string(), "cannot write");
    truth.push_back({sequence.timestamp(i), sequence.poses[static_cast<std::size_t>(i)]});
  }
  write_camera_yaml(dir / "camera.yaml", camera, sequence.fps);
  write_tum_trajectory(dir / "groundtruth.txt", truth);

  // From the files, as the Python side reads them.
  const Sequence files = Sequence::open(DatasetKind::folder, dir, std::nullopt, sequence.fps);
  System<DefaultPolicies> slam(*files.camera(), synchronous_options(), BowPlaceRecognizer(vocabulary()));
  for (std::size_t i = 0; i < files.size(); ++i) slam.process(files.load_gray(i), files.frames()[i].timestamp);
  slam.finish();
  std::FILE* out = std::fopen((dir / "poses_cpp.txt").string().c_str(), "w");
  if (out == nullptr) throw Error(ErrorKind::io, (dir / "poses_cpp.txt").string(), "cannot write");
  for (const StampedFramePose& p : slam.frame_poses()) {
    const Vector3& t = p.pose.translation();
    const Eigen::Quaterniond& q = p.pose.quaternion();
    std::fprintf(out, "%a %a %a %a %a %a %a %a\n", p.timestamp, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  }
  std::fclose(out);
}

void write_video(const fs::path& dir, const fs::path& file) {
  const Sequence frames = Sequence::open(DatasetKind::folder, dir);
  const Camera camera = *frames.camera();
  cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0,
                         cv::Size(camera.width(), camera.height()), /*isColor=*/false);
  if (!writer.isOpened()) throw Error(ErrorKind::io, file.string(), "cannot open a video writer");
  for (std::size_t i = 0; i < frames.size(); ++i) writer.write(frames.load_gray(i));
}

void time_process(DatasetKind kind, const fs::path& path, const std::optional<fs::path>& config) {
  const Sequence sequence = Sequence::open(kind, path, config);
  std::vector<cv::Mat> images;
  for (std::size_t i = 0; i < sequence.size(); ++i) images.push_back(sequence.load_gray(i));
  System<DefaultPolicies> slam(*sequence.camera(), synchronous_options(), BowPlaceRecognizer(vocabulary()));
  double seconds = 0.0;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const auto started = std::chrono::steady_clock::now();
    slam.process(images[i], sequence.frames()[i].timestamp);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
  std::printf("{\"frames\": %zu, \"keyframes\": %zu, \"process_seconds\": %.6f}\n", images.size(),
              slam.statistics().keyframes, seconds);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "render" && argc == 4) {
      render(argv[2], std::stoi(argv[3]));
    } else if (mode == "video" && argc == 4) {
      write_video(argv[2], argv[3]);
    } else if (mode == "time" && (argc == 4 || argc == 5)) {
      time_process(parse_dataset_kind(argv[2]), argv[3],
                   argc == 5 ? std::optional<fs::path>(argv[4]) : std::nullopt);
    } else {
      std::fprintf(stderr, "usage: py_reference_run render DIR FRAMES | video DIR FILE | time KIND PATH [CONFIG]\n");
      return 2;
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "py_reference_run: %s\n", e.what());
    return 1;
  }
  return 0;
}
