"""`cmake --install` puts a working package into site-packages under the prefix."""

import os
import subprocess
import sys

import pytest


def test_installed_package_imports_and_finds_its_vocabulary(tmp_path):
    if not os.environ.get("SUBSLAM_BINARY_DIR"):
        pytest.skip("run through CTest, which names the build to install")
    prefix = tmp_path / "prefix"
    subprocess.run([os.environ["SUBSLAM_CMAKE"], "--install", os.environ["SUBSLAM_BINARY_DIR"], "--component",
                    "python", "--prefix", str(prefix)], check=True, capture_output=True)
    site = prefix / os.environ["SUBSLAM_PYTHON_INSTALL_DIR"]
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SUBSLAM_VOCABULARY")}
    env["PYTHONPATH"] = str(site)
    script = ("import subslam; print(subslam.__file__); path = subslam.Vocabulary.default_path(); print(path); "
              "print(subslam.Vocabulary.load(path).checksum)")
    out = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, check=True, capture_output=True,
                         text=True).stdout.splitlines()
    assert out[0].startswith(str(site / "subslam"))
    assert out[1] == str(site / "subslam" / "data" / "orb_k10_l5.ssvoc")
    assert int(out[2]) != 0
