// Crash-safe writes (detail::write_file_atomically, used by every writer of subslam): SIGKILL
// at random points while saving a large g2o file never leaves a partial or missing file.
#include <doctest/doctest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <thread>
#include <vector>

#include "io/kill_test.hpp"
#include "subslam/graph/synthetic.hpp"
#include "subslam/io/g2o.hpp"
#include "subslam/io/text.hpp"
#include "support/data.hpp"

using namespace subslam;

namespace {

std::string read_all(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

G2oGraph graph_of(std::size_t vertices, std::uint64_t seed) {
  SyntheticOptions options;
  options.vertices = vertices;
  options.seed = seed;
  G2oGraph g;
  g.graph = make_synthetic_graph(options).graph;
  for (std::size_t i = 0; i < g.graph.vertex_count(); ++i) g.vertex_ids.push_back(static_cast<std::int64_t>(i));
  g.switch_ids.assign(g.graph.edge_count(), -1);
  return g;
}

}  // namespace

TEST_CASE("write_file_atomically replaces the whole file and leaves no temporary") {
  const auto dir = test::scratch_dir("atomic_write_basic");
  const auto file = dir / "f.txt";
  detail::write_file_atomically(file, std::string_view("first"));
  detail::write_file_atomically(file, [](std::ostream& out) { out << "second, longer"; });
  CHECK(read_all(file) == "second, longer");
  detail::write_file_atomically(file, std::string_view(""));
  CHECK(read_all(file).empty());
  CHECK(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()) == 1);
  // A missing folder is an Error(io) and creates nothing.
  CHECK_THROWS_AS(detail::write_file_atomically(dir / "none" / "f.txt", std::string_view("x")), Error);
}

TEST_CASE("write_file_atomically: a failing writer keeps the old file") {
  const auto dir = test::scratch_dir("atomic_write_failure");
  const auto file = dir / "f.txt";
  detail::write_file_atomically(file, std::string_view("old"));
  CHECK_THROWS(detail::write_file_atomically(file, [](std::ostream& out) {
    out << "half";
    throw Error(ErrorKind::io, "formatter gave up");
  }));
  CHECK(read_all(file) == "old");
  CHECK(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()) == 1);
}

TEST_CASE("write_file_atomically: concurrent writers of one file never mix their bytes") {
  const auto dir = test::scratch_dir("atomic_write_concurrent");
  const auto file = dir / "f.txt";
  const std::string a(200000, 'a'), b(300000, 'b');
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t)
    writers.emplace_back([&, t] {
      for (int k = 0; k < 10; ++k) detail::write_file_atomically(file, std::string_view((t + k) % 2 ? a : b));
    });
  for (auto& w : writers) w.join();
  const std::string content = read_all(file);
  CHECK((content == a || content == b));
  CHECK(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()) == 1);
}

TEST_CASE("SIGKILL while saving a large g2o file: 100 of 100 trials leave a loadable file") {
  const auto dir = test::scratch_dir("atomic_write_kill_g2o");
  const auto file = dir / "graph.g2o";
  const G2oGraph versions[2] = {graph_of(5000, 1), graph_of(5200, 2)};
  const std::size_t counts[2] = {versions[0].graph.vertex_count(), versions[1].graph.vertex_count()};
  REQUIRE(counts[0] != counts[1]);
  const std::string texts[2] = {format_g2o(versions[0]), format_g2o(versions[1])};
  const auto figures = test::kill_while_saving(
      file, 100, [&](int k) { write_g2o(file, versions[k % 2]); },
      [&]() -> int {
        const std::string text = read_all(file);
        const int which = text == texts[0] ? 0 : text == texts[1] ? 1 : -1;
        if (which < 0) return -1;
        try {
          return read_g2o(file).graph.vertex_count() == counts[which] ? which : -1;
        } catch (const Error&) {
          return -1;
        }
      });
  MESSAGE("g2o kill test: " << figures.loadable << "/" << figures.trials << " loadable (version A/B "
                            << figures.found_a << "/" << figures.found_b << "), "
                            << figures.temporaries_left << " trials left a temporary, one save "
                            << figures.save_ms << " ms, " << texts[0].size() / 1024 << " KiB");
  CHECK(figures.loadable == 100);
}
