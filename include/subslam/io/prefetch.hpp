#pragma once
// Decodes the frames of a Sequence ahead of the consumer on one background thread, so that a
// runner's loop does not wait for the image codec (a KITTI PNG takes ≈ 8 ms to decode here, a
// 640×480 JPEG ≈ 1 ms):
//
//   subslam::FramePrefetcher frames(sequence, /*depth=*/4);
//   while (auto frame = frames.next()) system.process(frame->image, frame->timestamp);
//
// Frames come in order. A frame that fails to load rethrows its Error from `next()` at its
// position (the frames before it are delivered first). The Sequence must outlive the
// prefetcher; the destructor stops and joins the thread without decoding the rest.

#include <algorithm>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "subslam/io/sequence.hpp"

namespace subslam {

class FramePrefetcher {
 public:
  /// Frames [first, min(end, size)) with at most `depth` (≥ 1) decoded ahead.
  explicit FramePrefetcher(const Sequence& sequence, std::size_t depth = 4, std::size_t first = 0,
                           std::size_t end = std::numeric_limits<std::size_t>::max())
      : sequence_(sequence), depth_(depth), first_(first), end_(std::min(end, sequence.size())) {
    if (depth == 0) throw Error(ErrorKind::invalid_argument, "FramePrefetcher: depth must be >= 1");
    worker_ = std::thread([this] { run(); });
  }

  FramePrefetcher(const FramePrefetcher&) = delete;
  FramePrefetcher& operator=(const FramePrefetcher&) = delete;

  ~FramePrefetcher() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    worker_.join();
  }

  /// The next frame, waiting for it if needed; nothing after the last one.
  std::optional<LoadedFrame> next() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [this] { return !queue_.empty() || failure_ || finished_; });
    if (queue_.empty()) {
      if (failure_) {
        const std::exception_ptr failure = std::exchange(failure_, nullptr);
        std::rethrow_exception(failure);
      }
      return std::nullopt;
    }
    LoadedFrame frame = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    changed_.notify_all();
    return frame;
  }

 private:
  void run() {
    for (std::size_t i = first_; i < end_; ++i) {
      {
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [this] { return stop_ || queue_.size() < depth_; });
        if (stop_) break;
      }
      LoadedFrame frame{i, sequence_.frames()[i].timestamp, {}};
      try {
        frame.image = sequence_.load_gray(i);
      } catch (...) {
        std::lock_guard lock(mutex_);
        failure_ = std::current_exception();
        break;
      }
      {
        std::lock_guard lock(mutex_);
        queue_.push_back(std::move(frame));
      }
      changed_.notify_all();
    }
    {
      std::lock_guard lock(mutex_);
      finished_ = true;
    }
    changed_.notify_all();
  }

  const Sequence& sequence_;
  const std::size_t depth_;
  const std::size_t first_;
  const std::size_t end_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<LoadedFrame> queue_;
  std::exception_ptr failure_;
  bool stop_ = false;
  bool finished_ = false;
  std::thread worker_;
};

}  // namespace subslam
