// subslam_place_bench: speed and loop recall of the bag-of-words place recognizer.
//
// Prints JSON lines, each with "name" and "median_ms" or "value":
//   - vocabulary load time (ours, and a text-format loader as the baseline, like DBoW2's .txt);
//   - transform time per image of 500 ORB descriptors (ours; baseline: the same tree descended
//     with cv::norm(NORM_HAMMING) per child and a std::map vector, the shape of DBoW2's code);
//   - top-5 query time against 1k and 10k keyframes (ours: inverted index; baseline: a linear
//     scan scoring every stored vector);
//   - loop recall on TUM fr3 cabinet and on a revisit composed from KITTI 07, before and after
//     two-view verification. The library's own TwoView is written in parallel, so verification
//     here is OpenCV's: ORB matches (cross-checked Hamming), cv::findEssentialMat RANSAC,
//     a candidate passes with at least --inliers inliers (default 80 of 500 features; a sweep
//     of other thresholds is printed too).
//
//   subslam_place_bench [--vocabulary FILE] [--data DIR] [--inliers N] [--quick] [--recall-only]
//                       [--verbose]   (--verbose: per loop query, candidates and true matches)

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "subslam/place.hpp"

namespace fs = std::filesystem;
using namespace subslam;

namespace {

bool verbose = false;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

template <typename F>
double time_ms(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void emit_ms(const std::string& name, const std::string& impl, double ms, const std::string& extra = "") {
  std::printf("{\"name\": \"%s\", \"impl\": \"%s\", \"median_ms\": %.5f%s}\n", name.c_str(), impl.c_str(), ms,
              extra.c_str());
  std::fflush(stdout);
}
void emit_value(const std::string& name, double value, const std::string& extra = "") {
  std::printf("{\"name\": \"%s\", \"value\": %.4f%s}\n", name.c_str(), value, extra.c_str());
  std::fflush(stdout);
}

struct Frame {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // T_world_cam
};

Frame extract(const fs::path& image) {
  static const cv::Ptr<cv::ORB> orb = cv::ORB::create(500);
  const cv::Mat gray = cv::imread(image.string(), cv::IMREAD_GRAYSCALE);
  if (gray.empty()) throw Error(ErrorKind::io, image.string(), "cannot read the image");
  Frame f;
  orb->detectAndCompute(gray, cv::noArray(), f.keypoints, f.descriptors);
  return f;
}

// --------------------------------------------------------------------------------------------
// Datasets (parsed here: ground truth is simple text)

struct Sequence {
  std::string name;
  std::vector<Frame> frames;
  cv::Matx33d K;
  double max_distance = 1.0;  // a true match: within this many metres ...
  double max_angle_deg = 30.0;  // ... and degrees of viewing direction
};

std::vector<std::string> data_lines(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(ErrorKind::io, file.string(), "cannot open");
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') out.push_back(line);
  return out;
}

Sequence load_tum_layout(const fs::path& dir, const std::string& name_of_sequence, const cv::Matx33d& K) {
  Sequence s;
  s.name = name_of_sequence;
  s.K = K;
  const auto images = data_lines(dir / "rgb.txt");
  const auto truth = data_lines(dir / "groundtruth.txt");
  if (images.size() != truth.size())
    throw Error(ErrorKind::parse, (dir / "groundtruth.txt").string(), "one pose per image expected");
  for (std::size_t i = 0; i < images.size(); ++i) {
    std::istringstream a(images[i]);
    double t = 0;
    std::string name;
    a >> t >> name;
    Frame f = extract(dir / name);
    std::istringstream b(truth[i]);
    double tt, x, y, z, qx, qy, qz, qw;
    b >> tt >> x >> y >> z >> qx >> qy >> qz >> qw;
    f.pose.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    f.pose.translation() = Eigen::Vector3d(x, y, z);
    s.frames.push_back(std::move(f));
  }
  return s;
}

// First pass on even frames, then a second pass on the odd frames from the middle on: every
// second-pass frame revisits the road of the first pass from a slightly different position.
Sequence load_kitti_revisit(const fs::path& dir) {
  Sequence s;
  s.name = "kitti_07_revisit";
  s.max_distance = 5.0;
  const auto calib = data_lines(dir / "sequences/07/calib.txt");
  std::istringstream p0(calib.at(0).substr(3));
  double p[12];
  for (double& v : p) p0 >> v;
  s.K = cv::Matx33d(p[0], p[1], p[2], p[4], p[5], p[6], p[8], p[9], p[10]);
  const auto poses = data_lines(dir / "poses/07.txt");
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(poses.size()); i += 2) order.push_back(i);
  for (int i = static_cast<int>(poses.size()) / 2 + 1; i < static_cast<int>(poses.size()); i += 2) order.push_back(i);
  for (const int i : order) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    Frame f = extract(dir / "sequences/07/image_0" / name);
    std::istringstream in(poses[static_cast<std::size_t>(i)]);
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) in >> T(r, c);
    f.pose.matrix() = T;
    s.frames.push_back(std::move(f));
  }
  return s;
}

