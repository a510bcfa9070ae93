#pragma once
// The repository's default vocabulary, loaded once per test binary and shared by its tests.

#include <memory>

#include "subslam/place/default_vocabulary.hpp"
#include "subslam/place/vocabulary.hpp"
#include "support/data.hpp"

namespace subslam::test {

inline std::shared_ptr<const Vocabulary> default_vocabulary() {
  static const auto vocabulary = std::make_shared<const Vocabulary>(
      Vocabulary::load(repo_data(std::string("vocabulary/") + default_vocabulary_file)));
  return vocabulary;
}

}  // namespace subslam::test
