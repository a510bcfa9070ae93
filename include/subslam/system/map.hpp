#pragma once
// A map as it is saved, loaded, relocalized in and continued: everything a System knows about
// its keyframes and graph, in plain data. `System::export_map()` makes one, the System
// constructor that takes a Map continues from one, `Relocalizer` localizes images in one, and
// system/map_file.hpp reads and writes it.
//
// Bag-of-words vectors are not stored: they are rebuilt from the descriptors with the
// vocabulary whose checksum the map records (a map refuses any other vocabulary), so that the
// file does not depend on one place-recognizer policy and cannot disagree with it.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/core/ids.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/features/descriptor.hpp"
#include "subslam/graph/pose_graph.hpp"
#include "subslam/system/frame_result.hpp"
#include "subslam/system/keyframe.hpp"
#include "subslam/system/options.hpp"

namespace subslam {

/// One processed frame of the map's trajectory, relative to its reference keyframe (so that it
/// follows the optimized keyframe). Mirrors System's frame record; kept apart so that the file
/// format does not change when the system's internals do.
struct MapFrame {
  FrameId id = invalid_id<FrameId>;
  double timestamp = 0.0;
  FrameStatus status = FrameStatus::tracked;
  KeyframeId reference = invalid_id<KeyframeId>;
  SE3 reference_to_frame;  ///< T_ref_frame
  bool interpolated = false;  ///< pose interpolated by time to the next keyframe
};

struct Map {
  explicit Map(const Camera& camera_) : camera(camera_) {}

  Camera camera;
  SystemOptions options;
  /// Vocabulary::checksum() of the vocabulary the keyframes were recognized with (0: none).
  std::uint64_t vocabulary_checksum = 0;
  /// keyframes[i].id == i; each one's vertex lies in `graph`, with the same submap.
  std::vector<Keyframe> keyframes;
  /// Per keyframe: length of the edge that created it (carries the scale when mapping goes on).
  std::vector<double> edge_scales;
  /// Every accepted frame of the mapping run, in order.
  std::vector<MapFrame> frames;
  /// Vertices (poses, submaps, fixed and active flags), edges and switches.
  PoseGraph graph;

  std::size_t size() const { return keyframes.size(); }
  bool empty() const { return keyframes.empty(); }

  /// The keyframes' descriptor type (every keyframe's is the same); nullopt when no keyframe
  /// has features.
  std::optional<DescriptorType> descriptor_type() const {
    for (const Keyframe& kf : keyframes)
      if (!kf.features.empty()) return descriptor_type_of(kf.features.descriptors);
    return std::nullopt;
  }

  SE3 keyframe_pose(KeyframeId id) const { return graph.vertex(keyframes.at(id).vertex).pose; }
  bool keyframe_active(KeyframeId id) const { return graph.vertex(keyframes.at(id).vertex).active; }

  /// Camera-to-world pose of a frame of the map's trajectory (through its keyframe; an
  /// interpolated frame between its keyframe and the next one, as the system does).
  SE3 frame_pose(const MapFrame& frame) const {
    const Keyframe& kf = keyframes.at(frame.reference);
    const SE3 reference_pose = graph.vertex(kf.vertex).pose;
    const KeyframeId next = frame.reference + 1;
    if (!frame.interpolated || next >= keyframes.size())
      return reference_pose * frame.reference_to_frame;
    const Keyframe& after = keyframes[next];
    const double span = after.timestamp - kf.timestamp;
    const double alpha = span > 0.0 ? (frame.timestamp - kf.timestamp) / span : 0.0;
    const SE3 step = reference_pose.between(graph.vertex(after.vertex).pose);
    return reference_pose * SE3::exp(std::min(1.0, std::max(0.0, alpha)) * step.log());
  }

  /// Fixes every vertex (the paper's relocalization experiment keeps the map as it is).
  void fix_all() {
    for (VertexId v = 0; v < graph.vertex_count(); ++v) graph.set_fixed(v, true);
  }

