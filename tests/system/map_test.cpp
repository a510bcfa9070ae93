// Map save/load: round trip (every option included), version-1 files, refused files and maps,
// interrupted saves, continuing a loaded map.
#include <doctest/doctest.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sys/wait.h>
#include <unistd.h>

#include "subslam/io/sequence.hpp"
#include "subslam/place/default_vocabulary.hpp"
#include "subslam/system.hpp"
#include "support/data.hpp"
#include "support/vocabulary.hpp"

using namespace subslam;
namespace fs = std::filesystem;

namespace {

const Sequence& cabinet() {
  static const Sequence s = Sequence::open(DatasetKind::tum, test::repo_data("tum_fr3_cabinet_sub58"));
  return s;
}

SystemOptions map_options() {
  SystemOptions options;
  options.synchronous = true;
  options.keep_keyframe_images = true;
  return options;
}

/// A map of the first `frames` frames of the bundled cabinet sequence (cached per count).
const Map& cabinet_map(std::size_t frames) {
  static std::map<std::size_t, Map> cache;
  if (auto it = cache.find(frames); it != cache.end()) return it->second;
  System<DefaultPolicies> slam(*cabinet().camera(), map_options(), BowPlaceRecognizer(test::default_vocabulary()));
  for (std::size_t i = 0; i < frames; ++i)
    slam.process(cabinet().load_gray(i), cabinet().frames()[i].timestamp);
  slam.finish();
  return cache.emplace(frames, slam.export_map()).first->second;
}

/// Recomputes the payload hash, so that a modified payload reaches the parser (as a fuzzer would).
void rehash(std::vector<std::byte>& bytes) {
  const auto* payload = reinterpret_cast<const std::uint8_t*>(bytes.data()) + 32;
  const std::uint64_t hash = detail::content_hash(payload, bytes.size() - 32);
  std::memcpy(bytes.data() + 24, &hash, 8);
}

/// Every option as a double, in visit_map_options' order (bools and enums as 0, 1, ...).
std::vector<double> option_values(const SystemOptions& options) {
  std::vector<double> values;
  detail::visit_map_options(options, map_file_version, [&](const auto& field) {
    values.push_back(static_cast<double>(field));
  });
  return values;
}

/// Converts to any field type, so that `T{Any{}, ...}` counts the fields of an aggregate.
struct AnyField {
  template <typename T>
  operator T() const;
};

template <typename T, typename... Fields>
constexpr std::size_t aggregate_field_count() {
  if constexpr (requires { T{Fields{}..., AnyField{}}; }) return aggregate_field_count<T, Fields..., AnyField>();
  else return sizeof...(Fields);
}

ErrorKind load_error(std::span<const std::byte> bytes, std::string* message = nullptr) {
  try {
    (void)load_map_from_bytes(bytes, "test.map");
  } catch (const Error& e) {
    if (message) *message = e.what();
    return e.kind();
  }
  FAIL("the bytes loaded as a map");
  return ErrorKind::io;
}

void check_same(const Map& a, const Map& b) {
  REQUIRE(a.keyframes.size() == b.keyframes.size());
  CHECK(a.camera.fx() == b.camera.fx());
  CHECK(a.camera.width() == b.camera.width());
  CHECK(a.options.loop_min_inliers == b.options.loop_min_inliers);
  CHECK(a.options.edge_scale == b.options.edge_scale);
  CHECK(a.options.keep_keyframe_images == b.options.keep_keyframe_images);
  CHECK(a.vocabulary_checksum == b.vocabulary_checksum);
  CHECK(a.edge_scales == b.edge_scales);
  for (std::size_t i = 0; i < a.keyframes.size(); ++i) {
    const Keyframe& x = a.keyframes[i];
    const Keyframe& y = b.keyframes[i];
    CHECK(x.frame == y.frame);
    CHECK(x.timestamp == y.timestamp);
    CHECK(x.vertex == y.vertex);
    CHECK(x.submap == y.submap);
    REQUIRE(x.features.size() == y.features.size());
    CHECK(cv::norm(x.features.descriptors, y.features.descriptors, cv::NORM_HAMMING) == 0.0);
    bool same_features = true;
    for (std::size_t f = 0; f < x.features.size(); ++f) {
      same_features &= x.features.keypoints[f].pt == y.features.keypoints[f].pt &&
                       x.features.keypoints[f].octave == y.features.keypoints[f].octave &&
                       x.features.undistorted[f] == y.features.undistorted[f] &&
                       x.features.normalized[f] == y.features.normalized[f] &&
                       x.has_point(f) == y.has_point(f) && (!x.has_point(f) || x.points[f] == y.points[f]);
    }
    CHECK(same_features);
    REQUIRE(x.image.empty() == y.image.empty());
    if (!x.image.empty()) CHECK(cv::norm(x.image, y.image, cv::NORM_INF) == 0.0);
  }
  REQUIRE(a.graph.vertex_count() == b.graph.vertex_count());
  REQUIRE(a.graph.edge_count() == b.graph.edge_count());
  CHECK(a.graph.submap_count() == b.graph.submap_count());
  for (const Vertex& v : a.graph.vertices()) {
    const Vertex& w = b.graph.vertex(v.id);
    CHECK((v.pose.matrix() - w.pose.matrix()).cwiseAbs().maxCoeff() < 1e-15);
    CHECK(v.submap == w.submap);
    CHECK(v.fixed == w.fixed);
    CHECK(v.active == w.active);
  }
  for (const Edge& e : a.graph.edges()) {
    const Edge& f = b.graph.edge(e.id);
    CHECK(e.kind == f.kind);
    CHECK(e.from == f.from);
    CHECK(e.to == f.to);
    CHECK(e.information == f.information);
    CHECK((e.measurement.matrix() - f.measurement.matrix()).cwiseAbs().maxCoeff() < 1e-15);
    REQUIRE(e.switch_.has_value() == f.switch_.has_value());
    if (e.switch_) CHECK(e.switch_->value == f.switch_->value);
  }
  REQUIRE(a.frames.size() == b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    CHECK(a.frames[i].reference == b.frames[i].reference);
    CHECK((a.frame_pose(a.frames[i]).matrix() - b.frame_pose(b.frames[i]).matrix()).cwiseAbs().maxCoeff() < 1e-12);
  }
}

}  // namespace

