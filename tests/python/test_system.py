"""The System from Python: the same poses as C++, bit for bit; refused input; maps and relocalization."""

import gc
import math

import numpy as np
import pytest

import subslam
from conftest import read_hex_poses


def run(sequence, vocabulary, frames=None, image=lambda img: img, between=None):
    system = subslam.System(sequence.camera, subslam.SystemOptions(synchronous=True), vocabulary)
    for index, (timestamp, img) in enumerate(sequence):
        if frames is not None and index >= frames:
            break
        if between is not None:
            between(system, img, timestamp)
        result = system.process(image(img), timestamp)
        assert result.status != subslam.FrameStatus.invalid_input
    system.finish()
    return system


@pytest.fixture(scope="module")
def sequence(rendered):
    return subslam.Sequence("folder", rendered, fps=10.0)


def test_rendered_run_is_bit_identical_to_cpp(rendered, sequence, vocabulary):
    system = run(sequence, vocabulary)
    poses = system.frame_poses()
    expected = read_hex_poses(rendered / "poses_cpp.txt")
    assert poses.shape == expected.shape == (60, 8)
    assert np.array_equal(poses, expected), np.abs(poses - expected).max()
    stats = system.statistics
    assert stats.frames == 60 and stats.keyframes > 2 and stats.loops_accepted > 0
    assert system.keyframe_poses().shape == (stats.keyframes, 8)


def test_bgr_and_non_contiguous_images_give_the_gray_run(sequence, vocabulary):
    gray = run(sequence, vocabulary, frames=20).frame_poses()
    bgr = run(sequence, vocabulary, frames=20, image=lambda img: np.dstack([img, img, img])).frame_poses()
    fortran = run(sequence, vocabulary, frames=20, image=np.asfortranarray).frame_poses()
    assert np.array_equal(gray, bgr)
    assert np.array_equal(gray, fortran)


def test_refused_input_raises_and_leaves_the_system_unchanged(sequence, vocabulary):
    camera = sequence.camera
    seen = []

    def bad_inputs(system, img, timestamp):
        with pytest.raises(ValueError, match="uint8"):
            system.process(img.astype(np.float32), timestamp)
        with pytest.raises(ValueError, match="uint8"):
            system.process(img.astype(np.uint16), timestamp)
        with pytest.raises(ValueError, match="H×W"):
            system.process(np.zeros((camera.height, camera.width, 4), np.uint8), timestamp)
        with pytest.raises(ValueError, match="image size differs"):
            system.process(np.zeros((camera.height // 2, camera.width), np.uint8), timestamp)
        with pytest.raises(ValueError, match="timestamp is not finite"):
            system.process(img, math.nan)
        with pytest.raises(ValueError, match="timestamp is not finite"):
            system.process(img, math.inf)
        if seen:
            with pytest.raises(ValueError, match="timestamp does not increase"):
                system.process(img, seen[-1])
        with pytest.raises(TypeError):
            system.process("not an image", timestamp)
        seen.append(timestamp)

    clean = run(sequence, vocabulary, frames=12)
    disturbed = run(sequence, vocabulary, frames=12, between=bad_inputs)
    assert np.array_equal(clean.frame_poses(), disturbed.frame_poses())
    assert disturbed.statistics.frames == 12
    assert disturbed.statistics.invalid_frames == 12 * 4 - 1  # the C++ System's own refusals


def test_missing_files_raise_subslam_error(tmp_path):
    missing = tmp_path / "missing"
    for call in (
        lambda: subslam.Vocabulary.load(missing),
        lambda: subslam.load_map(missing),
        lambda: subslam.Camera.from_yaml(missing),
        lambda: subslam.SystemOptions.from_yaml(missing),
        lambda: subslam.Sequence("tum", missing),
        lambda: subslam.VideoSource(missing),
    ):
        with pytest.raises(subslam.Error) as error:
            call()
        assert str(missing) in str(error.value)
        assert error.value.kind == "io"
    assert issubclass(subslam.Error, RuntimeError)


def test_map_round_trip_relocalizer_and_lifetimes(tmp_path, sequence, vocabulary):
    system = run(sequence, vocabulary, frames=30)
    keyframes = system.keyframe_poses()
    frame_poses = system.frame_poses()
    exported = system.export_map()
    del system
    gc.collect()
    assert len(exported) == keyframes.shape[0]
    assert np.array_equal(exported.keyframe_poses(), keyframes)

    path = tmp_path / "room.map"
    subslam.save_map(path, exported)
    loaded = subslam.load_map(path, vocabulary)
    assert np.allclose(loaded.keyframe_poses(), keyframes, rtol=0, atol=1e-12)

    relocalizer = subslam.Relocalizer(loaded, vocabulary)
    del loaded
    gc.collect()
    timestamp, image = sequence[10]
    answer = relocalizer.localize(image)
    assert answer.localized
    extent = np.ptp(frame_poses[:, 1:4], axis=0).max()
    assert np.linalg.norm(answer.pose.translation - frame_poses[10, 1:4]) < 0.05 * extent
    assert relocalizer.map.camera.width == image.shape[1]
    with pytest.raises(subslam.Error, match="camera's size"):
        relocalizer.localize(image[:100])

    # Continue mapping from the saved map with later frames.
    continued = subslam.System.from_map(subslam.load_map(path, vocabulary), vocabulary=vocabulary)
    for t, img in (sequence[i] for i in range(30, 36)):
        continued.process(img, t)
    with pytest.raises(ValueError, match="timestamp does not increase"):
        continued.process(sequence[0][1], sequence[0][0])
    assert continued.statistics.frames == 36


def test_options_validation_and_yaml(tmp_path):
    options = subslam.SystemOptions(synchronous=True, loop_candidates=5)
    assert options.synchronous and options.loop_candidates == 5
    assert "loop_candidates=5" in repr(options)
    with pytest.raises(subslam.Error, match="tracking_min_inliers") as error:
        subslam.SystemOptions(tracking_min_inliers=3)
    assert error.value.kind == "invalid_argument"
    with pytest.raises(TypeError, match="unknown option 'no_such_option'"):
        subslam.SystemOptions(no_such_option=1)
    yaml = tmp_path / "config.yaml"
    yaml.write_text("%YAML:1.0\nSystem.loop_candidates: 7\n")
    assert subslam.SystemOptions.from_yaml(yaml).loop_candidates == 7
    yaml.write_text("%YAML:1.0\nSystem.no_such_option: 7\n")
    with pytest.raises(subslam.Error, match="no_such_option"):
        subslam.SystemOptions.from_yaml(yaml)
    bad = subslam.SystemOptions()
    bad.switch_off_threshold = -1.0
    with pytest.raises(subslam.Error):
        bad.validate()
    with pytest.raises(subslam.Error):
        subslam.System(subslam.Camera(400, 400, 319.5, 239.5, 640, 480), bad)
