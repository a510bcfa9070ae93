#pragma once
// Map files: a versioned binary with a payload checksum, written atomically (temporary file,
// flush, rename: detail::write_file_atomically), so a crash mid-save leaves the previous map.
//
// Layout (little endian), version 5:
//   "SUBSLMAP" | u32 version | u32 reserved (0) | u64 payload bytes | u64 payload hash
//   | payload: camera | options | u64 vocabulary checksum | graph | keyframes | frames
// Versions 1 to 4 are version 5 without the options added since (see visit_map_options): 2
// added the scale-drift options, 3 the local map's, 4 keyframe_strict_on_two_view, 5
// final_refinement_iterations. They are still read, and those options take their defaults,
// except keyframe_strict_on_two_view, off as in the System that wrote them. Files are always written in the newest version.
// The hash is detail::content_hash (the vocabulary's). Every count in the payload is checked
// against the bytes that remain before anything is allocated for it, so arbitrary bytes give an
// Error(corrupt_data), never a crash or an unbounded allocation; `load_map_from_bytes` is the
// whole reader (easy to fuzz). Keyframe images are optional, PNG-compressed.
// Descriptors: each keyframe records a u32 descriptor format, the bytes per row in the low 31
// bits and, in bit 31, whether the rows are real (little-endian f32, CV_32FC1) rather than
// binary (CV_8UC1); files of binary maps are those of before real descriptors existed, and a
// reader of that time refuses a real map as an implausible descriptor size.
//
// Errors: a file that is not a map, truncated, failing its checksum or inconsistent →
// Error(corrupt_data); a format version this build does not read or (with a vocabulary given)
// another vocabulary → Error(version_mismatch); a file that cannot be read or written → Error(io).

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/io/text.hpp"
#include "subslam/place/detail/hamming.hpp"
#include "subslam/place/vocabulary.hpp"
#include "subslam/system/map.hpp"

namespace subslam {

/// The version save_map writes; load_map reads every version from 1 up to it.
inline constexpr std::uint32_t map_file_version = 5;

namespace detail {

inline constexpr char map_magic[8] = {'S', 'U', 'B', 'S', 'L', 'M', 'A', 'P'};
inline constexpr std::size_t map_header_bytes = 32;
/// Bit 31 of a keyframe's descriptor format: the rows are f32 (see the top of this file).
inline constexpr std::uint32_t map_real_descriptor_flag = 0x80000000U;

/// The SystemOptions fields a file of `version` holds, in file order; `f` is called with a
/// reference to each. One list for the writer and the reader. A field added later goes at the
/// end, after a test on the new file version (the reader of an older file leaves it default).
template <typename Options, typename F>
void visit_map_options(Options& o, std::uint32_t version, F&& f) {
  f(o.keyframe_min_rotation_deg);
  f(o.keyframe_min_parallax_deg);
  f(o.keyframe_min_descriptor_distance);
  f(o.keyframe_min_inlier_share);
  f(o.tracking_min_inliers);
  f(o.loop_min_inliers);
  f(o.loop_candidates);
  f(o.loop_min_index_gap);
  f(o.promote_last_tracked_frame);
  f(o.pnp_min_inliers);
  f(o.pnp_reprojection_px);
  f(o.triangulation_min_parallax_deg);
  f(o.edge_scale);
  f(o.information_scale);
  f(o.switch_prior_information);
  f(o.min_scale_points);
  f(o.regular_optimization_edges);
  f(o.regular_iterations);
  f(o.free_time_iterations);
  f(o.final_iterations);
  f(o.switch_off_threshold);
  f(o.end_condition_count);
  f(o.synchronous);
  f(o.keep_keyframe_images);
  f(o.recovery_keyframes);
  f(o.local_refinement_window);
  f(o.local_refinement_iterations);
  if (version < 2) return;
  f(o.correct_scale_drift);
  f(o.scale_drift_tolerance);
  f(o.scale_drift_loop_weight);
  if (version < 3) return;
  f(o.local_map_keyframes);
  f(o.map_min_inliers);
  f(o.map_search_radius_px);
  f(o.map_distance_factor);
  f(o.map_ratio);
  f(o.map_cull_found_share);
  if (version < 4) return;
  f(o.keyframe_strict_on_two_view);
  if (version < 5) return;
  f(o.final_refinement_iterations);
}

class MapWriter {
 public:
  std::vector<std::uint8_t> bytes;

