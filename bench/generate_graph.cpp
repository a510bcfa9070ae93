// subslam_generate_graph: writes a synthetic pose graph (graph/synthetic.hpp) as g2o, with its
// ground truth alongside, for demos and scaling runs.
//
//   subslam_generate_graph -o OUT.g2o [--shape sphere|grid] [--vertices N] [--seed S]
//                          [--sigma-t T] [--sigma-r R] [--truth TRUTH.g2o]

#include <cstdio>
#include <cstdlib>
#include <string>
#include <subslam/graph/synthetic.hpp>
#include <subslam/io/g2o.hpp>

namespace {
[[noreturn]] void usage(const std::string& m) {
  std::fprintf(stderr,
               "subslam_generate_graph: %s\nusage: subslam_generate_graph -o OUT.g2o [--shape "
               "sphere|grid] [--vertices N] [--seed S] [--sigma-t T] [--sigma-r R] [--truth "
               "TRUTH.g2o]\n",
               m.c_str());
  std::exit(2);
}
}  // namespace

int main(int argc, char** argv) {
  subslam::SyntheticOptions o;
  std::string out, truth;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (k + 1 >= argc) usage("missing value after " + a);
    const std::string v = argv[++k];
    if (a == "-o") out = v;
    else if (a == "--truth") truth = v;
    else if (a == "--shape" && (v == "sphere" || v == "grid"))
      o.shape = v == "sphere" ? subslam::SyntheticShape::sphere : subslam::SyntheticShape::grid;
    else if (a == "--vertices") o.vertices = std::strtoul(v.c_str(), nullptr, 10);
    else if (a == "--seed") o.seed = std::strtoull(v.c_str(), nullptr, 10);
    else if (a == "--sigma-t") o.translation_sigma = std::strtod(v.c_str(), nullptr);
    else if (a == "--sigma-r") o.rotation_sigma = std::strtod(v.c_str(), nullptr);
    else usage("bad option " + a + " " + v);
  }
  if (out.empty()) usage("need -o OUT.g2o");
  try {
    subslam::G2oGraph g;
    subslam::SyntheticGraph s = subslam::make_synthetic_graph(o);
    g.graph = std::move(s.graph);
    for (std::size_t k = 0; k < g.graph.vertex_count(); ++k) g.vertex_ids.push_back(static_cast<std::int64_t>(k));
    g.switch_ids.assign(g.graph.edge_count(), -1);
    subslam::write_g2o(out, g);
    if (!truth.empty()) {
      for (std::size_t k = 0; k < s.truth.size(); ++k) g.graph.set_pose(k, s.truth[k]);
      subslam::write_g2o(truth, g);
    }
    std::printf("{\"output\": \"%s\", \"vertices\": %zu, \"edges\": %zu, \"seed\": %llu}\n", out.c_str(),
                g.graph.vertex_count(), g.graph.edge_count(), static_cast<unsigned long long>(o.seed));
    return 0;
  } catch (const subslam::Error& e) {
    std::fprintf(stderr, "subslam_generate_graph: %s\n", e.what());
    return 1;
  }
}
