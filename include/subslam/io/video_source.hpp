#pragma once
// Frames of a video file or a live camera (cv::VideoCapture), decoded one at a time:
//
//   auto video = subslam::VideoSource::open_file("room.avi", cv::Size(640, 480));
//   while (auto frame = video.next()) system.process(frame->image, frame->timestamp);
//
// Unlike a Sequence there is no frame list: a file's frame count is a header field that a
// truncated file keeps, and a camera has none, so frames come as they decode and `next()` returns
// nothing at the end of the stream. Opening decodes the first frame, so a file that is missing,
// is not a video OpenCV can decode, or whose frames are not `expected_size` is an Error at once,
// naming the file. A file that ends before the count its header announced (truncated) ends after
// its last decodable frame with a logged warning; `ended_early()` tells.
//
// Timestamps [s]: a file's frame times (CAP_PROP_POS_MSEC) while they are valid and increasing,
// else the previous timestamp plus 1 / fps (so i / fps when the file has no usable times), with
// fps the stream's CAP_PROP_FPS or else `fallback_fps`; a camera's, the steady clock since it was
// opened. Color frames are converted to gray (BT.601 luma, as load_gray_image).

#include <chrono>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include "subslam/core/error.hpp"
#include "subslam/core/log.hpp"
#include "subslam/io/image.hpp"
#include "subslam/io/sequence.hpp"

namespace subslam {

class VideoSource {
 public:
  /// Error(io) when `file` does not exist, Error(parse) when no frame of it decodes,
  /// Error(invalid_argument) when its frames are not `expected_size`.
  static VideoSource open_file(const std::filesystem::path& file,
                               std::optional<cv::Size> expected_size = {}, double fallback_fps = 30.0) {
    if (!(fallback_fps > 0.0) || !std::isfinite(fallback_fps))
      throw Error(ErrorKind::invalid_argument, "VideoSource: fallback_fps must be finite and > 0");
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
      throw Error(ErrorKind::io, file.string(), "video file not found");
    VideoSource source(file.string(), /*live=*/false, expected_size);
    // CAP_ANY would also try GStreamer and the image-sequence reader, which print OpenCV errors
    // of their own for a file that is not a video before giving up.
    const int backend = cv::videoio_registry::hasBackend(cv::CAP_FFMPEG) ? cv::CAP_FFMPEG : cv::CAP_ANY;
    source.open([&](cv::VideoCapture& capture) { return capture.open(file.string(), backend); });
    const double stream_fps = source.capture_->get(cv::CAP_PROP_FPS);
    source.fps_ = stream_fps > 0.0 && std::isfinite(stream_fps) ? stream_fps : fallback_fps;
    const double count = source.capture_->get(cv::CAP_PROP_FRAME_COUNT);
    if (count >= 1.0 && std::isfinite(count)) source.announced_frames_ = static_cast<std::size_t>(count);
    source.read_first_frame();
    return source;
  }

  /// Camera `index` (as cv::VideoCapture numbers them), asked for `expected_size` when given.
  /// Error(io) when it cannot be opened or delivers no frame, Error(invalid_argument) when its
  /// frames are not `expected_size`.
  static VideoSource open_camera(int index, std::optional<cv::Size> expected_size = {}) {
    VideoSource source("camera " + std::to_string(index), /*live=*/true, expected_size);
    source.open([&](cv::VideoCapture& capture) {
      if (!capture.open(index)) return false;
      if (expected_size) {
        capture.set(cv::CAP_PROP_FRAME_WIDTH, expected_size->width);
        capture.set(cv::CAP_PROP_FRAME_HEIGHT, expected_size->height);
      }
      return true;
    });
    const double camera_fps = source.capture_->get(cv::CAP_PROP_FPS);
    if (camera_fps > 0.0 && std::isfinite(camera_fps)) source.fps_ = camera_fps;
    source.opened_at_ = std::chrono::steady_clock::now();
    source.read_first_frame();
    return source;
  }