  template <typename T>
  void put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t at = bytes.size();
    bytes.resize(at + sizeof(T));
    std::memcpy(bytes.data() + at, &value, sizeof(T));
  }
  void put_bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    bytes.insert(bytes.end(), p, p + n);
  }
  void put_count(std::size_t n) { put<std::uint64_t>(n); }
  void put_pose(const SE3& pose) {
    const Eigen::Quaterniond& q = pose.quaternion();
    for (double v : {q.x(), q.y(), q.z(), q.w()}) put(v);
    for (int i = 0; i < 3; ++i) put(pose.translation()[i]);
  }
};

/// Reads from a byte span; every read and every count is checked against what remains.
class MapReader {
 public:
  MapReader(std::span<const std::uint8_t> bytes, const std::string& name)
      : bytes_(bytes), name_(name) {}

  [[noreturn]] void fail(const std::string& why) const {
    throw Error(ErrorKind::corrupt_data, name_, why + " (at payload byte " + std::to_string(at_) + ")");
  }
  const std::uint8_t* take(std::size_t n, const char* what) {
    if (n > remaining()) fail(std::string("truncated: ") + what + " needs " + std::to_string(n) +
                              " bytes, " + std::to_string(remaining()) + " remain");
    const std::uint8_t* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  template <typename T>
  T get(const char* what) {
    T value;
    std::memcpy(&value, take(sizeof(T), what), sizeof(T));
    return value;
  }
  double get_finite(const char* what) {
    const double v = get<double>(what);
    if (!std::isfinite(v)) fail(std::string(what) + " is not finite");
    return v;
  }
  /// A count of elements that take at least `min_element_bytes` each: refused when they could
  /// not fit in the bytes that remain (so no allocation exceeds the file's size).
  std::size_t get_count(std::size_t min_element_bytes, const char* what) {
    const std::uint64_t n = get<std::uint64_t>(what);
    if (n > remaining() / std::max<std::size_t>(1, min_element_bytes))
      fail(std::string(what) + " " + std::to_string(n) + " cannot fit in the " +
           std::to_string(remaining()) + " bytes that remain");
    return static_cast<std::size_t>(n);
  }
  SE3 get_pose(const char* what) {
    double c[7];
    for (double& v : c) v = get_finite(what);
    const Eigen::Quaterniond q(c[3], c[0], c[1], c[2]);
    if (std::abs(q.norm() - 1.0) > 1e-6) fail(std::string(what) + " has no unit quaternion");
    return SE3(q, Vector3(c[4], c[5], c[6]));
  }
  std::size_t remaining() const { return bytes_.size() - at_; }
  const std::string& name() const { return name_; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = 0;
  std::string name_;
};

inline void write_map_camera(MapWriter& w, const Camera& c) {
  for (double v : {c.fx(), c.fy(), c.cx(), c.cy()}) w.put(v);
  w.put<std::int32_t>(c.width());
  w.put<std::int32_t>(c.height());
  const Distortion& d = c.distortion();
  for (double v : {d.k1, d.k2, d.p1, d.p2, d.k3}) w.put(v);
}

inline Camera read_map_camera(MapReader& r) {
  double k[4];
  for (double& v : k) v = r.get_finite("camera");
  const auto width = r.get<std::int32_t>("camera width");
  const auto height = r.get<std::int32_t>("camera height");
  Distortion d;
  for (double* v : {&d.k1, &d.k2, &d.p1, &d.p2, &d.k3}) *v = r.get_finite("distortion");
  try {
    return Camera(k[0], k[1], k[2], k[3], width, height, d);
  } catch (const Error& e) {
    r.fail(e.message());
  }
}

inline void write_map_options(MapWriter& w, const SystemOptions& options) {
  visit_map_options(options, map_file_version, [&](const auto& field) {
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, bool>) w.put<std::uint8_t>(field ? 1 : 0);
    else if constexpr (std::is_enum_v<T>) w.put<std::uint8_t>(static_cast<std::uint8_t>(field));
    else if constexpr (std::is_floating_point_v<T>) w.put<double>(field);
    else w.put<std::int64_t>(static_cast<std::int64_t>(field));
  });
}

inline SystemOptions read_map_options(MapReader& r, std::uint32_t version) {
  SystemOptions options;
  // The System that wrote a file before version 4 asked PnP's inliers for a keyframe's strict s.
  if (version < 4) options.keyframe_strict_on_two_view = false;
  visit_map_options(options, version, [&](auto& field) {
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, bool>) {
      const auto v = r.get<std::uint8_t>("option");
      if (v > 1) r.fail("a boolean option is neither 0 nor 1");
      field = v == 1;
    } else if constexpr (std::is_same_v<T, EdgeScale>) {
      const auto v = r.get<std::uint8_t>("option");
      if (v > static_cast<std::uint8_t>(EdgeScale::propagated)) r.fail("unknown edge scale");
      field = static_cast<EdgeScale>(v);
    } else if constexpr (std::is_floating_point_v<T>) {
      field = r.get_finite("option");
    } else {
      const auto v = r.get<std::int64_t>("option");
      if (v < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
          static_cast<std::uint64_t>(v) > static_cast<std::uint64_t>(std::numeric_limits<T>::max()))
        r.fail("an integer option is out of range");
      field = static_cast<T>(v);
    }
  });
  try {
    options.validate();
  } catch (const Error& e) {
    r.fail(e.message());
  }
  return options;
}

