// Timestamp association, Umeyama alignment, ATE, orientation error and the trajectory report.
#include <doctest/doctest.h>

#include <limits>
#include <numbers>
#include <random>

#include "io/test_files.hpp"
#include "subslam/eval/ate.hpp"
#include "subslam/eval/orientation.hpp"
#include "subslam/eval/rpe.hpp"
#include "subslam/eval/statistics.hpp"
#include "subslam/eval/trajectory_report.hpp"
#include "subslam/io/trajectory.hpp"
#include "support/data.hpp"

using namespace subslam;

namespace {

std::vector<StampedPose> transformed(const std::vector<StampedPose>& in, double scale, const SE3& t) {
  Alignment a;
  a.scale = scale;
  a.transform = t;
  return apply_alignment(in, a);
}

SE3 some_transform() {
  Vector6 xi;
  xi << 3.0, -1.0, 0.5, 0.4, -1.2, 2.5;
  return SE3::exp(xi);
}

}  // namespace

TEST_CASE("associate: nearest pairs within max_dt, each pose used once") {
  const std::vector<double> est{0.0, 0.1, 0.2, 0.3, 0.5};
  const std::vector<double> gt{0.005, 0.095, 0.1, 0.21, 0.45, 0.52};
  const auto m = associate_timestamps(est, gt, 0.02);
  REQUIRE(m.size() == 4);
  CHECK(m[0].estimate == 0);
  CHECK(m[0].ground_truth == 0);
  CHECK(m[1].estimate == 1);
  CHECK(m[1].ground_truth == 2);  // 0.1 is exact, 0.095 loses
  CHECK(m[2].ground_truth == 3);
  CHECK(m[3].estimate == 4);
  CHECK(m[3].ground_truth == 5);
  CHECK(m[3].dt == doctest::Approx(0.02));
  // Two estimates competing for one ground-truth pose: the closer one wins.
  const auto c = associate_timestamps(std::vector<double>{1.0, 1.01}, std::vector<double>{1.009}, 0.05);
  REQUIRE(c.size() == 1);
  CHECK(c[0].estimate == 1);
  CHECK(associate_timestamps(std::vector<double>{}, gt, 0.1).empty());
  CHECK_THROWS_AS((void)associate_timestamps(est, gt, -1.0), Error);
  CHECK_THROWS_AS((void)associate_timestamps(std::vector<double>{0.2, 0.1}, gt, 0.1), Error);
}

TEST_CASE("Umeyama recovers a known Sim(3) to 1e-9") {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 2.0);
  std::vector<Vector3> src(40), dst(40);
  const SE3 t = some_transform();
  const double scale = 0.37;
  for (std::size_t i = 0; i < src.size(); ++i) {
    src[i] = Vector3(n(rng), n(rng), n(rng));
    dst[i] = scale * (t.so3() * src[i]) + t.translation();
  }
  const Alignment a = align_umeyama(src, dst, true);
  CHECK(std::abs(a.scale - scale) < 1e-9);
  CHECK((a.transform.rotation_matrix() - t.rotation_matrix()).norm() < 1e-9);
  CHECK((a.transform.translation() - t.translation()).norm() < 1e-9);
  for (std::size_t i = 0; i < src.size(); ++i) CHECK((a.apply(src[i]) - dst[i]).norm() < 1e-9);

  // SE(3) on a rigid copy; a reflected copy still gives a proper rotation.
  for (std::size_t i = 0; i < src.size(); ++i) dst[i] = t * src[i];
  const Alignment r = align_umeyama(src, dst, false);
  CHECK(r.scale == 1.0);
  CHECK((r.transform.rotation_matrix() - t.rotation_matrix()).norm() < 1e-9);
  for (Vector3& p : dst) p.x() = -p.x();
  CHECK(align_umeyama(src, dst, true).transform.rotation_matrix().determinant() == doctest::Approx(1.0));

  // Three points suffice; fewer, mismatched, coincident or NaN points do not.
  const std::vector<Vector3> three{Vector3(0, 0, 0), Vector3(1, 0, 0), Vector3(0, 1, 0)};
  std::vector<Vector3> three_dst;
  for (const Vector3& p : three) three_dst.push_back(2.0 * (t.so3() * p) + t.translation());
  CHECK(align_umeyama(three, three_dst, true).scale == doctest::Approx(2.0).epsilon(1e-12));
  CHECK_THROWS_AS((void)align_umeyama(std::span(three).first(2), std::span(three_dst).first(2), true), Error);
  CHECK_THROWS_AS((void)align_umeyama(three, std::span(three_dst).first(2), true), Error);
  const std::vector<Vector3> same(3, Vector3(1, 2, 3));
  CHECK_THROWS_WITH_AS((void)align_umeyama(same, three_dst, true), doctest::Contains("coincide"), Error);
  std::vector<Vector3> bad = three;
  bad[1].y() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS((void)align_umeyama(bad, three_dst, false), doctest::Contains("not finite"), Error);
}

