// Inputs the fuzzers of tests/fuzz found (tests/fuzz/findings/<target>/): each one crashed a
// reader before its fix; now each gives a subslam::Error. Also: the map_file seeds are maps of
// the current file version (rewritten when it changes).
#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "io/test_files.hpp"
#include "subslam/io/camera_yaml.hpp"
#include "subslam/io/euroc_dataset.hpp"
#include "subslam/system/map_file.hpp"
#include "subslam/system/options_yaml.hpp"

using subslam::test::error_of;

namespace {

std::filesystem::path fuzz_dir() { return std::filesystem::path(__FILE__).parent_path().parent_path() / "fuzz"; }

std::filesystem::path finding(const std::string& target, const std::string& name) {
  return fuzz_dir() / "findings" / target / name;
}

void check_all_yaml_readers_refuse(const std::filesystem::path& file) {
  REQUIRE(std::filesystem::is_regular_file(file));
  CHECK(error_of([&] { (void)subslam::load_camera_settings(file); }).kind() == subslam::ErrorKind::parse);
  CHECK(error_of([&] { (void)subslam::read_euroc_sensor_yaml(file); }).kind() == subslam::ErrorKind::parse);
  subslam::SystemOptions options;
  CHECK(error_of([&] { subslam::load_system_options(file, options); }).kind() == subslam::ErrorKind::parse);
}

// The fuzzers' contract: a value or a subslam::Error, nothing else.
template <class F>
void value_or_error(F&& read) {
  try {
    read();
  } catch (const subslam::Error&) {
  }
}

}  // namespace

TEST_CASE("yaml: a top-level sequence is refused (OpenCV asserted on the key lookup)") {
  check_all_yaml_readers_refuse(finding("yaml", "yaml_top_level_sequence.yaml"));
}

TEST_CASE("yaml: OpenCV's std::length_error while parsing becomes Error(parse)") {
  check_all_yaml_readers_refuse(finding("yaml", "yaml_length_error.yaml"));
}

TEST_CASE("yaml: a later document ('---') that is not a map is never searched") {
  const auto file = finding("yaml", "yaml_second_document_not_a_map.yaml");
  REQUIRE(std::filesystem::is_regular_file(file));
  CHECK(error_of([&] { (void)subslam::load_camera_settings(file); }).kind() == subslam::ErrorKind::parse);
  CHECK(error_of([&] { (void)subslam::read_euroc_sensor_yaml(file); }).kind() == subslam::ErrorKind::parse);
  subslam::SystemOptions options;
  value_or_error([&] { subslam::load_system_options(file, options); });
}

TEST_CASE("yaml: inputs on which OpenCV's parser looped forever are refused (own parser since)") {
  // Found as libFuzzer timeouts in cv::FileStorage; the minimal form (an indented first key,
  // then a dedented line with "---") was reduced by hand.
  for (const char* name : {"yaml_parser_loop.yaml", "yaml_parser_loop_minimal.yaml"}) {
    INFO(name);
    const auto file = finding("yaml", name);
    check_all_yaml_readers_refuse(file);
    CHECK(std::string(error_of([&] { (void)subslam::load_camera_settings(file); }).what()).find("indented") !=
          std::string::npos);
  }
}

TEST_CASE("yaml: the two later OpenCV parser hangs end with an Error") {
  // A "---" inside lines after flow sequences that never close (a 30 s random-seed CTest run),
  // and the input the deterministic CTest run (seed 1) reached at about 18 000 inputs. Both
  // made cv::FileStorage loop forever; YamlConfig's own parser reads each line once.
  for (const char* name : {"yaml_parser_loop_unclosed_flow.yaml", "yaml_parser_loop_seed1.yaml"}) {
    INFO(name);
    check_all_yaml_readers_refuse(finding("yaml", name));
  }
}

TEST_CASE("map_file: a keyframe PNG whose header claims a huge image is refused before decoding") {
  // Found by reading the reader, confirmed with the map_file harness (-malloc_limit_mb): the
  // PNG's size was checked against the camera's only, and the camera is in the file too, so a
  // 7 KB map claiming a 32768x32768 camera made OpenCV allocate 8 GB (16-bit RGBA) or 1 GB
  // (8-bit gray) before finding the pixel data missing.
  for (const char* name : {"map_png_16bit_rgba_32768x32768.bin", "map_png_gray_32768x32768.bin"}) {
    INFO(name);
    std::ifstream in(finding("map_file", name), std::ios::binary);
    const std::vector<char> input((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    REQUIRE(input.size() > 33);
    // As the harness does for a control byte with bit 0 set: drop it, fix the header's hash.
    std::vector<std::byte> file(input.size() - 1);
    std::memcpy(file.data(), input.data() + 1, file.size());
    const std::uint64_t hash =
        subslam::detail::content_hash(reinterpret_cast<const std::uint8_t*>(file.data()) + 32, file.size() - 32);
    std::memcpy(file.data() + 24, &hash, 8);
    const subslam::Error e = error_of([&] { (void)subslam::load_map_from_bytes(file, name); });
    CHECK(e.kind() == subslam::ErrorKind::corrupt_data);
    CHECK_MESSAGE(std::string(e.what()).find("before decoding") != std::string::npos, e.what());
  }
}

TEST_CASE("map_file: the seeds are maps of the current version, so that mutations start from the current layout") {
  for (const char* name : {"cabinet8_small_fix0.bin", "cabinet8_small_fix1.bin"}) {
    INFO(name);
    std::ifstream in(fuzz_dir() / "corpus" / "map_file" / name, std::ios::binary);
    const std::vector<char> input((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    REQUIRE(input.size() > 33);
    std::vector<std::byte> file(input.size() - 1);  // without the harness's control byte
    std::memcpy(file.data(), input.data() + 1, file.size());
    std::uint32_t version = 0;
    std::memcpy(&version, file.data() + 8, 4);
    CHECK(version == subslam::map_file_version);
    const subslam::Map map = subslam::load_map_from_bytes(file, name);
    CHECK(map.keyframes.size() >= 2);
    CHECK(map.problem().empty());
  }
}