inline void write_map_graph(MapWriter& w, const PoseGraph& graph) {
  w.put_count(graph.submap_count());
  w.put_count(graph.vertex_count());
  for (const Vertex& v : graph.vertices()) {
    w.put_pose(v.pose);
    w.put<std::uint32_t>(v.submap);
    w.put<std::uint8_t>(static_cast<std::uint8_t>((v.fixed ? 1 : 0) | (v.active ? 2 : 0)));
  }
  w.put_count(graph.edge_count());
  for (const Edge& e : graph.edges()) {
    w.put<std::uint8_t>(e.kind == EdgeKind::loop ? 1 : 0);
    w.put<std::uint64_t>(e.from);
    w.put<std::uint64_t>(e.to);
    w.put_pose(e.measurement);
    for (int i = 0; i < 6; ++i)
      for (int j = i; j < 6; ++j) w.put(e.information(i, j));
    w.put<std::uint8_t>(e.switch_ ? 1 : 0);
    if (e.switch_) {
      w.put(e.switch_->value);
      w.put(e.switch_->prior_information);
    }
  }
}

inline PoseGraph read_map_graph(MapReader& r) {
  constexpr std::size_t vertex_bytes = 7 * 8 + 4 + 1;
  constexpr std::size_t edge_bytes = 1 + 8 + 8 + 7 * 8 + 21 * 8 + 1;
  PoseGraph graph;
  // A submap costs no bytes of its own, but every submap but the last has a first vertex.
  const auto submaps = r.get<std::uint64_t>("submap count");
  const std::size_t vertices = r.get_count(vertex_bytes, "vertex count");
  if (submaps > vertices + 1) r.fail("more submaps than vertices");
  for (std::uint64_t s = 0; s < submaps; ++s) graph.new_submap();
  try {
    for (std::size_t i = 0; i < vertices; ++i) {
      const SE3 pose = r.get_pose("vertex pose");
      const auto submap = r.get<std::uint32_t>("vertex submap");
      const auto flags = r.get<std::uint8_t>("vertex flags");
      if (flags > 3) r.fail("vertex " + std::to_string(i) + " has unknown flags");
      const VertexId id = graph.add_vertex(pose, submap, (flags & 1) != 0);
      graph.set_active(id, (flags & 2) != 0);
    }
    const std::size_t edges = r.get_count(edge_bytes, "edge count");
    for (std::size_t i = 0; i < edges; ++i) {
      const auto kind = r.get<std::uint8_t>("edge kind");
      if (kind > 1) r.fail("edge " + std::to_string(i) + " has an unknown kind");
      const auto from = r.get<std::uint64_t>("edge vertex");
      const auto to = r.get<std::uint64_t>("edge vertex");
      const SE3 measurement = r.get_pose("edge measurement");
      Matrix6 information;
      for (int a = 0; a < 6; ++a)
        for (int b = a; b < 6; ++b) information(a, b) = information(b, a) = r.get_finite("information");
      const auto has_switch = r.get<std::uint8_t>("edge switch flag");
      if (has_switch > 1) r.fail("edge " + std::to_string(i) + " has an unknown switch flag");
      std::optional<Switch> sw;
      if (has_switch == 1) {
        Switch s;
        s.value = r.get_finite("switch value");
        s.prior_information = r.get_finite("switch prior");
        sw = s;
      }
      graph.add_edge(kind == 1 ? EdgeKind::loop : EdgeKind::tracking, from, to, measurement,
                     information, sw);
    }
  } catch (const Error& e) {
    if (e.kind() == ErrorKind::corrupt_data) throw;
    r.fail("inconsistent graph: " + e.message());
  }
  return graph;
}

