#pragma once
// TwoView: the relative pose of two calibrated views from feature matches (the paper's tracking
// and loop edges, section III "Tracking" and IV "Relative pose calculation implementation").
//
// As in ORB-SLAM's initializer (Mur-Artal et al., T-RO 2015, section IV): a fundamental matrix
// (normalized 8-point, Hartley 1997) and a homography (normalized 4-point DLT) are found by
// RANSAC side by side from the same seeded samples and scored by their symmetric transfer
// errors; the homography wins when R_H = S_H / (S_H + S_F) exceeds `homography_ratio`. The winner
// is re-fitted on its inliers (the paper refines F this way); E = Kᵀ·F·K gives four (R, t) and
// the homography up to four (Malis & Vargas 2007, via cv::decomposeHomographyMat); every
// candidate triangulates the inliers, and cheirality, reprojection error and parallax pick one.
// A pose from F is then polished by Levenberg–Marquardt on the Sampson error of the matches
// it explains.
//
// Conventions: matches go a → b (Match::query in a, Match::train in b). The result is T_ab,
// camera b in camera a (p_a = T_ab·p_b; X_b = X_a·T_ab), with |t| = 1; points are in frame a at
// that scale. Geometry uses Features::undistorted (pixels) and Features::normalized, so any
// Camera with distortion works. Pure rotation (no parallax, enough rotation, and a homography
// or a rotation that wins Torr's GRIC over the general motion) is reported as success with
// `rotation_only` set, a zero translation and the rotation fitted to the inliers' bearings,
// since the direction of travel is then unobservable; no motion at all is a failure
// (`no_parallax`).
//
// Not thread-safe (scratch buffers); the same input and seed give the same output.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "subslam/core/camera.hpp"
#include "subslam/core/error.hpp"
#include "subslam/core/se3.hpp"
#include "subslam/core/small_cholesky.hpp"
#include "subslam/core/so3.hpp"
#include "subslam/core/symmetric_eigen.hpp"
#include "subslam/core/types.hpp"
#include "subslam/features/features.hpp"
#include "subslam/features/match.hpp"

namespace subslam {

enum class TwoViewModel { fundamental, homography };

enum class TwoViewFailure {
  none,             ///< success
  too_few_matches,  ///< fewer matches or model inliers than the options ask for
  no_parallax,      ///< no (or too little) translation, and not a usable pure rotation
  ambiguous,        ///< two decompositions explain the inliers about equally well
  degenerate,       ///< no model fits, or too few inliers triangulate in front of both views
};

constexpr std::string_view to_string(TwoViewModel model) noexcept {
  return model == TwoViewModel::fundamental ? "fundamental" : "homography";
}

constexpr std::string_view to_string(TwoViewFailure failure) noexcept {
  switch (failure) {
    case TwoViewFailure::none: return "none";
    case TwoViewFailure::too_few_matches: return "too_few_matches";
    case TwoViewFailure::no_parallax: return "no_parallax";
    case TwoViewFailure::ambiguous: return "ambiguous";
    case TwoViewFailure::degenerate: return "degenerate";
  }
  return "unknown";
}

struct RelativePose {
  SE3 pose;                    ///< T_ab: camera b in camera a, |translation| = 1 (0 if rotation_only)
  int inlier_count = 0;        ///< s: inliers of the chosen model
  int feature_count = 0;       ///< n: min(|a|, |b|), the features the information Ω = s/n·100 weighs
  TwoViewModel model = TwoViewModel::fundamental;
  bool rotation_only = false;  ///< pure rotation: translation unobservable, set to zero
  /// On a `no_parallax` failure, and on a `degenerate` one where a model was found but no
  /// decomposition of it triangulates enough inliers: the inliers that the rotation in `pose`
  /// (the turn fitted to them, zero translation) transfers within 3σ. A pair without parallax
  /// may still have turned far (F wins the race on a hand-held turn), and an F fitted to a fast
  /// turn with little translation puts its points anywhere (any epipole fits); 0 when no
  /// rotation explains them.
  int rotation_inliers = 0;
  double median_parallax_deg = 0.0;  ///< over the triangulated points
  /// First-order standard deviations of the rotation and of the translation direction, from
  /// the epipolar residuals of `points` at `sigma_px` (infinite when unconstrained; 0 for a
  /// rotation-only result). Large values mean the matches hardly fix the pose.
  double rotation_sigma_deg = 0.0;
  double direction_sigma_deg = 0.0;
  /// Triangulated matches that the pose explains (in front of both views, small reprojection
  /// error), in frame a at the unit-translation scale.
  std::vector<Vector3> points;
  std::vector<int> point_match; ///< for each point, its index into the matches
  std::vector<int> inliers;     ///< indices into the matches of the chosen model's inliers
};

struct TwoViewResult {
  bool ok = false;
  TwoViewFailure reason = TwoViewFailure::degenerate;
  RelativePose relative;        ///< meaningful when ok (partly filled on failure, for diagnosis)
  // Diagnostics of the model race.
  int fundamental_inliers = 0;
  int homography_inliers = 0;
  double homography_ratio = 0.0;  ///< R_H = S_H / (S_H + S_F)