bool true_match(const Sequence& s, std::size_t a, std::size_t b) {
  const auto& A = s.frames[a].pose;
  const auto& B = s.frames[b].pose;
  const double distance = (A.translation() - B.translation()).norm();
  const double angle = Eigen::AngleAxisd(A.linear().transpose() * B.linear()).angle() * 180.0 / M_PI;
  return distance <= s.max_distance && angle <= s.max_angle_deg;
}

// Two-view verification with OpenCV: essential-matrix RANSAC inliers of cross-checked matches.
int verify(const Frame& a, const Frame& b, const cv::Matx33d& K) {
  if (a.descriptors.rows < 8 || b.descriptors.rows < 8) return 0;
  static const cv::Ptr<cv::BFMatcher> matcher = cv::BFMatcher::create(cv::NORM_HAMMING, true);
  std::vector<cv::DMatch> matches;
  matcher->match(a.descriptors, b.descriptors, matches);
  std::vector<cv::Point2f> pa, pb;
  for (const auto& m : matches) {
    if (m.distance > 64) continue;  // a quarter of ORB's 256 bits
    pa.push_back(a.keypoints[static_cast<std::size_t>(m.queryIdx)].pt);
    pb.push_back(b.keypoints[static_cast<std::size_t>(m.trainIdx)].pt);
  }
  if (pa.size() < 8) return 0;
  cv::setRNGSeed(1);
  cv::Mat mask;
  const cv::Mat E = cv::findEssentialMat(pa, pb, cv::Mat(K), cv::RANSAC, 0.999, 1.0, mask);
  if (E.empty() || mask.empty()) return 0;
  return cv::countNonZero(mask);
}