inline void write_map_keyframe(MapWriter& w, const Keyframe& kf, double edge_scale) {
  const Features& f = kf.features;
  w.put<std::uint64_t>(kf.id);
  w.put<std::uint64_t>(kf.frame);
  w.put(kf.timestamp);
  w.put<std::uint64_t>(kf.vertex);
  w.put<std::uint32_t>(kf.submap);
  w.put<std::int32_t>(kf.tracking_inliers);
  w.put(edge_scale);
  w.put<std::int32_t>(f.image_width);
  w.put<std::int32_t>(f.image_height);
  const std::size_t n = f.size();
  const std::optional<DescriptorType> type = descriptor_type_of(f.descriptors);
  const auto row_bytes = static_cast<std::uint32_t>(n > 0 && type ? type->row_bytes() : 0);
  const bool real = n > 0 && type && type->kind == DescriptorKind::real;
  w.put_count(n);
  w.put(row_bytes | (real ? map_real_descriptor_flag : 0U));
  for (const cv::KeyPoint& k : f.keypoints) {
    for (float v : {k.pt.x, k.pt.y, k.size, k.angle, k.response}) w.put(v);
    w.put<std::int32_t>(k.octave);
    w.put<std::int32_t>(k.class_id);
  }
  for (std::size_t i = 0; i < n; ++i) w.put_bytes(f.descriptors.ptr(static_cast<int>(i)), row_bytes);
  for (std::size_t i = 0; i < n; ++i) {
    w.put(f.undistorted[i].x());
    w.put(f.undistorted[i].y());
    w.put(f.normalized[i].x());
    w.put(f.normalized[i].y());
  }
  w.put_count(kf.point_count());
  for (std::size_t i = 0; i < n; ++i) {
    if (!kf.has_point(i)) continue;
    w.put<std::uint32_t>(static_cast<std::uint32_t>(i));
    for (int c = 0; c < 3; ++c) w.put(kf.points[i][c]);
  }
  std::size_t landmarks = 0;
  for (std::size_t i = 0; i < n && i < kf.landmarks.size(); ++i)
    landmarks += kf.landmarks[i] != invalid_id<LandmarkId> ? 1 : 0;
  w.put_count(landmarks);
  for (std::size_t i = 0; i < n && i < kf.landmarks.size(); ++i) {
    if (kf.landmarks[i] == invalid_id<LandmarkId>) continue;
    w.put<std::uint32_t>(static_cast<std::uint32_t>(i));
    w.put<std::uint32_t>(kf.landmarks[i]);
  }
  std::vector<std::uint8_t> png;
  if (!kf.image.empty() && !cv::imencode(".png", kf.image, png))
    throw Error(ErrorKind::io, "save_map: cannot PNG-encode the image of keyframe " + std::to_string(kf.id));
  w.put_count(png.size());
  w.put_bytes(png.data(), png.size());
}

