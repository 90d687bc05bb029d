"""Type stubs of the native module vservo._vservo (re-exported by the package
``vservo``, whose ``__init__.py`` mypy reads as it is). Checked against the
built module by ``python -m mypy.stubtest vservo._vservo`` (tests/test_stubs.py)."""

from os import PathLike
from typing import Any, Literal, Self, Sequence, TypeAlias, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "__version__",
    "Camera",
    "project",
    "twist_exp",
    "twist_log",
    "pose_vector",
    "pose_matrix",
    "scheme_names",
    "Measurements",
    "CorrectionReport",
    "Estimator",
    "Task",
    "StopRule",
    "ControlOutput",
    "Ibvs",
    "Robot",
    "EyeInHand",
    "EyeToHand",
    "bundled_urdf",
    "bundled_robots",
    "Detector",
    "Tracker",
    "run_scenario",
    "check_scenario",
    "run_campaign",
    "merge_campaign",
    "bundled_scenarios",
    "bundled_campaigns",
    "Frame",
    "Simulation",
    "interaction_matrix",
    "velocity_twist_matrix",
    "solve_pnp",
    "Mpc",
    "MpcOutput",
]

__version__: str

_F64: TypeAlias = npt.NDArray[np.float64]
_Bool: TypeAlias = npt.NDArray[np.bool_]
#: float64 arrays, or lists/tuples converted with numpy.asarray(dtype=float64)
_ArrayF64: TypeAlias = _F64 | Sequence[float] | Sequence[Sequence[float]]
_ArrayBool: TypeAlias = _Bool | Sequence[bool]
#: a pose: a 4 x 4 homogeneous matrix or a 6-vector (tx, ty, tz, theta_ux, theta_uy, theta_uz)
_PoseLike: TypeAlias = _ArrayF64
_StrPath: TypeAlias = str | PathLike[str]

_Scheme: TypeAlias = Literal[
    "image_pred_image_corr",
    "image_pred_pose_corr",
    "pose_pred_image_corr",
    "pose_pred_pose_corr",
    "pose_euler_pred_image_corr",
    "pose_euler_pred_pose_corr",
    "pose_pred_filter_corr",
]

@final
class Camera:
    """Pinhole intrinsics: u = u0 + px x, v = v0 + py y (pixels), with the image size."""

    def __reduce__(self) -> tuple[Any, ...]: ...

    def __new__(
        cls,
        px: float = 800.0,
        py: float = 800.0,
        u0: float = 320.0,
        v0: float = 240.0,
        width: int = 640,
        height: int = 480,
    ) -> Self: ...
    @property
    def px(self) -> float: ...
    @property
    def py(self) -> float: ...
    @property
    def u0(self) -> float: ...
    @property
    def v0(self) -> float: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def K(self) -> _F64:
        """(3, 3) intrinsic matrix."""
    @property
    def fov(self) -> tuple[float, float]:
        """(horizontal, vertical) field of view, radians."""
    def to_pixels(self, s: _ArrayF64) -> _F64:
        """Normalized coordinates (N, 2) to pixels (N, 2)."""
    def to_normalized(self, uv: _ArrayF64) -> _F64:
        """Pixels (N, 2) to normalized coordinates (N, 2)."""

def scheme_names() -> list[str]:
    """The scheme names Estimator accepts (the paper's four first)."""

def project(c_m_o: _PoseLike, o_points: _ArrayF64) -> tuple[_F64, _F64]:
    """(s (N, 2), z (N,)): the projection of the target points (N, 3) at cMo."""

def twist_exp(v: _ArrayF64, dt: float = 1.0) -> _F64:
    """exp(dt v^) (4 x 4) of the twist v = (vx, vy, vz, wx, wy, wz)."""

def twist_log(a_m_b: _PoseLike) -> _F64:
    """The twist (6,) whose exponential is aMb."""

def pose_vector(a_m_b: _PoseLike) -> _F64:
    """A pose as (t, theta u) (6,)."""

def pose_matrix(a_m_b: _PoseLike) -> _F64:
    """A pose as its 4 x 4 homogeneous matrix (checked)."""

