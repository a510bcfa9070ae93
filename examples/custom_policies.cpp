// subslam_custom_policies: the SLAM system with user-side policies swapped in, one at a time and
// all together, on a sequence as subslam_run takes it (same options, same JSON line, plus what
// each policy did, so that a run cannot fall back to a default unnoticed):
//
//   default  GridOrbDetector + HammingMatcher + BowPlaceRecognizer + GaussNewtonSolver<CHOLMOD>
//   sift     (a) cv::SIFT detector (128 floats) + L2Matcher, a vocabulary trained for SIFT
//   brisk    (b) cv::BRISK detector (64 bytes) + HammingMatcher, a vocabulary trained for BRISK
//   global   (c) a place recognizer without bag of words: a whole-image global descriptor
//                (mean descriptor per image quadrant), brute-force search
//   lm       (d) Levenberg–Marquardt with the EigenLDLT linear-solver policy
//   all      sift + global + lm
//
// The sift and brisk variants need a vocabulary for their descriptors: --vocabulary FILE (one
// trained for them) or --training-images DIR to train one at start-up (--save-vocabulary FILE
// keeps it; nothing is cached elsewhere).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/args.hpp"
#include "common/image_list.hpp"
#include "common/run_support.hpp"
#include "subslam/solver/eigen_ldlt.hpp"
#include "subslam/subslam.hpp"

using namespace subslam;

namespace {

const std::string usage =
    std::string("usage: subslam_custom_policies ") + examples::run_usage +
    "       [--variant default|sift|brisk|global|lm|all] [--training-images DIR]\n"
    "       [--training-every N] [--save-vocabulary FILE]\n"
    "Runs the system with user-side policies (see the top of examples/custom_policies.cpp).\n"
    "sift and brisk need --vocabulary FILE trained for their descriptors or --training-images DIR\n"
    "(e.g. ../shared/data/vocabulary_training) to train one first (every N-th image, default 1);\n"
    "--save-vocabulary writes it. The JSON line adds the variant and what each policy did.";

constexpr int paper_features = 500;  // N of the paper, as GridOrbDetector's default

// ---------------------------------------------------------------------------------------------
// (a), (b): detectors from OpenCV. Each declares its descriptors, so that the System checks its
// matcher (at compile time) and its vocabulary (when it is built) against them.

/// SIFT keypoints pack octave, layer and scale into KeyPoint::octave; the library reads it as a
/// pyramid level (map files, epipolar matching), so it gets SIFT's octave + 1 (≥ 0).
inline void sift_levels(std::vector<cv::KeyPoint>& keypoints) {
  for (cv::KeyPoint& k : keypoints)
    k.octave = std::max(0, static_cast<int>(static_cast<std::int8_t>(k.octave & 255)) + 1);
}

class SiftDetector {
 public:
  static constexpr DescriptorType descriptor_type{DescriptorKind::real, 128};

  explicit SiftDetector(int features = paper_features) : sift_(cv::SIFT::create(features)) {}

  void detect(const cv::Mat& gray, const Camera& camera, Features& out) {
    check_detector_input(gray, camera, "SiftDetector");
    sift_->detectAndCompute(gray, cv::noArray(), out.keypoints, out.descriptors);
    sift_levels(out.keypoints);
    set_feature_geometry(camera, gray.cols, gray.rows, out);
  }
  /// Descriptors only, for training a vocabulary on images of any size.
  cv::Mat describe(const cv::Mat& gray) {
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    sift_->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
    return descriptors;
  }

 private:
  cv::Ptr<cv::SIFT> sift_;
};

class BriskDetector {
 public:
  static constexpr DescriptorType descriptor_type{DescriptorKind::binary, 64};

  explicit BriskDetector(int features = paper_features) : features_(features) {
    for (const int threshold : {30, 20, 10, 5}) brisk_.push_back(cv::BRISK::create(threshold));
  }

  void detect(const cv::Mat& gray, const Camera& camera, Features& out) {
    check_detector_input(gray, camera, "BriskDetector");
    describe(gray, out.keypoints, out.descriptors);
    set_feature_geometry(camera, gray.cols, gray.rows, out);
  }
  cv::Mat describe(const cv::Mat& gray) {
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    describe(gray, keypoints, descriptors);
    return descriptors;
  }

 private:
  // BRISK has no feature budget of its own: its FAST threshold (OpenCV's default 30) is lowered
  // until the image gives N keypoints (low-texture scenes give a few dozen at 30), and the
  // strongest N are described.
  void describe(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
    for (const cv::Ptr<cv::BRISK>& brisk : brisk_) {
      brisk->detect(gray, keypoints);
      if (static_cast<int>(keypoints.size()) >= features_) break;
    }
    cv::KeyPointsFilter::retainBest(keypoints, features_);
    brisk_.front()->compute(gray, keypoints, descriptors);
  }

