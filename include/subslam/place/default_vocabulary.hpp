#pragma once
// Where to find the vocabulary the repository ships (data/vocabulary/), for examples and tools
// that were given no --vocabulary. The candidates, in order:
//   1. $SUBSLAM_VOCABULARY, if set (a file);
//   2. <SUBSLAM_REPO_DATA_DIR>/vocabulary/<file>, when that macro is defined (tests, benches);
//   3. data/vocabulary/<file> in the source tree this header sits in (include/subslam/place/ or,
//      amalgamated, single_include/subslam/), for programs compiled against the repository;
//   4. ../../data/vocabulary/<file> and ../share/subslam/vocabulary/<file> next to the running
//      executable (build/bin inside the repository; an installed prefix);
//   5. data/vocabulary/<file> below the current directory.

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "subslam/core/error.hpp"

namespace subslam {

/// File name of the default vocabulary inside data/vocabulary/.
inline constexpr const char* default_vocabulary_file = "orb_k10_l5.ssvoc";

/// Every place looked at, in order (see the header comment).
inline std::vector<std::filesystem::path> default_vocabulary_candidates() {
  namespace fs = std::filesystem;
  std::vector<fs::path> out;
  if (const char* env = std::getenv("SUBSLAM_VOCABULARY"); env != nullptr && *env != '\0')
    out.emplace_back(env);
#ifdef SUBSLAM_REPO_DATA_DIR
  out.push_back(fs::path(SUBSLAM_REPO_DATA_DIR) / "vocabulary" / default_vocabulary_file);
#endif
  const fs::path header(__FILE__);
  if (header.is_absolute()) {
    const fs::path up2 = header.parent_path().parent_path();
    out.push_back(up2.parent_path().parent_path() / "data" / "vocabulary" / default_vocabulary_file);
    out.push_back(up2.parent_path() / "data" / "vocabulary" / default_vocabulary_file);
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    out.push_back(exe.parent_path() / ".." / ".." / "data" / "vocabulary" / default_vocabulary_file);
    out.push_back(exe.parent_path() / ".." / "share" / "subslam" / "vocabulary" /
                  default_vocabulary_file);
  }
  out.push_back(fs::path("data") / "vocabulary" / default_vocabulary_file);
  return out;
}

/// The first candidate that exists; throws Error(io) listing all of them when none does.
inline std::filesystem::path default_vocabulary_path() {
  std::string tried;
  for (const auto& p : default_vocabulary_candidates()) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) return p.lexically_normal();
    tried += "\n  " + p.string();
  }
  throw Error(ErrorKind::io,
              std::string("default vocabulary not found (pass --vocabulary or set "
                          "SUBSLAM_VOCABULARY); looked at:") +
                  tried);
}

}  // namespace subslam