  explicit operator bool() const { return ok; }
};

struct TwoViewOptions {
  int max_iterations = 200;       ///< RANSAC iterations at most (per model)
  double confidence = 0.999;      ///< adaptive stop once a sample this likely was all-inlier
  double sigma_px = 1.0;          ///< keypoint noise (pixels); thresholds are χ² at 95% of it
  double homography_ratio = 0.45; ///< choose H when R_H is above this (ORB-SLAM's value)
  int min_matches = 20;           ///< fewer matches fail with too_few_matches
  int min_inliers = 15;           ///< fewer inliers of the chosen model fail likewise
  /// Fewer inliers than this share of the matches is `ambiguous` (0 switches it off).
  double min_inlier_ratio = 0.0;
  double min_parallax_deg = 0.5;  ///< median parallax below this is no_parallax (or rotation)
  /// Share of the inliers that must triangulate in front of both cameras with small error.
  double min_good_ratio = 0.6;
  /// A second decomposition with more than this share of the best one's good points makes
  /// the pair ambiguous.
  double ambiguity_ratio = 0.7;
  /// The same for a homography's decompositions: a plane leaves two that both fit, the wrong
  /// one usually putting some points behind a camera; a stricter ratio would refuse most planes.
  double homography_ambiguity_ratio = 0.9;
  /// ... or when its inliers are at least this share of F's (F is then degenerate).
  double homography_inlier_share = 0.9;
  bool refine = true;             ///< polish a pose from F by Levenberg–Marquardt (Sampson error)
  /// Calibrated RANSAC: every F hypothesis is replaced by the nearest essential matrix and
  /// re-fitted on its inliers in the 5 dof of (R, t) (Levenberg–Marquardt on the Sampson
  /// error) instead of by the linear 8-point fit. More KITTI pairs solved (docs/frontend.md),
  /// but on a low-texture scene it also finds more wrong poses, and on a small baseline it
  /// wins over H and leaves the pair `no_parallax`: off by default.
  bool essential = false;
  /// A pose whose first-order uncertainty (RelativePose::rotation_sigma_deg,
  /// direction_sigma_deg) exceeds these is `ambiguous`: the matches hardly fix it.
  double max_rotation_sigma_deg = std::numeric_limits<double>::infinity();
  double max_direction_sigma_deg = std::numeric_limits<double>::infinity();
  bool allow_rotation_only = true;
  double min_rotation_deg = 0.5;  ///< a pure rotation smaller than this is "no motion"
  /// Where F wins but its pose leaves less than `min_parallax_deg`, choose a pure rotation
  /// over `no_parallax` when it explains the inliers better by Torr's GRIC (Torr, "Geometric
  /// motion segmentation and model selection", Phil. Trans. R. Soc. A 356, 1998) and transfers
  /// most of them within 3σ: the rotation pays for its residuals, the general motion for its
  /// extra dimension and parameters. Off by default: in the System it turns the orientation
  /// error on a hand-held rotation (TUM fr1_rpy) from 9.6° to 4.0–6.6°, but a rotation-only
  /// keyframe carries no points, and in a translating scene that breaks the scale chain
  /// (rendered room 0.08 → 0.47 m; docs/frontend.md, "Rotation model selection").
  bool select_rotation_model = false;
  std::uint64_t seed = 0x5eed;

  void validate() const {
    auto fail = [](const std::string& what) {
      throw Error(ErrorKind::invalid_argument, "TwoView::Options: " + what);
    };
    if (max_iterations < 1) fail("max_iterations must be at least 1");
    if (!(confidence > 0.0 && confidence < 1.0)) fail("confidence must be in (0, 1)");
    if (!(sigma_px > 0.0) || !std::isfinite(sigma_px)) fail("sigma_px must be positive");
    if (!(homography_ratio >= 0.0 && homography_ratio <= 1.0)) fail("homography_ratio must be in [0, 1]");
    if (!(homography_inlier_share > 0.0 && homography_inlier_share <= 1.0))
      fail("homography_inlier_share must be in (0, 1]");
    if (min_matches < 8) fail("min_matches must be at least 8 (the 8-point algorithm)");
    if (min_inliers < 8) fail("min_inliers must be at least 8");
    if (!(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0)) fail("min_inlier_ratio must be in [0, 1]");
    if (!(min_parallax_deg >= 0.0) || !std::isfinite(min_parallax_deg)) fail("min_parallax_deg must be >= 0");
    if (!(min_good_ratio > 0.0 && min_good_ratio <= 1.0)) fail("min_good_ratio must be in (0, 1]");
    if (!(ambiguity_ratio > 0.0 && ambiguity_ratio <= 1.0)) fail("ambiguity_ratio must be in (0, 1]");
    if (!(homography_ambiguity_ratio > 0.0 && homography_ambiguity_ratio <= 1.0))
      fail("homography_ambiguity_ratio must be in (0, 1]");
    if (!(min_rotation_deg >= 0.0) || !std::isfinite(min_rotation_deg)) fail("min_rotation_deg must be >= 0");
    if (!(max_rotation_sigma_deg > 0.0)) fail("max_rotation_sigma_deg must be positive");
    if (!(max_direction_sigma_deg > 0.0)) fail("max_direction_sigma_deg must be positive");
  }
};

class TwoView {
 public:
  using Options = TwoViewOptions;

  explicit TwoView(Options options = {}) : options_(options) { options_.validate(); }

  const Options& options() const { return options_; }

  TwoViewResult estimate(const Features& a, const Features& b, std::span<const Match> matches,
                         const Camera& camera) {
    check_input(a, b, matches);
    TwoViewResult result;
    result.relative.feature_count = static_cast<int>(std::min(a.size(), b.size()));
    const int n = static_cast<int>(matches.size());
    if (n < options_.min_matches) return fail(result, TwoViewFailure::too_few_matches);
    focal_x_ = camera.fx();
    focal_y_ = camera.fy();
    k_ = camera.K();
    k_inv_ = k_.inverse();
    load(a, b, matches);

    race(result);
    // F is degenerate for a plane or a pure rotation (any epipole fits), yet it then scores
    // about as well as H: choose H too when it explains nearly all of F's inliers (the idea of
    // DEGENSAC, Chum et al. 2005).
    const bool use_h = h_found_ && (result.homography_ratio > options_.homography_ratio ||
                                    result.homography_inliers >=
                                        options_.homography_inlier_share * result.fundamental_inliers);
    RelativePose& rel = result.relative;
    rel.model = use_h ? TwoViewModel::homography : TwoViewModel::fundamental;
    if (use_h ? !h_found_ : !f_found_) return fail(result, TwoViewFailure::degenerate);
    const std::vector<char>& inlier_flags = use_h ? h_inliers_ : f_inliers_;
    rel.inliers.clear();
    for (int i = 0; i < n; ++i)
      if (inlier_flags[static_cast<std::size_t>(i)]) rel.inliers.push_back(i);
    rel.inlier_count = static_cast<int>(rel.inliers.size());
    if (rel.inlier_count < options_.min_inliers) return fail(result, TwoViewFailure::too_few_matches);
    // A model that explains only a small share of the matches found a chance consensus
    // among outliers as often as the motion (low texture, repeated edges).
    if (rel.inlier_count < options_.min_inlier_ratio * n) return fail(result, TwoViewFailure::ambiguous);

    // Candidate poses from the chosen model.
    candidates_.clear();
    const Matrix3 k = camera.K();
    if (use_h) {
      cv::Mat h_cv, k_cv;
      cv::eigen2cv(h_, h_cv);
      cv::eigen2cv(k, k_cv);
      std::vector<cv::Mat> rotations, translations, normals;
      cv::decomposeHomographyMat(h_cv, k_cv, rotations, translations, normals);
      for (std::size_t c = 0; c < rotations.size(); ++c) {
        Matrix3 r;
        Vector3 t;
        cv::cv2eigen(rotations[c], r);
        cv::cv2eigen(translations[c], t);
        if (t.norm() > 1e-9) candidates_.push_back({r, t.normalized()});
      }
    } else {
      Matrix3 r1, r2;
      Vector3 t;
      essential_pose(k.transpose() * f_ * k, r1, t, &r2);
      candidates_ = {{r1, t}, {r1, -t}, {r2, t}, {r2, -t}};
    }

    // Score every candidate by the matches it explains (all of them, not only the model's
    // inliers: off-plane points settle which of a homography's decompositions is right).
    all_.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) all_[static_cast<std::size_t>(i)] = i;
    int best = -1, best_good = -1, second_good = 0;
    for (std::size_t c = 0; c < candidates_.size(); ++c) {
      const int good = check_pose(candidates_[c].r, candidates_[c].t, all_, nullptr);
      if (good > best_good) {
        second_good = std::max(second_good, best_good);
        best_good = good;
        best = static_cast<int>(c);
      } else {
        second_good = std::max(second_good, good);
      }
    }