  std::vector<cv::Ptr<cv::BRISK>> brisk_;  // by falling threshold
  int features_;
};

/// HammingMatcher's thresholds are in bits of a 256-bit ORB descriptor: scaled to `bits`.
HammingMatcher::Options hamming_options_for(int bits) {
  HammingMatcher::Options o;
  o.min_threshold = o.min_threshold * bits / 256;
  o.max_distance = o.max_distance * bits / 256;
  return o;
}

// ---------------------------------------------------------------------------------------------
// (c): a PlaceRecognizer without a vocabulary. A keyframe's global descriptor is the mean
// descriptor of the features in each image quadrant (bit frequencies − ½ for binary
// descriptors), concatenated and normalized; similarity is the cosine, searched by brute force.

class GlobalDescriptorRecognizer {
 public:
  void add(KeyframeId id, const Features& f) {
    auto it = std::lower_bound(ids_.begin(), ids_.end(), id);
    if (it != ids_.end() && *it == id)
      throw Error(ErrorKind::invalid_argument, "GlobalDescriptorRecognizer: keyframe " + std::to_string(id) + " is stored already");
    const auto at = it - ids_.begin();
    ids_.insert(it, id);
    describe(f, scratch_);
    vectors_.insert(vectors_.begin() + at, scratch_);
  }

  std::vector<PlaceCandidate> query(const Features& f, std::size_t k, KeyframeId newest_allowed) {
    ++queries_;
    describe(f, scratch_);
    std::vector<PlaceCandidate> out;
    for (std::size_t i = 0; i < ids_.size() && ids_[i] <= newest_allowed; ++i)
      out.push_back({ids_[i], similarity(scratch_, vectors_[i])});
    // Best first, ties by lower id (stable over the id order).
    std::stable_sort(out.begin(), out.end(), [](const PlaceCandidate& a, const PlaceCandidate& b) { return a.score > b.score; });
    if (out.size() > k) out.resize(k);
    return out;
  }

  double distance(const Features& f, KeyframeId id) {
    const auto it = std::lower_bound(ids_.begin(), ids_.end(), id);
    if (it == ids_.end() || *it != id)
      throw Error(ErrorKind::invalid_argument, "GlobalDescriptorRecognizer: keyframe " + std::to_string(id) + " is not stored");
    describe(f, scratch_);
    return 1.0 - similarity(scratch_, vectors_[static_cast<std::size_t>(it - ids_.begin())]);
  }

  void remove(KeyframeId id) {
    const auto it = std::lower_bound(ids_.begin(), ids_.end(), id);
    if (it == ids_.end() || *it != id) return;
    vectors_.erase(vectors_.begin() + (it - ids_.begin()));
    ids_.erase(it);
  }

  std::size_t size() const { return ids_.size(); }
  std::size_t queries() const { return queries_; }

 private:
  static constexpr int cells = 2;  // per side

  static double similarity(const std::vector<float>& a, const std::vector<float>& b) {
    if (a.size() != b.size()) return 0.0;  // no features in one of them
    double dot = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) dot += static_cast<double>(a[i]) * b[i];
    return std::clamp(dot, 0.0, 1.0);  // unit vectors: the cosine, opposite counts as unrelated
  }

  static void describe(const Features& f, std::vector<float>& out) {
    out.clear();
    if (f.empty()) return;
    const cv::Mat& d = f.descriptors;
    const bool binary = d.depth() == CV_8U;
    const int width = binary ? d.cols * 8 : d.cols;
    out.assign(static_cast<std::size_t>(cells * cells * width), 0.0F);
    std::vector<int> count(cells * cells, 0);
    for (std::size_t i = 0; i < f.size(); ++i) {
      const cv::Point2f p = f.keypoints[i].pt;
      const int cx = std::clamp(static_cast<int>(p.x * cells / std::max(1, f.image_width)), 0, cells - 1);
      const int cy = std::clamp(static_cast<int>(p.y * cells / std::max(1, f.image_height)), 0, cells - 1);
      const int cell = cy * cells + cx;
      float* v = out.data() + static_cast<std::ptrdiff_t>(cell) * width;
      ++count[static_cast<std::size_t>(cell)];
      const int row = static_cast<int>(i);
      if (binary) {
        const std::uint8_t* bytes = d.ptr<std::uint8_t>(row);
        for (int b = 0; b < width; ++b) v[b] += ((bytes[b / 8] >> (b % 8)) & 1) ? 0.5F : -0.5F;
      } else {
        const float* x = d.ptr<float>(row);
        for (int b = 0; b < width; ++b) v[b] += x[b];
      }
    }
    for (int c = 0; c < cells * cells; ++c)
      if (count[static_cast<std::size_t>(c)] > 0)
        for (int b = 0; b < width; ++b) out[static_cast<std::size_t>(c * width + b)] /= static_cast<float>(count[static_cast<std::size_t>(c)]);
    double norm = 0.0;
    for (float x : out) norm += static_cast<double>(x) * x;
    if (norm > 0.0)
      for (float& x : out) x = static_cast<float>(x / std::sqrt(norm));
  }

