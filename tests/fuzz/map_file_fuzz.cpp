// Binary map files (system/map_file.hpp). The first input byte steers the harness, the rest is
// the file: with bit 0 set the harness rewrites the header's payload size and content hash to
// match the payload, so that mutations reach the payload checks behind the checksum instead of
// all stopping at it. A map that loads must be consistent (Map::problem() empty) and survive
// serialize_map → load_map_from_bytes with the same counts.
#include <cstring>
#include <span>

#include "fuzz_support.hpp"
#include "subslam/system/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool fix_header = (data[0] & 1) != 0;
  std::vector<std::uint8_t> file(data + 1, data + size);
  constexpr std::size_t header = subslam::detail::map_header_bytes;
  if (fix_header && file.size() >= header) {
    const std::uint64_t payload = file.size() - header;
    const std::uint64_t hash = subslam::detail::content_hash(file.data() + header, payload);
    std::memcpy(file.data() + 16, &payload, 8);
    std::memcpy(file.data() + 24, &hash, 8);
  }
  const auto path = subslam::fuzz::write_input(file.data(), file.size(), "input.ssmap");
  subslam::fuzz::accepts([&] {
    const subslam::Map map = subslam::load_map(path);
    if (!map.problem().empty()) __builtin_trap();
    const std::vector<std::uint8_t> again = subslam::serialize_map(map);
    const subslam::Map reloaded =
        subslam::load_map_from_bytes(std::as_bytes(std::span(again)), "reserialized");
    if (reloaded.keyframes.size() != map.keyframes.size() ||
        reloaded.graph.vertex_count() != map.graph.vertex_count() ||
        reloaded.graph.edge_count() != map.graph.edge_count() || reloaded.frames.size() != map.frames.size())
      __builtin_trap();
  });
  return 0;
}
