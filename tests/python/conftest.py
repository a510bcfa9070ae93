"""Fixtures of the Python tests: the module of this build, the shipped vocabulary, the C++
reference program, and where the bundled and shared data are."""

import os
import pathlib
import subprocess

import pytest

import subslam

REPO_DATA = pathlib.Path(os.environ.get("SUBSLAM_REPO_DATA_DIR", pathlib.Path(__file__).parents[2] / "data"))
SHARED_DATA = pathlib.Path(os.environ.get("SUBSLAM_SHARED_DATA_DIR", pathlib.Path(__file__).parents[3] / "shared" / "data"))


def tool(variable):
    """The path of a C++ program that CTest hands over in `variable`; skips without it."""
    path = os.environ.get(variable)
    if not path or not os.path.isfile(path):
        pytest.skip(f"{variable} is not set to a built program (run the test through CTest)")
    return path


def shared(relative):
    """A file or folder of the shared data; skips with a message when it is absent."""
    path = SHARED_DATA / relative
    if not path.exists():
        pytest.skip(f"shared data absent: {path}")
    return path


@pytest.fixture(scope="session")
def vocabulary():
    return subslam.Vocabulary.load(subslam.Vocabulary.default_path())


@pytest.fixture(scope="session")
def rendered(tmp_path_factory):
    """60 frames of the synthetic room loop rendered by the C++ reference program, which also ran
    the System on them (synchronous mode) and wrote its frame poses in hex floats."""
    folder = tmp_path_factory.mktemp("rendered")
    subprocess.run([tool("SUBSLAM_PY_REFERENCE_RUN"), "render", str(folder), "60"], check=True)
    return folder


def read_hex_poses(path):
    import numpy as np

    rows = [[float.fromhex(v) for v in line.split()] for line in pathlib.Path(path).read_text().splitlines()]
    return np.array(rows, dtype=np.float64).reshape(-1, 8)