TEST_CASE("ATE of a trajectory against its scaled and rotated copy is ~0") {
  const auto gt = test::helix_trajectory(200, 30.0, 100.0);
  const auto est = transformed(gt, 4.2, some_transform());
  const AteResult sim3 = compute_ate(est, gt, AlignmentKind::sim3);
  CHECK(sim3.count == 200);
  CHECK(sim3.rmse < 1e-9);
  CHECK(sim3.max < 1e-9);
  CHECK(sim3.alignment.scale == doctest::Approx(1.0 / 4.2).epsilon(1e-12));
  CHECK(sim3.ground_truth_length > 5.0);
  // SE(3) cannot undo the scale: a large error remains.
  CHECK(compute_ate(est, gt, AlignmentKind::se3).rmse > 0.5);
  CHECK(compute_ate(gt, gt, AlignmentKind::none).rmse == 0.0);
  auto broken = est;
  broken[17].pose.translation().y() = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS((void)compute_ate(broken, gt, AlignmentKind::none), doctest::Contains("pose 17"), Error);
}

TEST_CASE("ATE statistics on a known perturbation") {
  auto gt = test::helix_trajectory(100, 10.0);
  auto est = gt;
  // Offsets ±d along z alternating: a rigid alignment cannot remove them (mean zero, no rotation fits).
  const double d = 0.05;
  for (std::size_t i = 0; i < est.size(); ++i)
    est[i].pose.translation() += Vector3(0, 0, (i % 2 == 0) ? d : -d);
  const AteResult r = compute_ate(est, gt, AlignmentKind::none);
  CHECK(r.rmse == doctest::Approx(d));
  CHECK(r.mean == doctest::Approx(d));
  CHECK(r.median == doctest::Approx(d));
  CHECK(r.max == doctest::Approx(d));
  CHECK(compute_ate(est, gt, AlignmentKind::se3).rmse <= r.rmse + 1e-12);
  CHECK(r.relative_rmse() == doctest::Approx(d / r.ground_truth_length));

  // Estimate at another rate, shifted in time: association picks the near ones.
  std::vector<StampedPose> sparse;
  for (std::size_t i = 0; i < gt.size(); i += 3) sparse.push_back({gt[i].timestamp + 0.004, gt[i].pose});
  CHECK(compute_ate(sparse, gt, AlignmentKind::sim3, 0.01).count == sparse.size());
  CHECK_THROWS_WITH_AS((void)compute_ate(sparse, gt, AlignmentKind::sim3, 0.001),
                       doctest::Contains("have a ground-truth pose within max_dt"), Error);
  CHECK(parse_alignment_kind("se3") == AlignmentKind::se3);
  CHECK_THROWS_AS((void)parse_alignment_kind("sim(3)"), Error);
}

TEST_CASE("Run statistics") {
  CHECK(tracking_percentage(0, 0) == 0.0);
  CHECK(tracking_percentage(3, 4) == 75.0);
  const std::vector<int> submaps{0, 0, 1, -1, 1, 1, 2};
  CHECK(tracking_percentage(submaps, [](int s) { return s >= 0; }) == doctest::Approx(600.0 / 7.0));
  CHECK(distinct_count(submaps) == 3);
  CHECK(largest_group_fraction(submaps) == doctest::Approx(3.0 / 7.0));
  CHECK(largest_group_fraction(std::vector<int>{}) == 0.0);
}

TEST_CASE("Shared data: ATE of the KITTI ground truth against itself, moved") {
  if (auto p = test::shared_data("sequences/kitti_07_first160/poses/07.txt")) {
    const auto gt = read_kitti_trajectory(*p);
    const AteResult r = compute_ate(transformed(gt, 0.01, some_transform()), gt, AlignmentKind::sim3);
    CHECK(r.count == 160);
    CHECK(r.rmse < 1e-6);
    CHECK(r.ground_truth_length == doctest::Approx(91.0).epsilon(0.05));
  }
}