    double parallax = 0.0;
    Matrix3 r = Matrix3::Identity();
    Vector3 t = Vector3::Zero();
    if (best >= 0) {
      r = candidates_[static_cast<std::size_t>(best)].r;
      t = candidates_[static_cast<std::size_t>(best)].t;
      check_pose(r, t, all_, &parallax, &rel);
    }
    rel.median_parallax_deg = parallax;
    if (best < 0 || parallax < options_.min_parallax_deg) {
      // Too little parallax for a translation. With F chosen this is no rotation either,
      // unless the rotation model wins the model selection: on low-texture scenes a wrong F
      // often triangulates its points far away, and then a rotation does not explain them.
      const bool rotation = use_h || (options_.select_rotation_model && best >= 0 &&
                                      rotation_preferred(r, t, rel.inliers));
      if (rotation && options_.allow_rotation_only) return rotation_only(result);
      return no_parallax(result);
    }
    if (best_good < options_.min_good_ratio * rel.inlier_count)
      return with_turn(result, TwoViewFailure::degenerate);
    const double ambiguity =
        use_h ? options_.homography_ambiguity_ratio : options_.ambiguity_ratio;
    if (second_good > ambiguity * best_good) return fail(result, TwoViewFailure::ambiguous);

    // Only F's pose is polished: for a homography the epipolar constraint of (mostly planar)
    // points is weaker than the refitted H itself, and polishing on it loses accuracy.
    if (options_.refine && !use_h) {
      // Polish on the matches the chosen pose explains.
      good_.assign(rel.point_match.begin(), rel.point_match.end());
      Matrix3 r_refined = r;
      Vector3 t_refined = t;
      polish(r_refined, t_refined, good_);
      if (check_pose(r_refined, t_refined, all_, nullptr) >= best_good * 0.98) {
        r = r_refined;
        t = t_refined;
      }
    }
    check_pose(r, t, all_, &parallax, &rel);
    rel.pose = SE3(r, t);
    rel.median_parallax_deg = parallax;
    good_.assign(rel.point_match.begin(), rel.point_match.end());
    pose_sigma(r, t, good_, rel.rotation_sigma_deg, rel.direction_sigma_deg);
    if (rel.rotation_sigma_deg > options_.max_rotation_sigma_deg ||
        rel.direction_sigma_deg > options_.max_direction_sigma_deg)
      return fail(result, TwoViewFailure::ambiguous);
    result.ok = true;
    result.reason = TwoViewFailure::none;
    return result;
  }

 private:
  struct Candidate {
    Matrix3 r;
    Vector3 t;
  };

  static TwoViewResult& fail(TwoViewResult& result, TwoViewFailure reason) {
    result.ok = false;
    result.reason = reason;
    return result;
  }

  static void check_input(const Features& a, const Features& b, std::span<const Match> matches) {
    auto check_one = [](const Features& f, const char* name) {
      if (f.undistorted.size() != f.size() || f.normalized.size() != f.size())
        throw Error(ErrorKind::invalid_argument,
                    std::string("TwoView::estimate: features ") + name +
                        " lack undistorted/normalized coordinates (one per keypoint)");
    };
    check_one(a, "a");
    check_one(b, "b");
    for (std::size_t m = 0; m < matches.size(); ++m) {
      const Match& match = matches[m];
      if (match.query < 0 || static_cast<std::size_t>(match.query) >= a.size() || match.train < 0 ||
          static_cast<std::size_t>(match.train) >= b.size())
        throw Error(ErrorKind::invalid_argument,
                    "TwoView::estimate: match " + std::to_string(m) + " (" +
                        std::to_string(match.query) + " -> " + std::to_string(match.train) +
                        ") is out of range for " + std::to_string(a.size()) + " and " +
                        std::to_string(b.size()) + " features");
      const Vector2& pa = a.undistorted[static_cast<std::size_t>(match.query)];
      const Vector2& pb = b.undistorted[static_cast<std::size_t>(match.train)];
      if (!pa.allFinite() || !pb.allFinite())
        throw Error(ErrorKind::invalid_argument,
                    "TwoView::estimate: match " + std::to_string(m) + " has a non-finite coordinate");
    }
  }