void recall(const Sequence& s, const std::shared_ptr<const Vocabulary>& vocabulary, int min_gap,
            int min_inliers, const std::vector<int>& sweep) {
  BowPlaceRecognizer recognizer(vocabulary);
  struct Query {
    bool has_true = false;
    std::vector<PlaceCandidate> candidates;
    std::vector<int> inliers;
  };
  std::vector<Query> queries;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    Features f;
    f.keypoints = s.frames[i].keypoints;
    f.descriptors = s.frames[i].descriptors;
    if (i >= static_cast<std::size_t>(min_gap)) {
      Query q;
      for (std::size_t j = 0; j + static_cast<std::size_t>(min_gap) <= i; ++j) q.has_true = q.has_true || true_match(s, i, j);
      q.candidates = recognizer.query(f, 5, i - static_cast<std::size_t>(min_gap));
      for (const auto& c : q.candidates) q.inliers.push_back(verify(s.frames[i], s.frames[c.id], s.K));
      if (verbose && q.has_true) {
        std::fprintf(stderr, "%s query %zu:", s.name.c_str(), i);
        for (std::size_t c = 0; c < q.candidates.size(); ++c)
          std::fprintf(stderr, " [%llu %.3f %s %d]", static_cast<unsigned long long>(q.candidates[c].id),
                       q.candidates[c].score, true_match(s, i, q.candidates[c].id) ? "T" : "f", q.inliers[c]);
        std::fprintf(stderr, "  true:");
        for (std::size_t j = 0; j + static_cast<std::size_t>(min_gap) <= i; ++j)
          if (true_match(s, i, j)) std::fprintf(stderr, " %zu(%d)", j, verify(s.frames[i], s.frames[j], s.K));
        std::fprintf(stderr, "\n");
      }
      queries.push_back(std::move(q));
    }
    recognizer.add(i, f);
  }
  std::size_t with_true = 0;
  for (std::size_t qi = 0; qi < queries.size(); ++qi) with_true += queries[qi].has_true ? 1 : 0;

  // Before verification: the BoW ranking, top-1 kept when its score reaches min_score.
  const std::string tag = ", \"sequence\": \"" + s.name + "\", \"queries\": " + std::to_string(queries.size()) +
                          ", \"with_true_match\": " + std::to_string(with_true);
  const auto ratio = [](std::size_t a, std::size_t b) { return b == 0 ? 0.0 : static_cast<double>(a) / static_cast<double>(b); };
  for (const double min_score : {0.0, 0.05, 0.1, 0.2}) {
    std::size_t hit1 = 0, hit5 = 0, answered = 0, correct1 = 0;
    for (std::size_t qi = 0; qi < queries.size(); ++qi) {
      const auto& q = queries[qi];
      const std::size_t i = qi + static_cast<std::size_t>(min_gap);
      if (q.candidates.empty() || q.candidates[0].score < min_score) continue;
      ++answered;
      const bool first = true_match(s, i, q.candidates[0].id);
      correct1 += first ? 1 : 0;
      if (!q.has_true) continue;
      hit1 += first ? 1 : 0;
      bool any = false;
      for (const auto& c : q.candidates) any = any || (c.score >= min_score && true_match(s, i, c.id));
      hit5 += any ? 1 : 0;
    }
    char score_tag[96];
    std::snprintf(score_tag, sizeof(score_tag), ", \"min_score\": %.2f, \"answered\": %zu", min_score, answered);
    emit_value("recall_at_1_before_verification", ratio(hit1, with_true), tag + score_tag);
    emit_value("recall_at_5_before_verification", ratio(hit5, with_true), tag + score_tag);
    emit_value("precision_at_1_before_verification", ratio(correct1, answered), tag + score_tag);
  }

  // After verification: candidates with at least `threshold` inliers, best inlier count first.
  for (const int threshold : sweep) {
    std::size_t v_hit1 = 0, v_hit5 = 0, v_answered = 0, v_correct1 = 0;
    for (std::size_t qi = 0; qi < queries.size(); ++qi) {
      const auto& q = queries[qi];
      const std::size_t i = qi + static_cast<std::size_t>(min_gap);
      int best = -1;
      bool any = false;
      for (std::size_t c = 0; c < q.candidates.size(); ++c) {
        if (q.inliers[c] < threshold) continue;
        if (best < 0 || q.inliers[c] > q.inliers[static_cast<std::size_t>(best)]) best = static_cast<int>(c);
        any = any || true_match(s, i, q.candidates[c].id);
      }
      if (best < 0) continue;
      ++v_answered;
      const bool first = true_match(s, i, q.candidates[static_cast<std::size_t>(best)].id);
      v_correct1 += first ? 1 : 0;
      if (!q.has_true) continue;
      v_hit1 += first ? 1 : 0;
      v_hit5 += any ? 1 : 0;
    }
    const std::string vtag = tag + ", \"min_inliers\": " + std::to_string(threshold) +
                             ", \"verified_top1\": " + std::to_string(v_answered) +
                             (threshold == min_inliers ? ", \"chosen\": true" : "");
    emit_value("recall_at_1_after_verification", ratio(v_hit1, with_true), vtag);
    emit_value("recall_at_5_after_verification", ratio(v_hit5, with_true), vtag);
    emit_value("precision_at_1_after_verification", ratio(v_correct1, v_answered), vtag);
  }
}

