// Every policy concept has a mock that satisfies it and a type that does not (the failing
// compilations, with the concept's name in the diagnostic, are the must_fail/ files run by
// expect_compile_failure.cmake).
#include <doctest/doctest.h>

#include <vector>

#include "subslam/policies.hpp"
#include "subslam/solver/eigen_ldlt.hpp"
#include "subslam/solver/linear_solver.hpp"

namespace {

using namespace subslam;

struct MockDetector {
  static constexpr DescriptorType descriptor_type{DescriptorKind::real, 4};
  void detect(const cv::Mat&, const Camera&, Features& out) { out.clear(); }
};
struct MockMatcher {
  static constexpr DescriptorKind descriptor_kind = DescriptorKind::real;
  void match(const Features&, const Features&, std::vector<Match>& out) { out.clear(); }
};
struct MockPlaceRecognizer {
  void add(KeyframeId, const Features&) { ++count; }
  std::vector<PlaceCandidate> query(const Features&, std::size_t, KeyframeId) { return {}; }
  double distance(const Features&, KeyframeId) { return 1.0; }
  void remove(KeyframeId) {}
  std::size_t size() const { return count; }
  std::size_t count = 0;
};
struct MockSolver {
  SolveReport solve(PoseGraph&, const SolveOptions&) { return {}; }
};
struct MockLinearSolver {
  static constexpr const char* name = "mock";
  void analyze(const SparseSymmetric&) {}
  bool factorize(const SparseSymmetric&) { return true; }
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) { x = b; }
};

// Types that miss one member each (or get its signature wrong).
struct DetectorWithoutCamera {
  void detect(const cv::Mat&, Features&) {}
};
struct MatcherReturningMatches {
  std::vector<Match> match(const Features&, const Features&);
};
struct RecognizerWithoutRemove {
  void add(KeyframeId, const Features&) {}
  std::vector<PlaceCandidate> query(const Features&, std::size_t, KeyframeId) { return {}; }
  double distance(const Features&, KeyframeId) { return 1.0; }
  std::size_t size() const { return 0; }
};
struct RecognizerQueryingIds {
  void add(KeyframeId, const Features&) {}
  std::vector<KeyframeId> query(const Features&, std::size_t, KeyframeId) { return {}; }
  double distance(const Features&, KeyframeId) { return 1.0; }
  void remove(KeyframeId) {}
  std::size_t size() const { return 0; }
};
struct SolverReturningBool {
  bool solve(PoseGraph&, const SolveOptions&) { return true; }
};
struct LinearSolverWithoutName {
  void analyze(const SparseSymmetric&) {}
  bool factorize(const SparseSymmetric&) { return true; }
  void solve(const Eigen::VectorXd&, Eigen::VectorXd&) {}
};

static_assert(FeatureDetector<MockDetector> && FeatureDetector<GridOrbDetector>);
static_assert(!FeatureDetector<DetectorWithoutCamera> && !FeatureDetector<int>);
static_assert(DescriptorMatcher<MockMatcher> && DescriptorMatcher<HammingMatcher> &&
              DescriptorMatcher<L2Matcher>);
static_assert(!DescriptorMatcher<MatcherReturningMatches>);
static_assert(PlaceRecognizer<MockPlaceRecognizer> && PlaceRecognizer<BowPlaceRecognizer>);
static_assert(!PlaceRecognizer<RecognizerWithoutRemove> && !PlaceRecognizer<RecognizerQueryingIds>);
static_assert(PoseGraphSolver<MockSolver> && PoseGraphSolver<GaussNewtonSolver<CholmodSupernodal>> &&
              PoseGraphSolver<GaussNewtonSolver<EigenLDLT>>);
static_assert(!PoseGraphSolver<SolverReturningBool>);
static_assert(LinearSolver<MockLinearSolver> && LinearSolver<EigenLDLT> && LinearSolver<CholmodSupernodal>);
static_assert(!LinearSolver<LinearSolverWithoutName>);

struct MockPolicies {
  using Detector = MockDetector;
  using Matcher = MockMatcher;
  using PlaceRecognizer = MockPlaceRecognizer;
  using Solver = MockSolver;
};
struct HalfMockPolicies : DefaultPolicies {
  using PlaceRecognizer = RecognizerWithoutRemove;
};
struct ImmovableSolverPolicies : DefaultPolicies {
  using Solver = GaussNewtonSolver<EigenLDLT>;  // Eigen's SimplicialLDLT cannot be moved
};
struct RealDetectorHammingMatcher : DefaultPolicies {
  using Detector = MockDetector;
};
struct RealDetectorL2Matcher : DefaultPolicies {
  using Detector = MockDetector;
  using Matcher = L2Matcher;
};

static_assert(SystemPolicies<DefaultPolicies> && SystemPolicies<MockPolicies>);
static_assert(!SystemPolicies<HalfMockPolicies> && !SystemPolicies<ImmovableSolverPolicies>);
static_assert(descriptors_agree<DefaultPolicies>() && descriptors_agree<MockPolicies>() &&
              descriptors_agree<RealDetectorL2Matcher>());
static_assert(!descriptors_agree<RealDetectorHammingMatcher>());

}  // namespace

TEST_CASE("Descriptor types are read from descriptor matrices and named") {
  CHECK(descriptor_type_of(cv::Mat(3, 32, CV_8UC1)) == DescriptorType{DescriptorKind::binary, 32});
  CHECK(descriptor_type_of(cv::Mat(3, 61, CV_8UC1)) == DescriptorType{DescriptorKind::binary, 61});
  CHECK(descriptor_type_of(cv::Mat(3, 128, CV_32FC1)) == DescriptorType{DescriptorKind::real, 128});
  CHECK_FALSE(descriptor_type_of(cv::Mat(3, 8, CV_64FC1)));
  CHECK_FALSE(descriptor_type_of(cv::Mat()));
  CHECK(DescriptorType{DescriptorKind::real, 128}.row_bytes() == 512);
  CHECK(DescriptorType{DescriptorKind::binary, 64}.to_string() == "64-byte binary");
  CHECK(describe_descriptors(cv::Mat(2, 8, CV_64FC1)).find("CV_64F") != std::string::npos);
  CHECK(declared_descriptor_type<GridOrbDetector>() == DescriptorType{DescriptorKind::binary, 32});
  CHECK_FALSE(declared_descriptor_type<DetectorWithoutCamera>());
  CHECK(declared_descriptor_kind<L2Matcher>() == DescriptorKind::real);
}

TEST_CASE("A vocabulary for other descriptors than the detector's is refused by name") {
  std::vector<cv::Mat> training;
  cv::RNG rng(7);
  for (int i = 0; i < 4; ++i) {
    cv::Mat d(40, 4, CV_32FC1);
    rng.fill(d, cv::RNG::UNIFORM, 0.0, 1.0);
    training.push_back(d);
  }
  TrainOptions options;
  options.branching = 3;
  options.depth = 2;
  const auto real = std::make_shared<const Vocabulary>(Vocabulary::train(training, options));
  const BowPlaceRecognizer place(real);
  CHECK_NOTHROW(detail::check_vocabulary_descriptors<MockDetector>(place, "test"));
  try {
    detail::check_vocabulary_descriptors<GridOrbDetector>(place, "test");
    FAIL("expected a refusal");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::invalid_argument);
    CHECK(std::string(e.what()).find("32-byte binary") != std::string::npos);
    CHECK(std::string(e.what()).find("4-float") != std::string::npos);
  }
}
