"""SE3, Camera, the evaluation, trajectory files, the plot and the sequence readers."""

import subprocess

import numpy as np
import pytest

import subslam
from conftest import REPO_DATA, tool

CABINET = REPO_DATA / "tum_fr3_cabinet_sub58"


def trajectory(n=50, seed=7):
    rng = np.random.default_rng(seed)
    rows = []
    pose = subslam.SE3()
    for i in range(n):
        pose = pose @ subslam.SE3.exp(np.concatenate([[0.1, 0.0, 0.02], rng.normal(0, 0.05, 3)]))
        rows.append([i * 0.1, *pose.translation, *pose.quaternion])
    return np.array(rows)


def moved(rows, transform, scale):
    out = rows.copy()
    for row in out:
        pose = subslam.SE3.from_quaternion(row[4:8], row[1:4] * scale)
        moved_pose = transform @ pose
        row[1:4], row[4:8] = moved_pose.translation, moved_pose.quaternion
    return out


def test_se3_group():
    xi = np.array([0.3, -0.1, 2.0, 0.2, -0.4, 0.1])
    a = subslam.SE3.exp(xi)
    assert np.allclose(a.log(), xi)
    assert np.allclose((a @ a.inverse()).matrix(), np.eye(4), atol=1e-12)
    b = subslam.SE3.exp(xi[::-1].copy())
    assert np.allclose((a @ b).matrix(), a.matrix() @ b.matrix())
    assert np.allclose(a.compose(b).matrix(), (a @ b).matrix())
    points = np.array([[1.0, 2, 3], [0, 0, 0]])
    assert np.allclose(a @ points, (a.matrix()[:3, :3] @ points.T).T + a.matrix()[:3, 3])
    assert np.allclose(subslam.SE3(a.matrix()).matrix(), a.matrix())
    assert np.allclose(np.asarray(a), a.matrix())
    with pytest.raises(ValueError, match="last row"):
        subslam.SE3(np.ones((4, 4)))
    with pytest.raises(ValueError, match="not finite"):
        subslam.SE3(np.full((4, 4), np.nan))


def test_camera(tmp_path):
    camera = subslam.Camera(400, 410, 320, 240, 640, 480, k1=-0.1, p2=0.001)
    assert camera.distortion == (-0.1, 0.0, 0.0, 0.001, 0.0)
    pixel = camera.project(np.array([0.1, -0.2, 2.0]))
    ray = camera.unproject(pixel)
    assert np.allclose(ray * 2.0, [0.1, -0.2, 2.0], atol=1e-9)
    assert camera.project(np.array([0.0, 0.0, -1.0])) is None
    camera.to_yaml(tmp_path / "camera.yaml", fps=20.0)
    again = subslam.Camera.from_yaml(tmp_path / "camera.yaml")
    assert np.array_equal(again.K, camera.K) and again.distortion == camera.distortion
    with pytest.raises(subslam.Error, match="positive"):
        subslam.Camera(-1, 400, 320, 240, 640, 480)


def test_ate_recovers_a_similarity_and_rpe_is_invariant():
    truth = trajectory()
    transform = subslam.SE3.exp(np.array([1.0, 2, 3, 0.3, 0.2, -0.5]))
    estimate = moved(truth, transform, 0.5)
    ate = subslam.compute_ate(estimate, truth, "sim3")
    assert ate.rmse < 1e-9 and ate.count == len(truth)
    assert ate.scale == pytest.approx(2.0)
    assert ate.collapse_ratio() < 1e-8
    report = subslam.evaluate_trajectory(estimate, truth)
    assert report.orientation.rmse_deg < 1e-6
    assert "ATE" in report.summary()
    rpe = subslam.compute_rpe(moved(truth, transform, 1.0), truth)
    assert rpe.translation_rmse < 1e-9 and rpe.rotation_rmse < 1e-9
    # A shrunken estimate aligned without scale does hardly better than one collapsed to a point.
    shrunk = moved(truth, subslam.SE3(), 0.01)
    assert subslam.compute_ate(shrunk, truth, "se3").collapse_ratio() == pytest.approx(1.0, abs=0.02)
    collapsed = truth.copy()
    collapsed[:, 1:4] = 0.0
    with pytest.raises(subslam.Error, match="coincide"):
        subslam.compute_ate(collapsed, truth)
    with pytest.raises(subslam.Error):
        subslam.compute_ate(truth[:, :7], truth)


def test_association():
    truth = trajectory(10)
    estimate = truth[::2].copy()
    estimate[:, 0] += 0.005
    index, dt = subslam.associate(estimate, truth, max_dt=0.01)
    assert np.array_equal(index, np.array([[i, 2 * i] for i in range(5)]))
    assert np.allclose(dt, 0.005)
    assert subslam.associate(estimate, truth, max_dt=0.001)[0].shape == (0, 2)


def test_trajectory_files_and_plot(tmp_path):
    rows = trajectory()
    subslam.write_tum_trajectory(tmp_path / "t.txt", rows)
    again = subslam.read_trajectory(tmp_path / "t.txt")
    assert np.allclose(again, rows, rtol=0, atol=1e-9)
    subslam.write_kitti_poses(tmp_path / "k.txt", rows)
    assert len((tmp_path / "k.txt").read_text().splitlines()) == len(rows)
    png = tmp_path / "plot.png"
    subslam.plot_trajectories(png, rows[:, 1:4], ground_truth=rows[:, 1:4] + 0.1, submap=[0] * 25 + [1] * 25,
                              loops=[(rows[0, 1:4], rows[-1, 1:4], False)], title="test")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(subslam.Error):
        subslam.plot_trajectories(tmp_path / "no" / "such" / "dir.png", rows[:, 1:4])


def test_tum_sequence_reader():
    sequence = subslam.Sequence("tum", CABINET)
    assert len(sequence) == 58 and sequence.camera is not None
    frames = list(sequence)
    assert len(frames) == 58
    timestamp, image = frames[0]
    assert image.dtype == np.uint8 and image.shape == (sequence.camera.height, sequence.camera.width)
    assert image.flags.c_contiguous
    assert timestamp == sequence.timestamps[0]
    assert np.array_equal(sequence[-1][1], frames[-1][1])
    assert sequence.ground_truth.shape[1] == 8
    with pytest.raises(IndexError):
        sequence[58]
    with pytest.raises(subslam.Error, match="dataset kind|unknown|kind"):
        subslam.Sequence("nonsense", CABINET)


def test_video_source(rendered, tmp_path):
    video = tmp_path / "room.avi"
    subprocess.run([tool("SUBSLAM_PY_REFERENCE_RUN"), "video", str(rendered), str(video)], check=True)
    frames = list(subslam.VideoSource(video, size=(640, 480)))
    assert len(frames) == 60
    assert np.allclose([t for t, _ in frames], np.arange(60) / 10.0)
    image = frames[7][1]
    original = subslam.Sequence("folder", rendered)[7][1]
    assert image.dtype == np.uint8 and image.shape == original.shape
    assert np.abs(image.astype(np.int16) - original).mean() < 3  # MJPG is lossy
    with pytest.raises(subslam.Error, match="size|640"):
        subslam.VideoSource(video, size=(320, 240))