// --------------------------------------------------------------------------------------------
// Baselines

// DBoW2-shaped transform: per child cv::norm, words counted in a std::map.
void naive_transform(const Vocabulary& v, const std::vector<WordId>& word_of_node, const cv::Mat& d,
                     std::map<WordId, double>& out) {
  out.clear();
  const int bytes = v.descriptor_bytes();
  for (int r = 0; r < d.rows; ++r) {
    const cv::Mat q = d.row(r);
    NodeId node = 0;
    while (v.child_count(node) != 0) {
      NodeId best = v.first_child(node);
      double best_d = 1e9;
      for (std::uint32_t c = 0; c < v.child_count(node); ++c) {
        const NodeId child = v.first_child(node) + c;
        const cv::Mat centre(1, bytes, CV_8UC1, const_cast<std::uint8_t*>(v.node_descriptor(child)));
        const double dist = cv::norm(q, centre, cv::NORM_HAMMING);
        if (dist < best_d) {
          best_d = dist;
          best = child;
        }
      }
      node = best;
    }
    out[word_of_node[node]] += v.word_weight(word_of_node[node]);
  }
}

// The text baseline stores one node per line: parent, leaf flag, weight, descriptor bytes.
void write_text(const Vocabulary& v, const fs::path& file) {
  std::ofstream out(file);
  out << v.branching() << ' ' << v.depth() << ' ' << v.num_nodes() << '\n';
  std::vector<NodeId> parent(v.num_nodes(), 0);
  std::vector<float> weight(v.num_nodes(), 0.0F);
  for (NodeId n = 0; n < v.num_nodes(); ++n)
    for (std::uint32_t c = 0; c < v.child_count(n); ++c) parent[v.first_child(n) + c] = n;
  for (WordId w = 0; w < v.num_words(); ++w) weight[v.node_of_word(w)] = v.word_weight(w);
  for (NodeId n = 1; n < v.num_nodes(); ++n) {
    out << parent[n] << ' ' << (v.child_count(n) == 0 ? 1 : 0) << ' ' << weight[n];
    for (int b = 0; b < v.descriptor_bytes(); ++b) out << ' ' << static_cast<int>(v.node_descriptor(n)[b]);
    out << '\n';
  }
}
std::size_t read_text(const fs::path& file) {
  std::ifstream in(file);
  std::size_t k, depth, nodes;
  in >> k >> depth >> nodes;
  struct Node {
    std::size_t parent;
    int leaf;
    float weight;
    std::vector<std::uint8_t> d;
    std::vector<std::size_t> children;
  };
  std::vector<Node> tree(nodes);
  std::string line;
  std::getline(in, line);
  for (std::size_t n = 1; n < nodes && std::getline(in, line); ++n) {
    std::istringstream s(line);
    s >> tree[n].parent >> tree[n].leaf >> tree[n].weight;
    int b;
    while (s >> b) tree[n].d.push_back(static_cast<std::uint8_t>(b));
    tree[tree[n].parent].children.push_back(n);
  }
  return tree.size();
}

}  // namespace

