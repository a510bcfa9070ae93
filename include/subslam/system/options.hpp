#pragma once
// Options of the SLAM system, named after the paper's terms (sections III–V).

#include <cmath>
#include <cstddef>
#include <string>

#include "subslam/core/error.hpp"

namespace subslam {

/// How the translation of an edge is scaled.
enum class EdgeScale {
  /// The paper's edges: two-view translation of unit length; the optimizer balances directions.
  unit,
  /// Relative scale carried along the tracking chain from points triangulated in consecutive
  /// keyframe pairs (and estimated for loop edges the same way): edges agree up to one scale per
  /// submap, and a submap is rescaled to the one it merges into.
  propagated,
};

struct SystemOptions {
  // --- Keyframe selection (section III-A) ---
  /// Condition (1), motion: rotation from the last keyframe at least this many degrees ...
  double keyframe_min_rotation_deg = 8.0;
  /// ... or a median parallax of the tracked points at least this many degrees.
  double keyframe_min_parallax_deg = 2.0;
  /// Condition (2), appearance: place-recognizer distance to the last keyframe at least this.
  double keyframe_min_descriptor_distance = 0.95;
  /// Also a keyframe when s falls below this share of the best s of any frame tracked from the
  /// last keyframe, so that tracking is handed on before it breaks.
  double keyframe_min_inlier_share = 0.5;

  // --- Tracking edges (strict) and loop-closure edges (lax) on s (sections III-B, III-C) ---
  int tracking_min_inliers = 30;      ///< strict threshold on s
  int loop_min_inliers = 20;          ///< lax threshold on s
  std::size_t loop_candidates = 3;    ///< k: place-recognition hits verified per keyframe
  std::size_t loop_min_index_gap = 8; ///< a candidate is at least this many keyframes back
  /// When the current frame cannot be tracked from the last keyframe, first promote the last
  /// frame that was tracked to a keyframe and try again from it (keeps the chain unbroken).
  bool promote_last_tracked_frame = true;
  /// Then try this many keyframes before it on its tracking chain, newest first, before the
  /// frame counts as lost.
  std::size_t recovery_keyframes = 3;

  /// Frames between keyframes are posed by PnP on the reference keyframe's points
  /// (EdgeScale::propagated) when at least this many inliers support it.
  int pnp_min_inliers = 15;
  /// Such a frame can become a keyframe when its two views reach the strict s, even where PnP
  /// finds fewer inliers than that (the reference's points are leaving the view, and a PnP on
  /// the few left drifts off: 2–14° on a fast turn of the rendered room). Off, PnP's own
  /// inliers must reach it, and the keyframe comes later, when PnP loses the frame. Medians
  /// of 55 runs each (docs/benchmarks.md, "Keyframes while PnP thins out"): on, rendered room
  /// 0.032 m / 1.0° (off: 0.095 m / 2.4°), fr1_rpy collapse ratio 0.75 / 2.7° (off: 0.87 /
  /// 3.5°); but KITTI 07 0.57 m (off: 0.33 m), whose keyframes hold few points, so PnP is
  /// weak there all the time and the earlier keyframes drift in scale.
  bool keyframe_strict_on_two_view = true;
  double pnp_reprojection_px = 3.0;
  /// New points are triangulated only where the two rays part by at least this angle.
  double triangulation_min_parallax_deg = 0.5;

  // --- Edges ---
  EdgeScale edge_scale = EdgeScale::propagated;
  double information_scale = 100.0;  ///< Ω = information_scale · s / n (eq. 1)
  double switch_prior_information = 1.0;
  std::size_t min_scale_points = 8;  ///< shared points needed to carry the scale to a new pair
  /// EdgeScale::propagated: after each tracked keyframe, bundle-adjust the newest keyframes of
  /// its tracking chain (this many; 0 = off) with every point they share, so that the carried
  /// scale rests on all views of a point. The oldest two keyframes of the window stay fixed.
  std::size_t local_refinement_window = 6;
  int local_refinement_iterations = 8;
  /// EdgeScale::propagated: where a switched-on loop joins landmarks, `finish()` bundle-adjusts
  /// the whole map (every keyframe, every landmark seen twice, the two sides of each such
  /// loop's matches as one landmark), twice with this many iterations (0 = off), the second
  /// time without the first's outliers, and keeps it where the first pass ends consistent
  /// (mean cost within pnp_reprojection_px²); the frames between keyframes are then posed
  /// again on the refined landmarks. It takes out the bend the pose graph leaves between loops:
  /// rendered room median 0.026 → 0.015 m, 1.01° → 0.42° (docs/benchmarks.md, "Final refinement").
  int final_refinement_iterations = 10;
  /// EdgeScale::propagated: when two or more loops of a new keyframe inside its own component
  /// agree (within `scale_drift_tolerance`, a share) that the chain's scale has drifted by more
  /// than that, the drift is spread over the chain before the loop edges are added
  /// (system/scale_drift.hpp); loops already in the graph weigh `scale_drift_loop_weight`
  /// tracking edges each there.
  bool correct_scale_drift = true;
  double scale_drift_tolerance = 0.1;
  double scale_drift_loop_weight = 100.0;

