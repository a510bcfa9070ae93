#pragma once
// GridOrbDetector: FAST corners spread evenly over the image by a grid on every pyramid level,
// oriented by intensity centroid, described with OpenCV's ORB (the default FeatureDetector).
//
// The paper (section III, "Tracking") places a grid on the image for an even feature
// distribution, as ORB-SLAM does (Mur-Artal et al., T-RO 2015, section III-A): each level gets a
// share of the N features proportional to its area, each cell of a level a share of that; a
// cell where FAST at `fast_threshold` finds fewer than its share is searched again at
// `min_fast_threshold`; cells are then filled round by round, best response first, so that
// texture-rich cells cannot starve the others.
//
// Descriptors come from cv::ORB::compute on our keypoints, so they are bit for bit what cv::ORB
// computes for the same keypoints (a vocabulary trained on cv::ORB descriptors applies as is).
// Each level is described on its own, in the window around its keypoints, from a pyramid built
// as cv::ORB builds its own: cv::ORB::compute on the whole image would build that pyramid and
// then pad and blur all of every level.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "subslam/core/assert.hpp"
#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/features/feature_detector.hpp"
#include "subslam/features/features.hpp"

namespace subslam {

/// Options of GridOrbDetector (outside the class so that `Options = {}` can default an
/// argument inside it).
struct GridOrbDetectorOptions {
  int max_features = 500;     ///< N, as in the paper
  int levels = 8;             ///< pyramid levels
  double scale_factor = 1.2;  ///< scale between consecutive levels
  int fast_threshold = 20;    ///< FAST threshold tried first in every cell
  int min_fast_threshold = 7; ///< threshold for cells where the first finds too few
  /// Smallest grid cell side, in pixels of each level; cells grow so that a level has about
  /// as many cells as features to find.
  int cell_size = 16;
  /// Keypoints stay this far (in pixels of their level) from the level's edge; at least 16 so
  /// that the orientation patch (radius 15) fits.
  int border = 19;
  /// Detect on the pyramid the descriptors are computed on (built with INTER_LINEAR_EXACT,
  /// as cv::ORB builds its own) instead of building a second one with INTER_LINEAR for
  /// detection: the same descriptors as cv::ORB either way and about 0.5 ms less per 640×480
  /// image, but the levels' pixels (so the keypoints) differ slightly from the default's,
  /// which flips fragile pairs (a rendered room pair becomes `ambiguous` between H's
  /// decompositions) and, measured through subslam_run, raised the ATE on KITTI 07 and the
  /// rendered room (docs/frontend.md): off. (The name is older than its meaning: every level
  /// is described on its own either way.)
  bool describe_per_level = false;

  void validate() const {
    auto fail = [](const std::string& what) {
      throw Error(ErrorKind::invalid_argument, "GridOrbDetector::Options: " + what);
    };
    if (max_features < 1) fail("max_features must be at least 1");
    if (levels < 1 || levels > 32) fail("levels must be in [1, 32]");
    if (!(scale_factor > 1.0) || !std::isfinite(scale_factor) || scale_factor > 4.0)
      fail("scale_factor must be in (1, 4]");
    if (fast_threshold < 1 || fast_threshold > 254) fail("fast_threshold must be in [1, 254]");
    if (min_fast_threshold < 1 || min_fast_threshold > fast_threshold)
      fail("min_fast_threshold must be in [1, fast_threshold]");
    if (cell_size < 8) fail("cell_size must be at least 8 pixels");
    if (border < 16) fail("border must be at least 16 pixels (the orientation patch radius + 1)");
  }
};

class GridOrbDetector {
 public:
  using Options = GridOrbDetectorOptions;
  /// ORB: 256 bits.
  static constexpr DescriptorType descriptor_type{DescriptorKind::binary, 32};

  explicit GridOrbDetector(Options options = {}) : options_(options) {
    options_.validate();
    orb_ = make_orb();
    // Half-widths of the circular orientation patch per row: the largest u with u² + v² ≤ r².
    for (int v = 0; v <= kPatchRadius; ++v)
      umax_[static_cast<std::size_t>(v)] =
          static_cast<int>(std::floor(std::sqrt(double(kPatchRadius * kPatchRadius - v * v)) + 1e-9));
  }

  // Copies get their own cv::ORB (it is not shared between threads).
  GridOrbDetector(const GridOrbDetector& other) : GridOrbDetector(other.options_) {}
  GridOrbDetector& operator=(const GridOrbDetector& other) {
    if (this != &other) *this = GridOrbDetector(other.options_);
    return *this;
  }
  GridOrbDetector(GridOrbDetector&&) noexcept = default;
  GridOrbDetector& operator=(GridOrbDetector&&) noexcept = default;
  ~GridOrbDetector() = default;