inline void read_map_keyframe(MapReader& r, const Camera& camera, Keyframe& kf, double& edge_scale) {
  constexpr std::size_t keypoint_bytes = 7 * 4;
  kf.id = r.get<std::uint64_t>("keyframe id");
  kf.frame = r.get<std::uint64_t>("keyframe frame");
  kf.timestamp = r.get_finite("keyframe timestamp");
  kf.vertex = r.get<std::uint64_t>("keyframe vertex");
  kf.submap = r.get<std::uint32_t>("keyframe submap");
  kf.tracking_inliers = r.get<std::int32_t>("keyframe inliers");
  edge_scale = r.get_finite("keyframe edge scale");
  Features& f = kf.features;
  f.image_width = r.get<std::int32_t>("image width");
  f.image_height = r.get<std::int32_t>("image height");
  const std::size_t n = r.get_count(keypoint_bytes + 32, "feature count");
  const auto format = r.get<std::uint32_t>("descriptor format");
  const bool real = (format & map_real_descriptor_flag) != 0;
  const std::uint32_t row_bytes = format & ~map_real_descriptor_flag;
  if (n > 0 && (row_bytes == 0 || row_bytes > 4096 || (real && row_bytes % 4 != 0)))
    r.fail("implausible descriptor size");
  if (n > 0 && n * (keypoint_bytes + row_bytes + 32) > r.remaining())
    r.fail("truncated: " + std::to_string(n) + " features do not fit");
  f.keypoints.resize(n);
  for (cv::KeyPoint& k : f.keypoints) {
    float v[5];
    for (float& x : v) {
      x = r.get<float>("keypoint");
      if (!std::isfinite(x)) r.fail("a keypoint is not finite");
    }
    const auto octave = r.get<std::int32_t>("keypoint octave");
    const auto class_id = r.get<std::int32_t>("keypoint class");
    k = cv::KeyPoint(v[0], v[1], v[2], v[3], v[4], octave, class_id);
  }
  if (n > 0) {
    f.descriptors.create(static_cast<int>(n), static_cast<int>(real ? row_bytes / 4 : row_bytes),
                         real ? CV_32FC1 : CV_8UC1);
    for (std::size_t i = 0; i < n; ++i)
      std::memcpy(f.descriptors.ptr(static_cast<int>(i)), r.take(row_bytes, "descriptors"), row_bytes);
    if (real && !cv::checkRange(f.descriptors)) r.fail("a descriptor is not finite");
  }
  f.undistorted.resize(n);
  f.normalized.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double ux = r.get_finite("undistorted"), uy = r.get_finite("undistorted");
    const double nx = r.get_finite("normalized"), ny = r.get_finite("normalized");
    f.undistorted[i] = Vector2(ux, uy);
    f.normalized[i] = Vector2(nx, ny);
  }
  kf.points.assign(n, Vector3::Constant(std::numeric_limits<double>::quiet_NaN()));
  const std::size_t points = r.get_count(4 + 24, "point count");
  for (std::size_t p = 0; p < points; ++p) {
    const auto index = r.get<std::uint32_t>("point index");
    if (index >= n) r.fail("a point refers to feature " + std::to_string(index) + " of " + std::to_string(n));
    Vector3 point;
    for (int c = 0; c < 3; ++c) point[c] = r.get_finite("point");
    kf.points[index] = point;
  }
  kf.landmarks.assign(n, invalid_id<LandmarkId>);
  const std::size_t landmarks = r.get_count(8, "landmark count");
  for (std::size_t l = 0; l < landmarks; ++l) {
    const auto index = r.get<std::uint32_t>("landmark index");
    if (index >= n) r.fail("a landmark refers to feature " + std::to_string(index) + " of " + std::to_string(n));
    const auto id = r.get<std::uint32_t>("landmark id");
    if (id == invalid_id<LandmarkId>) r.fail("a landmark id is invalid");
    kf.landmarks[index] = id;
  }
  const std::size_t png_bytes = r.get_count(1, "image bytes");
  if (png_bytes > 0) {
    const std::uint8_t* png = r.take(png_bytes, "image");
    // Check the PNG header's size before decoding, so a forged one cannot ask for gigabytes.
    constexpr std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (png_bytes < 24 || !std::equal(signature, signature + 8, png)) r.fail("keyframe image is not a PNG");
    auto be32 = [&](std::size_t at) {
      return std::uint32_t{png[at]} << 24 | std::uint32_t{png[at + 1]} << 16 |
             std::uint32_t{png[at + 2]} << 8 | std::uint32_t{png[at + 3]};
    };
    if (be32(16) != static_cast<std::uint32_t>(camera.width()) ||
        be32(20) != static_cast<std::uint32_t>(camera.height()))
      r.fail("keyframe image is not of the camera's size");
    // The camera's size comes from the file too, so a forged header could make the decoder
    // allocate gigabytes: accept 8-bit images only (what Map::problem() allows and save_map
    // writes: IHDR bit depth 8, colour type gray, gray+alpha, RGB or RGBA) and bound their
    // decoded bytes by what the PNG's bytes can hold (deflate expands at most 1032:1).
    const int channels = png_bytes < 26 || png[24] != 8 ? 0
                         : png[25] == 0                 ? 1
                         : png[25] == 4                 ? 2
                         : png[25] == 2                 ? 3
                         : png[25] == 6                 ? 4
                                                        : 0;
    if (channels == 0) r.fail("keyframe image is not an 8-bit PNG (refused before decoding)");
    if (std::uint64_t{be32(16)} * be32(20) * static_cast<std::uint64_t>(channels) > std::uint64_t{1032} * png_bytes)
      r.fail("keyframe image claims more pixels than its " + std::to_string(png_bytes) +
             " PNG bytes can hold (refused before decoding)");
    try {
      const cv::Mat encoded(1, static_cast<int>(png_bytes), CV_8UC1, const_cast<std::uint8_t*>(png));
      kf.image = cv::imdecode(encoded, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      kf.image.release();
    }
    if (kf.image.empty()) r.fail("keyframe image cannot be decoded");
  }
}