  /// What is inconsistent, or an empty string for a usable map: ids, vertices, submaps, feature
  /// arrays (points and landmark ids included) of equal length, finite values, frame references.
  std::string problem() const {
    auto at = [](const char* what, std::size_t i) { return std::string(what) + " " + std::to_string(i) + ": "; };
    if (edge_scales.size() != keyframes.size())
      return "edge_scales has " + std::to_string(edge_scales.size()) + " entries for " +
             std::to_string(keyframes.size()) + " keyframes";
    std::vector<char> vertex_used(graph.vertex_count(), 0);
    std::optional<DescriptorType> descriptors;  // of the first keyframe with features
    for (std::size_t i = 0; i < keyframes.size(); ++i) {
      const Keyframe& kf = keyframes[i];
      if (kf.id != i) return at("keyframe", i) + "id " + std::to_string(kf.id) + " is not its index";
      if (kf.vertex >= graph.vertex_count()) return at("keyframe", i) + "vertex is not in the graph";
      if (vertex_used[kf.vertex]++) return at("keyframe", i) + "shares its vertex with another keyframe";
      if (graph.vertex(kf.vertex).submap != kf.submap)
        return at("keyframe", i) + "submap differs from its vertex's";
      if (!std::isfinite(kf.timestamp)) return at("keyframe", i) + "timestamp is not finite";
      if (!std::isfinite(edge_scales[i]) || edge_scales[i] < 0.0)
        return at("keyframe", i) + "edge scale is not finite and non-negative";
      const Features& f = kf.features;
      const std::size_t n = f.size();
      if (f.undistorted.size() != n || f.normalized.size() != n || kf.points.size() != n)
        return at("keyframe", i) + "feature arrays differ in length";
      // One per feature, as the points: continuing mapping hands a landmark id to each point
      // a pair triangulates, and a keyframe without the array would silently give its pairs
      // no points (hence no scale). A feature that observes none holds invalid_id<LandmarkId>.
      if (kf.landmarks.size() != n)
        return at("keyframe", i) + "landmarks has " + std::to_string(kf.landmarks.size()) + " ids for " +
               std::to_string(n) + " features (one per feature, invalid_id<LandmarkId> where none)";
      if (n > 0) {
        const std::optional<DescriptorType> type = descriptor_type_of(f.descriptors);
        if (f.descriptors.rows != static_cast<int>(n) || !type)
          return at("keyframe", i) +
                 "descriptors must be one binary (CV_8UC1) or real (CV_32FC1) row per keypoint";
        if (!descriptors) descriptors = type;
        if (*type != *descriptors)
          return at("keyframe", i) + "descriptors are " + type->to_string() +
                 ", an earlier keyframe's are " + descriptors->to_string();
      }
      if (f.image_width != camera.width() || f.image_height != camera.height())
        return at("keyframe", i) + "features are of another image size than the camera's";
      for (const Vector3& p : kf.points)
        if (std::isfinite(p.x()) && !p.allFinite()) return at("keyframe", i) + "a point is not finite";
      if (!kf.image.empty() && (kf.image.cols != camera.width() || kf.image.rows != camera.height() ||
                                kf.image.depth() != CV_8U))
        return at("keyframe", i) + "image is not 8-bit of the camera's size";
    }
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const MapFrame& f = frames[i];
      if (f.reference >= keyframes.size()) return at("frame", i) + "reference keyframe does not exist";
      if (!std::isfinite(f.timestamp) || !f.reference_to_frame.is_finite())
        return at("frame", i) + "timestamp or pose is not finite";
    }
    return {};
  }
};

/// Throws Error(invalid_argument) naming `who` when the map's descriptors are not those the
/// Detector declares (a map of ORB keyframes cannot be continued with SIFT).
template <class Detector>
void check_map_descriptors(const Map& map, const char* who) {
  constexpr auto declared = declared_descriptor_type<Detector>();
  if constexpr (declared.has_value()) {
    const std::optional<DescriptorType> type = map.descriptor_type();
    if (type && *type != *declared)
      throw Error(ErrorKind::invalid_argument,
                  std::string(who) + ": the map's descriptors are " + type->to_string() +
                      ", the detector makes " + declared->to_string());
  }
}

}  // namespace subslam