TEST_CASE("Map: save then load gives the same keyframes, graph, poses and query results") {
  const Map& map = cabinet_map(cabinet().size());
  REQUIRE(map.keyframes.size() >= 2);
  REQUIRE(map.graph.edge_count() >= 1);
  const fs::path path = test::scratch_dir("map_round_trip") / "cabinet.map";
  save_map(path, map);
  const Map loaded = load_map(path, *test::default_vocabulary());
  check_same(map, loaded);
  MESSAGE("cabinet map: " << map.keyframes.size() << " keyframes, " << map.graph.edge_count()
                          << " edges, " << fs::file_size(path) << " bytes with PNG images");

  // The same place-recognition answers.
  BowPlaceRecognizer original(test::default_vocabulary()), reloaded(test::default_vocabulary());
  for (const Keyframe& kf : map.keyframes) original.add(kf.id, kf.features);
  for (const Keyframe& kf : loaded.keyframes) reloaded.add(kf.id, kf.features);
  for (const Keyframe& kf : map.keyframes)
    CHECK(original.query(kf.features, 5, map.keyframes.size()) ==
          reloaded.query(loaded.keyframes[kf.id].features, 5, map.keyframes.size()));
}

TEST_CASE("Map files store every SystemOptions field: each one set off its default survives save and load") {
  // A field added to SystemOptions but not to visit_map_options would load as its default.
  CHECK(option_values(SystemOptions{}).size() == aggregate_field_count<SystemOptions>());

  Map map = cabinet_map(20);
  SystemOptions& o = map.options;
  o.keyframe_min_rotation_deg = 7.5;
  o.keyframe_min_parallax_deg = 1.5;
  o.keyframe_min_descriptor_distance = 0.9;
  o.keyframe_min_inlier_share = 0.4;
  o.tracking_min_inliers = 35;
  o.loop_min_inliers = 25;
  o.loop_candidates = 4;
  o.loop_min_index_gap = 9;
  o.promote_last_tracked_frame = false;
  o.keyframe_strict_on_two_view = false;
  o.recovery_keyframes = 2;
  o.pnp_min_inliers = 16;
  o.pnp_reprojection_px = 2.5;
  o.triangulation_min_parallax_deg = 0.75;
  o.edge_scale = EdgeScale::unit;
  o.information_scale = 50.0;
  o.switch_prior_information = 2.0;
  o.min_scale_points = 9;
  o.local_refinement_window = 5;
  o.local_refinement_iterations = 7;
  o.final_refinement_iterations = 0;
  o.correct_scale_drift = false;
  o.scale_drift_tolerance = 0.2;
  o.scale_drift_loop_weight = 50.0;
  o.local_map_keyframes = 8;  // the default is 0 (off)
  o.map_min_inliers = 25;
  o.map_search_radius_px = 12.0;
  o.map_distance_factor = 1.25;
  o.map_ratio = 0.9;
  o.map_cull_found_share = 0.3;
  o.regular_optimization_edges = 21;
  o.regular_iterations = 6;
  o.free_time_iterations = 11;
  o.final_iterations = 31;
  o.switch_off_threshold = 0.4;
  o.end_condition_count = 11;
  o.synchronous = true;
  o.keep_keyframe_images = true;
  const std::vector<double> defaults = option_values(SystemOptions{}), set = option_values(o);
  REQUIRE(set.size() == defaults.size());
  for (std::size_t i = 0; i < set.size(); ++i) {
    INFO("option " << i << " in file order");
    CHECK(set[i] != defaults[i]);
  }
  REQUIRE_NOTHROW(o.validate());
  const fs::path path = test::scratch_dir("map_options") / "options.map";
  save_map(path, map);
  const std::vector<double> loaded = option_values(load_map(path).options);
  REQUIRE(loaded.size() == set.size());
  for (std::size_t i = 0; i < set.size(); ++i) {
    INFO("option " << i << " in file order");
    CHECK(loaded[i] == set[i]);
  }
}