@final
class Measurements:
    """One frame's measurements of N features, with their visibility."""

    def __new__(cls, n: int) -> Self: ...
    def set(self, s: _ArrayF64, visible: _ArrayBool | None = None) -> None:
        """Normalized coordinates (N, 2); visible (N,) hides where False."""
    def set_pixels(self, uv: _ArrayF64, camera: Camera, visible: _ArrayBool | None = None) -> None:
        """Pixel coordinates (N, 2) converted with camera."""
    def hide(self, i: int) -> None: ...
    def hide_all(self) -> None: ...
    @property
    def n_visible(self) -> int: ...
    @property
    def s(self) -> _F64: ...
    @property
    def visible(self) -> _Bool: ...
    def __len__(self) -> int: ...

@final
class CorrectionReport:
    """What one Estimator.correct did."""

    @property
    def measured(self) -> int: ...
    @property
    def pose_corrected(self) -> bool: ...
    @property
    def fallback(self) -> str | None: ...
    @property
    def fallback_kind(
        self,
    ) -> Literal["too_few_points", "ill_conditioned", "step_behind_camera", "no_descent"] | None: ...
    @property
    def iterations(self) -> int: ...
    @property
    def residual(self) -> float: ...
    @property
    def innovation(self) -> float: ...

@final
class Estimator:
    """Feature prediction while features are missing and correction when they are
    measured: the paper's schemes, (4)(5) or (8) and (9) or (10)(11)."""

    def __copy__(self) -> Estimator: ...
    def __deepcopy__(self, memo: Any, /) -> Estimator: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __new__(
        cls,
        o_points: _ArrayF64,
        scheme: _Scheme | str = "pose_pred_filter_corr",
        c_m_o_model: _PoseLike | None = None,
        *,
        iterations: int | None = None,
        tolerance: float | None = None,
        min_points: int = 3,
        min_pivot_ratio: float = 1e-8,
        filter: dict[str, Any] | None = None,
    ) -> Self: ...
    def reset(self, c_m_o_model: _PoseLike) -> None:
        """Starts again from the model c_m_o_model."""
    def correct(
        self,
        measurements: Measurements | _ArrayF64,
        visible: _ArrayBool | None = None,
        camera: Camera | None = None,
    ) -> CorrectionReport:
        """Corrects with this frame's measurements (normalized, or pixels with camera)."""
    def estimate(self) -> tuple[_F64, _F64, _Bool]:
        """(s (N, 2), z (N,), measured (N,)): what the control law uses."""
    def predict(
        self,
        c_v: _ArrayF64 | None = None,
        tau: float | None = None,
        *,
        displacement: _PoseLike | None = None,
    ) -> None:
        """Predicts the next frame's features from the twist c_v held for tau
        seconds, or from the camera displacement c0Mc1 (4 x 4)."""
    @property
    def c_m_o_model(self) -> _F64 | None: ...
    @property
    def n_measured(self) -> int: ...
    @property
    def n_features(self) -> int: ...
    @property
    def scheme(self) -> str: ...
    @property
    def last_correction(self) -> CorrectionReport | None: ...
    @property
    def covariance(self) -> _F64 | None:
        """The pose filter's covariance (6, 6) of (rho, phi), object frame."""
    @property
    def known_directions(self) -> int | None:
        """How many of the pose's 6 directions the filter has fixed."""
    def nees(self, c_m_o_true: _PoseLike) -> float:
        """xi^T P^-1 xi of a true pose: chi-square with 6 dof when consistent."""
    @property
    def filter_report(self) -> dict[str, Any] | None:
        """What the filter's last update did (counts, iterations, nis, start)."""

@final
class Task:
    """A servo task: desired features s* (N, 2) and depths Z* (N,)."""

    def __reduce__(self) -> tuple[Any, ...]: ...

    def __new__(cls, s_star: _ArrayF64, z_star: _ArrayF64) -> Self: ...
    @staticmethod
    def from_pose(c_m_o_star: _PoseLike, o_points: _ArrayF64) -> Task:
        """The task of reaching the desired target pose cMo*."""
    @property
    def s_star(self) -> _F64: ...
    @property
    def z_star(self) -> _F64: ...
    def __len__(self) -> int: ...

