"""examples/python/run_sequence.py on the bundled TUM fr1_rpy stretch gives the C++ demo's figures."""

import pathlib
import re
import subprocess
import sys


import subslam
from conftest import REPO_DATA, tool

EXAMPLE = pathlib.Path(__file__).parents[2] / "examples" / "python" / "run_sequence.py"


def test_run_sequence_example(tmp_path):
    data = str(REPO_DATA / "tum_fr1_rpy_180_330")
    trajectory, plot = tmp_path / "trajectory.txt", tmp_path / "trajectory.png"
    out = subprocess.run([sys.executable, str(EXAMPLE), "--dataset", "tum", data,
                          "--synchronous", "--output", str(trajectory), "--plot", str(plot)],
                         check=True, capture_output=True, text=True).stdout.splitlines()
    # The same job as `tools/demo.sh` (subslam_run --synchronous on the same data), run here so
    # that the figures are compared, not pinned: the counts, and the ATE line to the digit.
    reference = subprocess.run([tool("SUBSLAM_RUN"), "--dataset", "tum", data, "--synchronous"],
                               check=True, capture_output=True, text=True).stdout.splitlines()
    counts = re.compile(r"frames (\d+), keyframes (\d+), submaps (\d+)")
    assert counts.match(out[0]).groups() == counts.match(reference[0]).groups()
    assert counts.match(out[0]).group(1) == "150"
    assert out[1] == reference[1] and out[1].startswith("ATE (sim3) ")
    assert subslam.read_trajectory(trajectory).shape == (150, 8)
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_run_sequence_example_refuses_a_video_without_calibration(tmp_path):
    result = subprocess.run([sys.executable, str(EXAMPLE), "--dataset", "video", str(tmp_path / "x.mp4")],
                            capture_output=True, text=True)
    assert result.returncode == 2 and "no calibration" in result.stderr