inline void write_map_frame(MapWriter& w, const MapFrame& f) {
  w.put<std::uint64_t>(f.id);
  w.put(f.timestamp);
  w.put<std::uint8_t>(static_cast<std::uint8_t>(f.status));
  w.put<std::uint64_t>(f.reference);
  w.put_pose(f.reference_to_frame);
  w.put<std::uint8_t>(f.interpolated ? 1 : 0);
}

inline MapFrame read_map_frame(MapReader& r) {
  MapFrame f;
  f.id = r.get<std::uint64_t>("frame id");
  f.timestamp = r.get_finite("frame timestamp");
  const auto status = r.get<std::uint8_t>("frame status");
  if (status > static_cast<std::uint8_t>(FrameStatus::invalid_input)) r.fail("unknown frame status");
  f.status = static_cast<FrameStatus>(status);
  f.reference = r.get<std::uint64_t>("frame reference");
  f.reference_to_frame = r.get_pose("frame pose");
  const auto interpolated = r.get<std::uint8_t>("frame flag");
  if (interpolated > 1) r.fail("unknown frame flag");
  f.interpolated = interpolated == 1;
  return f;
}

inline void require_little_endian() {
  if constexpr (std::endian::native != std::endian::little)
    throw Error(ErrorKind::unsupported, "map files are read and written on little-endian hosts only");
}

}  // namespace detail

/// The file's bytes (header and payload). Error(invalid_argument) for an inconsistent map.
inline std::vector<std::uint8_t> serialize_map(const Map& map) {
  detail::require_little_endian();
  if (const std::string why = map.problem(); !why.empty())
    throw Error(ErrorKind::invalid_argument, "save_map: inconsistent map: " + why);
  detail::MapWriter w;
  std::size_t estimate = detail::map_header_bytes + 1024 + map.graph.vertex_count() * 64 +
                         map.graph.edge_count() * 256 + map.frames.size() * 96;
  for (const Keyframe& kf : map.keyframes)
    estimate += 128 + kf.features.size() * (100 + kf.features.descriptors.elemSize() *
                                                      static_cast<std::size_t>(kf.features.descriptors.cols)) +
                kf.image.total() * kf.image.elemSize();
  w.bytes.reserve(estimate);  // one allocation instead of a doubling series
  w.bytes.resize(detail::map_header_bytes, 0);
  detail::write_map_camera(w, map.camera);
  detail::write_map_options(w, map.options);
  w.put<std::uint64_t>(map.vocabulary_checksum);
  detail::write_map_graph(w, map.graph);
  w.put_count(map.keyframes.size());
  for (const Keyframe& kf : map.keyframes) detail::write_map_keyframe(w, kf, map.edge_scales[kf.id]);
  w.put_count(map.frames.size());
  for (const MapFrame& f : map.frames) detail::write_map_frame(w, f);

  const std::size_t payload = w.bytes.size() - detail::map_header_bytes;
  const std::uint64_t hash = detail::content_hash(w.bytes.data() + detail::map_header_bytes, payload);
  std::uint8_t* h = w.bytes.data();
  std::memcpy(h, detail::map_magic, 8);
  const std::uint32_t version = map_file_version, reserved = 0;
  const std::uint64_t payload_bytes = payload;
  std::memcpy(h + 8, &version, 4);
  std::memcpy(h + 12, &reserved, 4);
  std::memcpy(h + 16, &payload_bytes, 8);
  std::memcpy(h + 24, &hash, 8);
  return std::move(w.bytes);
}