@final
class StopRule:
    """||e|| < eps for `frames` frames ends a task (with require_measured, only
    frames whose features are all measured count); max_iterations or ||e|| >
    diverge_above end the run."""

    def __reduce__(self) -> tuple[Any, ...]: ...

    def __new__(
        cls,
        eps: float = 1e-5,
        frames: int = 5,
        max_iterations: int = 10000,
        diverge_above: float = 10.0,
        require_measured: bool = False,
    ) -> Self: ...
    @property
    def eps(self) -> float: ...
    @property
    def frames(self) -> int: ...
    @property
    def max_iterations(self) -> int: ...
    @property
    def diverge_above(self) -> float: ...
    @property
    def require_measured(self) -> bool: ...

_Outcome: TypeAlias = Literal["converged", "iteration_limit", "diverged", "too_few_features"]

@final
class ControlOutput:
    """The result of one frame of the law."""

    @property
    def twist(self) -> _F64:
        """c_v (eye-in-hand, (14)) or e_v (eye-to-hand, (15)), (6,)."""
    @property
    def error_norm(self) -> float: ...
    @property
    def error(self) -> _F64:
        """s - s* (2N,), zero where a feature was unused."""
    @property
    def status(self) -> Literal["running", "task_switched", "finished"]: ...
    @property
    def finished(self) -> bool: ...
    @property
    def outcome(self) -> _Outcome | None: ...
    @property
    def task_index(self) -> int: ...
    @property
    def saturation(self) -> float: ...
    @property
    def used_features(self) -> int: ...

@final
class Ibvs:
    """The IBVS law with missing features, (14) eye-in-hand or (15) eye-to-hand."""

    def __reduce__(self) -> tuple[Any, ...]: ...

    def __new__(
        cls,
        tasks: Task | Sequence[Task],
        *,
        gain: float | dict[str, float] | None = None,
        interaction: Literal["desired", "current", "mean"] = "desired",
        missing: Literal["predict", "drop", "weight"] = "predict",
        rcond: float | None = None,
        mu: float | None = None,
        v_max: float = 1.0,
        w_max: float = 1.5707963267948966,
        continuity_mu: float | None = None,
        min_points: int = 3,
        camera: Camera | None = None,
        weight_window: _ArrayF64 | None = None,
        weight_border: float = 20.0,
        stop: StopRule | None = None,
    ) -> Self: ...
    def control(
        self, features: Estimator | tuple[_ArrayF64, _ArrayF64, _ArrayBool], t: float, *, e_m_c: _PoseLike | None = None
    ) -> ControlOutput:
        """One frame of the law at time t."""
    def reset(self) -> None: ...
    @property
    def n_features(self) -> int: ...
    @property
    def n_tasks(self) -> int: ...
    @property
    def iteration(self) -> int: ...
    @property
    def weights(self) -> _F64: ...

_RobotName: TypeAlias = Literal["ur5", "panda", "iiwa14", "jaco2"]

def bundled_robots() -> list[str]:
    """The bundled robots' names."""

def bundled_urdf(name: _RobotName | str) -> str:
    """The URDF text of a bundled robot."""

@final
class Robot:
    """A serial chain from a bundled robot or a URDF file, with its kinematics."""

    def __new__(
        cls,
        robot: _RobotName | str | None = None,
        *,
        urdf: _StrPath | None = None,
        base: str | None = None,
        tip: str | None = None,
    ) -> Self: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def links(self) -> tuple[str, str]: ...
    @property
    def position_limits(self) -> _F64: ...
    @property
    def velocity_limits(self) -> _F64: ...
    def fk(self, q: _ArrayF64) -> _F64:
        """bMe(q), 4 x 4."""
    def joint_frames(self, q: _ArrayF64) -> list[_F64]: ...
    def jacobian(self, q: _ArrayF64, frame: Literal["tip", "base"] = "tip") -> _F64:
        """The geometric Jacobian (6, dof), linear rows first."""