  /// The file name, or "camera N".
  const std::string& name() const { return name_; }
  bool live() const { return live_; }
  /// The stream's nominal rate (for a file, the fallback when the file gives none).
  std::optional<double> fps() const { return fps_; }
  /// The frame count a file's header announces: a hint, not a promise; nothing for a camera.
  std::optional<std::size_t> announced_frames() const { return announced_frames_; }
  /// True once a file has ended before the frame count it announced.
  bool ended_early() const { return ended_early_; }

  /// The next frame as 8-bit gray; nothing at the end of the stream.
  std::optional<LoadedFrame> next() {
    if (first_) return std::exchange(first_, std::nullopt);
    return decode();
  }

 private:
  VideoSource(std::string name, bool live, std::optional<cv::Size> expected_size)
      : name_(std::move(name)), live_(live), expected_size_(expected_size) {}

  template <typename OpenCapture>
  void open(OpenCapture&& open_capture) {
    bool opened = false;
    try {
      opened = open_capture(*capture_);
    } catch (const cv::Exception& e) {
      throw Error(live_ ? ErrorKind::io : ErrorKind::parse, name_, "cannot open: " + e.msg);
    }
    if (!opened || !capture_->isOpened())
      throw Error(live_ ? ErrorKind::io : ErrorKind::parse, name_,
                  live_ ? "cannot open the camera" : "not a video OpenCV can decode");
  }

  void read_first_frame() {
    first_ = decode();
    if (!first_)
      throw Error(live_ ? ErrorKind::io : ErrorKind::parse, name_,
                  live_ ? "the camera delivers no frame" : "no frame decodes (not a video, or truncated)");
  }

  std::optional<LoadedFrame> decode() {
    cv::Mat raw;
    bool read = false;
    try {
      read = capture_->read(raw);
    } catch (const cv::Exception& e) {
      log_message(LogLevel::warning, name_, ": frame ", decoded_, " does not decode (", e.msg,
                  "): ending the stream there");
    }
    if (!read || raw.empty()) {
      if (!live_ && announced_frames_ && decoded_ < *announced_frames_ && !ended_early_) {
        ended_early_ = true;
        log_message(LogLevel::warning, name_, ": ended after ", decoded_, " of the ",
                    *announced_frames_, " frames its header announces (truncated?)");
      }
      return std::nullopt;
    }
    LoadedFrame frame{decoded_, live_ ? steady_time() : file_time(), to_gray(raw)};
    previous_timestamp_ = frame.timestamp;
    ++decoded_;
    return frame;
  }

  cv::Mat to_gray(const cv::Mat& raw) const {
    if (raw.depth() != CV_8U)
      throw Error(ErrorKind::unsupported, name_,
                  "expected 8-bit frames, got " + std::to_string(raw.elemSize1() * 8) + " bits per channel");
    cv::Mat gray;
    if (raw.channels() == 1) gray = raw;
    else cv::cvtColor(raw, gray, raw.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    if (expected_size_) detail::check_image_size(gray, *expected_size_, name_);
    return gray;
  }

  double file_time() const {
    const double stream_time = capture_->get(cv::CAP_PROP_POS_MSEC) / 1000.0;
    if (std::isfinite(stream_time) && stream_time >= 0.0 &&
        (!previous_timestamp_ || stream_time > *previous_timestamp_))
      return stream_time;
    return previous_timestamp_ ? *previous_timestamp_ + 1.0 / *fps_ : 0.0;
  }

  double steady_time() const {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - opened_at_).count();
    // The clock is monotonic but not strictly so at its resolution; the System wants increasing
    // timestamps.
    return previous_timestamp_ && elapsed <= *previous_timestamp_ ? *previous_timestamp_ + 1e-6 : elapsed;
  }

  std::string name_;
  bool live_;
  std::optional<cv::Size> expected_size_;
  // Held by pointer: cv::VideoCapture's implicit copy shares its handle, which the copy's
  // destructor would release.
  std::unique_ptr<cv::VideoCapture> capture_ = std::make_unique<cv::VideoCapture>();
  std::optional<double> fps_;
  std::optional<std::size_t> announced_frames_;
  std::chrono::steady_clock::time_point opened_at_;
  std::optional<LoadedFrame> first_;
  std::optional<double> previous_timestamp_;
  std::size_t decoded_ = 0;
  bool ended_early_ = false;
};

}  // namespace subslam
