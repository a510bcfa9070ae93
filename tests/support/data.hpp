#pragma once
// Where the tests find their data. The shared datasets are absent on users' machines: a test
// that needs them calls `shared_data(...)` and returns early, with a message, when it is empty.

#include <doctest/doctest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <source_location>
#include <string>
#include <vector>

namespace subslam::test {

/// The shared data folder: $SUBSLAM_SHARED_DATA if set, else the path configured at build time.
inline std::filesystem::path shared_data_root() {
  if (const char* env = std::getenv("SUBSLAM_SHARED_DATA"); env != nullptr && *env != '\0')
    return env;
  return SUBSLAM_SHARED_DATA_DIR;
}

/// `relative` inside the shared data folder, or nothing (after a "skipped" message) when absent.
inline std::optional<std::filesystem::path> shared_data(const std::string& relative) {
  const std::filesystem::path path = shared_data_root() / relative;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    MESSAGE("skipped: shared data not found at " << path.string()
                                                 << " (set SUBSLAM_SHARED_DATA to run this test)");
    return std::nullopt;
  }
  return path;
}

/// The repository's own data folder (always present).
inline std::filesystem::path repo_data(const std::string& relative) {
  return std::filesystem::path(SUBSLAM_REPO_DATA_DIR) / relative;
}

/// A fresh scratch folder for one test, under the build tree in a folder of the calling test
/// file's own (tmp/<file stem>/<name>): CTest runs each file as its own entry, two at once, so
/// two files that pick the same name must not share (and remove) each other's folder.
inline std::filesystem::path scratch_dir(const std::string& name,
                                         const std::source_location caller = std::source_location::current()) {
  const std::filesystem::path dir =
      std::filesystem::path(SUBSLAM_TEST_TMP_DIR) / std::filesystem::path(caller.file_name()).stem() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// The bytes of a file (empty when it cannot be read), as `Byte` (char, std::uint8_t, std::byte).
template <class Byte = char>
std::vector<Byte> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<Byte> bytes(chars.size());
  if (!chars.empty()) std::memcpy(bytes.data(), chars.data(), chars.size());
  return bytes;
}

}  // namespace subslam::test
