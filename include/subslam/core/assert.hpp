#pragma once
// SUBSLAM_ASSERT checks internal invariants (not user input: that gets a subslam::Error).
// The failure handler can be replaced, e.g. to throw in a test harness or to log before abort.
// Define SUBSLAM_DISABLE_ASSERTS to compile the checks out.

#include <atomic>
#include <cstdio>
#include <cstdlib>

namespace subslam {

/// Called with the failed expression, an explanation, the source file and line. A handler that
/// returns lets execution continue past the failed check.
using AssertionHandler = void (*)(const char* expression, const char* message, const char* file,
                                  int line);

namespace detail {

inline void default_assertion_handler(const char* expression, const char* message,
                                      const char* file, int line) {
  std::fprintf(stderr, "subslam: assertion '%s' failed at %s:%d: %s\n", expression, file, line,
               message);
  std::abort();
}

inline std::atomic<AssertionHandler>& assertion_handler_slot() {
  static std::atomic<AssertionHandler> handler{&default_assertion_handler};
  return handler;
}

inline void assertion_failed(const char* expression, const char* message, const char* file,
                             int line) {
  assertion_handler_slot().load()(expression, message, file, line);
}

}  // namespace detail

/// Installs `handler` (nullptr restores the default, which prints and aborts); returns the old one.
inline AssertionHandler set_assertion_handler(AssertionHandler handler) {
  return detail::assertion_handler_slot().exchange(
      handler != nullptr ? handler : &detail::default_assertion_handler);
}

}  // namespace subslam

#ifdef SUBSLAM_DISABLE_ASSERTS
#define SUBSLAM_ASSERT(condition, message) ((void)0)
#else
#define SUBSLAM_ASSERT(condition, message)                                          \
  ((condition) ? (void)0                                                            \
               : ::subslam::detail::assertion_failed(#condition, message, __FILE__, \
                                                     __LINE__))
#endif