TEST_CASE("Map files of version 1 still load; the options versions 2 and 3 added take their defaults") {
  // ... but keyframe_strict_on_two_view (version 4) is off: the System that wrote them did not
  // have it, and a map continued from such a file keeps making keyframes as it did.
  // Written by the version-1 writer (tests/fuzz/make_seeds.cpp's map: 8 cabinet frames,
  // keyframes cut to 6 features, synchronous and keep_keyframe_images set).
  const fs::path v1 = fs::path(__FILE__).parent_path() / "files" / "cabinet8_small_version1.map";
  const std::vector<std::byte> bytes = test::read_bytes<std::byte>(v1);
  REQUIRE(bytes.size() > 32);
  std::uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  REQUIRE(version == 1);
  const Map map = load_map(v1, *test::default_vocabulary());
  CHECK(map.keyframes.size() >= 2);
  CHECK(map.options.synchronous);
  CHECK(map.options.keep_keyframe_images);
  CHECK(option_values(map.options) == option_values([] {
          SystemOptions o;
          o.synchronous = true;
          o.keep_keyframe_images = true;
          o.keyframe_strict_on_two_view = false;
          return o;
        }()));

  // Saved again, it is a file of the current version with the same content.
  const std::vector<std::uint8_t> again = serialize_map(map);
  std::memcpy(&version, again.data() + 8, 4);
  CHECK(version == map_file_version);
  const Map reloaded = load_map_from_bytes(std::as_bytes(std::span(again)), "again");
  check_same(map, reloaded);
  CHECK(option_values(reloaded.options) == option_values(map.options));
}

TEST_CASE("Map: a keyframe with features but no landmark ids is refused, not mapped on without points") {
  Map map = cabinet_map(20);
  REQUIRE(map.keyframes.size() >= 2);
  REQUIRE(map.keyframes.back().features.size() > 0);
  map.keyframes.back().landmarks.clear();
  const std::string why = map.problem();
  CHECK_MESSAGE(why.find("landmarks has 0 ids for") != std::string::npos, why);
  CHECK_THROWS_AS((void)serialize_map(map), Error);
  CHECK_THROWS_AS((void)System<DefaultPolicies>(map, map.options, BowPlaceRecognizer(test::default_vocabulary())), Error);
  map.keyframes.back().landmarks.assign(map.keyframes.back().features.size(), invalid_id<LandmarkId>);
  CHECK(map.problem().empty());
}

TEST_CASE("Map: corrupt, truncated, foreign, wrong-version and wrong-vocabulary files are refused") {
  const fs::path dir = test::scratch_dir("map_refused");
  const fs::path path = dir / "good.map";
  save_map(path, cabinet_map(cabinet().size()));
  const std::vector<std::byte> good = test::read_bytes<std::byte>(path);
  std::string message;

  std::vector<std::byte> corrupt = good;
  corrupt[good.size() / 2] ^= std::byte{0x10};
  CHECK(load_error(corrupt, &message) == ErrorKind::corrupt_data);
  CHECK(message.find("checksum") != std::string::npos);

  const std::vector<std::byte> truncated(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(good.size() - 100));
  CHECK(load_error(truncated, &message) == ErrorKind::corrupt_data);
  CHECK(message.find("truncated") != std::string::npos);
  CHECK(load_error(std::span(good).first(20), &message) == ErrorKind::corrupt_data);
  CHECK(message.find("truncated") != std::string::npos);

  std::vector<std::byte> foreign(200, std::byte{'x'});
  CHECK(load_error(foreign, &message) == ErrorKind::corrupt_data);
  CHECK(message.find("not a subslam map") != std::string::npos);
  CHECK(load_error({}, &message) == ErrorKind::corrupt_data);

  for (const std::uint32_t unknown : {0U, map_file_version + 1}) {
    std::vector<std::byte> version = good;
    version[8] = static_cast<std::byte>(unknown);
    CHECK(load_error(version, &message) == ErrorKind::version_mismatch);
    CHECK(message.find("version " + std::to_string(unknown) + ", this build reads 1 to " +
                       std::to_string(map_file_version)) != std::string::npos);
  }

  Map other = cabinet_map(cabinet().size());
  other.vocabulary_checksum ^= 1;
  save_map(dir / "other_vocabulary.map", other);
  try {
    (void)load_map(dir / "other_vocabulary.map", *test::default_vocabulary());
    FAIL("a map of another vocabulary was accepted");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::version_mismatch);
    CHECK(std::string(e.what()).find("vocabulary") != std::string::npos);
  }
  CHECK_THROWS_AS((void)System<DefaultPolicies>(other, map_options(), BowPlaceRecognizer(test::default_vocabulary())), Error);

  CHECK_THROWS_AS((void)load_map(dir / "missing.map"), Error);
}

