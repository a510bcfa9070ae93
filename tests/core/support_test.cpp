// Error, logging sink and assertion handler.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "subslam/core/assert.hpp"
#include "subslam/core/error.hpp"
#include "subslam/core/log.hpp"

using namespace subslam;

TEST_CASE("Error names its file and line") {
  const Error with_line(ErrorKind::parse, "graph.g2o", 12, "expected 7 numbers");
  CHECK(std::string(with_line.what()) == "graph.g2o:12: expected 7 numbers");
  CHECK(with_line.kind() == ErrorKind::parse);
  CHECK(with_line.file() == "graph.g2o");
  CHECK(with_line.line() == 12);
  CHECK(with_line.message() == "expected 7 numbers");

  const Error file_only(ErrorKind::io, "map.bin", "cannot open");
  CHECK(std::string(file_only.what()) == "map.bin: cannot open");
  const Error plain(ErrorKind::invalid_argument, "k must be positive");
  CHECK(std::string(plain.what()) == "k must be positive");
  CHECK(to_string(ErrorKind::version_mismatch) == "version_mismatch");
}

TEST_CASE("Logging goes to a replaceable sink and respects the level") {
  std::vector<std::pair<LogLevel, std::string>> seen;
  set_log_sink([&](LogLevel level, std::string_view message) { seen.emplace_back(level, message); });
  const LogLevel previous = log_level();
  set_log_level(LogLevel::info);
  log(LogLevel::debug, "hidden");
  log_message(LogLevel::warning, "n = ", 3, ", x = ", 0.5);
  set_log_level(LogLevel::off);
  log(LogLevel::error, "hidden too");
  set_log_level(previous);
  set_log_sink({});
  REQUIRE(seen.size() == 1);
  CHECK(seen[0].first == LogLevel::warning);
  CHECK(seen[0].second == "n = 3, x = 0.5");
}

namespace {
int failures = 0;
void counting_handler(const char*, const char*, const char*, int) { ++failures; }
}  // namespace

TEST_CASE("Assertion handler can be redirected") {
  const AssertionHandler previous = set_assertion_handler(&counting_handler);
  SUBSLAM_ASSERT(1 + 1 == 2, "arithmetic");
  SUBSLAM_ASSERT(1 + 1 == 3, "arithmetic");
  set_assertion_handler(previous);
  CHECK(failures == 1);
}
