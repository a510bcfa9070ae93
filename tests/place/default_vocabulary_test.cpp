// default_vocabulary_path: the documented search order.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "subslam/place/default_vocabulary.hpp"
#include "support/data.hpp"

using namespace subslam;

TEST_CASE("the default vocabulary is found in the repository, or via SUBSLAM_VOCABULARY") {
  const auto candidates = default_vocabulary_candidates();
  REQUIRE_FALSE(candidates.empty());
  CHECK(candidates.back() == std::filesystem::path("data") / "vocabulary" / default_vocabulary_file);
  const auto shipped = test::repo_data(std::string("vocabulary/") + default_vocabulary_file);
  if (std::filesystem::exists(shipped)) {
    CHECK(std::filesystem::equivalent(default_vocabulary_path(), shipped));
  }
  const auto dir = test::scratch_dir("default_vocabulary");
  const auto custom = dir / "mine.ssvoc";
  { std::ofstream(custom) << "x"; }
  ::setenv("SUBSLAM_VOCABULARY", custom.c_str(), 1);
  CHECK(default_vocabulary_candidates().front() == custom);
  CHECK(std::filesystem::equivalent(default_vocabulary_path(), custom));
  ::unsetenv("SUBSLAM_VOCABULARY");
}