TEST_CASE("RPE: zero for a moved and scaled copy, the step error for a known drift") {
  const auto gt = test::helix_trajectory(100, 10.0);
  const auto est = transformed(gt, 3.0, some_transform());
  const RpeResult same = compute_rpe(est, gt, 1, 1.0 / 3.0);
  CHECK(same.count == 99);
  CHECK(same.translation_rmse < 1e-12);
  CHECK(same.rotation_rmse < 1e-9);
  // Every relative motion of the estimate gets an extra 1 cm along its own x: RPE = 1 cm.
  std::vector<StampedPose> drift = gt;
  for (std::size_t i = 1; i < drift.size(); ++i)
    drift[i].pose = drift[i - 1].pose * (gt[i - 1].pose.between(gt[i].pose) * SE3(SO3(), Vector3(0.01, 0, 0)));
  const RpeResult d = compute_rpe(drift, gt, 1);
  CHECK(d.translation_rmse == doctest::Approx(0.01));
  CHECK(d.rotation_rmse < 1e-12);
  CHECK(compute_rpe(drift, gt, 10).count == 90);
  CHECK_THROWS_AS((void)compute_rpe(drift, gt, 0), Error);
  CHECK_THROWS_AS((void)compute_rpe(drift, gt, 100), Error);
  CHECK_THROWS_AS((void)compute_rpe(drift, gt, 1, -1.0), Error);
}

TEST_CASE("A blown-up estimate: the alignment shrinks it, the collapse ratio says so") {
  const auto gt = test::helix_trajectory(200, 30.0);
  // Positions unrelated to the truth, 10 km across: the best Sim(3) shrinks them to a point.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-5000.0, 5000.0);
  auto est = gt;
  for (StampedPose& p : est) p.pose.translation() = Vector3(u(rng), u(rng), u(rng));
  const TrajectoryReport report = evaluate_trajectory(est, gt, AlignmentKind::sim3);
  const AteResult& ate = report.ate;
  CHECK(ate.alignment.scale < 1e-3);
  CHECK(ate.extent_ratio < 0.2);
  // Every pose at the truth's centroid scores the collapse baseline exactly.
  auto collapsed = gt;
  Vector3 centroid = Vector3::Zero();
  for (const StampedPose& p : gt) centroid += p.pose.translation();
  centroid /= static_cast<double>(gt.size());
  double sum_sq = 0.0;
  for (StampedPose& p : collapsed) {
    sum_sq += (p.pose.translation() - centroid).squaredNorm();
    p.pose.translation() = centroid;
  }
  CHECK(ate.collapse_rmse == doctest::Approx(std::sqrt(sum_sq / 200.0)).epsilon(1e-12));
  CHECK(compute_ate(collapsed, gt, AlignmentKind::none).rmse ==
        doctest::Approx(ate.collapse_rmse).epsilon(1e-12));
  CHECK(ate.collapse_ratio() > 0.9);
  CHECK(ate.collapse_ratio() <= 1.0 + 1e-12);
  REQUIRE(report.warning());
  CHECK(report.warning()->find("the alignment shrinks the estimate: it carries little information") !=
        std::string::npos);
  CHECK(report.json_fields().find("\"ate_collapse_ratio\":0.9") != std::string::npos);
}

