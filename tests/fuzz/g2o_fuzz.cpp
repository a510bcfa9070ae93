// g2o text (SE2/SE3, FIX, Vertigo switch tags), with and without information repair. A file
// that parses must survive a round trip: written and read again it has the same vertices,
// edges, switches and fixed vertices.
#include <cstdlib>
#include <string_view>

#include "fuzz_support.hpp"
#include "subslam/io/g2o.hpp"

namespace {

void check_round_trip(const subslam::G2oGraph& g) {
  const subslam::G2oGraph again = subslam::parse_g2o(subslam::format_g2o(g), "round trip");
  const auto& a = g.graph;
  const auto& b = again.graph;
  if (a.vertex_count() != b.vertex_count() || a.edge_count() != b.edge_count() ||
      again.planar != g.planar || again.switch_ids != g.switch_ids || again.vertex_ids != g.vertex_ids)
    std::abort();
  for (std::size_t v = 0; v < a.vertex_count(); ++v)
    if (a.vertex(static_cast<subslam::VertexId>(v)).fixed != b.vertex(static_cast<subslam::VertexId>(v)).fixed)
      std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const bool repair : {false, true}) {
    subslam::G2oReadOptions options;
    options.repair_information = repair;
    subslam::fuzz::accepts([&] { check_round_trip(subslam::parse_g2o(text, "fuzz.g2o", options)); });
  }
  return 0;
}