  std::vector<KeyframeId> ids_;  // ascending, parallel to vectors_
  std::vector<std::vector<float>> vectors_;
  std::vector<float> scratch_;
  std::size_t queries_ = 0;
};
static_assert(PlaceRecognizer<GlobalDescriptorRecognizer>);

// ---------------------------------------------------------------------------------------------
// (d): the System asks for SolveOptions' default method; this solver always damps (LM) and
// factorizes with Eigen's simplicial LDLᵀ instead of CHOLMOD. It counts its solves (the
// worker thread calls it too, hence atomic) so that the run shows it was used.

class LevenbergMarquardtSolver {
 public:
  using Counter = std::shared_ptr<std::atomic<std::size_t>>;
  explicit LevenbergMarquardtSolver(Counter solves = std::make_shared<std::atomic<std::size_t>>(0))
      : solves_(std::move(solves)) {}

  SolveReport solve(PoseGraph& graph, const SolveOptions& options) {
    SolveOptions lm = options;
    lm.method = SolveMethod::levenberg_marquardt;
    solves_->fetch_add(1);
    return solver_->solve(graph, lm);
  }

 private:
  // Behind a pointer: Eigen's SimplicialLDLT cannot be moved, and the System takes its solver
  // by value.
  std::unique_ptr<GaussNewtonSolver<EigenLDLT>> solver_ = std::make_unique<GaussNewtonSolver<EigenLDLT>>();
  Counter solves_;
};
static_assert(PoseGraphSolver<LevenbergMarquardtSolver>);

// ---------------------------------------------------------------------------------------------
// The bundles: derived from the defaults, one member swapped (or several).

struct SiftPolicies : DefaultPolicies {
  using Detector = SiftDetector;
  using Matcher = L2Matcher;
};
struct BriskPolicies : DefaultPolicies {
  using Detector = BriskDetector;
};
struct GlobalPolicies : DefaultPolicies {
  using PlaceRecognizer = GlobalDescriptorRecognizer;
};
struct LmPolicies : DefaultPolicies {
  using Solver = LevenbergMarquardtSolver;
};
struct AllPolicies : DefaultPolicies {
  using Detector = SiftDetector;
  using Matcher = L2Matcher;
  using PlaceRecognizer = GlobalDescriptorRecognizer;
  using Solver = LevenbergMarquardtSolver;
};

std::string json_string(const std::string& s) { return '"' + s + '"'; }

/// A vocabulary for `detector`'s descriptors: --vocabulary, else trained on --training-images.
template <class Detector>
std::shared_ptr<const Vocabulary> vocabulary_for(const examples::Args& args, Detector& detector,
                                                 const std::string& variant, std::string& how) {
  if (auto file = args.get("--vocabulary")) {
    how = "loaded";
    return std::make_shared<const Vocabulary>(Vocabulary::load(*file));
  }
  const auto folder = args.get("--training-images");
  if (!folder)
    throw Error(ErrorKind::invalid_argument,
                "the " + variant + " variant needs a vocabulary for " +
                    Detector::descriptor_type.to_string() +
                    " descriptors: pass --vocabulary FILE or --training-images DIR");
  const auto every = static_cast<std::size_t>(args.number("--training-every", 1));
  if (every < 1) args.fail("--training-every must be at least 1");
  const auto started = std::chrono::steady_clock::now();
  const std::vector<std::filesystem::path> images = examples::images_of(*folder);
  std::vector<cv::Mat> descriptors;
  for (std::size_t i = 0; i < images.size(); i += every) {
    const cv::Mat gray = cv::imread(images[i].string(), cv::IMREAD_GRAYSCALE);
    if (gray.empty()) throw Error(ErrorKind::io, images[i].string(), "cannot read the image");
    descriptors.push_back(detector.describe(gray));
  }
  auto vocabulary = std::make_shared<const Vocabulary>(Vocabulary::train(descriptors));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::ostringstream text;
  text << "trained on " << descriptors.size() << " images in " << seconds << " s";
  how = text.str();
  if (!args.flag("--quiet")) std::cerr << "vocabulary " << how << '\n';
  if (auto out = args.get("--save-vocabulary")) vocabulary->save(*out);
  return vocabulary;
}

