#pragma once
// Splitting a loop over contiguous ranges of indices across threads.
//
// For work whose result must not depend on the thread count: each index belongs to exactly one
// range, so a body that writes only what its indices own (and sums in index order within them)
// gives the same bits on one thread as on many. Threads are started per call: meant for loops
// of milliseconds, not microseconds.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <system_error>
#include <thread>
#include <vector>

namespace subslam {

/// Threads a call to parallel_for may use: `requested` when positive, else every hardware
/// thread (at least 1).
inline int resolve_thread_count(int requested) {
  if (requested > 0) return requested;
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

/// Calls body(begin, end) on consecutive ranges covering [0, count), at most `threads` of them
/// at once, one range per thread (the calling thread takes the first). `weight_prefix`, when
/// not empty, holds count + 1 running sums of the indices' costs and places the range
/// boundaries at equal shares of the total; else the ranges have equal lengths. The first
/// exception a body throws is rethrown after every range has ended.
template <class Body>
void parallel_for(std::size_t count, int threads, Body&& body,
                  const std::vector<std::size_t>& weight_prefix = {}) {
  const std::size_t parts = std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), count);
  if (parts <= 1) {
    if (count > 0) body(std::size_t{0}, count);
    return;
  }
  const bool weighted = !weight_prefix.empty() && weight_prefix.size() - 1 == count;
  const std::size_t total = weighted ? weight_prefix.back() : 0;
  std::vector<std::size_t> bounds(parts + 1, count);
  bounds[0] = 0;
  for (std::size_t t = 1; t < parts; ++t) {
    if (weighted) {
      const std::size_t target = total / parts * t;
      bounds[t] = static_cast<std::size_t>(
          std::lower_bound(weight_prefix.begin(), weight_prefix.end(), target) - weight_prefix.begin());
    } else {
      bounds[t] = count / parts * t;
    }
    bounds[t] = std::clamp(bounds[t], bounds[t - 1], count);
  }
  std::vector<std::exception_ptr> failures(parts);
  const auto run = [&](std::size_t t) {
    try {
      if (bounds[t] < bounds[t + 1]) body(bounds[t], bounds[t + 1]);
    } catch (...) {
      failures[t] = std::current_exception();
    }
  };
  std::vector<std::thread> workers;
  workers.reserve(parts - 1);
  for (std::size_t t = 1; t < parts; ++t) {
    try {
      workers.emplace_back(run, t);
    } catch (const std::system_error&) {
      run(t);  // no thread to be had: this range runs here
    }
  }
  run(0);
  for (std::thread& w : workers) w.join();
  for (const std::exception_ptr& failure : failures)
    if (failure) std::rethrow_exception(failure);
}

}  // namespace subslam
