#pragma once
// Shared by the libFuzzer targets: most readers take a path, so each input is written to one
// scratch file per process (under $TMPDIR, named by pid) and the reader opens it. The contract
// a target checks: a reader returns a value or throws subslam::Error; any other exception, a
// crash, a leak, a sanitizer report or an unbounded allocation is a finding.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "subslam/core/error.hpp"

namespace subslam::fuzz {

/// A scratch folder private to this process, created on first use.
inline const std::filesystem::path& scratch_folder() {
  static const std::filesystem::path folder = [] {
    std::filesystem::path f = std::filesystem::temp_directory_path() /
                              ("subslam_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(f);
    return f;
  }();
  return folder;
}

/// Writes `size` bytes to `name` in the scratch folder and returns its path.
inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size,
                                         std::string_view name) {
  const std::filesystem::path path = scratch_folder() / std::string(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

/// Runs `read`; subslam::Error is the expected way to refuse an input, anything else escapes
/// to libFuzzer, which reports it.
template <class F>
bool accepts(F&& read) {
  try {
    read();
    return true;
  } catch (const Error&) {
    return false;
  }
}

}  // namespace subslam::fuzz