  // The decomposition E = [t]×·R (Hartley & Zisserman 9.6.2): R = U·W·Vᵀ or U·Wᵀ·Vᵀ (into
  // `r_twisted`), t = ±u₃; the four (R, t) share every match's epipolar error.
  static void essential_pose(const Matrix3& e, Matrix3& r, Vector3& t, Matrix3* r_twisted = nullptr) {
    Eigen::JacobiSVD<Matrix3> svd(e, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Matrix3 u = svd.matrixU(), v = svd.matrixV();
    if (u.determinant() < 0) u = -u;
    if (v.determinant() < 0) v = -v;
    Matrix3 w;
    w << 0, -1, 0, 1, 0, 0, 0, 0, 1;
    r = u * w * v.transpose();
    if (r_twisted != nullptr) *r_twisted = u * w.transpose() * v.transpose();
    t = u.col(2);
  }

  // Hartley normalization: centroid to the origin, mean distance √2.
  static Matrix3 normalizer(const std::vector<Vector2>& points) {
    Vector2 mean = Vector2::Zero();
    for (const Vector2& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    double spread = 0.0;
    for (const Vector2& p : points) spread += (p - mean).norm();
    spread /= static_cast<double>(points.size());
    const double s = spread > 1e-12 ? std::sqrt(2.0) / spread : 1.0;
    Matrix3 t;
    t << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
    return t;
  }

  void load(const Features& a, const Features& b, std::span<const Match> matches) {
    const std::size_t n = matches.size();
    pa_.resize(n);
    pb_.resize(n);
    ra_.resize(n);
    rb_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      pa_[i] = a.undistorted[static_cast<std::size_t>(matches[i].query)];
      pb_[i] = b.undistorted[static_cast<std::size_t>(matches[i].train)];
      ra_[i] = a.normalized[static_cast<std::size_t>(matches[i].query)];
      rb_[i] = b.normalized[static_cast<std::size_t>(matches[i].train)];
    }
    ta_ = normalizer(pa_);
    tb_ = normalizer(pb_);
    qa_.resize(n);
    qb_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      qa_[i] = (ta_ * pa_[i].homogeneous()).hnormalized();
      qb_[i] = (tb_ * pb_[i].homogeneous()).hnormalized();
    }
  }

  using Matrix9 = Eigen::Matrix<double, 9, 9>;
  using Vector9 = Eigen::Matrix<double, 9, 1>;

  static Vector9 null_vector(const Matrix9& ata) {
    return symmetric_eigen<9>(ata).vectors.col(0);
  }

  using MinimalSystem = std::array<Vector9, 8>;

  // Null vector of a minimal sample's 8×9 system (the eight F rows, or two H rows for each of
  // four matches) by Gaussian elimination with full pivoting: about 1 µs, where the eigen
  // decomposition of AᵀA that more rows need takes over 10 µs, and RANSAC fits a minimal sample
  // up to max_iterations times per model. False when the sample is degenerate (rank < 8).
  static bool minimal_null_vector(MinimalSystem a, Vector9& v) {
    std::array<int, 9> col{0, 1, 2, 3, 4, 5, 6, 7, 8};
    double scale = 0.0;
    for (const Vector9& row : a) scale = std::max(scale, row.cwiseAbs().maxCoeff());
    if (!(scale > 0.0) || !std::isfinite(scale)) return false;
    for (int k = 0; k < 8; ++k) {
      int pivot_row = k, pivot_col = k;
      double best = 0.0;
      for (int r = k; r < 8; ++r)
        for (int c = k; c < 9; ++c)
          if (const double m = std::abs(a[r](col[c])); m > best) {
            best = m;
            pivot_row = r;
            pivot_col = c;
          }
      if (!(best > 1e-12 * scale)) return false;
      std::swap(a[k], a[pivot_row]);
      std::swap(col[k], col[pivot_col]);
      const double pivot = a[k](col[k]);
      for (int r = k + 1; r < 8; ++r) {
        const double factor = a[r](col[k]) / pivot;
        if (factor == 0.0) continue;
        for (int c = k; c < 9; ++c) a[r](col[c]) -= factor * a[k](col[c]);
      }
    }
    // Upper triangular in the permuted columns; the last one is free (set to 1).
    v.setZero();
    v(col[8]) = 1.0;
    for (int k = 7; k >= 0; --k) {
      double sum = 0.0;
      for (int c = k + 1; c < 9; ++c) sum += a[k](col[c]) * v(col[c]);
      v(col[k]) = -sum / a[k](col[k]);
    }
    const double norm = v.norm();
    if (!(norm > 0.0) || !std::isfinite(norm)) return false;
    v /= norm;
    return true;
  }

  // The rows of A·v = 0 for F or H: a minimal sample (exactly 8 rows) keeps them for
  // elimination; a refit on more matches accumulates AᵀA for its smallest eigenvector.
  class NullSpaceRows {
   public:
    explicit NullSpaceRows(bool minimal) : minimal_(minimal) {}

    void add(const Vector9& row) {
      if (minimal_)
        rows_[count_++] = row;
      else
        ata_.selfadjointView<Eigen::Lower>().rankUpdate(row);
    }

    bool solve(Vector9& v) {
      if (minimal_) return count_ == rows_.size() && minimal_null_vector(rows_, v);
      ata_ = ata_.selfadjointView<Eigen::Lower>();
      v = null_vector(ata_);
      return true;
    }

   private:
    bool minimal_;
    MinimalSystem rows_;
    std::size_t count_ = 0;
    Matrix9 ata_ = Matrix9::Zero();
  };

  // F with x_aᵀ·F·x_b = 0 from the matches in `idx` (≥ 8), in pixels.
  template <class Indices>
  bool fit_f(const Indices& idx, Matrix3& f) const {
    NullSpaceRows rows(idx.size() == 8);
    for (int i : idx) {
      const Vector2& a = qa_[static_cast<std::size_t>(i)];
      const Vector2& b = qb_[static_cast<std::size_t>(i)];
      Vector9 row;
      row << a.x() * b.x(), a.x() * b.y(), a.x(), a.y() * b.x(), a.y() * b.y(), a.y(), b.x(), b.y(), 1.0;
      rows.add(row);
    }
    Vector9 v;
    if (!rows.solve(v)) return false;
    Matrix3 fn;
    fn << v(0), v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8);
    Eigen::JacobiSVD<Matrix3> svd(fn, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Vector3 s = svd.singularValues();
    s(2) = 0.0;
    fn = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
    f = ta_.transpose() * fn * tb_;
    if (!f.allFinite() || !(f.norm() > 0.0)) return false;
    if (options_.essential) {
      // The nearest essential matrix (singular values 1, 1, 0): the camera is calibrated, and
      // on scenes close to a plane the 7-dof F fits the inliers with a wrong epipole.
      Eigen::JacobiSVD<Matrix3> esvd(k_.transpose() * f * k_, Eigen::ComputeFullU | Eigen::ComputeFullV);
      f = k_inv_.transpose() * esvd.matrixU() * Vector3(1.0, 1.0, 0.0).asDiagonal() *
          esvd.matrixV().transpose() * k_inv_;
      if (!f.allFinite()) return false;
    }
    return true;
  }