  // --- Local map (EdgeScale::propagated; system/local_map.hpp) ---
  /// Every frame is also tracked against the landmarks of this many keyframes of the reference
  /// keyframe's tracking chain (0 = off): they are projected with the predicted pose, searched
  /// within `map_search_radius_px` and the pose refined on every landmark found. Where that
  /// finds `map_min_inliers`, its pose replaces the two-view one, and the keyframe it makes
  /// observes the same landmarks (not new copies of them). Off by default until it helps
  /// everywhere: with 10 it lowers the rendered room's median ATE from 0.080 to 0.021 m but
  /// raises KITTI 07's from 0.32 to 0.59 m (docs/benchmarks.md, "Local map").
  std::size_t local_map_keyframes = 0;
  int map_min_inliers = 30;
  double map_search_radius_px = 15.0;
  /// A landmark's match is the frame feature nearest in descriptor distance within the radius,
  /// below `map_distance_factor` times the largest distance among the Matcher policy's matches
  /// of the frame (what the matcher takes for a match, a little widened: the window already
  /// rules out most wrong candidates), and below `map_ratio` of the second nearest.
  double map_distance_factor = 1.5;
  double map_ratio = 1.0;
  /// A landmark expected in at least 8 tracked frames and found in less than this share of
  /// them leaves the map.
  double map_cull_found_share = 0.25;

  // --- Back-end scheduling (section V-B) ---
  std::size_t regular_optimization_edges = 20;  ///< T_e
  int regular_iterations = 5;
  int free_time_iterations = 10;
  int final_iterations = 30;
  /// Switch value below which a loop edge counts as off (merging, discarding, statistics).
  double switch_off_threshold = 0.5;

  // --- End-condition (section V-A) ---
  /// c: times in a row that S_nv ≤ T_e / (k + 1) must hold before exploration is complete.
  int end_condition_count = 10;

  // --- Execution ---
  /// Everything in the caller's thread, no worker: same input, same output, bit for bit.
  bool synchronous = false;
  /// Keep each keyframe's image (the paper keeps complete images for later dense use).
  bool keep_keyframe_images = false;

  /// Throws Error(invalid_argument) naming the first option that is out of its domain.
  void validate() const {
    auto require = [](bool ok, const std::string& what) {
      if (!ok) throw Error(ErrorKind::invalid_argument, "SystemOptions: " + what);
    };
    auto finite_nonnegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
    require(finite_nonnegative(keyframe_min_rotation_deg), "keyframe_min_rotation_deg must be >= 0");
    require(finite_nonnegative(keyframe_min_parallax_deg), "keyframe_min_parallax_deg must be >= 0");
    require(finite_nonnegative(keyframe_min_descriptor_distance),
            "keyframe_min_descriptor_distance must be >= 0");
    require(std::isfinite(keyframe_min_inlier_share) && keyframe_min_inlier_share >= 0.0 &&
                keyframe_min_inlier_share <= 1.0,
            "keyframe_min_inlier_share must be in [0, 1]");
    require(pnp_min_inliers >= 6, "pnp_min_inliers must be >= 6");
    require(std::isfinite(pnp_reprojection_px) && pnp_reprojection_px > 0.0,
            "pnp_reprojection_px must be positive");
    require(finite_nonnegative(triangulation_min_parallax_deg),
            "triangulation_min_parallax_deg must be >= 0");
    require(tracking_min_inliers >= 8, "tracking_min_inliers must be >= 8 (two-view needs 8 points)");
    require(loop_min_inliers >= 8, "loop_min_inliers must be >= 8 (two-view needs 8 points)");
    require(loop_min_inliers <= tracking_min_inliers,
            "loop_min_inliers (lax) must not exceed tracking_min_inliers (strict)");
    require(loop_min_index_gap >= 1, "loop_min_index_gap must be >= 1");
    require(std::isfinite(information_scale) && information_scale > 0.0,
            "information_scale must be positive");
    require(std::isfinite(switch_prior_information) && switch_prior_information > 0.0,
            "switch_prior_information must be positive");
    require(min_scale_points >= 3, "min_scale_points must be >= 3");
    require(local_refinement_window == 0 || local_refinement_window >= 3,
            "local_refinement_window must be 0 (off) or >= 3 (two fixed keyframes and one free)");
    require(local_refinement_iterations >= 1, "local_refinement_iterations must be >= 1");
    require(final_refinement_iterations >= 0, "final_refinement_iterations must be >= 0");
    require(finite_nonnegative(scale_drift_tolerance), "scale_drift_tolerance must be >= 0");
    require(std::isfinite(scale_drift_loop_weight) && scale_drift_loop_weight > 0.0,
            "scale_drift_loop_weight must be positive");
    require(map_min_inliers >= 6, "map_min_inliers must be >= 6");
    require(std::isfinite(map_search_radius_px) && map_search_radius_px > 0.0,
            "map_search_radius_px must be positive");
    require(std::isfinite(map_distance_factor) && map_distance_factor > 0.0,
            "map_distance_factor must be positive");
    require(std::isfinite(map_ratio) && map_ratio > 0.0 && map_ratio <= 1.0,
            "map_ratio must be in (0, 1]");
    require(std::isfinite(map_cull_found_share) && map_cull_found_share >= 0.0 &&
                map_cull_found_share <= 1.0,
            "map_cull_found_share must be in [0, 1]");
    require(regular_optimization_edges >= 1, "regular_optimization_edges (T_e) must be >= 1");
    require(regular_iterations >= 1, "regular_iterations must be >= 1");
    require(free_time_iterations >= 1, "free_time_iterations must be >= 1");
    require(final_iterations >= 1, "final_iterations must be >= 1");
    require(switch_off_threshold > 0.0 && switch_off_threshold < 1.0,
            "switch_off_threshold must be in (0, 1)");
    require(end_condition_count >= 1, "end_condition_count (c) must be >= 1");
  }
};

}  // namespace subslam
