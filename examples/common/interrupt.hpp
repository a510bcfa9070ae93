#pragma once
// Ctrl-C for runs on a stream (a video file or a camera): the first SIGINT only asks the frame
// loop to stop, so the run still finishes (final optimization, every output file); the handler
// then restores the default action, so a second Ctrl-C terminates as usual.

#include <atomic>
#include <csignal>

namespace subslam::examples {

namespace detail {

// A signal handler may touch only lock-free atomics (or volatile sig_atomic_t).
static_assert(std::atomic<bool>::is_always_lock_free);
inline std::atomic<bool> interrupt_requested_flag{false};

inline void request_stop(int /*signal*/) {
  interrupt_requested_flag.store(true);
  std::signal(SIGINT, SIG_DFL);
}

}  // namespace detail

inline void stop_on_interrupt() { std::signal(SIGINT, &detail::request_stop); }

inline bool interrupt_requested() { return detail::interrupt_requested_flag.load(); }

}  // namespace subslam::examples
