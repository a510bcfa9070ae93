#pragma once
// SystemOptions from a YAML parameter file (io/yaml_config.hpp), beside the camera's `Camera.*` keys:
// every option may appear as `System.<name>`; absent keys keep their value. Unknown
// `System.*` keys are refused, so that a typo does not silently leave a default in place.

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <type_traits>

#include "subslam/core/error.hpp"
#include "subslam/io/yaml_config.hpp"
#include "subslam/system/options.hpp"

namespace subslam {

/// Reads into `options` only when the whole file is valid; on error `options` is unchanged.
inline void load_system_options(const std::filesystem::path& path, SystemOptions& target) {
  SystemOptions options = target;
  // YamlConfig opens and parses the file (Error(io) when missing, Error(parse) when it is not
  // a map of 'key: value' lines in the supported subset).
  const YamlConfig yaml(path);
  const YamlNode& root = yaml.root();
  std::set<std::string> known;
  auto number = [&](const char* key, auto& field) {
    known.insert(key);
    const YamlNode& node = root[std::string("System.") + key];
    if (node.empty()) return;
    if (!node.is_number())
      throw Error(ErrorKind::parse, path.string(),
                  std::string("System.") + key + " must be a number");
    using Field = std::decay_t<decltype(field)>;
    const double value = node.number();
    if (!std::isfinite(value))
      throw Error(ErrorKind::parse, path.string(), std::string("System.") + key + " must be finite");
    if constexpr (std::is_integral_v<Field>) {
      // Range first: converting a double outside the field's range is undefined behaviour.
      if (!(value >= 0.0) || value != std::floor(value) ||
          value >= static_cast<double>(std::numeric_limits<Field>::max()))
        throw Error(ErrorKind::parse, path.string(),
                    std::string("System.") + key + " must be a non-negative integer that fits");
    }
    field = static_cast<Field>(value);
  };
  number("keyframe_min_rotation_deg", options.keyframe_min_rotation_deg);
  number("keyframe_min_parallax_deg", options.keyframe_min_parallax_deg);
  number("keyframe_min_descriptor_distance", options.keyframe_min_descriptor_distance);
  number("keyframe_min_inlier_share", options.keyframe_min_inlier_share);
  number("pnp_min_inliers", options.pnp_min_inliers);
  number("pnp_reprojection_px", options.pnp_reprojection_px);
  number("triangulation_min_parallax_deg", options.triangulation_min_parallax_deg);
  number("tracking_min_inliers", options.tracking_min_inliers);
  number("loop_min_inliers", options.loop_min_inliers);
  number("loop_candidates", options.loop_candidates);
  number("loop_min_index_gap", options.loop_min_index_gap);
  number("recovery_keyframes", options.recovery_keyframes);
  number("information_scale", options.information_scale);
  number("switch_prior_information", options.switch_prior_information);
  number("min_scale_points", options.min_scale_points);
  number("local_refinement_window", options.local_refinement_window);
  number("local_refinement_iterations", options.local_refinement_iterations);
  number("final_refinement_iterations", options.final_refinement_iterations);
  number("scale_drift_tolerance", options.scale_drift_tolerance);
  number("local_map_keyframes", options.local_map_keyframes);
  number("map_min_inliers", options.map_min_inliers);
  number("map_search_radius_px", options.map_search_radius_px);
  number("map_distance_factor", options.map_distance_factor);
  number("map_ratio", options.map_ratio);
  number("map_cull_found_share", options.map_cull_found_share);
  number("scale_drift_loop_weight", options.scale_drift_loop_weight);
  number("regular_optimization_edges", options.regular_optimization_edges);
  number("regular_iterations", options.regular_iterations);
  number("free_time_iterations", options.free_time_iterations);
  number("final_iterations", options.final_iterations);
  number("switch_off_threshold", options.switch_off_threshold);
  number("end_condition_count", options.end_condition_count);

  auto flag = [&](const char* key, bool& field) {
    known.insert(key);
    const YamlNode& node = root[std::string("System.") + key];
    if (node.empty()) return;
    if (!node.is_integer() || (node.number() != 0.0 && node.number() != 1.0))
      throw Error(ErrorKind::parse, path.string(), std::string("System.") + key + " must be 0 or 1");
    field = node.number() == 1.0;
  };
  flag("promote_last_tracked_frame", options.promote_last_tracked_frame);
  flag("keyframe_strict_on_two_view", options.keyframe_strict_on_two_view);
  flag("synchronous", options.synchronous);
  flag("correct_scale_drift", options.correct_scale_drift);
  flag("keep_keyframe_images", options.keep_keyframe_images);

  known.insert("edge_scale");
  if (const YamlNode& node = root["System.edge_scale"]; !node.empty()) {
    const std::string value = node.is_string() ? node.text() : std::string();
    if (value == "unit") options.edge_scale = EdgeScale::unit;
    else if (value == "propagated") options.edge_scale = EdgeScale::propagated;
    else throw Error(ErrorKind::parse, path.string(), "System.edge_scale must be unit or propagated");
  }

  for (const auto& [name, node] : root.entries()) {
    if (name.rfind("System.", 0) == 0 && !known.count(name.substr(7)))
      throw Error(ErrorKind::parse, path.string(), "unknown option " + name);
  }
  try {
    options.validate();
  } catch (const Error& e) {
    throw Error(ErrorKind::invalid_argument, path.string(), e.message());
  }
  target = options;
}

}  // namespace subslam