@final
class EyeInHand:
    """A camera on the robot's tip at eMc."""

    def __new__(cls, robot: Robot | _RobotName | str, e_m_c: _PoseLike) -> Self: ...
    @property
    def dof(self) -> int: ...
    @property
    def e_m_c(self) -> _F64: ...
    def b_m_c(self, q: _ArrayF64) -> _F64: ...
    def joint_velocity(self, q: _ArrayF64, c_v: _ArrayF64) -> _F64:
        """q_dot = eJe^+ eVc c_v (damped least squares, velocity limits)."""
    def camera_twist(self, q: _ArrayF64, q_dot: _ArrayF64) -> _F64:
        """The camera twist (16) of q_dot at q."""

@final
class EyeToHand:
    """A static camera at bMc watching a target carried at eMo."""

    def __new__(cls, robot: Robot | _RobotName | str, b_m_c: _PoseLike, e_m_o: _PoseLike) -> Self: ...
    @property
    def dof(self) -> int: ...
    def c_m_o(self, q: _ArrayF64) -> _F64: ...
    def e_m_c(self, q: _ArrayF64) -> _F64:
        """The camera seen from the effector: the e_m_c of Ibvs.control for (15)."""
    def joint_velocity(self, q: _ArrayF64, e_v: _ArrayF64) -> _F64: ...
    def camera_twist(self, q: _ArrayF64, q_dot: _ArrayF64) -> _F64: ...

@final
class Detector:
    """Dots in uint8 images: threshold, connected components, sub-pixel centroids."""

    def __new__(
        cls,
        width: int,
        height: int,
        *,
        threshold: int = 130,
        background: int = 40,
        min_area: int = 3,
        max_area: int = 20000,
        max_detections: int = 64,
        dark: bool = False,
    ) -> Self: ...
    def detect(self, image: npt.NDArray[np.uint8]) -> _F64:
        """(M, 2) centroids (u, v), pixels, of an (H, W) or (H, W, 3) image."""
    @property
    def areas(self) -> npt.NDArray[np.uint32]: ...
    def __len__(self) -> int: ...

@final
class Tracker:
    """Which detection is which feature: gates around predictions, Hungarian assignment."""

    def __new__(
        cls,
        n: int,
        *,
        max_detections: int = 64,
        gate_px: float = 12.0,
        ambiguity_px: float = 2.0,
        gating: Literal["predicted", "last_seen"] = "predicted",
    ) -> Self: ...
    def associate(
        self, detector: Detector, predicted: _ArrayF64, motion: _ArrayF64 | None = None
    ) -> npt.NDArray[np.int64]:
        """(N,) detection index per feature, -1 when none."""
    def associate_around(self, detector: Detector, centres: _ArrayF64) -> npt.NDArray[np.int64]: ...
    @property
    def statuses(self) -> list[Literal["associated", "no_candidate", "ambiguous", "no_centre"]]: ...
    def reset(self) -> None: ...

def run_scenario(
    source: _StrPath, overrides: dict[str, Any] | None = None
) -> tuple[dict[str, Any], dict[str, Any]]:
    """(log as numpy arrays, summary) of a scenario file or bundled name; releases the GIL."""

def check_scenario(source: _StrPath, overrides: dict[str, Any] | None = None) -> None:
    """Validates a scenario file or bundled scenario."""

def bundled_scenarios() -> list[str]: ...
def bundled_campaigns() -> list[str]: ...
def run_campaign(
    source: _StrPath,
    *,
    episodes: int | None = None,
    seed: int | None = None,
    shard: tuple[int, int] | None = None,
    threads: int | None = None,
    out: _StrPath | None = None,
    plots: bool = False,
) -> dict[str, Any]:
    """rows, aggregate and table of a campaign (file or bundled name); releases the GIL."""

def merge_campaign(
    inputs: Sequence[_StrPath], *, out: _StrPath | None = None, plots: bool = False
) -> dict[str, Any]:
    """rows, aggregate and table of merged campaign shards."""