  const Options& options() const { return options_; }

  void detect(const cv::Mat& gray, const Camera& camera, Features& out) {
    check_detector_input(gray, camera, "GridOrbDetector::detect");
    build_pyramid(gray);

    // Per-level shares of N proportional to the level's area (a geometric series in 1/f²),
    // the rest going to level 0.
    const int levels = static_cast<int>(pyramid_.size());
    const double area_ratio = 1.0 / (options_.scale_factor * options_.scale_factor);
    double weight_sum = 0.0;
    for (int l = 0; l < levels; ++l) weight_sum += std::pow(area_ratio, l);
    level_keypoints_.resize(static_cast<std::size_t>(levels));
    level_descriptors_.resize(static_cast<std::size_t>(levels));
    int assigned = 0, total = 0;
    short_share_ = 0.0;  // the coarsest level: two passes
    for (int l = levels - 1; l >= 0; --l) {
      const int share = l == 0 ? options_.max_features - assigned
                               : static_cast<int>(std::lround(options_.max_features *
                                                              std::pow(area_ratio, l) / weight_sum));
      std::vector<cv::KeyPoint>& level = level_keypoints_[static_cast<std::size_t>(l)];
      level.clear();
      if (share > 0) detect_level(l, share, level);
      assigned += static_cast<int>(level.size());
      total += static_cast<int>(level.size());
    }
    // Described level by level by a one-level cv::ORB on levels built as cv::ORB builds its
    // pyramid: the same bits as cv::ORB::compute on the image.
    const std::vector<cv::Mat>& described = describe_pyramid(gray);
    for (int l = 0; l < levels; ++l) {
      std::vector<cv::KeyPoint>& level = level_keypoints_[static_cast<std::size_t>(l)];
      if (level.empty()) continue;
      cv::Mat& descriptors = level_descriptors_[static_cast<std::size_t>(l)];
      describe_level(described[static_cast<std::size_t>(l)], level, descriptors);
      SUBSLAM_ASSERT(descriptors.rows == static_cast<int>(level.size()),
                     "cv::ORB::compute returned one descriptor row per keypoint");
    }
    // Level 0 first, as cv::ORB orders them; keypoints in level-0 pixels.
    std::vector<cv::KeyPoint>& keypoints = out.keypoints;
    keypoints.clear();
    out.descriptors.create(total, 32, CV_8U);
    for (int l = 0; l < levels; ++l) {
      const float scale = static_cast<float>(std::pow(options_.scale_factor, l));
      const cv::Mat& descriptors = level_descriptors_[static_cast<std::size_t>(l)];
      for (std::size_t i = 0; i < level_keypoints_[static_cast<std::size_t>(l)].size(); ++i) {
        cv::KeyPoint kp = level_keypoints_[static_cast<std::size_t>(l)][i];
        kp.pt *= scale;
        kp.octave = l;
        kp.size = static_cast<float>(2 * kPatchRadius + 1) * scale;
        descriptors.row(static_cast<int>(i)).copyTo(out.descriptors.row(static_cast<int>(keypoints.size())));
        keypoints.push_back(kp);
      }
    }

    set_feature_geometry(camera, gray.cols, gray.rows, out);
  }

 private:
  static constexpr int kPatchRadius = 15;  // ORB's patch is 31×31
  static constexpr int kFastRing = 3;      // FAST reads a circle of radius 3

  cv::Ptr<cv::ORB> make_orb() const {
    // One level: compute() describes keypoints (octave 0) on the pyramid level it is given.
    // The border lets every keypoint through.
    return cv::ORB::create(options_.max_features, static_cast<float>(options_.scale_factor), 1,
                           std::min(options_.border, 31), 0, 2, cv::ORB::HARRIS_SCORE,
                           2 * kPatchRadius + 1, options_.fast_threshold);
  }

  void build_pyramid(const cv::Mat& gray) {
    pyramid_.resize(static_cast<std::size_t>(options_.levels));
    pyramid_[0] = gray;
    int used = 1;
    for (int l = 1; l < options_.levels; ++l) {
      const double scale = std::pow(options_.scale_factor, l);
      const cv::Size size(cvRound(gray.cols / scale), cvRound(gray.rows / scale));
      if (size.width <= 2 * options_.border || size.height <= 2 * options_.border) break;
      // Per level: as cv::ORB builds its pyramid, the one described.
      cv::resize(pyramid_[static_cast<std::size_t>(l - 1)], pyramid_[static_cast<std::size_t>(l)],
                 size, 0, 0, options_.describe_per_level ? cv::INTER_LINEAR_EXACT : cv::INTER_LINEAR);
      ++used;
    }
    pyramid_.resize(static_cast<std::size_t>(used));
  }