template <class Policies>
int run(const examples::Args& args, const std::string& variant, examples::RunSetup& setup,
        typename Policies::PlaceRecognizer place, const std::string& vocabulary_how,
        typename Policies::Detector detector = typename Policies::Detector(),
        typename Policies::Matcher matcher = typename Policies::Matcher()) {
  using Solver = typename Policies::Solver;
  // The System owns its solver: the LM solver shares its counter with us.
  const auto solves = std::make_shared<std::atomic<std::size_t>>(0);
  auto make_solver = [&] {
    if constexpr (std::is_same_v<Solver, LevenbergMarquardtSolver>) return Solver(solves);
    else return Solver();
  };
  System<Policies> slam(setup.camera, setup.options, std::move(place), std::move(detector),
                        std::move(matcher), make_solver());
  const examples::RunCounts counts = examples::run_sequence(args, slam, setup.source);
  std::ostringstream extra;
  extra << ",\"variant\":" << json_string(variant);
  // Read back from the keyframes, not from the policy: the descriptors the run really used.
  std::string descriptors = "none";
  for (const Keyframe& kf : slam.keyframes())
    if (!kf.features.empty()) {
      const auto type = descriptor_type_of(kf.features.descriptors);
      descriptors = type ? type->to_string() : describe_descriptors(kf.features.descriptors);
      break;
    }
  extra << ",\"descriptors\":" << json_string(descriptors);
  if constexpr (requires { slam.place_recognizer().queries(); })
    extra << ",\"place\":\"global\",\"place_queries\":" << slam.place_recognizer().queries();
  else
    extra << ",\"place\":\"bow\",\"vocabulary\":" << json_string(vocabulary_how)
          << ",\"vocabulary_words\":" << slam.place_recognizer().vocabulary().num_words();
  if constexpr (std::is_same_v<Solver, LevenbergMarquardtSolver>)
    extra << ",\"solver\":\"lm_eigen_ldlt\",\"lm_solves\":" << solves->load();
  else
    extra << ",\"solver\":\"gauss_newton_cholmod\"";
  examples::report_run(args, slam, setup.source, counts, extra.str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  subslam::use_single_threaded_blas_unless_set();
  std::set<std::string> options = examples::run_options();
  options.insert({"--variant", "--training-images", "--training-every", "--save-vocabulary"});
  examples::Args args(argc, argv, usage, options, examples::run_flags());
  if (args.positional().size() != 1) args.fail("expected exactly one dataset PATH");
  if (args.flag("--verbose")) set_log_level(LogLevel::debug);
  const std::string variant = args.get("--variant").value_or("default");
  const std::set<std::string> variants = {"default", "sift", "brisk", "global", "lm", "all"};
  if (!variants.count(variant)) args.fail("--variant must be default, sift, brisk, global, lm or all");
  try {
    const bool own_vocabulary = variant == "sift" || variant == "brisk";
    const bool no_vocabulary = variant == "global" || variant == "all";
    examples::RunSetup setup = examples::prepare_run(args, !own_vocabulary && !no_vocabulary);
    if (variant == "default")
      return run<DefaultPolicies>(args, variant, setup, BowPlaceRecognizer(setup.vocabulary), "loaded");
    if (variant == "sift") {
      SiftDetector detector;
      std::string how;
      auto vocabulary = vocabulary_for(args, detector, variant, how);
      return run<SiftPolicies>(args, variant, setup, BowPlaceRecognizer(vocabulary), how, std::move(detector));
    }
    if (variant == "brisk") {
      BriskDetector detector;
      std::string how;
      auto vocabulary = vocabulary_for(args, detector, variant, how);
      return run<BriskPolicies>(args, variant, setup, BowPlaceRecognizer(vocabulary), how, std::move(detector),
                                HammingMatcher(hamming_options_for(8 * BriskDetector::descriptor_type.width)));
    }
    if (variant == "global") return run<GlobalPolicies>(args, variant, setup, GlobalDescriptorRecognizer(), "");
    if (variant == "lm") return run<LmPolicies>(args, variant, setup, BowPlaceRecognizer(setup.vocabulary), "loaded");
    return run<AllPolicies>(args, variant, setup, GlobalDescriptorRecognizer(), "");
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 1;
  }
}
