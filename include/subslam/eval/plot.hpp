#pragma once
// Top-view trajectory plot through OpenCV: the two world axes of largest extent, equal scale on
// both, a grid labelled in meters, the ground truth in gray, the estimate colored by submap
// (consecutive poses of one submap joined; a change of submap breaks the line), loop edges as
// segments (solid when on, dashed when switched off), a legend and a title.
//
//   subslam::PlotInput plot;
//   plot.estimate = aligned_positions;   plot.submap = submap_of_each_position;
//   plot.ground_truth = gt_positions;    plot.loops.push_back({p_a, p_b, /*on=*/true});
//   plot.title = "TUM fr3 cabinet, ATE 3.1 cm";
//   subslam::plot_trajectories("traj.png", plot);

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "subslam/core/error.hpp"
#include "subslam/core/types.hpp"
#include "subslam/io/text.hpp"

namespace subslam {

struct PlotLoop {
  Vector3 from = Vector3::Zero();
  Vector3 to = Vector3::Zero();
  bool on = true;  ///< false: the switchable constraint turned it off (drawn dashed)
};

struct PlotInput {
  std::vector<Vector3> estimate;      ///< positions, already in the ground truth's frame
  std::vector<int> submap;            ///< submap id per estimate position; empty: one color
  std::vector<Vector3> ground_truth;  ///< positions; may be empty
  std::vector<PlotLoop> loops;
  std::string title;
  std::string estimate_label = "estimate";
  std::string group_label = "submap";  ///< legend name of the groups `submap` numbers (e.g. "segment")
  int width = 1000;
  int height = 800;
};

namespace detail {

/// The title above the plot from x = `left` to 10 px short of the right edge: one line, its
/// font shrunk down to 0.4 to fit; longer ones in two lines, broken at the space nearest the
/// middle, each shrunk to fit (a run's title carries the figures it takes to read its ATE, and
/// they must not run off the image).
inline void draw_title(cv::Mat& image, const std::string& title, int left, int font, const cv::Scalar& color) {
  const double available = std::max(1, image.cols - left - 10);
  const auto width_at = [&](const std::string& text, double scale) {
    int base = 0;
    return static_cast<double>(cv::getTextSize(text, font, scale, 1, &base).width);
  };
  const auto fitting = [&](const std::string& text, double largest) {
    const double width = width_at(text, largest);
    return width <= available ? largest : largest * available / width;
  };
  const double one_line = fitting(title, 0.6);
  const std::size_t middle = title.size() / 2;
  const std::size_t before = title.rfind(' ', middle), after = title.find(' ', middle);
  std::size_t cut = std::string::npos;
  if (before != std::string::npos) cut = before;
  if (after != std::string::npos && (cut == std::string::npos || after - middle < middle - cut)) cut = after;
  if (one_line >= 0.4 || cut == std::string::npos) {
    cv::putText(image, title, cv::Point(left, 28), font, one_line, color, 1, cv::LINE_AA);
    return;
  }
  const std::string first = title.substr(0, cut), second = title.substr(cut + 1);
  const double scale = std::min(fitting(first, 0.5), fitting(second, 0.5));
  cv::putText(image, first, cv::Point(left, 18), font, scale, color, 1, cv::LINE_AA);
  cv::putText(image, second, cv::Point(left, 36), font, scale, color, 1, cv::LINE_AA);
}

// Colors (BGR) that stay apart from each other and from the gray of the ground truth.
inline constexpr std::array<std::array<unsigned char, 3>, 9> plot_palette{{
    {{180, 119, 31}}, {{14, 127, 255}}, {{44, 160, 44}}, {{40, 39, 214}}, {{189, 103, 148}},
    {{75, 86, 140}}, {{194, 119, 227}}, {{34, 189, 188}}, {{207, 190, 23}}}};

inline cv::Scalar palette_color(std::size_t i) {
  const auto& c = plot_palette[i % plot_palette.size()];
  return cv::Scalar(c[0], c[1], c[2]);
}

/// 1, 2 or 5 times a power of ten, near range / target_ticks.
inline double nice_step(double range, int target_ticks) {
  const double raw = range / target_ticks;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0})
    if (m * power >= raw) return m * power;
  return 10.0 * power;
}

inline std::string format_tick(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, std::abs(value) < step * 1e-6 ? 0.0 : value);
  return buffer;
}

