#pragma once
// Every figure of an estimate against its ground truth in one place, so that a small ATE is
// never printed without what it takes to read it: the alignment's scale, the collapse baseline
// and ratio, the extent after alignment, the orientation error (orientations aligned on their
// own), the frame-to-frame RPE and, for an estimate in several unmerged components, each
// component aligned on its own. The programs print `json_fields()`, `summary()` and `warning()`.

#include <algorithm>
#include <functional>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "subslam/eval/ate.hpp"
#include "subslam/eval/orientation.hpp"
#include "subslam/eval/rpe.hpp"
#include "subslam/io/text.hpp"
#include "subslam/io/trajectory.hpp"

namespace subslam {

/// Above this ATE / collapse baseline an estimate is hardly closer to the truth than a single
/// point at the truth's centroid.
inline constexpr double uninformative_collapse_ratio = 0.5;

struct TrajectoryReport {
  AlignmentKind kind = AlignmentKind::sim3;
  AteResult ate;
  OrientationError orientation;
  /// Between consecutive associated poses, the estimate's steps multiplied by the alignment's
  /// scale; absent when that scale is not positive.
  std::optional<RpeResult> rpe;
  /// Each component aligned on its own (those with 3 associated poses); empty unless the
  /// estimate has more than one.
  std::vector<ComponentAte> components;

  bool uninformative() const { return ate.collapse_ratio() > uninformative_collapse_ratio; }

  /// The warning to print when `uninformative()`, else nothing.
  std::optional<std::string> warning() const {
    if (!uninformative()) return std::nullopt;
    std::ostringstream out;
    out.precision(3);
    out << "ATE " << ate.rmse << " is " << ate.collapse_ratio()
        << " of the collapse baseline " << ate.collapse_rmse << " (every pose at the truth's centroid): "
        << (kind == AlignmentKind::sim3 ? "the alignment shrinks the estimate: " : "the estimate ")
        << "it carries little information";
    return out.str();
  }

  /// ",\"ate_scale\":...": the figures beside ate_rmse, for the end of a JSON object.
  std::string json_fields() const {
    std::string out;
    const auto field = [&out](const char* name, double value) {
      out.append(",\"").append(name).append("\":");
      detail::append_double(out, value);
    };
    field("ate_scale", ate.alignment.scale);
    field("ate_collapse_rmse", ate.collapse_rmse);
    field("ate_collapse_ratio", ate.collapse_ratio());
    field("extent_ratio", ate.extent_ratio);
    field("rotation_rmse_deg", orientation.rmse_deg);
    if (rpe) {
      field("rpe_translation_rmse", rpe->translation_rmse);
      field("rpe_rotation_rmse_deg", rpe->rotation_rmse * 180.0 / std::numbers::pi);
    }
    if (components.empty()) return out;
    out.append(",\"components\":[");
    for (const ComponentAte& c : components) {
      out.append(&c == components.data() ? "{" : ",{")
          .append("\"component\":").append(std::to_string(c.component))
          .append(",\"poses\":").append(std::to_string(c.poses))
          .append(",\"ate_count\":").append(std::to_string(c.ate.count));
      field("ate_rmse", c.ate.rmse);
      field("ate_scale", c.ate.alignment.scale);
      field("ate_collapse_ratio", c.ate.collapse_ratio());
      out.append("}");
    }
    out.append("]");
    return out;
  }

  /// A few readable lines (no trailing newline).
  std::string summary() const {
    std::ostringstream out;
    out.precision(4);
    out << "ATE (" << to_string(kind) << ") " << ate.rmse << " over " << ate.count
        << " poses, scale " << ate.alignment.scale << ", collapse baseline " << ate.collapse_rmse
        << " (ratio " << ate.collapse_ratio() << "), extent " << ate.extent_ratio
        << " of the truth's, orientation RMSE " << orientation.rmse_deg << " deg";
    if (rpe)
      out << ", RPE per step " << rpe->translation_rmse << " / "
          << rpe->rotation_rmse * 180.0 / std::numbers::pi << " deg";
    for (const ComponentAte& c : components)
      out << "\n  component " << c.component << ": " << c.poses << " poses, ATE " << c.ate.rmse
          << " over " << c.ate.count << ", scale " << c.ate.alignment.scale << ", collapse ratio "
          << c.ate.collapse_ratio();
    return out.str();
  }
};

/// The report of `estimate` against `ground_truth`. `component_of` (empty, or one label per
/// estimated pose) names the components to align on their own besides the whole. Errors as
/// compute_ate's, and Error(invalid_argument) for an orientation that is not finite.
inline TrajectoryReport evaluate_trajectory(std::span<const StampedPose> estimate,
                                            std::span<const StampedPose> ground_truth,
                                            AlignmentKind kind, double max_dt = 0.02,
                                            std::span<const std::size_t> component_of = {}) {
  TrajectoryReport report;
  report.kind = kind;
  report.ate = compute_ate(estimate, ground_truth, kind, max_dt);
  report.orientation = compute_orientation_error(estimate, ground_truth, report.ate.matches);
  if (report.ate.alignment.scale > 0.0)
    report.rpe = compute_rpe(estimate, ground_truth, 1, report.ate.alignment.scale, max_dt);
  const bool several_components =
      std::adjacent_find(component_of.begin(), component_of.end(), std::not_equal_to<>()) !=
      component_of.end();
  if (several_components)
    report.components = compute_component_ates(estimate, component_of, ground_truth, kind, max_dt);
  return report;
}

}  // namespace subslam
