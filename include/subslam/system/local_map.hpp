#pragma once
// The local map a frame is tracked against: the landmarks of a few keyframes near the
// reference (its tracking chain), each once, with its world position and a representative
// descriptor.
//
// A landmark lives in the keyframes that observe it (Keyframe::landmarks, the same id in each),
// its position in the newest of them that holds a point for it (Keyframe::points, in that
// keyframe's frame). Building the map from the keyframes' current poses keeps it consistent
// with every pose-graph optimization and rescaling without a second copy of the geometry to
// update. `LandmarkTally` counts how often a landmark was expected in a frame and found there,
// so that landmarks that are rarely found where they should be can be culled.

#include <cstddef>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "subslam/core/se3.hpp"
#include "subslam/core/types.hpp"
#include "subslam/system/keyframe.hpp"

namespace subslam {

struct LocalMap {
  std::vector<LandmarkId> ids;
  std::vector<Vector3> positions;  ///< world frame, at the submap's scale
  cv::Mat descriptors;             ///< row i: landmark i's descriptor (from its newest observation)
  std::vector<std::uint32_t> views;  ///< keyframes of the map that observe landmark i
  /// Where landmark i's position and descriptor come from.
  std::vector<KeyframeId> source_keyframe;
  std::vector<std::uint32_t> source_feature;

  std::size_t size() const { return ids.size(); }
  void clear() {
    ids.clear();
    positions.clear();
    descriptors.release();
    views.clear();
    source_keyframe.clear();
    source_feature.clear();
  }
};

/// Fills `out` with the landmarks of `keyframes` (newest first; `camera_to_world[i]` is
/// keyframes[i]'s pose) that have a point in at least one of them. `index` maps a landmark id
/// to its row (scratch, replaced).
inline void build_local_map(std::span<const Keyframe* const> keyframes,
                            std::span<const SE3> camera_to_world, LocalMap& out,
                            std::unordered_map<LandmarkId, std::size_t>& index) {
  out.clear();
  index.clear();
  int descriptor_type = -1, descriptor_cols = 0;
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    const Keyframe& kf = *keyframes[k];
    for (std::size_t f = 0; f < kf.landmarks.size(); ++f) {
      const LandmarkId id = kf.landmarks[f];
      if (id == invalid_id<LandmarkId>) continue;
      if (!kf.has_point(f) || index.count(id) != 0) continue;
      index.emplace(id, out.ids.size());
      out.ids.push_back(id);
      out.positions.push_back(camera_to_world[k] * kf.points[f]);
      out.source_keyframe.push_back(kf.id);
      out.source_feature.push_back(static_cast<std::uint32_t>(f));
      if (descriptor_type < 0) {
        descriptor_type = kf.features.descriptors.type();
        descriptor_cols = kf.features.descriptors.cols;
      }
    }
  }
  if (out.ids.empty()) return;
  out.views.assign(out.ids.size(), 0);
  for (const Keyframe* kf : keyframes)
    for (const LandmarkId id : kf->landmarks)
      if (const auto found = index.find(id); found != index.end()) ++out.views[found->second];
  out.descriptors.create(static_cast<int>(out.ids.size()), descriptor_cols, descriptor_type);
  std::unordered_map<KeyframeId, const Keyframe*> by_id;
  for (const Keyframe* kf : keyframes) by_id.emplace(kf->id, kf);
  for (std::size_t i = 0; i < out.ids.size(); ++i)
    by_id.at(out.source_keyframe[i])
        ->features.descriptors.row(static_cast<int>(out.source_feature[i]))
        .copyTo(out.descriptors.row(static_cast<int>(i)));
}

/// How often a landmark was inside a tracked frame's view and how often it was found there.
struct LandmarkTally {
  std::uint32_t visible = 0;
  std::uint32_t found = 0;

  /// Expected often enough to judge, and found in less than `min_found_share` of those frames.
  bool rarely_found(std::uint32_t min_visible, double min_found_share) const {
    return visible >= min_visible &&
           static_cast<double>(found) < min_found_share * static_cast<double>(visible);
  }
};

}  // namespace subslam
