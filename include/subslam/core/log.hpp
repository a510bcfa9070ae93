#pragma once
// Logging through a sink the user can replace (to route subslam's messages into their own
// logger) and a level below which messages are dropped before they are formatted.

#include <atomic>
#include <functional>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

namespace subslam {

enum class LogLevel { debug = 0, info = 1, warning = 2, error = 3, off = 4 };

constexpr std::string_view to_string(LogLevel level) noexcept {
  switch (level) {
    case LogLevel::debug: return "debug";
    case LogLevel::info: return "info";
    case LogLevel::warning: return "warning";
    case LogLevel::error: return "error";
    case LogLevel::off: return "off";
  }
  return "unknown";
}

using LogSink = std::function<void(LogLevel, std::string_view)>;

namespace detail {

struct LogState {
  std::mutex mutex;
  LogSink sink;  // empty: the default sink (std::clog)
  std::atomic<LogLevel> level{LogLevel::info};
};

inline LogState& log_state() {
  static LogState state;
  return state;
}

}  // namespace detail

/// Replaces the sink; an empty function restores the default (one line per message on std::clog).
/// The sink is called under a lock, so it need not be thread-safe itself.
inline void set_log_sink(LogSink sink) {
  auto& state = detail::log_state();
  std::lock_guard lock(state.mutex);
  state.sink = std::move(sink);
}

inline void set_log_level(LogLevel level) { detail::log_state().level.store(level); }
inline LogLevel log_level() { return detail::log_state().level.load(); }
inline bool log_enabled(LogLevel level) {
  return level != LogLevel::off && level >= log_level();
}

inline void log(LogLevel level, std::string_view message) {
  if (!log_enabled(level)) return;
  auto& state = detail::log_state();
  std::lock_guard lock(state.mutex);
  if (state.sink) {
    state.sink(level, message);
  } else {
    std::clog << "[subslam " << to_string(level) << "] " << message << '\n';
  }
}

/// Streams its arguments into one message: `log_message(LogLevel::info, "n = ", n)`.
template <typename... Args>
void log_message(LogLevel level, const Args&... args) {
  if (!log_enabled(level)) return;
  std::ostringstream out;
  (out << ... << args);
  log(level, out.str());
}

}  // namespace subslam