  // The levels the descriptors are computed on, built as cv::ORB builds its pyramid (each level
  // from the one before, INTER_LINEAR_EXACT, the same sizes) up to the coarsest level holding
  // keypoints: the detection pyramid itself with `describe_per_level`.
  const std::vector<cv::Mat>& describe_pyramid(const cv::Mat& gray) {
    if (options_.describe_per_level) return pyramid_;
    std::size_t used = 0;
    for (std::size_t l = 0; l < level_keypoints_.size(); ++l)
      if (!level_keypoints_[l].empty()) used = l + 1;
    exact_pyramid_.resize(used);
    if (used > 0) exact_pyramid_[0] = gray;
    for (std::size_t l = 1; l < used; ++l)
      cv::resize(exact_pyramid_[l - 1], exact_pyramid_[l], pyramid_[l].size(), 0, 0, cv::INTER_LINEAR_EXACT);
    return exact_pyramid_;
  }

  // cv::ORB::compute pads and blurs all of the image it is given, which costs more than the
  // descriptors themselves: it gets the window around the level's keypoints. cv::ORB pads a
  // view with the image around it, and the margin keeps every keypoint beyond its edge
  // threshold from the window's edge (the rotated test pattern then stays inside the window),
  // so the descriptors are the whole level's bit for bit. (Windows around clusters of
  // keypoints instead of one were no faster: a cv::ORB call costs about 10 µs.)
  void describe_level(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
    const int margin = std::min(options_.border, 31) + 2;  // cv::ORB's edge threshold (make_orb) + 2
    float x_min = static_cast<float>(image.cols), y_min = static_cast<float>(image.rows), x_max = 0.0f, y_max = 0.0f;
    for (const cv::KeyPoint& kp : keypoints) {
      x_min = std::min(x_min, kp.pt.x);
      y_min = std::min(y_min, kp.pt.y);
      x_max = std::max(x_max, kp.pt.x);
      y_max = std::max(y_max, kp.pt.y);
    }
    const cv::Rect roi = cv::Rect(cv::Point(static_cast<int>(x_min) - margin, static_cast<int>(y_min) - margin),
                                  cv::Point(static_cast<int>(x_max) + margin + 1, static_cast<int>(y_max) + margin + 1)) &
                         cv::Rect(0, 0, image.cols, image.rows);
    const cv::Point2f shift(static_cast<float>(roi.x), static_cast<float>(roi.y));
    for (cv::KeyPoint& kp : keypoints) kp.pt -= shift;
    orb_->compute(image(roi), keypoints, descriptors);
    for (cv::KeyPoint& kp : keypoints) kp.pt += shift;
  }