TEST_CASE("Map: arbitrary payload bytes give an Error, never a crash (checksum bypassed)") {
  const std::vector<std::uint8_t> serialized = serialize_map(cabinet_map(20));
  std::vector<std::byte> good(serialized.size());
  std::memcpy(good.data(), serialized.data(), serialized.size());
  std::mt19937_64 rng(7);
  std::size_t refused = 0, accepted = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::byte> bytes = good;
    if (trial % 3 == 0) {  // cut anywhere
      bytes.resize(32 + rng() % (bytes.size() - 32));
    } else {  // overwrite a few bytes, often in the counts near the start
      for (int k = 0; k < 4; ++k) {
        const std::size_t at = 32 + (trial % 3 == 1 ? rng() % 600 : rng() % (bytes.size() - 32));
        bytes[at] = static_cast<std::byte>(rng());
      }
    }
    rehash(bytes);
    try {
      (void)load_map_from_bytes(bytes);
      ++accepted;  // a changed value that is still a valid map (e.g. a descriptor bit)
    } catch (const Error& e) {
      ++refused;
      CHECK(e.kind() == ErrorKind::corrupt_data);
    }
  }
  MESSAGE(refused << " refused, " << accepted << " still valid");
  CHECK(refused > 100);
}

TEST_CASE("Map: a save killed between write and rename leaves the old map loadable") {
  const fs::path dir = test::scratch_dir("map_interrupted");
  const fs::path path = dir / "map.map";
  const Map& old_map = cabinet_map(20);
  save_map(path, old_map);
  const std::vector<std::uint8_t> new_bytes = serialize_map(cabinet_map(cabinet().size()));

  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // The writer dies after writing half the new map, before the rename.
    detail::write_file_atomically(path, [&](std::ostream& out) {
      out.write(reinterpret_cast<const char*>(new_bytes.data()), static_cast<std::streamsize>(new_bytes.size() / 2));
      out.flush();
      std::raise(SIGKILL);
    });
    _exit(0);
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  CHECK(WIFSIGNALED(status));
  check_same(old_map, load_map(path, *test::default_vocabulary()));

  // The half-written temporary is not a map; the next save replaces both cleanly.
  fs::path temporary = path;
  temporary += ".tmp~";
  if (fs::exists(temporary)) CHECK_THROWS_AS((void)load_map(temporary), Error);
  save_map(path, cabinet_map(cabinet().size()));
  check_same(cabinet_map(cabinet().size()), load_map(path));
}

TEST_CASE("Map: a loaded map continues mapping") {
  const std::size_t first = 40;
  const fs::path path = test::scratch_dir("map_continue") / "first40.map";
  save_map(path, cabinet_map(first));
  const Map loaded = load_map(path, *test::default_vocabulary());
  System<DefaultPolicies> slam(loaded, loaded.options, BowPlaceRecognizer(test::default_vocabulary()));
  CHECK(slam.keyframes().size() == loaded.keyframes.size());
  CHECK(slam.place_recognizer().size() == loaded.keyframes.size());
  CHECK(slam.frame_poses().size() == loaded.frames.size());
  for (std::size_t i = first; i < cabinet().size(); ++i) {
    const FrameResult r = slam.process(cabinet().load_gray(i), cabinet().frames()[i].timestamp);
    CHECK(r.status != FrameStatus::invalid_input);
  }
  slam.finish();
  const Map continued = slam.export_map();
  CHECK(continued.frames.size() == cabinet().size());
  CHECK(continued.keyframes.size() > loaded.keyframes.size());
  CHECK(continued.problem().empty());
  MESSAGE("continued: " << loaded.keyframes.size() << " -> " << continued.keyframes.size()
                        << " keyframes, submaps " << continued.graph.submap_count());
}
