"""Pose graphs, g2o files and the solver from Python, against subslam_optimize."""

import json
import subprocess

import numpy as np
import pytest

import subslam
from conftest import REPO_DATA, shared, tool

SPHERE = REPO_DATA / "posegraph" / "synthetic_sphere400.g2o"


def same_graph(a, b):
    assert (a.vertex_count, a.edge_count) == (b.vertex_count, b.edge_count)
    # Reading normalizes each quaternion, which may move its last bit.
    assert np.allclose(a.poses(), b.poses(), rtol=0, atol=1e-15)
    for ea, eb in zip(a.edges, b.edges):
        assert (ea.from_vertex, ea.to_vertex, ea.kind, ea.switch_value) == (eb.from_vertex, eb.to_vertex, eb.kind, eb.switch_value)
        assert np.allclose(ea.measurement.matrix(), eb.measurement.matrix(), rtol=0, atol=1e-15)
        assert np.allclose(ea.information, eb.information, rtol=1e-12, atol=0)


def test_g2o_round_trip(tmp_path):
    graph = subslam.read_g2o(SPHERE)
    assert graph.graph.vertex_count == 400 and not graph.planar
    subslam.write_g2o(tmp_path / "a.g2o", graph)
    again = subslam.read_g2o(tmp_path / "a.g2o")
    same_graph(graph.graph, again.graph)
    assert again.vertex_ids == graph.vertex_ids
    assert again.switch_ids == graph.switch_ids


def optimize_tool(path, tmp_path, *args):
    out = subprocess.run([tool("SUBSLAM_OPTIMIZE"), str(path), "-o", str(tmp_path / "tool.g2o"), "--json", *args],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def check_same_solve(path, tmp_path, tool_args=(), switchable=False):
    expected = optimize_tool(path, tmp_path, *tool_args)
    graph = subslam.read_g2o(path)
    if switchable:  # as --robust switchable
        graph.add_loop_switches()
    options = subslam.SolveOptions.for_g2o(graph)
    if switchable:
        options.loop_robustness = subslam.LoopRobustness.switchable
    report = subslam.optimize(graph, options)
    assert report.initial_chi2 == pytest.approx(expected["chi2_initial"], rel=1e-9)
    assert report.final_chi2 == pytest.approx(expected["chi2_final"], rel=1e-9)
    assert report.iterations == expected["iterations"]
    assert report.converged == expected["converged"]
    # What the tool wrote is what this solve left in the graph.
    subslam.write_g2o(tmp_path / "python.g2o", graph)
    assert (tmp_path / "python.g2o").read_bytes() == (tmp_path / "tool.g2o").read_bytes()
    return report


def test_solve_matches_subslam_optimize(tmp_path):
    report = check_same_solve(SPHERE, tmp_path)
    assert report.final_chi2 < report.initial_chi2
    assert "converged" in report.brief_report()


def test_chordal_solve_matches_subslam_optimize(tmp_path):
    expected = optimize_tool(SPHERE, tmp_path, "--init", "chordal")
    graph = subslam.read_g2o(SPHERE)
    report = subslam.optimize(graph, init="chordal")
    assert report.final_chi2 == pytest.approx(expected["chi2_final"], rel=1e-9)


def test_switchable_solve_on_shared_outliers_matches_subslam_optimize(tmp_path):
    path = shared("posegraph/outliers/manhattan_local100_switchable.g2o")
    report = check_same_solve(path, tmp_path, ("--robust", "switchable"), switchable=True)
    assert report.switches > 0


def test_graph_built_in_python_is_solved():
    graph = subslam.PoseGraph()
    submap = graph.new_submap()
    step = subslam.SE3.exp(np.array([1.0, 0, 0, 0, 0, 0.2]))
    noisy = subslam.SE3.exp(np.array([0.3, -0.2, 0.1, 0.05, 0.0, 0.1]))
    ids = [graph.add_vertex(subslam.SE3(), submap, fixed=True)]
    for _ in range(3):
        ids.append(graph.add_vertex(noisy, submap))
    for a, b in zip(ids, ids[1:]):
        graph.add_edge(subslam.EdgeKind.tracking, a, b, step)
    report = subslam.optimize(graph)
    assert report.converged and report.final_chi2 < 1e-12
    assert np.allclose(graph.vertex(3).pose.matrix(), (step @ step @ step).matrix(), atol=1e-8)


def test_bad_solver_input(tmp_path):
    with pytest.raises(subslam.Error, match="missing.g2o") as error:
        subslam.read_g2o(tmp_path / "missing.g2o")
    assert error.value.kind == "io"
    bad = tmp_path / "bad.g2o"
    bad.write_text("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 x 0 0 0 0 0 1\n")
    with pytest.raises(subslam.Error, match=r"bad.g2o:2") as error:
        subslam.read_g2o(bad)
    assert error.value.line == 2
    graph = subslam.read_g2o(SPHERE)
    with pytest.raises(ValueError, match="init"):
        subslam.optimize(graph, init="spectral")
    options = subslam.SolveOptions()
    options.max_iterations = -1
    with pytest.raises(subslam.Error, match="max_iterations"):
        subslam.optimize(graph, options)
    with pytest.raises(subslam.Error, match="no vertices"):
        subslam.optimize(subslam.PoseGraph())


def test_set_blas_threads_reaches_the_loaded_openblas():
    import ctypes

    try:  # the same library CHOLMOD loaded, when it is OpenBLAS (already loaded: no new copy)
        openblas = ctypes.CDLL("libopenblas.so.0", mode=getattr(ctypes, "RTLD_NOLOAD", 0) | ctypes.RTLD_LOCAL)
    except OSError:
        assert not subslam.set_blas_threads(1)
        pytest.skip("CHOLMOD's BLAS is not OpenBLAS here: no thread setter to reach")
    assert subslam.set_blas_threads(2)
    assert openblas.openblas_get_num_threads() == 2
    assert subslam.set_blas_threads(1)
    assert openblas.openblas_get_num_threads() == 1
