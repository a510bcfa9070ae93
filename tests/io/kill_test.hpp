#pragma once
// The SIGKILL test of crash-safe writes: a forked child saves one of two versions of a file in
// a loop (A, B, A, ...), the parent kills it at a random moment and then checks the file. Used
// by the io (g2o) and place (vocabulary) tests; a map file plugs in the same way.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <doctest/doctest.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <thread>

namespace subslam::test {

struct KillTestFigures {
  int trials = 0;
  int loadable = 0;           ///< the file loaded and was one of the two versions, complete
  int found_a = 0, found_b = 0;
  int temporaries_left = 0;   ///< trials that left a temporary file behind (never read)
  double save_ms = 0.0;       ///< one save, measured before the trials
};

/// `save(k)` writes version k % 2 to `path`; `identify()` loads `path` and returns 0 or 1 for a
/// complete version, anything else for a file that does not load or matches neither.
inline KillTestFigures kill_while_saving(const std::filesystem::path& path, int trials,
                                         const std::function<void(int)>& save,
                                         const std::function<int()>& identify,
                                         std::uint64_t seed = 1) {
  namespace fs = std::filesystem;
  KillTestFigures figures;
  save(0);  // the previous file every trial starts from (the first time)
  const auto started = std::chrono::steady_clock::now();
  for (int k = 0; k < 4; ++k) save(k);
  figures.save_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count() / 4.0;
  std::string temporary_prefix(1, '.');  // not "." + string: GCC 12 warns falsely (-Wrestrict)
  temporary_prefix.append(path.filename().string()).append(".tmp~");
  std::mt19937_64 rng(seed);
  // Kill anywhere within about three saves, so the moment falls in every phase (formatting,
  // writing, fsync, rename, folder fsync) over the trials.
  std::uniform_int_distribution<long> delay_us(0, static_cast<long>(figures.save_ms * 3000.0) + 1000);
  for (int trial = 0; trial < trials; ++trial) {
    REQUIRE(identify() >= 0);  // the previous file loads
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      for (int k = 1;; ++k) {
        try {
          save(k);
        } catch (...) {
          ::_exit(3);
        }
      }
    }
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    CHECK(WIFSIGNALED(status));
    ++figures.trials;
    const int found = identify();
    if (found == 0 || found == 1) ++figures.loadable;
    if (found == 0) ++figures.found_a;
    if (found == 1) ++figures.found_b;
    bool left = false;
    for (const auto& entry : fs::directory_iterator(path.parent_path())) {
      if (entry.path() == path) continue;
      // Only the writer's own temporaries may be there, and they are never the file.
      CHECK(entry.path().filename().string().rfind(temporary_prefix, 0) == 0);
      left = true;
      fs::remove(entry.path());
    }
    if (left) ++figures.temporaries_left;
  }
  return figures;
}

}  // namespace subslam::test