  // H with x_a ~ H·x_b from the matches in `idx` (≥ 4), in pixels.
  template <class Indices>
  bool fit_h(const Indices& idx, Matrix3& h) const {
    NullSpaceRows rows(idx.size() == 4);
    for (int i : idx) {
      const Vector2& a = qa_[static_cast<std::size_t>(i)];
      const Vector2& b = qb_[static_cast<std::size_t>(i)];
      Vector9 r1, r2;
      r1 << 0, 0, 0, -b.x(), -b.y(), -1, a.y() * b.x(), a.y() * b.y(), a.y();
      r2 << b.x(), b.y(), 1, 0, 0, 0, -a.x() * b.x(), -a.x() * b.y(), -a.x();
      rows.add(r1);
      rows.add(r2);
    }
    Vector9 v;
    if (!rows.solve(v)) return false;
    Matrix3 hn;
    hn << v(0), v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8);
    h = ta_.inverse() * hn * tb_;
    if (!h.allFinite() || std::abs(h.determinant()) < 1e-12 * std::pow(h.norm(), 3)) return false;
    h /= h.norm();
    return true;
  }

  // ORB-SLAM-style scores: Σ (χ²_score − χ²) over matches within χ²_inlier in both images.
  double score_f(const Matrix3& f, std::vector<char>& inliers) const {
    const double inv_var = 1.0 / (options_.sigma_px * options_.sigma_px);
    double score = 0.0;
    inliers.resize(pa_.size());
    for (std::size_t i = 0; i < pa_.size(); ++i) {
      const Vector3 a = pa_[i].homogeneous(), b = pb_[i].homogeneous();
      const Vector3 la = f * b, lb = f.transpose() * a;
      const double e = a.dot(la);
      const double chi_a = e * e / (la.head<2>().squaredNorm() + 1e-300) * inv_var;
      const double chi_b = e * e / (lb.head<2>().squaredNorm() + 1e-300) * inv_var;
      const bool in = chi_a < kChiLine && chi_b < kChiLine;
      inliers[i] = in;
      if (in) score += 2.0 * kChiScore - chi_a - chi_b;
    }
    return score;
  }

  double score_h(const Matrix3& h, std::vector<char>& inliers) const {
    const double inv_var = 1.0 / (options_.sigma_px * options_.sigma_px);
    const Matrix3 h_inv = h.inverse();
    double score = 0.0;
    inliers.resize(pa_.size());
    for (std::size_t i = 0; i < pa_.size(); ++i) {
      const Vector3 ta = h * pb_[i].homogeneous(), tb = h_inv * pa_[i].homogeneous();
      const double chi_a = (ta.hnormalized() - pa_[i]).squaredNorm() * inv_var;
      const double chi_b = (tb.hnormalized() - pb_[i]).squaredNorm() * inv_var;
      const bool in = ta.z() != 0.0 && tb.z() != 0.0 && chi_a < kChiScore && chi_b < kChiScore;
      inliers[i] = in;
      if (in) score += 2.0 * kChiScore - chi_a - chi_b;
    }
    return score;
  }

  static int iterations_needed(int inliers, int n, int sample, double confidence, int cap) {
    const double w = static_cast<double>(inliers) / n;
    const double all_inlier = std::pow(w, sample);
    if (all_inlier >= 1.0 - 1e-12) return 1;
    if (all_inlier <= 1e-12) return cap;
    const double k = std::log(1.0 - confidence) / std::log(1.0 - all_inlier);
    return static_cast<int>(std::min<double>(cap, std::ceil(k)));
  }

  // RANSAC for F and H side by side on the same seeded samples.
  void race(TwoViewResult& result) {
    const int n = static_cast<int>(pa_.size());
    std::mt19937_64 rng(options_.seed);
    pool_.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) pool_[static_cast<std::size_t>(i)] = i;
    f_found_ = h_found_ = false;
    double best_sf = 0.0, best_sh = 0.0;
    int f_count = 0, h_count = 0;
    int f_needed = options_.max_iterations, h_needed = options_.max_iterations;
    for (int it = 0; it < options_.max_iterations && (it < f_needed || it < h_needed); ++it) {
      for (int k = 0; k < 8; ++k) {
        const int j = k + static_cast<int>(rng() % static_cast<std::uint64_t>(n - k));
        std::swap(pool_[static_cast<std::size_t>(k)], pool_[static_cast<std::size_t>(j)]);
      }
      const std::span<const int> sample(pool_.data(), 8);
      Matrix3 model;
      if (it < f_needed && fit_f(sample, model)) {
        const double s = score_f(model, scratch_);
        if (s > best_sf) {
          best_sf = s;
          f_ = model;
          f_found_ = true;
          f_inliers_.swap(scratch_);
          sf_ = best_sf;
          refit_f();  // local optimization (Chum et al. 2003): minimal samples are noisy
          best_sf = sf_;
          f_count = static_cast<int>(std::count(f_inliers_.begin(), f_inliers_.end(), 1));
          f_needed = iterations_needed(f_count, n, 8, options_.confidence, options_.max_iterations);
        }
      }
      if (it < h_needed && fit_h(sample.first(4), model)) {
        const double s = score_h(model, scratch_);
        if (s > best_sh) {
          best_sh = s;
          h_ = model;
          h_found_ = true;
          h_inliers_.swap(scratch_);
          sh_ = best_sh;
          refit_h();
          best_sh = sh_;
          h_count = static_cast<int>(std::count(h_inliers_.begin(), h_inliers_.end(), 1));
          h_needed = iterations_needed(h_count, n, 4, options_.confidence, options_.max_iterations);
        }
      }
    }
    sf_ = best_sf;
    sh_ = best_sh;
    result.fundamental_inliers = f_count;
    result.homography_inliers = h_count;
    result.homography_ratio = best_sf + best_sh > 0.0 ? best_sh / (best_sf + best_sh) : 0.0;
  }

  // Least squares on the inliers, repeated while the score grows.
  void refit_f() {
    for (int round = 0; round < 10; ++round) {
      indices_.clear();
      for (std::size_t i = 0; i < f_inliers_.size(); ++i)
        if (f_inliers_[i]) indices_.push_back(static_cast<int>(i));
      Matrix3 model;
      if (indices_.size() < 8) return;
      if (options_.essential) {
        // Least squares in the 5 dof of (R, t): Levenberg–Marquardt on the Sampson error,
        // from any of the essential matrix's four (R, t) (they share the error).
        Matrix3 r;
        Vector3 t;
        essential_pose(k_.transpose() * f_ * k_, r, t);
        polish(r, t, indices_);
        model = k_inv_.transpose() * SO3::hat(t) * r * k_inv_;
        if (!model.allFinite()) return;
      } else if (!fit_f(indices_, model)) {
        return;
      }
      const double s = score_f(model, scratch_);
      if (s <= sf_) return;
      sf_ = s;
      f_ = model;
      f_inliers_.swap(scratch_);
    }
  }

  void refit_h() {
    for (int round = 0; round < 10; ++round) {
      indices_.clear();
      for (std::size_t i = 0; i < h_inliers_.size(); ++i)
        if (h_inliers_[i]) indices_.push_back(static_cast<int>(i));
      Matrix3 model;
      if (indices_.size() < 4 || !fit_h(indices_, model)) return;
      const double s = score_h(model, scratch_);
      if (s <= sh_) return;
      sh_ = s;
      h_ = model;
      h_inliers_.swap(scratch_);
    }
  }

  // Linear triangulation in frame a from normalized coordinates; p_a = R·p_b + t.
  static Vector3 triangulate(const Vector2& xa, const Vector2& xb, const Matrix3& r_ba,
                             const Vector3& t_ba) {
    // Rows of the DLT system for [I | 0] (view a) and [R_ba | t_ba] (view b).
    Eigen::Matrix<double, 4, 3> m;
    Eigen::Matrix<double, 4, 1> rhs;
    m.row(0) << -1.0, 0.0, xa.x();
    m.row(1) << 0.0, -1.0, xa.y();
    rhs(0) = 0.0;
    rhs(1) = 0.0;
    m.row(2) = xb.x() * r_ba.row(2) - r_ba.row(0);
    m.row(3) = xb.y() * r_ba.row(2) - r_ba.row(1);
    rhs(2) = -(xb.x() * t_ba.z() - t_ba.x());
    rhs(3) = -(xb.y() * t_ba.z() - t_ba.y());
    const Matrix3 normal = m.transpose() * m;
    return SmallCholesky<3>(normal).solve(m.transpose() * rhs);
  }

  // Good points of (R, t) among `inliers` (as ORB-SLAM's CheckRT): finite, in front of both
  // views, reprojection error within 2σ in both. Optionally the
  // median parallax (degrees) and, into `out`, the points.
  int check_pose(const Matrix3& r, const Vector3& t, const std::vector<int>& inliers,
                 double* median_parallax, RelativePose* out = nullptr) {
    const Matrix3 r_ba = r.transpose();
    const Vector3 t_ba = -(r_ba * t);
    const double th2 = 4.0 * options_.sigma_px * options_.sigma_px;
    const double fx2 = focal_x_ * focal_x_, fy2 = focal_y_ * focal_y_;
    parallax_cos_.clear();
    if (out != nullptr) {
      out->points.clear();
      out->point_match.clear();
    }
    int good = 0;
    for (int i : inliers) {
      const Vector2& xa = ra_[static_cast<std::size_t>(i)];
      const Vector2& xb = rb_[static_cast<std::size_t>(i)];
      const Vector3 pa = triangulate(xa, xb, r_ba, t_ba);
      if (!pa.allFinite()) continue;
      const Vector3 pb = r_ba * pa + t_ba;
      const Vector3 ray_b = pa - t;
      const double cos_parallax = pa.dot(ray_b) / (pa.norm() * ray_b.norm() + 1e-300);
      if (pa.z() <= 0.0 || pb.z() <= 0.0) continue;
      const Vector2 ea = pa.hnormalized() - xa, eb = pb.hnormalized() - xb;
      if (fx2 * ea.x() * ea.x() + fy2 * ea.y() * ea.y() > th2) continue;
      if (fx2 * eb.x() * eb.x() + fy2 * eb.y() * eb.y() > th2) continue;
      ++good;
      parallax_cos_.push_back(cos_parallax);
      if (out != nullptr) {
        out->points.push_back(pa);
        out->point_match.push_back(i);
      }
    }
    if (median_parallax != nullptr) {
      *median_parallax = 0.0;
      if (!parallax_cos_.empty()) {
        const auto mid = parallax_cos_.begin() + static_cast<std::ptrdiff_t>(parallax_cos_.size() / 2);
        std::nth_element(parallax_cos_.begin(), mid, parallax_cos_.end());
        *median_parallax = std::acos(std::clamp(*mid, -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
      }
    }
    return good;
  }

  // Sampson error of x_aᵀ·E·x_b in normalized coordinates.
  double sampson(const Matrix3& e, int i) const {
    const Vector3 a = ra_[static_cast<std::size_t>(i)].homogeneous();
    const Vector3 b = rb_[static_cast<std::size_t>(i)].homogeneous();
    const Vector3 eb = e * b, ea = e.transpose() * a;
    const double num = a.dot(eb);
    const double den = eb.head<2>().squaredNorm() + ea.head<2>().squaredNorm();
    return num / std::sqrt(den + 1e-300);
  }

  using Vector5 = Eigen::Matrix<double, 5, 1>;
  using Matrix5 = Eigen::Matrix<double, 5, 5>;

  // Tangent basis of the unit sphere at `dir`: the two directions a unit translation can move.
  static void sphere_basis(const Vector3& dir, Vector3& b1, Vector3& b2) {
    b1 = (std::abs(dir.x()) < 0.9 ? Vector3::UnitX() : Vector3::UnitY()).cross(dir).normalized();
    b2 = dir.cross(b1);
  }

  // (R, t) moved by d = [δω; δt in the sphere's basis b1, b2].
  static void apply_step(const Matrix3& r, const Vector3& t, const Vector5& d, const Vector3& b1,
                         const Vector3& b2, Matrix3& r_out, Vector3& t_out) {
    r_out = r * SO3::exp(d.head<3>()).matrix();
    t_out = (t + d(3) * b1 + d(4) * b2).normalized();
  }

  // JᵀJ and Jᵀr of the Sampson residuals of `inliers` at (R, t), by central differences.
  void normal_equations(const Matrix3& r, const Vector3& t, const std::vector<int>& inliers,
                        const Vector3& b1, const Vector3& b2, Matrix5& jtj, Vector5& jtr) const {
    constexpr double h = 1e-7;
    std::array<Matrix3, 5> e_plus, e_minus;
    for (int k = 0; k < 5; ++k) {
      Vector5 d = Vector5::Zero();
      Matrix3 rr;
      Vector3 tt;
      d(k) = h;
      apply_step(r, t, d, b1, b2, rr, tt);
      e_plus[static_cast<std::size_t>(k)] = SO3::hat(tt) * rr;
      d(k) = -h;
      apply_step(r, t, d, b1, b2, rr, tt);
      e_minus[static_cast<std::size_t>(k)] = SO3::hat(tt) * rr;
    }
    const Matrix3 e0 = SO3::hat(t) * r;
    jtj.setZero();
    jtr.setZero();
    for (int i : inliers) {
      Vector5 j;
      for (int k = 0; k < 5; ++k)
        j(k) = (sampson(e_plus[static_cast<std::size_t>(k)], i) -
                sampson(e_minus[static_cast<std::size_t>(k)], i)) / (2.0 * h);
      jtj.selfadjointView<Eigen::Lower>().rankUpdate(j);
      jtr += j * sampson(e0, i);
    }
    jtj = jtj.selfadjointView<Eigen::Lower>();
  }

  // Levenberg–Marquardt on (R·Exp(δω), t on the unit sphere) minimizing Σ Sampson².
  void polish(Matrix3& r, Vector3& t, const std::vector<int>& inliers) {
    auto cost_of = [&](const Matrix3& rr, const Vector3& tt) {
      const Matrix3 e = SO3::hat(tt) * rr;
      double c = 0.0;
      for (int i : inliers) c += std::pow(sampson(e, i), 2);
      return c;
    };
    double lambda = 1e-4;
    double cost = cost_of(r, t);
    for (int iteration = 0; iteration < 8; ++iteration) {
      Vector3 b1, b2;
      sphere_basis(t, b1, b2);
      Matrix5 jtj;
      Vector5 jtr;
      normal_equations(r, t, inliers, b1, b2, jtj, jtr);
      bool improved = false;
      for (int attempt = 0; attempt < 5 && !improved; ++attempt) {
        Matrix5 damped = jtj;
        damped.diagonal() *= 1.0 + lambda;
        const Vector5 step = -SmallCholesky<5>(damped).solve(jtr);
        if (!step.allFinite()) return;
        Matrix3 rr;
        Vector3 tt;
        apply_step(r, t, step, b1, b2, rr, tt);
        const double c = cost_of(rr, tt);
        if (c < cost) {
          const bool converged = cost - c < 1e-10 * cost;
          r = SO3::from_matrix(rr).matrix();
          t = tt;
          cost = c;
          lambda = std::max(1e-8, lambda * 0.1);
          improved = true;
          if (converged) return;
        } else {
          lambda *= 10.0;
        }
      }
      if (!improved) return;
    }
  }

  // First-order standard deviations (degrees) of the rotation and of the translation direction
  // of (R, t) given the Sampson residuals of `inliers` with `sigma_px` noise: Σ = σ²·(JᵀJ)⁻¹,
  // the largest eigenvalue of each block. A rotation that trades against the translation
  // (few points, little depth range: the bas-relief ambiguity) shows up here.
  void pose_sigma(const Matrix3& r, const Vector3& t, const std::vector<int>& inliers,
                  double& rotation_deg, double& direction_deg) const {
    Vector3 b1, b2;
    sphere_basis(t, b1, b2);
    Matrix5 jtj;
    Vector5 jtr;
    normal_equations(r, t, inliers, b1, b2, jtj, jtr);
    const double sigma = options_.sigma_px / (0.5 * (focal_x_ + focal_y_));
    rotation_deg = direction_deg = std::numeric_limits<double>::infinity();
    const SmallCholesky<5> cholesky(jtj);
    if (!cholesky.positive_definite()) return;
    const Matrix5 covariance = cholesky.inverse() * sigma * sigma;
    if (!covariance.allFinite()) return;
    constexpr double deg = 180.0 / 3.14159265358979323846;
    const Matrix3 rotation_block = covariance.topLeftCorner<3, 3>();
    const Eigen::Matrix2d direction_block = covariance.bottomRightCorner<2, 2>();
    rotation_deg = std::sqrt(std::max(0.0, symmetric_eigen<3>(rotation_block).values(2))) * deg;
    direction_deg = std::sqrt(std::max(0.0, symmetric_eigen<2>(direction_block).values(1))) * deg;
  }

  // Both transfers within 3σ: rotation_error2 is a quarter of their squares' sum.
  static constexpr double kRotationGate = 4.5;

  // Pure rotation: x_a ~ R_ab·x_b for every inlier. R is fitted to the inliers' bearing
  // vectors (Kabsch), then again to those it transfers within 3σ.
  TwoViewResult& rotation_only(TwoViewResult& result) {
    RelativePose& rel = result.relative;
    const Matrix3 r = fit_rotation(rel.inliers);
    const SO3 rotation = SO3::from_matrix(r);
    const double angle_deg = rotation.log().norm() * 180.0 / 3.14159265358979323846;
    if (angle_deg < options_.min_rotation_deg) return no_parallax(result);
    rel.pose = SE3(rotation, Vector3::Zero());
    rel.rotation_only = true;
    rel.median_parallax_deg = 0.0;
    rel.rotation_sigma_deg = 0.0;
    rel.direction_sigma_deg = 0.0;
    rel.points.clear();
    rel.point_match.clear();
    result.ok = true;
    result.reason = TwoViewFailure::none;
    return result;
  }

  // No translation this pair can show: the pose is the turn that best explains the inliers,
  // with the count it explains, and the caller decides whether that is enough to use it.
  TwoViewResult& with_turn(TwoViewResult& result, TwoViewFailure reason) const {
    RelativePose& rel = result.relative;
    rel.pose = SE3();
    rel.rotation_inliers = 0;
    rel.points.clear();
    rel.point_match.clear();
    if (rel.inliers.size() >= 3) {
      const Matrix3 r = fit_rotation(rel.inliers);
      const double gate = kRotationGate * options_.sigma_px * options_.sigma_px;
      for (int i : rel.inliers) rel.rotation_inliers += rotation_error2(r, i) <= gate ? 1 : 0;
      rel.pose = SE3(SO3::from_matrix(r), Vector3::Zero());
    }
    return fail(result, reason);
  }

  TwoViewResult& no_parallax(TwoViewResult& result) const {
    return with_turn(result, TwoViewFailure::no_parallax);
  }

  static Matrix3 kabsch(const Matrix3& correlation) {
    Eigen::JacobiSVD<Matrix3> svd(correlation, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Matrix3 d = Matrix3::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1.0;
    return svd.matrixU() * d * svd.matrixV().transpose();
  }

  // Squared transfer error of match i under a pure rotation R_ab, both ways, in pixels², over
  // four: about the squared distance of the match to the rotation's manifold in R⁴.
  double rotation_error2(const Matrix3& r, int i) const {
    const auto k = static_cast<std::size_t>(i);
    const Vector3 b_in_a = r * rb_[k].homogeneous();
    const Vector3 a_in_b = r.transpose() * ra_[k].homogeneous();
    if (!(b_in_a.z() > 0.0) || !(a_in_b.z() > 0.0)) return std::numeric_limits<double>::infinity();
    const Vector2 ea = b_in_a.hnormalized() - ra_[k], eb = a_in_b.hnormalized() - rb_[k];
    const double fx2 = focal_x_ * focal_x_, fy2 = focal_y_ * focal_y_;
    return 0.25 * (fx2 * (ea.x() * ea.x() + eb.x() * eb.x()) + fy2 * (ea.y() * ea.y() + eb.y() * eb.y()));
  }

  Matrix3 fit_rotation(const std::vector<int>& inliers) const {
    auto fit = [&](auto&& keep) {
      Matrix3 correlation = Matrix3::Zero();
      for (int i : inliers) {
        if (!keep(i)) continue;
        const auto k = static_cast<std::size_t>(i);
        correlation += ra_[k].homogeneous().normalized() * rb_[k].homogeneous().normalized().transpose();
      }
      return kabsch(correlation);
    };
    Matrix3 r = fit([](int) { return true; });
    const double gate = kRotationGate * options_.sigma_px * options_.sigma_px;
    for (int round = 0; round < 2; ++round)
      r = fit([&](int i) { return rotation_error2(r, i) <= gate; });
    return r;
  }

  // GRIC (r = 4 dimensions of a match, λ1 = ln r, λ2 = ln(r·n), λ3 = 2) of the pure rotation
  // (manifold dimension 2, 3 parameters) against the general motion (R, t) (dimension 3,
  // 5 parameters), over the chosen model's inliers.
  bool rotation_preferred(const Matrix3& r, const Vector3& t, const std::vector<int>& inliers) const {
    if (inliers.size() < 8) return false;
    const Matrix3 rotation = fit_rotation(inliers);
    const Matrix3 e = SO3::hat(t) * r;
    const double sigma2 = options_.sigma_px * options_.sigma_px;
    const double focal2 = focal_x_ * focal_y_;
    const double n = static_cast<double>(inliers.size());
    const double lambda1 = std::log(4.0), lambda2 = std::log(4.0 * n), lambda3 = 2.0;
    double rotation_cost = lambda1 * 2.0 * n + lambda2 * 3.0;
    double general_cost = lambda1 * 3.0 * n + lambda2 * 5.0;
    // GRIC compares the two models; a chance consensus (a wrong F on low texture) is explained
    // by neither, so the rotation must also transfer most inliers within 3σ (its fitting gate).
    int explained = 0;
    for (int i : inliers) {
      const double error2 = rotation_error2(rotation, i);
      explained += error2 <= kRotationGate * sigma2 ? 1 : 0;
      rotation_cost += std::min(error2 / sigma2, lambda3 * 2.0);
      const double s = sampson(e, i);
      general_cost += std::min(focal2 * s * s / sigma2, lambda3 * 1.0);
    }
    return explained >= std::max(options_.min_inliers, static_cast<int>(options_.min_good_ratio * n)) &&
           rotation_cost < general_cost;
  }

  static constexpr double kChiLine = 3.841;   // χ²(1 dof) at 95%: point to epipolar line
  static constexpr double kChiScore = 5.991;  // χ²(2 dof) at 95%: point to point

  Options options_;
  double focal_x_ = 1.0, focal_y_ = 1.0;
  Matrix3 k_ = Matrix3::Identity(), k_inv_ = Matrix3::Identity();
  // Scratch, reused across calls.
  std::vector<Vector2> pa_, pb_, qa_, qb_, ra_, rb_;
  Matrix3 ta_ = Matrix3::Identity(), tb_ = Matrix3::Identity();
  std::vector<int> pool_, indices_, all_, good_;
  std::vector<char> f_inliers_, h_inliers_, scratch_;
  std::vector<double> parallax_cos_;
  std::vector<Candidate> candidates_;
  Matrix3 f_ = Matrix3::Zero(), h_ = Matrix3::Identity();
  bool f_found_ = false, h_found_ = false;
  double sf_ = 0.0, sh_ = 0.0;
};

}  // namespace subslam

