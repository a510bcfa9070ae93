#pragma once
// The viewer's input (io/map_viewer.hpp) from a Map: its active keyframes colored by submap,
// the frames placed through them, the graph's edges between active vertices, and one point per
// landmark, every position moved by `alignment` (the Sim(3) the run's ATE found, to lie on the
// ground truth). A System's map is `System::export_map()`.
//
//   subslam::ViewerInput view = subslam::viewer_input(slam.export_map(), ate.alignment);
//   for (const auto& p : truth) view.ground_truth.push_back(p.pose.translation());
//   subslam::write_viewer("map.html", view);

#include <cstddef>
#include <string>
#include <unordered_set>

#include "subslam/eval/umeyama.hpp"
#include "subslam/io/map_viewer.hpp"
#include "subslam/system/map.hpp"

namespace subslam {

/// Discarded keyframes (never constrained) and the edges that touch them are left out, as the
/// trajectory files' evaluation leaves them out. A landmark seen by several keyframes is drawn
/// once, from the first keyframe that holds its point. The figures hold the keyframe, submap and
/// frame counts.
inline ViewerInput viewer_input(const Map& map, const Alignment& alignment = {}) {
  ViewerInput view;
  std::unordered_set<LandmarkId> drawn;
  for (const Keyframe& kf : map.keyframes) {
    if (!map.keyframe_active(kf.id)) continue;
    const SE3 pose = map.keyframe_pose(kf.id);
    view.keyframes.push_back(alignment.apply(pose));
    view.keyframe_submaps.push_back(kf.submap);
    for (std::size_t i = 0; i < kf.points.size(); ++i) {
      if (!kf.has_point(i)) continue;
      const LandmarkId id = i < kf.landmarks.size() ? kf.landmarks[i] : invalid_id<LandmarkId>;
      if (id != invalid_id<LandmarkId> && !drawn.insert(id).second) continue;
      view.landmarks.push_back(alignment.apply(Vector3(pose * kf.points[i])));
    }
  }
  for (const MapFrame& frame : map.frames)
    if (map.keyframe_active(frame.reference))
      view.trajectory.push_back(alignment.apply(map.frame_pose(frame).translation()));
  for (const Edge& e : map.graph.edges()) {
    const Vertex& from = map.graph.vertex(e.from);
    const Vertex& to = map.graph.vertex(e.to);
    if (!from.active || !to.active) continue;
    view.edges.push_back({alignment.apply(from.pose.translation()), alignment.apply(to.pose.translation()),
                          e.kind == EdgeKind::loop, e.is_on(map.options.switch_off_threshold)});
  }
  view.figures = {{"keyframes", std::to_string(map.keyframes.size())},
                  {"submaps", std::to_string(map.graph.submap_count())},
                  {"frames", std::to_string(map.frames.size())}};
  return view;
}

}  // namespace subslam
