#pragma once
// Identifiers shared by the graph, the front-end and the system. Plain integers, so that they
// serialize trivially; `invalid_id` marks "none".

#include <cstdint>
#include <limits>

namespace subslam {

using VertexId = std::uint64_t;
using EdgeId = std::uint64_t;
using SubmapId = std::uint32_t;
using FrameId = std::uint64_t;
using KeyframeId = std::uint64_t;

template <typename Id>
inline constexpr Id invalid_id = std::numeric_limits<Id>::max();

}  // namespace subslam