inline void dashed_line(cv::Mat& image, cv::Point2d a, cv::Point2d b, const cv::Scalar& color,
                        int thickness, double dash = 9.0, double gap = 6.0) {
  const cv::Point2d d = b - a;
  const double length = std::hypot(d.x, d.y);
  if (length < 1e-9) return;
  const cv::Point2d u = d / length;
  for (double s = 0.0; s < length; s += dash + gap) {
    const double e = std::min(length, s + dash);
    cv::line(image, a + u * s, a + u * e, color, thickness, cv::LINE_AA);
  }
}

}  // namespace detail

/// The plot as a BGR image of `input.width`×`input.height`. Error(invalid_argument) when there
/// is nothing to draw, a position is not finite, the submap ids do not match the estimate, or
/// the image is smaller than 320×240.
inline cv::Mat render_trajectories(const PlotInput& input) {
  if (input.width < 320 || input.height < 240)
    throw Error(ErrorKind::invalid_argument, "plot_trajectories: image must be at least 320x240");
  if (!input.submap.empty() && input.submap.size() != input.estimate.size())
    throw Error(ErrorKind::invalid_argument,
                "plot_trajectories: " + std::to_string(input.submap.size()) + " submap ids for " +
                    std::to_string(input.estimate.size()) + " estimate positions");
  std::vector<Vector3> all(input.estimate);
  all.insert(all.end(), input.ground_truth.begin(), input.ground_truth.end());
  for (const PlotLoop& l : input.loops) {
    all.push_back(l.from);
    all.push_back(l.to);
  }
  if (all.empty()) throw Error(ErrorKind::invalid_argument, "plot_trajectories: nothing to plot");
  Vector3 lo = all.front(), hi = all.front();
  for (const Vector3& p : all) {
    if (!p.allFinite()) throw Error(ErrorKind::invalid_argument, "plot_trajectories: a position is not finite");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // The two axes of largest extent, drawn in index order (lower index horizontal).
  const Vector3 extent = hi - lo;
  int drop = 0;
  for (int k = 1; k < 3; ++k)
    if (extent(k) < extent(drop)) drop = k;
  const int ax = drop == 0 ? 1 : 0;
  const int ay = drop == 2 ? 1 : 2;

  const int left = 75, right = 190, top = 45, bottom = 55;
  const double pw = input.width - left - right, ph = input.height - top - bottom;
  const double range_x = std::max(extent(ax), 1e-6) * 1.06, range_y = std::max(extent(ay), 1e-6) * 1.06;
  const double scale = std::min(pw / range_x, ph / range_y);
  const double cx = 0.5 * (lo(ax) + hi(ax)), cy = 0.5 * (lo(ay) + hi(ay));
  const auto pixel = [&](const Vector3& p) {
    return cv::Point2d(left + 0.5 * pw + (p(ax) - cx) * scale, top + 0.5 * ph - (p(ay) - cy) * scale);
  };

  cv::Mat image(input.height, input.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const cv::Scalar black(0, 0, 0), grid(228, 228, 228), gray(175, 175, 175);

  // Grid and tick labels in meters over the visible data range.
  const double vis_x = pw / scale, vis_y = ph / scale;
  const double step = detail::nice_step(std::max(vis_x, vis_y), 8);
  for (double v = std::ceil((cx - 0.5 * vis_x) / step) * step; v <= cx + 0.5 * vis_x; v += step) {
    const double x = left + 0.5 * pw + (v - cx) * scale;
    cv::line(image, cv::Point2d(x, top), cv::Point2d(x, top + ph), grid, 1);
    const std::string label = detail::format_tick(v, step);
    int base = 0;
    const cv::Size size = cv::getTextSize(label, font, 0.4, 1, &base);
    cv::putText(image, label, cv::Point2d(x - size.width / 2.0, top + ph + 16), font, 0.4, black, 1, cv::LINE_AA);
  }
  for (double v = std::ceil((cy - 0.5 * vis_y) / step) * step; v <= cy + 0.5 * vis_y; v += step) {
    const double y = top + 0.5 * ph - (v - cy) * scale;
    cv::line(image, cv::Point2d(left, y), cv::Point2d(left + pw, y), grid, 1);
    const std::string label = detail::format_tick(v, step);
    int base = 0;
    const cv::Size size = cv::getTextSize(label, font, 0.4, 1, &base);
    cv::putText(image, label, cv::Point2d(left - 6 - size.width, y + 4), font, 0.4, black, 1, cv::LINE_AA);
  }
  cv::rectangle(image, cv::Point(left, top), cv::Point(left + static_cast<int>(pw), top + static_cast<int>(ph)), black, 1);
  const char* axis_names[] = {"x [m]", "y [m]", "z [m]"};
  cv::putText(image, axis_names[ax], cv::Point2d(left + 0.5 * pw - 20, top + ph + 40), font, 0.5, black, 1, cv::LINE_AA);
  cv::putText(image, axis_names[ay], cv::Point2d(8, top - 8), font, 0.5, black, 1, cv::LINE_AA);
  detail::draw_title(image, input.title, left, font, black);

  for (std::size_t i = 1; i < input.ground_truth.size(); ++i)
    cv::line(image, pixel(input.ground_truth[i - 1]), pixel(input.ground_truth[i]), gray, 4, cv::LINE_AA);  // wider: stays visible under the estimate

  // Submap ids in order of first appearance get the palette in that order.
  std::map<int, std::size_t> color_of;
  std::vector<int> submap_order;
  const auto submap_at = [&](std::size_t i) { return input.submap.empty() ? 0 : input.submap[i]; };
  for (std::size_t i = 0; i < input.estimate.size(); ++i)
    if (color_of.emplace(submap_at(i), color_of.size()).second) submap_order.push_back(submap_at(i));
  for (std::size_t i = 0; i < input.estimate.size(); ++i) {
    const cv::Scalar color = detail::palette_color(color_of[submap_at(i)]);
    const bool joins = i > 0 && submap_at(i - 1) == submap_at(i);
    if (joins) cv::line(image, pixel(input.estimate[i - 1]), pixel(input.estimate[i]), color, 2, cv::LINE_AA);
    const bool isolated = !joins && (i + 1 >= input.estimate.size() || submap_at(i + 1) != submap_at(i));
    if (isolated) cv::circle(image, pixel(input.estimate[i]), 2, color, cv::FILLED, cv::LINE_AA);
  }
  const cv::Scalar loop_on(40, 40, 40), loop_off(255, 0, 255);  // off the palette
  bool any_on = false, any_off = false;
  for (const PlotLoop& l : input.loops) {
    if (l.on) {
      cv::line(image, pixel(l.from), pixel(l.to), loop_on, 1, cv::LINE_AA);
      any_on = true;
    } else {
      detail::dashed_line(image, pixel(l.from), pixel(l.to), loop_off, 1);
      any_off = true;
    }
  }

  // Legend.
  int y = top + 14;
  const int lx = input.width - right + 14;
  const auto entry = [&](const std::string& text, const cv::Scalar& color, bool dashed, int thickness) {
    if (dashed) {
      detail::dashed_line(image, cv::Point2d(lx, y - 4), cv::Point2d(lx + 28, y - 4), color, thickness, 6.0, 4.0);
    } else {
      cv::line(image, cv::Point(lx, y - 4), cv::Point(lx + 28, y - 4), color, thickness, cv::LINE_AA);
    }
    cv::putText(image, text, cv::Point(lx + 36, y), font, 0.42, black, 1, cv::LINE_AA);
    y += 20;
  };
  if (!input.ground_truth.empty()) entry("ground truth", gray, false, 4);
  const std::size_t shown = submap_order.size() > 10 ? 9 : submap_order.size();
  for (std::size_t k = 0; k < shown; ++k) {
    const std::string label = input.submap.empty() || submap_order.size() == 1
                                  ? input.estimate_label
                                  : input.group_label + " " + std::to_string(submap_order[k]);
    entry(label, detail::palette_color(k), false, 2);
  }
  if (shown < submap_order.size())
    entry("+" + std::to_string(submap_order.size() - shown) + " more " + input.group_label + "s", detail::palette_color(shown), false, 2);
  if (any_on) entry("loop edge", loop_on, false, 1);
  if (any_off) entry("loop edge (off)", loop_off, true, 1);
  return image;
}

/// Renders the plot and writes it (PNG, or any format OpenCV knows by the extension),
/// atomically. Error(io) when the file cannot be written.
inline void plot_trajectories(const std::filesystem::path& png, const PlotInput& input) {
  const cv::Mat image = render_trajectories(input);
  std::vector<std::uint8_t> encoded;
  try {
    if (!cv::imencode(png.extension().string(), image, encoded))
      throw Error(ErrorKind::io, png.string(), "cannot encode the plot");
  } catch (const cv::Exception& e) {
    throw Error(ErrorKind::io, png.string(), "cannot write the plot: " + e.msg);
  }
  detail::write_file_atomically(
      png, std::string_view(reinterpret_cast<const char*>(encoded.data()), encoded.size()));
}

}  // namespace subslam