/// Parses a whole map file held in memory; `name` appears in error messages.
inline Map load_map_from_bytes(std::span<const std::byte> file, const std::string& name = "map") {
  detail::require_little_endian();
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(file.data()), file.size());
  if (bytes.size() < 8 || !std::equal(detail::map_magic, detail::map_magic + 8, bytes.begin()))
    throw Error(ErrorKind::corrupt_data, name, "not a subslam map (no SUBSLMAP signature)");
  if (bytes.size() < detail::map_header_bytes)
    throw Error(ErrorKind::corrupt_data, name,
                "truncated: " + std::to_string(bytes.size()) + " bytes, the header alone has " +
                    std::to_string(detail::map_header_bytes));
  std::uint32_t version = 0;
  std::uint64_t payload_bytes = 0, hash = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  std::memcpy(&payload_bytes, bytes.data() + 16, 8);
  std::memcpy(&hash, bytes.data() + 24, 8);
  if (version < 1 || version > map_file_version)
    throw Error(ErrorKind::version_mismatch, name,
                "map format version " + std::to_string(version) + ", this build reads 1 to " +
                    std::to_string(map_file_version));
  const std::size_t have = bytes.size() - detail::map_header_bytes;
  if (payload_bytes != have)
    throw Error(ErrorKind::corrupt_data, name,
                (payload_bytes > have ? "truncated: the header announces " : "corrupt: the header announces ") +
                    std::to_string(payload_bytes) + " payload bytes, the file has " + std::to_string(have));
  const auto payload = bytes.subspan(detail::map_header_bytes);
  if (detail::content_hash(payload.data(), payload.size()) != hash)
    throw Error(ErrorKind::corrupt_data, name, "corrupt: the payload fails its checksum");

  detail::MapReader r(payload, name);
  Map map(detail::read_map_camera(r));
  map.options = detail::read_map_options(r, version);
  map.vocabulary_checksum = r.get<std::uint64_t>("vocabulary checksum");
  map.graph = detail::read_map_graph(r);
  const std::size_t keyframes = r.get_count(8 * 8, "keyframe count");
  map.keyframes.resize(keyframes);
  map.edge_scales.resize(keyframes);
  for (std::size_t i = 0; i < keyframes; ++i)
    detail::read_map_keyframe(r, map.camera, map.keyframes[i], map.edge_scales[i]);
  const std::size_t frames = r.get_count(8 + 8 + 1 + 8 + 56 + 1, "frame count");
  map.frames.reserve(frames);
  for (std::size_t i = 0; i < frames; ++i) map.frames.push_back(detail::read_map_frame(r));
  if (r.remaining() != 0) r.fail(std::to_string(r.remaining()) + " bytes after the map's end");
  if (const std::string why = map.problem(); !why.empty())
    throw Error(ErrorKind::corrupt_data, name, "inconsistent map: " + why);
  return map;
}

/// Writes `map` atomically: the old file at `path` stays intact until the new one is complete.
inline void save_map(const std::filesystem::path& path, const Map& map) {
  const std::vector<std::uint8_t> bytes = serialize_map(map);
  detail::write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

/// Throws Error(version_mismatch) when `map` was built with another vocabulary.
inline void check_map_vocabulary(const Map& map, const Vocabulary& vocabulary,
                                 const std::string& name = "map") {
  if (map.vocabulary_checksum != vocabulary.checksum())
    throw Error(ErrorKind::version_mismatch, name,
                "the map was built with vocabulary checksum " + std::to_string(map.vocabulary_checksum) +
                    ", the vocabulary given has " + std::to_string(vocabulary.checksum()) +
                    " (load the map with the vocabulary it was built with)");
}

inline Map load_map(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(ErrorKind::io, name, "no such map file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::io, name, "cannot open the map file");
  in.seekg(0, std::ios::end);
  const auto end = in.tellg();
  if (end < 0) throw Error(ErrorKind::io, name, "cannot read the map file");
  std::vector<std::byte> bytes(static_cast<std::size_t>(end));
  in.seekg(0, std::ios::beg);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size())))
    throw Error(ErrorKind::io, name, "cannot read the map file");
  return load_map_from_bytes(bytes, name);
}

/// Loads and checks that the map was built with `vocabulary`.
inline Map load_map(const std::filesystem::path& path, const Vocabulary& vocabulary) {
  Map map = load_map(path);
  check_map_vocabulary(map, vocabulary, path.string());
  return map;
}

}  // namespace subslam