@final
class Frame:
    """One frame of a simulated run (Simulation.step)."""

    @property
    def k(self) -> int: ...
    @property
    def t(self) -> float: ...
    @property
    def s(self) -> _F64: ...
    @property
    def measured(self) -> _Bool: ...
    @property
    def s_true(self) -> _F64: ...
    @property
    def z_true(self) -> _F64: ...
    @property
    def z_model(self) -> _F64: ...
    @property
    def twist(self) -> _F64: ...
    @property
    def c_m_o(self) -> _F64: ...
    @property
    def c_m_o_model(self) -> _F64 | None: ...
    @property
    def error_norm(self) -> float: ...
    @property
    def task(self) -> int: ...
    @property
    def pose_corrected(self) -> bool: ...
    @property
    def q(self) -> _F64: ...
    @property
    def q_dot(self) -> _F64: ...

@final
class Simulation:
    """A scenario built and stepped frame by frame."""

    def __new__(
        cls, source: _StrPath, overrides: dict[str, Any] | None = None, **kwargs: Any
    ) -> Self: ...
    @staticmethod
    def from_toml(
        text: str, overrides: dict[str, Any] | None = None, *, name: str = "scenario", **kwargs: Any
    ) -> Simulation: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    def step(self) -> Frame | None: ...
    def run(self) -> dict[str, Any]: ...
    def reset(self) -> None: ...
    @property
    def finished(self) -> bool: ...
    @property
    def frames(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def period(self) -> float: ...
    @property
    def camera(self) -> Camera: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def toml(self) -> str: ...
    @property
    def summary(self) -> dict[str, Any] | None: ...
    @property
    def outcome(self) -> str | None: ...
    @property
    def history(self) -> dict[str, Any]: ...
    def plot_p(self, ax: Any = None, **kwargs: Any) -> Any: ...
    def plot_vel(self, ax: Any = None, **kwargs: Any) -> Any: ...
    def plot_pose(self, ax: Any = None, **kwargs: Any) -> Any: ...
    def plot_error(self, ax: Any = None, **kwargs: Any) -> Any: ...

def interaction_matrix(
    points_xy: _ArrayF64, depths: float | _ArrayF64, *, camera: Camera | None = None
) -> _F64:
    """(2N, 6) interaction matrix (3) of N points (Corke's visjac_p)."""

def velocity_twist_matrix(a_m_b: _PoseLike) -> _F64:
    """(6, 6) aVb of aMb (ViSP's vpVelocityTwistMatrix)."""

def solve_pnp(
    o_points: _ArrayF64, s: _ArrayF64, *, camera: Camera | None = None
) -> list[tuple[_F64, float]]:
    """Every candidate pose cMo (4 x 4) with its RMS residual, best first."""

@final
class Mpc:
    """The visibility-constrained predictive controller (vs-mpc), free-flying camera."""

    def __new__(
        cls,
        o_points: _ArrayF64,
        *,
        camera: Camera | None = None,
        window: Sequence[float] | None = None,
        period: float = 0.04,
        config: dict[str, Any] | None = None,
    ) -> Self: ...
    def control(
        self,
        c_m_o_model: _PoseLike,
        s_star: _ArrayF64,
        *,
        s_current: _ArrayF64 | None = None,
        fallback: _ArrayF64 | None = None,
    ) -> MpcOutput: ...
    def planned_features(self) -> _F64: ...
    def reset(self) -> None: ...
    @property
    def config(self) -> dict[str, Any]: ...
    @property
    def n_features(self) -> int: ...
    @property
    def period(self) -> float: ...
    @property
    def window(self) -> tuple[float, float, float, float]: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

@final
class MpcOutput:
    """What Mpc.control decided."""

    @property
    def twist(self) -> _F64: ...
    @property
    def solved(self) -> bool: ...
    @property
    def fallback_reason(self) -> str | None: ...
    @property
    def cost(self) -> float | None: ...
    @property
    def sqp_iterations(self) -> int: ...
    @property
    def max_violation_px(self) -> float | None: ...
