"""examples/python/run_sequence.py on the bundled TUM fr1_rpy stretch gives the C++ demo's figures."""

import pathlib
import subprocess
import sys


import subslam
from conftest import REPO_DATA

EXAMPLE = pathlib.Path(__file__).parents[2] / "examples" / "python" / "run_sequence.py"


def test_run_sequence_example(tmp_path):
    trajectory, plot = tmp_path / "trajectory.txt", tmp_path / "trajectory.png"
    out = subprocess.run([sys.executable, str(EXAMPLE), "--dataset", "tum", str(REPO_DATA / "tum_fr1_rpy_180_330"),
                          "--synchronous", "--output", str(trajectory), "--plot", str(plot)],
                         check=True, capture_output=True, text=True).stdout.splitlines()
    # The figures README.md shows for `tools/demo.sh` (subslam_run --synchronous on the same data).
    assert out[0].startswith("frames 150, keyframes 28, submaps 1, merged 100.0%")
    assert out[1].startswith("ATE (sim3) 0.01874 over 150 poses, scale 0.03308")
    assert subslam.read_trajectory(trajectory).shape == (150, 8)
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_run_sequence_example_refuses_a_video_without_calibration(tmp_path):
    result = subprocess.run([sys.executable, str(EXAMPLE), "--dataset", "video", str(tmp_path / "x.mp4")],
                            capture_output=True, text=True)
    assert result.returncode == 2 and "no calibration" in result.stderr