  // Appends up to `share` keypoints of level `level` (in the level's pixels) to `out`.
  void detect_level(int level, int share, std::vector<cv::KeyPoint>& out) {
    const cv::Mat& image = pyramid_[static_cast<std::size_t>(level)];
    const int b = options_.border;
    const int x0 = b, y0 = b, x1 = image.cols - b, y1 = image.rows - b;
    if (x1 <= x0 || y1 <= y0) return;
    // About one cell per feature of the share, never smaller than `cell_size`: the first
    // round of the fill then already covers the whole level.
    const double side = std::max<double>(options_.cell_size,
                                         std::sqrt(double(x1 - x0) * (y1 - y0) / share));
    const int nx = std::max(1, static_cast<int>(std::lround((x1 - x0) / side)));
    const int ny = std::max(1, static_cast<int>(std::lround((y1 - y0) / side)));
    const int cells = nx * ny;
    const int per_cell = (share + cells - 1) / cells;
    auto cell_x = [&](int k) { return x0 + k * (x1 - x0) / nx; };
    auto cell_y = [&](int k) { return y0 + k * (y1 - y0) / ny; };
    auto cell_of = [&](const cv::Point2f& p) {
      const int cx = std::min(nx - 1, static_cast<int>((p.x - x0) * nx / (x1 - x0)));
      const int cy = std::min(ny - 1, static_cast<int>((p.y - y0) * ny / (y1 - y0)));
      return cy * nx + cx;
    };

    // FAST scores do not depend on the threshold, and a corner at the low threshold that scores
    // at least `fast_threshold` is one at the high threshold too (a neighbour that suppresses it
    // scores higher still), so two ways find nearly the same corners: one pass at the high
    // threshold and a second at the low one over the runs of cells short of their share, or one
    // pass at the low threshold that keeps only the strong corners of the cells with enough of
    // them. (Not quite the same: a run's FAST call does not see the non-maximum suppression
    // across its edges, and the fill's order among equal scores follows the order found.)
    // The second is cheaper when most cells are short (FAST at 7 costs about twice FAST at 20
    // per pixel); the share of short cells on the coarser level, done before this one,
    // predicts which. Levels with few short cells keep the two passes and their corners.
    const bool one_pass = options_.min_fast_threshold < options_.fast_threshold && short_share_ > 0.7;
    const cv::Rect inner(x0 - kFastRing, y0 - kFastRing, x1 - x0 + 2 * kFastRing,
                         y1 - y0 + 2 * kFastRing);
    cv::FAST(image(inner), fast_, one_pass ? options_.min_fast_threshold : options_.fast_threshold, true);
    candidates_.clear();
    cell_count_.assign(static_cast<std::size_t>(cells), 0);
    for (cv::KeyPoint kp : fast_) {
      kp.pt.x += static_cast<float>(inner.x);
      kp.pt.y += static_cast<float>(inner.y);
      if (kp.pt.x < x0 || kp.pt.y < y0 || kp.pt.x >= x1 || kp.pt.y >= y1) continue;
      kp.class_id = cell_of(kp.pt);
      cell_count_[static_cast<std::size_t>(kp.class_id)] += kp.response >= static_cast<float>(options_.fast_threshold);
      candidates_.push_back(kp);
    }
    short_.assign(static_cast<std::size_t>(cells), 0);
    int short_cells = 0;
    for (int c = 0; c < cells; ++c) {
      short_[static_cast<std::size_t>(c)] = cell_count_[static_cast<std::size_t>(c)] < per_cell;
      short_cells += short_[static_cast<std::size_t>(c)];
    }
    short_share_ = static_cast<double>(short_cells) / cells;
    if (short_cells > 0 && options_.min_fast_threshold < options_.fast_threshold) {
      // One pass: the weak corners stay in short cells only. Two passes: the short cells' strong
      // corners go and are found again by their second pass.
      std::size_t kept = 0;
      for (std::size_t i = 0; i < candidates_.size(); ++i)
        if (one_pass == static_cast<bool>(short_[static_cast<std::size_t>(candidates_[i].class_id)]) ||
            (one_pass && candidates_[i].response >= static_cast<float>(options_.fast_threshold)))
          candidates_[kept++] = candidates_[i];
      candidates_.resize(kept);
      for (int c = 0; c < cells && !one_pass; ++c) {
        if (!short_[static_cast<std::size_t>(c)]) continue;
        // A run of short cells in one row of the grid: one FAST call.
        const int cy = c / nx, first = c % nx;
        int last = first;
        while (last + 1 < nx && short_[static_cast<std::size_t>(cy * nx + last + 1)]) ++last;
        c = cy * nx + last;
        const cv::Rect band(cell_x(first) - kFastRing, cell_y(cy) - kFastRing,
                            cell_x(last + 1) - cell_x(first) + 2 * kFastRing,
                            cell_y(cy + 1) - cell_y(cy) + 2 * kFastRing);
        cv::FAST(image(band), fast_, options_.min_fast_threshold, true);
        for (cv::KeyPoint kp : fast_) {
          kp.pt.x += static_cast<float>(band.x);
          kp.pt.y += static_cast<float>(band.y);
          if (kp.pt.x < x0 || kp.pt.y < y0 || kp.pt.x >= x1 || kp.pt.y >= y1) continue;
          kp.class_id = cell_of(kp.pt);
          if (kp.class_id / nx != cy || !short_[static_cast<std::size_t>(kp.class_id)]) continue;
          candidates_.push_back(kp);
        }
      }
    }

    // Group by cell (counting sort).
    cell_begin_.assign(static_cast<std::size_t>(cells) + 1, 0);
    for (const cv::KeyPoint& kp : candidates_) ++cell_begin_[static_cast<std::size_t>(kp.class_id) + 1];
    for (int c = 0; c < cells; ++c)
      cell_begin_[static_cast<std::size_t>(c) + 1] += cell_begin_[static_cast<std::size_t>(c)];
    bucketed_.resize(candidates_.size());
    cell_count_.assign(cell_begin_.begin(), cell_begin_.end() - 1);  // reused as write cursors
    for (const cv::KeyPoint& kp : candidates_)
      bucketed_[static_cast<std::size_t>(cell_count_[static_cast<std::size_t>(kp.class_id)]++)] = kp;

    // Round-robin fill: the largest per-cell cap k whose total fits the share, then the
    // (k+1)-th best of the fuller cells by response for what is left.
    auto count_of = [&](int c) {
      return cell_begin_[static_cast<std::size_t>(c) + 1] - cell_begin_[static_cast<std::size_t>(c)];
    };
    auto total_with_cap = [&](int k) {
      int total = 0;
      for (int c = 0; c < cells; ++c) total += std::min(k, count_of(c));
      return total;
    };
    int lo = 0, hi = share;
    while (lo < hi) {  // largest k with total_with_cap(k) <= share
      const int mid = (lo + hi + 1) / 2;
      if (total_with_cap(mid) <= share) lo = mid; else hi = mid - 1;
    }
    const int cap = lo;
    const auto stronger = [](const cv::KeyPoint& p, const cv::KeyPoint& q) { return p.response > q.response; };
    selected_.clear();
    extra_.clear();
    for (int c = 0; c < cells; ++c) {
      const auto begin = bucketed_.begin() + cell_begin_[static_cast<std::size_t>(c)];
      const int count = count_of(c);
      if (count > cap) std::nth_element(begin, begin + cap, begin + count, stronger);
      selected_.insert(selected_.end(), begin, begin + std::min(cap, count));
      if (count > cap) extra_.push_back(*(begin + cap));
    }
    const std::size_t left = static_cast<std::size_t>(share) - selected_.size();
    if (left > 0 && !extra_.empty()) {
      const std::size_t take = std::min(left, extra_.size());
      std::nth_element(extra_.begin(), extra_.begin() + static_cast<std::ptrdiff_t>(take - 1),
                       extra_.end(), stronger);
      selected_.insert(selected_.end(), extra_.begin(),
                       extra_.begin() + static_cast<std::ptrdiff_t>(take));
    }

    // In the level's pixels, octave 0, for the one-level cv::ORB that describes them.
    for (cv::KeyPoint kp : selected_) {
      kp.angle = orientation(image, cvRound(kp.pt.x), cvRound(kp.pt.y));
      kp.octave = 0;
      kp.size = static_cast<float>(2 * kPatchRadius + 1);
      kp.class_id = -1;
      out.push_back(kp);
    }
  }

