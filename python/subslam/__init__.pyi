# Type stubs of the subslam package (the compiled subslam._subslam and __init__.py); docstrings
# and behaviour: docs/python.md and help(subslam.<name>).
from __future__ import annotations

import enum
import os
from typing import Iterator, Optional, Sequence as _Seq, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

_Path = Union[str, os.PathLike[str]]
_F = npt.NDArray[np.float64]
_Image = npt.NDArray[np.uint8]
_ArrayLike = npt.ArrayLike

__version__: str

class Error(RuntimeError):
    kind: str  # io, parse, corrupt_data, version_mismatch, invalid_argument, invalid_state, numeric, unsupported
    file: str
    line: int
    message: str

class SE3:
    @overload
    def __init__(self) -> None: ...
    @overload
    def __init__(self, matrix: _ArrayLike) -> None: ...
    @overload
    def __init__(self, rotation: _ArrayLike, translation: _ArrayLike) -> None: ...
    @staticmethod
    def from_quaternion(xyzw: _ArrayLike, translation: _ArrayLike) -> SE3: ...
    @staticmethod
    def identity() -> SE3: ...
    @staticmethod
    def exp(xi: _ArrayLike) -> SE3: ...
    def log(self) -> _F: ...
    def inverse(self) -> SE3: ...
    def compose(self, other: SE3) -> SE3: ...
    def between(self, other: SE3) -> SE3: ...
    @overload
    def __matmul__(self, other: SE3) -> SE3: ...
    @overload
    def __matmul__(self, other: _ArrayLike) -> _F: ...
    def act(self, point: _ArrayLike) -> _F: ...
    def matrix(self) -> _F: ...
    def adjoint(self) -> _F: ...
    @property
    def rotation(self) -> _F: ...
    @property
    def translation(self) -> _F: ...
    @property
    def quaternion(self) -> _F: ...
    def __array__(self, dtype: object = None) -> _F: ...

class Camera:
    def __init__(self, fx: float, fy: float, cx: float, cy: float, width: int, height: int, *, k1: float = 0.0,
                 k2: float = 0.0, p1: float = 0.0, p2: float = 0.0, k3: float = 0.0) -> None: ...
    @staticmethod
    def from_yaml(path: _Path) -> Camera: ...
    def to_yaml(self, path: _Path, fps: Optional[float] = None) -> None: ...
    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    @property
    def K(self) -> _F: ...
    @property
    def distortion(self) -> Tuple[float, float, float, float, float]: ...
    def project(self, point: _ArrayLike, border: float = 0.0) -> Optional[_F]: ...
    def unproject(self, pixel: _ArrayLike) -> _F: ...
    def scaled(self, factor: float) -> Camera: ...

class EdgeScale(enum.Enum):
    unit = 0
    propagated = 1

class SystemOptions:
    fields: Tuple[str, ...]
    keyframe_min_rotation_deg: float
    keyframe_min_parallax_deg: float
    keyframe_min_descriptor_distance: float
    keyframe_min_inlier_share: float
    tracking_min_inliers: int
    loop_min_inliers: int
    loop_candidates: int
    loop_min_index_gap: int
    promote_last_tracked_frame: bool
    keyframe_strict_on_two_view: bool
    recovery_keyframes: int
    pnp_min_inliers: int
    pnp_reprojection_px: float
    triangulation_min_parallax_deg: float
    edge_scale: EdgeScale
    information_scale: float
    switch_prior_information: float
    min_scale_points: int
    local_refinement_window: int
    local_refinement_iterations: int
    final_refinement_iterations: int
    correct_scale_drift: bool
    scale_drift_tolerance: float
    scale_drift_loop_weight: float
    local_map_keyframes: int
    map_min_inliers: int
    map_search_radius_px: float
    map_distance_factor: float
    map_ratio: float
    map_cull_found_share: float
    regular_optimization_edges: int
    regular_iterations: int
    free_time_iterations: int
    final_iterations: int
    switch_off_threshold: float
    end_condition_count: int
    synchronous: bool
    keep_keyframe_images: bool
    def __init__(self, **fields: object) -> None: ...
    def validate(self) -> None: ...
    @staticmethod
    def from_yaml(path: _Path, base: Optional[SystemOptions] = None) -> SystemOptions: ...

class Vocabulary:
    @staticmethod
    def load(path: _Path) -> Vocabulary: ...
    @staticmethod
    def default_path() -> str: ...
    def save(self, path: _Path) -> None: ...
    checksum: int
    branching: int
    depth: int
    empty: bool

class FrameStatus(enum.Enum):
    tracked = 0
    keyframe = 1
    relocalized = 2
    new_submap = 3
    first_frame = 4
    invalid_input = 5

class FrameResult:
    frame: int
    status: FrameStatus
    is_keyframe: bool
    keyframe: int
    submap: int
    tracking_edge: bool
    loops_tried: int
    loops_accepted: int
    edges: int
    inliers: int
    pose: SE3

