// Timestamp association, Umeyama alignment and ATE.
#include <doctest/doctest.h>

#include <limits>
#include <random>

#include "io/test_files.hpp"
#include "subslam/eval/ate.hpp"
#include "subslam/eval/rpe.hpp"
#include "subslam/eval/statistics.hpp"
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