  // Direction (degrees) from the patch centre to its intensity centroid (Rosin 1999, as ORB).
  float orientation(const cv::Mat& image, int x, int y) const {
    const std::uint8_t* centre = image.ptr<std::uint8_t>(y) + x;
    const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(image.step1());
    long m10 = 0, m01 = 0;
    for (int u = -kPatchRadius; u <= kPatchRadius; ++u) m10 += u * centre[u];
    for (int v = 1; v <= kPatchRadius; ++v) {
      const int half = umax_[static_cast<std::size_t>(v)];
      long row_difference = 0;
      for (int u = -half; u <= half; ++u) {
        const int below = centre[u + v * step], above = centre[u - v * step];
        row_difference += below - above;
        m10 += u * (below + above);
      }
      m01 += v * row_difference;
    }
    return cv::fastAtan2(static_cast<float>(m01), static_cast<float>(m10));
  }

  Options options_;
  cv::Ptr<cv::ORB> orb_;
  std::array<int, kPatchRadius + 1> umax_{};
  // Scratch, reused across calls.
  std::vector<cv::Mat> pyramid_, exact_pyramid_;  // detected on, described on (default options)
  std::vector<std::vector<cv::KeyPoint>> level_keypoints_;
  std::vector<cv::Mat> level_descriptors_;
  std::vector<cv::KeyPoint> fast_, candidates_, bucketed_, selected_, extra_;
  std::vector<int> cell_count_, cell_begin_;
  std::vector<char> short_;
  double short_share_ = 0.0;  // of the level detected last
};

static_assert(FeatureDetector<GridOrbDetector>);

/// Share of the cells of a `cols`×`rows` grid over the image that hold at least one keypoint:
/// how evenly a detector spreads its features (1 = every cell has one).
inline double grid_coverage(std::span<const cv::KeyPoint> keypoints, int image_width,
                            int image_height, int cols = 16, int rows = 12) {
  if (image_width <= 0 || image_height <= 0 || cols <= 0 || rows <= 0)
    throw Error(ErrorKind::invalid_argument, "grid_coverage: sizes must be positive");
  std::vector<char> hit(static_cast<std::size_t>(cols * rows), 0);
  for (const cv::KeyPoint& kp : keypoints) {
    const int cx = std::clamp(static_cast<int>(kp.pt.x * cols / image_width), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>(kp.pt.y * rows / image_height), 0, rows - 1);
    hit[static_cast<std::size_t>(cy * cols + cx)] = 1;
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), 1)) / static_cast<double>(hit.size());
}

}  // namespace subslam