TEST_CASE("A correct estimate, scaled and rotated: ratio ~0, scale the inverse, orientation ~0") {
  const auto gt = test::helix_trajectory(200, 30.0);
  const TrajectoryReport report =
      evaluate_trajectory(transformed(gt, 25.0, some_transform()), gt, AlignmentKind::sim3);
  CHECK(report.ate.collapse_ratio() < 1e-9);
  CHECK(report.ate.collapse_rmse > 0.5);
  CHECK(report.ate.alignment.scale == doctest::Approx(1.0 / 25.0).epsilon(1e-12));
  CHECK(report.ate.extent_ratio == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(report.orientation.rmse_deg < 1e-6);
  CHECK(report.orientation.count == 200);
  REQUIRE(report.rpe);
  CHECK(report.rpe->translation_rmse < 1e-9);
  CHECK(!report.warning());
  CHECK(report.components.empty());
  CHECK(report.json_fields().find("\"ate_scale\":0.04") != std::string::npos);
}

TEST_CASE("Orientation error: a constant world offset is aligned away, per-pose errors stay") {
  const auto gt = test::helix_trajectory(120, 10.0);
  const SO3 offset = SO3::exp(Vector3(0.3, -1.1, 0.7));
  // The estimate's world frame is rotated: R_est,i = Q·R_gt,i; the alignment is Q⁻¹.
  auto est = gt;
  for (StampedPose& p : est) p.pose = SE3(offset * p.pose.so3(), p.pose.translation());
  const auto matches = associate(est, gt, 0.02);
  const OrientationError rotated = compute_orientation_error(est, gt, matches);
  CHECK(rotated.rmse_deg < 1e-6);
  CHECK(rotated.alignment.between(offset.inverse()).log().norm() < 1e-9);

  // Each pose turned by ±5° about one world axis, alternately: the best alignment is the
  // identity (the two signs balance) and every pose keeps its 5°.
  const double angle = 5.0 * std::numbers::pi / 180.0;
  const Vector3 axis = Vector3(1.0, 2.0, -0.5).normalized();
  auto perturbed = est;
  for (std::size_t i = 0; i < perturbed.size(); ++i)
    perturbed[i].pose = SE3(SO3::exp((i % 2 == 0 ? angle : -angle) * axis) * est[i].pose.so3(),
                            est[i].pose.translation());
  const OrientationError e = compute_orientation_error(perturbed, gt, matches);
  CHECK(e.rmse_deg == doctest::Approx(5.0).epsilon(1e-9));
  CHECK(e.max_deg == doctest::Approx(5.0).epsilon(1e-9));
  CHECK(e.alignment.between(offset.inverse()).log().norm() < 1e-9);

  // A NaN orientation is an error that names the pose, not a crash or a silent identity.
  auto broken = gt;
  broken[42].pose = SE3(SO3::exp(Vector3(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0)),
                        broken[42].pose.translation());
  CHECK_THROWS_WITH_AS((void)compute_orientation_error(broken, gt, matches),
                       doctest::Contains("orientation is not finite (estimate pose 42)"), Error);
  CHECK_THROWS_WITH_AS((void)evaluate_trajectory(broken, gt, AlignmentKind::sim3),
                       doctest::Contains("estimate pose 42"), Error);
  CHECK_THROWS_AS((void)align_orientations(std::vector<SO3>{}, std::vector<SO3>{}), Error);
}

TEST_CASE("Components aligned on their own: two pieces, each offset differently") {
  const auto gt = test::helix_trajectory(202, 30.0);
  // First half scaled by 3 and moved one way, second half by 0.5 and moved another: each half
  // aligns exactly on its own, the whole does not.
  SE3 second = some_transform();
  second.translation() = Vector3(-40.0, 7.0, 2.0);
  const auto first_half = transformed(gt, 3.0, SE3(SO3::exp(Vector3(0.0, 0.0, 0.8)), Vector3(5.0, 0.0, 0.0)));
  const auto second_half = transformed(gt, 0.5, second);
  std::vector<StampedPose> est;
  std::vector<std::size_t> component_of;
  for (std::size_t i = 0; i < 200; ++i) {
    const bool first = i < 100;
    est.push_back(first ? first_half[i] : second_half[i]);
    component_of.push_back(first ? 4 : 9);
  }
  // Two poses of a third component: too few to align, left out.
  est.push_back({gt[200].timestamp, SE3()});
  est.push_back({gt[201].timestamp, SE3()});
  component_of.insert(component_of.end(), {11, 11});

  const TrajectoryReport report = evaluate_trajectory(est, gt, AlignmentKind::sim3, 0.02, component_of);
  CHECK(report.ate.rmse > 0.1);
  REQUIRE(report.components.size() == 2);
  CHECK(report.components[0].component == 4);
  CHECK(report.components[0].poses == 100);
  CHECK(report.components[0].ate.count == 100);
  CHECK(report.components[0].ate.rmse < 1e-9);
  CHECK(report.components[0].ate.alignment.scale == doctest::Approx(1.0 / 3.0).epsilon(1e-12));
  CHECK(report.components[1].component == 9);
  CHECK(report.components[1].ate.rmse < 1e-9);
  CHECK(report.components[1].ate.alignment.scale == doctest::Approx(2.0).epsilon(1e-12));
  CHECK(report.components[1].ate.collapse_ratio() < 1e-9);
  const std::string json = report.json_fields();
  CHECK(json.find(",\"components\":[{\"component\":4,\"poses\":100,\"ate_count\":100,") != std::string::npos);
  CHECK(json.find("{\"component\":9,") != std::string::npos);
  CHECK(json.find("\"component\":11") == std::string::npos);
  CHECK(report.summary().find("component 9: 100 poses") != std::string::npos);
  CHECK_THROWS_AS((void)compute_component_ates(est, std::span(component_of).first(3), gt, AlignmentKind::sim3),
                  Error);
}
