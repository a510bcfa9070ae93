// subslam_add_outliers: adds wrong loop closures to a g2o pose graph, to test robust back-ends
// the way Vertigo's dataset script does (Sünderhauf & Protzel, IROS 2012), in g2o's own
// quaternion order.
//
//   subslam_add_outliers IN.g2o -o OUT.g2o --count N [--mode random|local|group]
//                        [--group-size K] [--local-span S] [--seed SEED] [--switchable]
//
// random: both ends anywhere; local: ends at most S ids apart (default 50); group: N/K groups of
// K consecutive, mutually consistent wrong loops (default K = 10). Measurements: a random
// rotation (yaw only for 2D files) and a translation up to the graph's largest odometry step in
// each axis. Information: the first loop edge's, else the first edge's. `--switchable` writes
// a switch (value 1, prior information 1) on every loop edge, true ones too; otherwise the
// wrong loops are ordinary edges. One JSON line reports what was added.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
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
    const auto n = static_cast<long>(graph.vertex_count());
    if (n < 4) throw subslam::Error(subslam::ErrorKind::invalid_argument, input, "fewer than 4 vertices");
    if (mode == "local" && span >= n) span = n - 1;
    double step = 0.0;
    subslam::Matrix6 information = graph.edge_count() ? graph.edge(0).information : subslam::Matrix6::Identity();
    bool have_loop_info = false;
    for (const subslam::Edge& e : graph.edges()) {
      if (e.kind == subslam::EdgeKind::tracking)
        step = std::max(step, e.measurement.translation().cwiseAbs().maxCoeff());
      else if (!have_loop_info) {
        information = e.information;
        have_loop_info = true;
      }
    }
    if (!(step > 0.0)) step = 1.0;
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    std::uniform_int_distribution<long> any(0, n - 1);
    const auto random_measurement = [&]() {
      const subslam::Vector3 t(step * unit(rng), step * unit(rng), g.planar ? 0.0 : step * unit(rng));
      if (g.planar) return subslam::SE3(subslam::SO3::exp(subslam::Vector3(0, 0, M_PI * unit(rng))), t);
      Eigen::Quaterniond q(unit(rng), unit(rng), unit(rng), unit(rng));
      while (q.norm() < 1e-3) q = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng));
      return subslam::SE3(q.normalized(), t);
    };
    const auto add = [&](long from, long to, const subslam::SE3& z) {
      graph.add_edge(subslam::EdgeKind::loop, static_cast<subslam::VertexId>(from),
                     static_cast<subslam::VertexId>(to), z, information);
      g.switch_ids.push_back(-1);
    };
    long added = 0;
    while (added < count) {
      if (mode == "group") {
        const long k = std::min(group, count - added);
        const long from = std::uniform_int_distribution<long>(0, n - 1 - k)(rng);
        long to = std::uniform_int_distribution<long>(0, n - 1 - k)(rng);
        if (std::abs(to - from) <= k + 1) continue;
        const subslam::SE3 z = random_measurement();
        for (long j = 0; j < k; ++j) add(from + j, to + j, z);
        added += k;
      } else {
        const long from = any(rng);
        const long to = mode == "random" ? any(rng)
                                         : from + std::uniform_int_distribution<long>(-span, span)(rng);
        if (to < 0 || to >= n || std::abs(to - from) <= 1) continue;
        add(from, to, random_measurement());
        ++added;
      }
    }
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