class SystemStatistics:
    frames: int
    invalid_frames: int
    keyframes: int
    submaps: int
    tracking_edges: int
    loops_tried: int
    loops_accepted: int
    frontend_seconds: float
    optimization_seconds: float
    def to_dict(self) -> dict[str, Union[int, float]]: ...

class Map:
    camera: Camera
    options: SystemOptions
    vocabulary_checksum: int
    graph: PoseGraph
    def __len__(self) -> int: ...
    def keyframe_poses(self) -> _F: ...

def save_map(path: _Path, map: Map) -> None: ...
def load_map(path: _Path, vocabulary: Optional[Vocabulary] = None) -> Map: ...

class System:
    def __init__(self, camera: Camera, options: SystemOptions = ..., vocabulary: Optional[Vocabulary] = None) -> None: ...
    @staticmethod
    def from_map(map: Map, options: Optional[SystemOptions] = None, vocabulary: Optional[Vocabulary] = None) -> System: ...
    def process(self, image: _Image, timestamp: float) -> FrameResult: ...
    def finish(self) -> None: ...
    camera: Camera
    options: SystemOptions
    vocabulary: Vocabulary
    statistics: SystemStatistics
    def merged_fraction(self) -> float: ...
    def exploration_complete(self) -> bool: ...
    def frame_poses(self, active_only: bool = False) -> _F: ...
    def keyframe_poses(self, active_only: bool = False) -> _F: ...
    def frame_pose_details(self) -> dict[str, np.ndarray]: ...
    def keyframe_pose_details(self) -> dict[str, np.ndarray]: ...
    def keyframe_components(self) -> list[int]: ...
    def graph(self) -> PoseGraph: ...
    def export_map(self) -> Map: ...

class RelocalizerOptions:
    def __init__(self, *, candidates: int = 8, min_inliers: int = 0, use_pnp: bool = True,
                 solver_iterations: int = 10, seed: int = 0x5EED) -> None: ...
    candidates: int
    min_inliers: int
    use_pnp: bool
    solver_iterations: int
    seed: int
    def validate(self) -> None: ...

class RelocalizationSource(enum.Enum):
    none = 0
    graph = 1
    pnp = 2

class Relocalization:
    localized: bool
    pose: SE3
    source: RelocalizationSource
    candidates_tried: int
    pnp_inliers: int
    support: int
    submap: int
    keyframes: list[int]
    def __bool__(self) -> bool: ...

class Relocalizer:
    def __init__(self, map: Map, vocabulary: Optional[Vocabulary] = None, options: RelocalizerOptions = ...) -> None: ...
    map: Map
    def localize(self, image: _Image) -> Relocalization: ...

class EdgeKind(enum.Enum):
    tracking = 0
    loop = 1

class Vertex:
    id: int
    pose: SE3
    submap: int
    fixed: bool
    active: bool

class Edge:
    id: int
    kind: EdgeKind
    from_vertex: int
    to_vertex: int
    measurement: SE3
    information: _F
    switch_value: Optional[float]
    def is_on(self, threshold: float = 0.5) -> bool: ...

class PoseGraph:
    def __init__(self) -> None: ...
    def new_submap(self) -> int: ...
    def add_vertex(self, pose: SE3, submap: int, fixed: bool = False) -> int: ...
    def add_edge(self, kind: EdgeKind, from_vertex: int, to_vertex: int, measurement: SE3,
                 information: _ArrayLike = ..., switch_prior: Optional[float] = None) -> int: ...
    def vertex(self, id: int) -> Vertex: ...
    def edge(self, id: int) -> Edge: ...
    vertices: list[Vertex]
    edges: list[Edge]
    def poses(self) -> _F: ...
    def set_pose(self, id: int, pose: SE3) -> None: ...
    def set_fixed(self, id: int, fixed: bool) -> None: ...
    vertex_count: int
    edge_count: int
    submap_count: int
    fixed_vertex_count: int
    def component_labels(self, threshold: float = 0.5) -> list[int]: ...
    def __len__(self) -> int: ...

class G2oGraph:
    graph: PoseGraph
    planar: bool
    vertex_ids: list[int]
    switch_ids: list[int]
    repaired_information: int
    def add_switch(self, edge: int, prior_information: float = 1.0) -> None: ...
    def add_loop_switches(self, prior_information: Optional[float] = None) -> int: ...

def read_g2o(path: _Path, repair_information: bool = False) -> G2oGraph: ...
def write_g2o(path: _Path, graph: G2oGraph) -> None: ...

class SolveMethod(enum.Enum):
    gauss_newton = 0
    levenberg_marquardt = 1

class LoopRobustness(enum.Enum):
    switchable = 0
    dcs = 1
    staged = 2

class ErrorModel(enum.Enum):
    log = 0
    quaternion = 1

class Retraction(enum.Enum):
    product = 0
    exp = 1

class StopReason(enum.Enum):
    function_tolerance = 0
    gradient_tolerance = 1
    step_tolerance = 2
    max_iterations = 3
    callback = 4
    no_progress = 5
    nothing_to_solve = 6

