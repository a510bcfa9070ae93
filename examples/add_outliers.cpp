// subslam_add_outliers: adds wrong loop closures to a g2o pose graph, to test robust back-ends
// the way Vertigo's dataset script does (Sünderhauf & Protzel, IROS 2012), in g2o's own
// quaternion order.
//
//   subslam_add_outliers IN.g2o -o OUT.g2o --count N [--mode random|local|group]
//                        [--group-size K] [--local-span S] [--seed SEED] [--switchable]
//
// random: both ends anywhere; local: ends at most S ids apart (default 50); group: N/K groups of
// K consecutive, mutually consistent wrong loops (default K = 10); see graph/outliers.hpp. `--switchable` writes
// a switch (value 1, prior information 1) on every loop edge, true ones too; otherwise the
// wrong loops are ordinary edges. One JSON line reports what was added.

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <subslam/graph/outliers.hpp>
#include <subslam/io/g2o.hpp>

namespace {

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr,
               "subslam_add_outliers: %s\nusage: subslam_add_outliers IN.g2o -o OUT.g2o --count N "
               "[--mode random|local|group] [--group-size K] [--local-span S] [--seed SEED] "
               "[--switchable]\n",
               message.c_str());
  std::exit(2);
}

long number(const std::string& flag, const char* text, long lo, long hi) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < lo || v > hi)
    usage("bad value '" + std::string(text) + "' for " + flag);
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::string input, output, mode = "random";
  long count = -1, group = 10, span = 50, seed = 1;
  bool switchable = false;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    const auto value = [&]() -> const char* {
      if (k + 1 >= argc) usage("missing value after " + a);
      return argv[++k];
    };
    if (a == "-o") output = value();
    else if (a == "--count") count = number(a, value(), 0, 100000000);
    else if (a == "--mode") mode = value();
    else if (a == "--group-size") group = number(a, value(), 1, 1000000);
    else if (a == "--local-span") span = number(a, value(), 2, 100000000);
    else if (a == "--seed") seed = number(a, value(), 0, 0x7fffffffL);
    else if (a == "--switchable") switchable = true;
    else if (!a.empty() && a[0] == '-') usage("unknown option " + a);
    else if (input.empty()) input = a;
    else usage("unexpected argument " + a);
  }
  if (input.empty() || output.empty()) usage("need IN.g2o and -o OUT.g2o");
  if (count < 0) usage("need --count N");
  if (mode != "random" && mode != "local" && mode != "group") usage("bad --mode " + mode);
  try {
    subslam::G2oGraph g = subslam::read_g2o(input);
    subslam::PoseGraph& graph = g.graph;
    subslam::OutlierOptions oo;
    oo.mode = mode == "random" ? subslam::OutlierMode::random
              : mode == "local" ? subslam::OutlierMode::local
                                : subslam::OutlierMode::group;
    oo.count = static_cast<std::size_t>(count);
    oo.group_size = static_cast<std::size_t>(group);
    oo.local_span = static_cast<std::size_t>(span);
    oo.seed = static_cast<std::uint64_t>(seed);
    oo.planar = g.planar;
    const long added = static_cast<long>(subslam::add_outlier_loops(graph, oo).size());
    g.switch_ids.resize(graph.edge_count(), -1);
    if (switchable)
      for (const subslam::Edge& e : graph.edges())
        if (e.kind == subslam::EdgeKind::loop && !e.switch_) g.add_switch(e.id);
    subslam::write_g2o(output, g);
    std::printf("{\"input\": \"%s\", \"output\": \"%s\", \"mode\": \"%s\", \"added\": %ld, "
                "\"seed\": %ld, \"switchable\": %s, \"vertices\": %zu, \"edges\": %zu}\n",
                input.c_str(), output.c_str(), mode.c_str(), added, seed,
                switchable ? "true" : "false", graph.vertex_count(), graph.edge_count());
    return 0;
  } catch (const subslam::Error& e) {
    std::fprintf(stderr, "subslam_add_outliers: %s\n", e.what());
    return 1;
  }
}
