#pragma once
// Pose-graph export as Graphviz `.dot` (render with `dot -Tsvg` or `neato -n`): one cluster per
// submap, tracking edges solid, loop edges bold and colored, switched-off loop edges dashed and
// gray, fixed vertices boxed. Takes a plain description so that it does not depend on graph/;
// the system fills it from its PoseGraph.

#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "subslam/io/text.hpp"

namespace subslam {

struct DotVertex {
  std::size_t id = 0;
  int submap = 0;
  bool fixed = false;
};

struct DotEdge {
  std::size_t from = 0;
  std::size_t to = 0;
  bool loop = false;  ///< false: a tracking edge
  bool on = true;     ///< a loop edge's switch state
};

/// Writes the graph atomically; Error(io) when the file cannot be written.
inline void write_graph_dot(const std::filesystem::path& file, std::span<const DotVertex> vertices,
                            std::span<const DotEdge> edges, const std::string& name = "pose_graph") {
  std::map<int, std::vector<const DotVertex*>> by_submap;
  for (const DotVertex& v : vertices) by_submap[v.submap].push_back(&v);
  std::string text = "graph \"" + name + "\" {\n  node [shape=circle, width=0.3, fontsize=8];\n";
  for (const auto& [submap, members] : by_submap) {
    text += "  subgraph cluster_" + std::to_string(submap < 0 ? 1000000 - submap : submap) +
            " {\n    label=\"submap " + std::to_string(submap) + "\";\n";
    for (const DotVertex* v : members) {
      text += "    " + std::to_string(v->id);
      if (v->fixed) text += " [shape=box]";
      text += ";\n";
    }
    text += "  }\n";
  }
  for (const DotEdge& e : edges) {
    text += "  " + std::to_string(e.from) + " -- " + std::to_string(e.to);
    if (e.loop) text += e.on ? " [color=\"#2ca02c\", penwidth=2]" : " [color=gray, style=dashed]";
    text += ";\n";
  }
  text += "}\n";
  detail::write_file_atomically(file, [&](std::ostream& out) { out << text; });
}

}  // namespace subslam
