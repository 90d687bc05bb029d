"""vservo: image-based visual servoing that keeps working when features are
missing (Cazy et al., ICRA 2015), from Python.

The per-frame step, as in the Rust crates::

    report = est.correct(s, visible)          # (9) or (10)(11)
    out = law.control(est, t)                 # (14): camera twist
    q_dot = rig.joint_velocity(q, out.twist)  # eJe^+ eVc c_v
    est.predict(displacement=c0_m_c1)         # (4)(5) or (8)

See docs/python.md.
"""

from . import plots
from ._errors import Error, InvalidValueError, NotFoundError, ShapeError
from ._vservo import (
    Camera,
    ControlOutput,
    CorrectionReport,
    Detector,
    Estimator,
    EyeInHand,
    EyeToHand,
    Frame,
    Ibvs,
    Measurements,
    Mpc,
    MpcOutput,
    Robot,
    Simulation,
    StopRule,
    Task,
    Tracker,
    __version__,
    bundled_campaigns,
    bundled_robots,
    bundled_scenarios,
    bundled_urdf,
    check_scenario,
    interaction_matrix,
    merge_campaign,
    pose_matrix,
    pose_vector,
    project,
    run_campaign,
    run_scenario,
    scheme_names,
    solve_pnp,
    twist_exp,
    twist_log,
    velocity_twist_matrix,
)

#: The prediction/correction schemes `Estimator` accepts, by their scenario
#: names (the paper's four first), as the Rust side lists them.
SCHEMES: tuple[str, ...] = tuple(scheme_names())

__all__ = [
    "Camera",
    "ControlOutput",
    "CorrectionReport",
    "Detector",
    "Error",
    "Estimator",
    "EyeInHand",
    "EyeToHand",
    "Frame",
    "Ibvs",
    "InvalidValueError",
    "Measurements",
    "Mpc",
    "MpcOutput",
    "NotFoundError",
    "Robot",
    "Simulation",
    "SCHEMES",
    "ShapeError",
    "StopRule",
    "Task",
    "Tracker",
    "__version__",
    "bundled_campaigns",
    "bundled_robots",
    "bundled_scenarios",
    "bundled_urdf",
    "check_scenario",
    "interaction_matrix",
    "merge_campaign",
    "plots",
    "pose_matrix",
    "pose_vector",
    "project",
    "run_campaign",
    "run_scenario",
    "scheme_names",
    "solve_pnp",
    "twist_exp",
    "twist_log",
    "velocity_twist_matrix",
]
