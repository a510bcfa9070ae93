#pragma once
// Search by projection: points whose image position is predicted (landmarks projected with a
// predicted pose) are matched to the features of a frame near that position, by descriptor
// distance. Only features within `radius_px` of the prediction compete, so the search finds
// correspondences a whole-image matcher loses to repeated texture, and costs a few
// comparisons per point. A match must be below `max_distance` and, against the second best
// candidate, below `ratio` of its distance (Lowe's test); a feature takes at most one point,
// the nearest in descriptor distance.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "subslam/core/error.hpp"
#include "subslam/core/types.hpp"
#include "subslam/features/descriptor_distance.hpp"
#include "subslam/features/features.hpp"
#include "subslam/features/match.hpp"

namespace subslam {

/// The features of one frame in square cells of their undistorted positions, for radius queries.
class FeatureGrid {
 public:
  void build(const Features& features, double cell_px = 32.0) {
    cell_ = cell_px;
    columns_ = std::max(1, static_cast<int>(std::ceil(std::max(1, features.image_width) / cell_)));
    rows_ = std::max(1, static_cast<int>(std::ceil(std::max(1, features.image_height) / cell_)));
    start_.assign(static_cast<std::size_t>(columns_ * rows_) + 1, 0);
    cell_of_.resize(features.size());
    for (std::size_t i = 0; i < features.size(); ++i) {
      cell_of_[i] = cell_index(features.undistorted[i]);
      ++start_[static_cast<std::size_t>(cell_of_[i]) + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    order_.resize(features.size());
    fill_ = start_;
    for (std::size_t i = 0; i < features.size(); ++i)
      order_[fill_[static_cast<std::size_t>(cell_of_[i])]++] = static_cast<int>(i);
    positions_ = &features.undistorted;
  }

  /// Calls visit(feature) for every feature within `radius` of `centre` (undistorted pixels).
  template <class Visit>
  void for_each_near(const Vector2& centre, double radius, Visit&& visit) const {
    if (positions_ == nullptr || !centre.allFinite()) return;
    const int c0 = clamp_column(static_cast<int>(std::floor((centre.x() - radius) / cell_)));
    const int c1 = clamp_column(static_cast<int>(std::floor((centre.x() + radius) / cell_)));
    const int r0 = clamp_row(static_cast<int>(std::floor((centre.y() - radius) / cell_)));
    const int r1 = clamp_row(static_cast<int>(std::floor((centre.y() + radius) / cell_)));
    const double r2 = radius * radius;
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) {
        const auto cell = static_cast<std::size_t>(r * columns_ + c);
        for (int k = start_[cell]; k < start_[cell + 1]; ++k) {
          const int f = order_[static_cast<std::size_t>(k)];
          if (((*positions_)[static_cast<std::size_t>(f)] - centre).squaredNorm() <= r2) visit(f);
        }
      }
  }

 private:
  int clamp_column(int c) const { return std::clamp(c, 0, columns_ - 1); }
  int clamp_row(int r) const { return std::clamp(r, 0, rows_ - 1); }
  int cell_index(const Vector2& p) const {
    if (!p.allFinite()) return 0;
    const int c = clamp_column(static_cast<int>(std::floor(p.x() / cell_)));
    const int r = clamp_row(static_cast<int>(std::floor(p.y() / cell_)));
    return r * columns_ + c;
  }

  double cell_ = 32.0;
  int columns_ = 1, rows_ = 1;
  std::vector<int> start_, fill_, cell_of_, order_;
  const std::vector<Vector2>* positions_ = nullptr;
};

struct ProjectionSearchOptions {
  double radius_px = 15.0;
  double max_distance = 80.0;  ///< on Match::distance's scale (bits, or L2)
  double ratio = 0.9;          ///< best < ratio · second best among the candidates of one point

  void validate() const {
    if (!(radius_px > 0.0) || !std::isfinite(radius_px))
      throw Error(ErrorKind::invalid_argument, "ProjectionSearchOptions: radius_px must be positive");
    if (!(max_distance >= 0.0) || !std::isfinite(max_distance))
      throw Error(ErrorKind::invalid_argument, "ProjectionSearchOptions: max_distance must be >= 0");
    if (!(ratio > 0.0 && ratio <= 1.0))
      throw Error(ErrorKind::invalid_argument, "ProjectionSearchOptions: ratio must be in (0, 1]");
  }
};

/// Matches point i (predicted at `predicted[i]`, undistorted pixels; its descriptor row i of
/// `descriptors`) to the features of `frame` (indexed by `grid`, built on `frame`).
/// `radius_scale` (empty, or one per point) widens each point's window. Replaces `out`:
/// Match::query is the point, Match::train the feature. Points with a non-finite prediction
/// are skipped.
inline void search_by_projection(std::span<const Vector2> predicted, const cv::Mat& descriptors,
                                 std::span<const double> radius_scale, const Features& frame,
                                 const FeatureGrid& grid, const ProjectionSearchOptions& options,
                                 std::vector<Match>& out) {
  options.validate();
  out.clear();
  if (predicted.size() != static_cast<std::size_t>(descriptors.rows) ||
      (!radius_scale.empty() && radius_scale.size() != predicted.size()))
    throw Error(ErrorKind::invalid_argument,
                "search_by_projection: predictions, descriptors and radius scales differ in count");
  if (frame.empty() || predicted.empty()) return;
  if (frame.descriptors.type() != descriptors.type() || frame.descriptors.cols != descriptors.cols)
    throw Error(ErrorKind::invalid_argument,
                "search_by_projection: the points' descriptors are not of the frame's type");
  constexpr double none = std::numeric_limits<double>::infinity();
  std::vector<double> taken(frame.size(), none);  // best distance that claimed each feature
  std::vector<int> taker(frame.size(), -1);
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    const double radius = options.radius_px * (radius_scale.empty() ? 1.0 : radius_scale[i]);
    double best = none, second = none;
    int best_feature = -1;
    grid.for_each_near(predicted[i], radius, [&](int f) {
      const double d = descriptor_distance(descriptors, static_cast<int>(i), frame.descriptors, f);
      if (d < best) {
        second = best;
        best = d;
        best_feature = f;
      } else if (d < second) {
        second = d;
      }
    });
    if (best_feature < 0 || best > options.max_distance) continue;
    if (second < none && best >= options.ratio * second) continue;
    const auto f = static_cast<std::size_t>(best_feature);
    if (best < taken[f]) {
      taken[f] = best;
      taker[f] = static_cast<int>(i);
    }
  }
  for (std::size_t f = 0; f < taker.size(); ++f)
    if (taker[f] >= 0)
      out.push_back({taker[f], static_cast<int>(f), static_cast<int>(std::lround(taken[f]))});
}

}  // namespace subslam