class SolveOptions:
    def __init__(self) -> None: ...
    @staticmethod
    def for_g2o(graph: G2oGraph) -> SolveOptions: ...
    method: SolveMethod
    monotone: bool
    max_iterations: int
    function_tolerance: float
    predict_stop: bool
    gradient_tolerance: float
    step_tolerance: float
    initial_lambda: float
    max_lambda: float
    optimize_switches: bool
    loop_robustness: LoopRobustness
    staged_max_rounds: int
    dcs_phi: float
    gauge_prior_information: float
    error_model: ErrorModel
    retraction: Retraction
    planar: bool
    decouple_switch_below: float
    def validate(self) -> None: ...

class IterationRow:
    iteration: int
    chi2: float
    relative_decrease: float
    gradient_max: float
    step_max: float
    lambda_: float
    trials: int
    seconds: float

class SolveReport:
    solver: str
    linear_solver: str
    method: SolveMethod
    vertices: int
    edges: int
    switches: int
    unknowns: int
    initial_chi2: float
    final_chi2: float
    iterations: int
    converged: bool
    stop_reason: StopReason
    staged_rounds: int
    total_seconds: float
    rows: list[IterationRow]
    def factorizations(self) -> int: ...
    def brief_report(self) -> str: ...
    def full_report(self) -> str: ...

@overload
def optimize(graph: G2oGraph, options: Optional[SolveOptions] = None, *, init: str = "odometry",
             fix_first: bool = True) -> SolveReport: ...
@overload
def optimize(graph: PoseGraph, options: Optional[SolveOptions] = None, *, init: str = "odometry",
             fix_first: bool = True) -> SolveReport: ...
def chi2_switch_prior(dof: int) -> float: ...
def set_blas_threads(threads: int) -> bool: ...

class Alignment:
    scale: float
    transform: SE3
    def apply(self, points: _ArrayLike) -> _F: ...
    def apply_pose(self, pose: SE3) -> SE3: ...

class AteResult:
    rmse: float
    mean: float
    median: float
    max: float
    count: int
    alignment: Alignment
    scale: float
    ground_truth_length: float
    collapse_rmse: float
    extent_ratio: float
    errors: list[float]
    def collapse_ratio(self) -> float: ...
    def relative_rmse(self) -> float: ...

class RpeResult:
    translation_rmse: float
    translation_mean: float
    rotation_rmse: float
    rotation_mean: float
    count: int

class OrientationError:
    rmse_deg: float
    mean_deg: float
    max_deg: float
    count: int

class TrajectoryReport:
    ate: AteResult
    orientation: OrientationError
    rpe: Optional[RpeResult]
    def uninformative(self) -> bool: ...
    def warning(self) -> Optional[str]: ...
    def summary(self) -> str: ...
    def json_fields(self) -> str: ...

def compute_ate(estimate: _ArrayLike, ground_truth: _ArrayLike, align: str = "sim3", max_dt: float = 0.02) -> AteResult: ...
def evaluate_trajectory(estimate: _ArrayLike, ground_truth: _ArrayLike, align: str = "sim3", max_dt: float = 0.02,
                        components: _Seq[int] = ...) -> TrajectoryReport: ...
def compute_rpe(estimate: _ArrayLike, ground_truth: _ArrayLike, delta: int = 1, scale: float = 1.0,
                max_dt: float = 0.02) -> RpeResult: ...
def associate(estimate: _ArrayLike, ground_truth: _ArrayLike, max_dt: float = 0.02) -> Tuple[npt.NDArray[np.int64], _F]: ...
def read_trajectory(path: _Path) -> _F: ...
def write_tum_trajectory(path: _Path, poses: _ArrayLike) -> None: ...
def write_kitti_poses(path: _Path, poses: _ArrayLike) -> None: ...
def plot_trajectories(path: _Path, estimate: _ArrayLike, ground_truth: Optional[_ArrayLike] = None,
                      submap: _Seq[int] = ..., loops: _Seq[Tuple[_ArrayLike, _ArrayLike, bool]] = ...,
                      title: str = "", width: int = 1000, height: int = 800) -> None: ...

class DatasetKind(enum.Enum):
    tum = 0
    euroc = 1
    kitti = 2
    folder = 3
    video = 4
    camera = 5

class Sequence:
    def __init__(self, kind: str, folder: _Path, config: Optional[_Path] = None, fps: float = 30.0) -> None: ...
    name: str
    root: os.PathLike[str]
    camera: Optional[Camera]
    fps: Optional[float]
    timestamps: list[float]
    ground_truth: _F
    def __len__(self) -> int: ...
    def __getitem__(self, index: int) -> Tuple[float, _Image]: ...
    def __iter__(self) -> Iterator[Tuple[float, _Image]]: ...

class VideoSource:
    def __init__(self, path: _Path, size: Optional[Tuple[int, int]] = None, fps: float = 30.0) -> None: ...
    name: str
    fps: Optional[float]
    def __iter__(self) -> Iterator[Tuple[float, _Image]]: ...
    def __next__(self) -> Tuple[float, _Image]: ...
