// Crash-safe map saves: a writer process is killed with SIGKILL at random moments while it saves
// one of two maps over the same file (tests/io/kill_test.hpp); after every kill the file must
// load and be one of the two maps, complete, byte for byte. No partial file is ever a map.
#include <doctest/doctest.h>

#include <fstream>
#include <iterator>
#include <memory>

#include "io/kill_test.hpp"
#include "subslam/io/sequence.hpp"
#include "subslam/place/default_vocabulary.hpp"
#include "subslam/system.hpp"
#include "support/data.hpp"
#include "support/vocabulary.hpp"

using namespace subslam;
namespace fs = std::filesystem;

namespace {

/// The map of the first `frames` frames of the bundled cabinet sequence, keyframe images kept
/// (so the file is a few MB, like a real one, and a save takes long enough to be interrupted).
Map cabinet_map(const Sequence& cabinet, const std::shared_ptr<const Vocabulary>& vocabulary,
                std::size_t frames) {
  SystemOptions options;
  options.synchronous = true;
  options.keep_keyframe_images = true;
  System<DefaultPolicies> slam(*cabinet.camera(), options, BowPlaceRecognizer(vocabulary));
  for (std::size_t i = 0; i < frames; ++i) slam.process(cabinet.load_gray(i), cabinet.frames()[i].timestamp);
  slam.finish();
  return slam.export_map();
}

}  // namespace

TEST_CASE("Map: SIGKILL at random moments of save_map always leaves a complete map (100 trials)") {
  const auto vocabulary = test::default_vocabulary();
  const Sequence cabinet = Sequence::open(DatasetKind::tum, test::repo_data("tum_fr3_cabinet_sub58"));
  const Map a = cabinet_map(cabinet, vocabulary, 30);
  const Map b = cabinet_map(cabinet, vocabulary, cabinet.size());
  const std::vector<std::uint8_t> bytes[2] = {serialize_map(a), serialize_map(b)};
  REQUIRE(bytes[0] != bytes[1]);
  const Map* which[2] = {&a, &b};

  const fs::path file = test::scratch_dir("map_kill") / "cabinet.ssmap";
  const auto figures = test::kill_while_saving(
      file, 100, [&](int k) { save_map(file, *which[k % 2]); },
      [&]() -> int {
        try {
          (void)load_map(file, *vocabulary);  // the reader's checks, then the exact bytes
          const std::vector<std::uint8_t> found = test::read_bytes<std::uint8_t>(file);
          return found == bytes[0] ? 0 : found == bytes[1] ? 1 : -1;
        } catch (const Error&) {
          return -1;
        }
      });
  MESSAGE("map kill test: " << figures.loadable << "/" << figures.trials << " loadable (map A/B "
                            << figures.found_a << "/" << figures.found_b << ", " << bytes[0].size() << " / "
                            << bytes[1].size() << " bytes), " << figures.temporaries_left
                            << " trials left a temporary, one save " << figures.save_ms << " ms");
  CHECK(figures.loadable == 100);
}
