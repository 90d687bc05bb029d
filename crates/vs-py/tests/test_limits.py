"""Hostile arguments: every size is bounded before anything is allocated, every
integer argument that does not fit is a vservo exception (never an abort, a
``PanicException``, an ``OverflowError`` or a ``TypeError``), and no float
result is NaN or inf. The cases are the reproducers of the reliability
issue."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

import vservo as vs

O_POINTS = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])
MODEL = np.array([0.0, 0.0, 0.6, 0.0, 0.0, 0.1])
TASK = vs.Task.from_pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS)

#: the values every integer argument is swept over, and a few non-integers
HOSTILE_INTS = [0, 1, 2**31, 2**32 - 1, 2**62, -1, 2**64, -(2**70), True, 2.0, "4", None]

#: each constructor (or sizing method) with its integer arguments: a callable
#: taking the argument's name and value
CONSTRUCTORS = {
    "Camera": (lambda **kw: vs.Camera(**kw), ["width", "height"]),
    "Measurements": (lambda n: vs.Measurements(n), ["n"]),
    "Measurements.hide": (lambda i: vs.Measurements(4).hide(i), ["i"]),
    "Estimator": (
        lambda **kw: vs.Estimator(O_POINTS, "pose_pred_pose_corr", MODEL, **kw),
        ["iterations", "min_points"],
    ),
    "StopRule": (lambda **kw: vs.StopRule(**kw), ["frames", "max_iterations"]),
    "Ibvs": (lambda **kw: vs.Ibvs(TASK, **kw), ["min_points"]),
    "Detector": (
        lambda **kw: vs.Detector(**({"width": 64, "height": 48} | kw)),
        ["width", "height", "threshold", "background", "min_area", "max_area", "max_detections"],
    ),
    "Tracker": (lambda **kw: vs.Tracker(**({"n": 4} | kw)), ["n", "max_detections"]),
    # the argument is converted before the file is looked for
    "run_campaign": (lambda threads: vs.run_campaign("/nonexistent/c.toml", threads=threads), ["threads"]),
}

SWEEP = [
    (ctor, arg, value)
    for ctor, (_, args) in CONSTRUCTORS.items()
    for arg in args
    for value in HOSTILE_INTS
]


@pytest.mark.parametrize("ctor, arg, value", SWEEP, ids=[f"{c}-{a}-{v!r}" for c, a, v in SWEEP])
def test_integer_arguments_raise_only_vservo_errors(ctor, arg, value):
    make, _ = CONSTRUCTORS[ctor]
    try:
        make(**{arg: value})
    except vs.NotFoundError:
        assert ctor == "run_campaign"
    except vs.Error as e:
        # the message names the argument or the value
        assert arg in str(e) or str(value) in str(e) or "feature index" in str(e), str(e)
    # anything else (BaseException included: PanicException) fails the test


@pytest.mark.parametrize(
    "make",
    [
        lambda: vs.Measurements(10**11),
        lambda: vs.Measurements(2**62),
        lambda: vs.Tracker(10**10),
        lambda: vs.Tracker(2**62),
        lambda: vs.Tracker(4, max_detections=2**62),
        lambda: vs.Detector(640, 480, max_detections=10**10),
        lambda: vs.Detector(2**32 - 1, 2**32 - 1),
        lambda: vs.Detector(100000, 100000),
        lambda: vs.Detector(65536, 65536),
        lambda: vs.Measurements(1025),
        lambda: vs.Tracker(1025),
        lambda: vs.Detector(64, 48, max_detections=4097),
    ],
    ids=[
        "Measurements(1e11)",
        "Measurements(2**62)",
        "Tracker(1e10)",
        "Tracker(2**62)",
        "Tracker(max_detections=2**62)",
        "Detector(max_detections=1e10)",
        "Detector(2**32-1)",
        "Detector(100000)",
        "Detector(65536)",
        "Measurements(1025)",
        "Tracker(1025)",
        "Detector(max_detections=4097)",
    ],
)
def test_sizes_above_their_bound_are_refused(make):
    with pytest.raises(vs.InvalidValueError):
        make()


def test_sizes_at_their_bound_are_accepted():
    assert len(vs.Measurements(1024)) == 1024
    vs.Tracker(1024, max_detections=4096)
    vs.Detector(8192, 8192, max_detections=4096)  # 2**26 pixels
    vs.Detector(65536, 1)
    vs.Camera(width=65536, height=65536)
    vs.Detector(64, 48, threshold=np.int64(200), background=np.uint8(10))  # numpy integers


def test_non_finite_results_are_refused():
    with pytest.raises(vs.InvalidValueError, match="twist_exp"):
        vs.twist_exp([1e300] * 6)
    with pytest.raises(vs.InvalidValueError, match="twist_exp"):
        vs.twist_exp([0.1, 0.0, 0.0, 0.0, 0.2, 0.0], dt=1e300)
    cam = vs.Camera()
    with pytest.raises(vs.InvalidValueError, match=r"s\[0, 0\]"):
        cam.to_pixels([[math.nan, 0.0]])
    with pytest.raises(vs.InvalidValueError, match=r"s\[0, 0\]"):
        cam.to_pixels([[1e308, 0.0]])
    with pytest.raises(vs.InvalidValueError, match=r"uv\[1, 1\]"):
        cam.to_normalized([[0.0, 0.0], [0.0, math.inf]])
    # the largest accepted values give finite results
    assert np.isfinite(cam.to_pixels([[1e6, -1e6]])).all()
    assert np.isfinite(cam.to_normalized([[1e9, -1e9]])).all()
    assert np.isfinite(vs.twist_exp([1e3] * 6, dt=1e3)).all()


def test_correct_refuses_huge_measurements():
    est = vs.Estimator(O_POINTS, "pose_pred_pose_corr", MODEL)
    with pytest.raises(vs.InvalidValueError, match="exceed"):
        est.correct(np.full((4, 2), 1e300))
    with pytest.raises(vs.InvalidValueError, match="focal length"):
        vs.Camera(px=1e-300)
    # a focal length at its lower bound and pixels far off the image: the
    # normalized coordinates are refused, not taken as 1e13
    with pytest.raises(vs.InvalidValueError, match="exceed"):
        est.correct(np.full((4, 2), 1e7), camera=vs.Camera(px=1e-3, py=1e-3))
    report = est.correct(vs.project(MODEL, O_POINTS)[0])
    assert math.isfinite(report.residual) and math.isfinite(report.innovation)


def test_control_refuses_huge_features():
    law = vs.Ibvs(TASK, stop=vs.StopRule(diverge_above=math.inf))
    s = np.full((4, 2), 1e300)
    z = np.full(4, 0.5)
    m = np.ones(4, dtype=bool)
    with pytest.raises(vs.InvalidValueError, match=r"s\[0\]"):
        law.control((s, z, m), 0.0)
    with pytest.raises(vs.InvalidValueError, match=r"z\[0\]"):
        law.control((np.zeros((4, 2)), np.full(4, 1e300), m), 0.0)
    out = law.control((np.full((4, 2), 1e6), z, m), 0.0)
    assert np.isfinite(out.twist).all() and math.isfinite(out.error_norm)


def test_pose_matrix_refuses_what_is_not_rigid():
    with pytest.raises(vs.InvalidValueError, match="bottom row"):
        vs.pose_matrix(np.ones((4, 4)))
    bottom = np.eye(4)
    bottom[3, 0] = 5.0
    with pytest.raises(vs.InvalidValueError, match="bottom row"):
        vs.pose_matrix(bottom)
    good = vs.pose_matrix([0.1, 0.2, 0.3, 0.4, -0.5, 0.6])
    with pytest.raises(vs.InvalidValueError, match="bottom row"):
        vs.pose_matrix(good.T)  # the translation in the bottom row
    scaled = good.copy()
    scaled[:3, :3] *= 1.01
    with pytest.raises(vs.InvalidValueError, match="not a rotation"):
        vs.pose_matrix(scaled)
    mirrored = good.copy()
    mirrored[:3, 2] *= -1.0
    with pytest.raises(vs.InvalidValueError, match="reflection"):
        vs.pose_matrix(mirrored)
    # the same checks wherever a pose is an argument
    with pytest.raises(vs.InvalidValueError, match="not a rotation"):
        vs.Estimator(O_POINTS, "pose_pred_pose_corr", np.diag([2.0, 2.0, 2.0, 1.0]))
    # a matrix printed with 8 significant digits is a rotation
    np.testing.assert_allclose(vs.pose_matrix(np.round(good, 8)), good, atol=1e-7)


def test_reprs():
    assert repr(vs.Robot("ur5")).startswith("Robot('ur5', base=")
    assert "dof=6" in repr(vs.Robot("ur5"))
    assert repr(vs.Robot("Panda")).startswith("Robot('panda'")
    assert repr(vs.StopRule()) == (
        "StopRule(eps=1e-5, frames=5, max_iterations=10000, diverge_above=10.0, require_measured=False)"
    )
    assert repr(vs.StopRule(diverge_above=math.inf)).endswith("diverge_above=inf, require_measured=False)")
    assert repr(TASK) == "Task(n_features=4, z_star in [0.5, 0.5] m)"
    assert repr(vs.Ibvs(TASK, missing="drop")) == (
        "Ibvs(n_features=4, n_tasks=1, interaction='desired', missing='drop', iteration=0)"
    )


@pytest.mark.parametrize(
    "obj",
    [
        vs.Camera,
        vs.Measurements,
        vs.Estimator,
        vs.Task,
        vs.StopRule,
        vs.Ibvs,
        vs.Robot,
        vs.EyeInHand,
        vs.EyeToHand,
        vs.Detector,
        vs.Tracker,
        vs.twist_exp,
        vs.run_campaign,
    ],
)
def test_signatures_show_the_real_defaults(obj):
    sig = inspect.signature(obj)
    for p in sig.parameters.values():
        assert p.default is not Ellipsis, f"{obj.__name__}: {p.name} = ..."


def test_signature_defaults_are_the_behaviour():
    assert inspect.signature(vs.StopRule).parameters["max_iterations"].default == 10000
    assert vs.StopRule().max_iterations == 10000
    assert inspect.signature(vs.Ibvs).parameters["w_max"].default == math.pi / 2
    assert inspect.signature(vs.Estimator).parameters["min_pivot_ratio"].default == 1e-8
    assert inspect.signature(vs.Detector).parameters["max_detections"].default == 64
    assert inspect.signature(vs.Camera).parameters["width"].default == vs.Camera().width


def test_scheme_names_are_the_estimators():
    assert vs.SCHEMES == tuple(vs.scheme_names())
    assert vs.SCHEMES[:4] == (
        "image_pred_image_corr",
        "image_pred_pose_corr",
        "pose_pred_image_corr",
        "pose_pred_pose_corr",
    )
    assert len(set(vs.SCHEMES)) == len(vs.SCHEMES)
    for name in vs.SCHEMES:
        assert vs.Estimator(O_POINTS, name, MODEL).scheme == name