int main(int argc, char** argv) {
  fs::path vocabulary_file;
  fs::path data = SUBSLAM_SHARED_DATA_DIR;
  int min_inliers = 80;
  bool quick = false;
  bool recall_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--vocabulary" && i + 1 < argc) vocabulary_file = argv[++i];
    else if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--inliers" && i + 1 < argc) min_inliers = std::stoi(argv[++i]);
    else if (a == "--quick") quick = true;
    else if (a == "--verbose") verbose = true;
    else if (a == "--recall-only") recall_only = true;
    else {
      std::fprintf(stderr, "usage: %s [--vocabulary FILE] [--data DIR] [--inliers N] [--quick] [--recall-only] [--verbose]\n", argv[0]);
      return 2;
    }
  }
  try {
    if (vocabulary_file.empty()) vocabulary_file = default_vocabulary_path();
    const int reps = quick ? 3 : 15;

    const fs::path kitti = data / "sequences/kitti_07_first160";
    const fs::path tum = data / "sequences/tum_fr3_cabinet_sub58";
    const bool have_data = fs::exists(kitti) && fs::exists(tum);
    std::vector<int> sweep{15, 20, min_inliers, 50, 80};
    std::sort(sweep.begin(), sweep.end());
    sweep.erase(std::unique(sweep.begin(), sweep.end()), sweep.end());
    const fs::path room = data / "sequences/rendered_room_loop";
    auto run_recall = [&](const std::shared_ptr<const Vocabulary>& vocabulary) {
      recall(load_tum_layout(tum, "tum_fr3_cabinet", cv::Matx33d(535.4, 0, 320.1, 0, 539.2, 247.6, 0, 0, 1)),
             vocabulary, 10, min_inliers, sweep);
      recall(load_kitti_revisit(kitti), vocabulary, 10, min_inliers, sweep);
      if (fs::exists(room))
        recall(load_tum_layout(room, "rendered_room_loop", cv::Matx33d(500, 0, 319.5, 0, 500, 239.5, 0, 0, 1)),
               vocabulary, 10, min_inliers, sweep);
    };
    if (recall_only && have_data) {
      auto vocabulary = std::make_shared<const Vocabulary>(Vocabulary::load(vocabulary_file));
      run_recall(vocabulary);
      return 0;
    }

    // Load.
    std::vector<double> t;
    std::shared_ptr<const Vocabulary> vocabulary;
    // The first load of a process also pays for fresh pages; its CPU time is printed too, since
    // on a shared machine the wall time of one call mostly measures the scheduler.
    const std::clock_t cpu0 = std::clock();
    const double first_load = time_ms([&] { vocabulary = std::make_shared<const Vocabulary>(Vocabulary::load(vocabulary_file)); });
    const double first_load_cpu = 1000.0 * static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    for (int r = 0; r < reps; ++r) t.push_back(time_ms([&] { (void)Vocabulary::load(vocabulary_file); }));
    const std::string vtag = ", \"vocabulary\": \"" + vocabulary_file.filename().string() + "\", \"words\": " +
                             std::to_string(vocabulary->num_words()) + ", \"bytes\": " +
                             std::to_string(fs::file_size(vocabulary_file));
    emit_ms("vocabulary_load", "subslam", median(t), vtag + ", \"first_load_ms\": " + std::to_string(first_load) +
                                                       ", \"first_load_cpu_ms\": " + std::to_string(first_load_cpu));
    const fs::path text = fs::temp_directory_path() / "subslam_place_bench_vocabulary.txt";
    write_text(*vocabulary, text);
    t.clear();
    for (int r = 0; r < std::min(reps, 3); ++r) t.push_back(time_ms([&] { (void)read_text(text); }));
    emit_ms("vocabulary_load", "text_baseline", median(t), vtag);
    fs::remove(text);

    // Images: KITTI frames (500 descriptors each) for transform timing and for keyframes.
    if (!have_data) {
      std::fprintf(stderr, "shared data not found under %s: only the load time was measured\n", data.string().c_str());
      return 0;
    }
    std::vector<cv::Mat> descriptors;
    for (int i = 0; i < 160; ++i) {
      char name[32];
      std::snprintf(name, sizeof(name), "%06d.png", i);
      descriptors.push_back(extract(kitti / "sequences/07/image_0" / name).descriptors);
    }
    for (const auto& line : data_lines(tum / "rgb.txt")) {
      std::istringstream in(line);
      double ts;
      std::string name;
      in >> ts >> name;
      descriptors.push_back(extract(tum / name).descriptors);
    }

    // Transform.
    BowVector bow;
    FeatureVector fv;
    std::map<WordId, double> naive;
    std::vector<WordId> word_of_node(vocabulary->num_nodes(), 0);
    for (WordId w = 0; w < vocabulary->num_words(); ++w) word_of_node[vocabulary->node_of_word(w)] = w;
    std::vector<double> ours, ours_di, base;
    std::size_t rows = 0;
    for (int r = 0; r < (quick ? 1 : 3); ++r)
      for (int i = 0; i < 160; ++i) {
        const cv::Mat& d = descriptors[static_cast<std::size_t>(i)];
        rows += static_cast<std::size_t>(d.rows);
        ours.push_back(time_ms([&] { vocabulary->transform(d, bow); }));
        ours_di.push_back(time_ms([&] { vocabulary->transform(d, bow, &fv); }));
        if (r == 0 && i % 8 == 0) base.push_back(time_ms([&] { naive_transform(*vocabulary, word_of_node, d, naive); }));
      }
    const std::string ttag = ", \"descriptors_per_image\": " + std::to_string(rows / ours.size()) +
                             ", \"popcnt\": " + (detail::cpu_has_popcnt() ? "true" : "false");
    emit_ms("transform_500", "subslam", median(ours), ttag);
    emit_ms("transform_500_with_direct_index", "subslam", median(ours_di), ttag);
    emit_ms("transform_500", "cvnorm_map_baseline", median(base), ttag);
    std::vector<double> generic;
    detail::force_generic_popcount() = true;
    for (int i = 0; i < 160; ++i)
      generic.push_back(time_ms([&] { vocabulary->transform(descriptors[static_cast<std::size_t>(i)], bow); }));
    detail::force_generic_popcount() = false;
    emit_ms("transform_500", "subslam_without_popcnt", median(generic), ttag);

    // Query: keyframes are real images with 80 % of their features and 3 % of bits flipped, so
    // that the word statistics are those of real data.
    std::mt19937 rng(7);
    auto perturbed = [&](const cv::Mat& d) {
      cv::Mat out;
      for (int r = 0; r < d.rows; ++r) {
        if (rng() % 5 == 0) continue;
        cv::Mat row = d.row(r).clone();
        for (int b = 0; b < row.cols * 8; ++b)
          if (rng() % 100 < 3) row.at<std::uint8_t>(0, b / 8) ^= static_cast<std::uint8_t>(1U << (b % 8));
        out.push_back(row);
      }
      return out;
    };
    std::vector<BowVector> stored;
    const std::size_t max_keyframes = quick ? 2000 : 10000;
    for (std::size_t i = 0; i < max_keyframes; ++i) {
      stored.push_back(vocabulary->transform(perturbed(descriptors[rng() % descriptors.size()])));
    }
    std::vector<BowVector> queries;
    for (int i = 0; i < 200; ++i) queries.push_back(vocabulary->transform(perturbed(descriptors[rng() % descriptors.size()])));
    for (const std::size_t n : {std::size_t{1000}, max_keyframes}) {
      BowDatabase db;
      for (std::size_t i = 0; i < n; ++i) db.add(i, stored[i]);
      std::vector<PlaceCandidate> out;
      std::vector<double> q_ours, q_base;
      for (const auto& q : queries) q_ours.push_back(time_ms([&] { db.query(q, 5, invalid_id<KeyframeId>, out); }));
      for (std::size_t i = 0; i < queries.size(); i += 4)
        q_base.push_back(time_ms([&] {
          out.clear();
          for (std::size_t j = 0; j < n; ++j) out.push_back({j, l1_score(queries[i], stored[j])});
          std::partial_sort(out.begin(), out.begin() + 5, out.end(),
                            [](const PlaceCandidate& a, const PlaceCandidate& b) { return a.score > b.score; });
          out.resize(5);
        }));
      const std::string qtag = ", \"keyframes\": " + std::to_string(n) + ", \"k\": 5";
      emit_ms("query_top5_" + std::to_string(n / 1000) + "k", "subslam", median(q_ours), qtag);
      emit_ms("query_top5_" + std::to_string(n / 1000) + "k", "linear_scan_baseline", median(q_base), qtag);
    }

    // Loop recall.
    run_recall(vocabulary);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "subslam_place_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
