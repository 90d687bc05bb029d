"""A wall-clock fuzz of the Python-facing argument conversion (docs/fuzzing.md).

Not part of the test suite: hypothesis draws a public function or method of
`vservo` and hostile arguments for it (arrays of any dtype, shape, order and
contiguity, nested lists, NaN, infinities, extremes, subnormals, integers far
outside any size, objects whose `__float__` or `__index__` raises), calls it,
and fails when a call

- raises anything but a `vservo.Error`, a `TypeError` (a float argument given
  a non-number, as any Python function taking a float) or an `OverflowError`
  (a Python int too large for a float: Python's own `float(10**400)`), or
  what an argument's own `__float__` raised; a
  `pyo3_runtime.PanicException` is a `BaseException` and fails it too;
- returns a non-finite float anywhere in its result;
- or kills the interpreter (the run then stops with the signal).

    python crates/vs-py/fuzz/fuzz_arguments.py --seconds 600

It reruns hypothesis' search in rounds of `--round` examples until the time is
up, and prints the number of examples run and the first failure, shrunk.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import vservo as vs

O_POINTS = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])
POSE = np.array([0.0, 0.0, 0.6, 0.0, 0.0, 0.1])
Q_UR5 = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])


class Hostile(Exception):
    """What `Raises` raises."""


class Raises:
    """An object whose conversions raise (the error must come out as it is)."""

    def __float__(self):
        raise Hostile("__float__ raises")

    def __index__(self):
        raise Hostile("__index__ raises")


FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1.0, 5e-324, 2.2250738585072014e-308, 1e-300, 1e300, -1e300,
                     1.7976931348623157e308, 1e6, 1e6 + 1, 1e9, 1e154, 1e155]),
    st.floats(-10.0, 10.0),
)
INTS = st.one_of(
    st.sampled_from([0, 1, -1, 2**31, 2**32 - 1, 2**32, 2**62, 2**63, 2**64, -(2**63), 10**30]),
    st.integers(-(2**70), 2**70),
    st.integers(0, 5000),
)
SHAPES = st.one_of(
    st.sampled_from([(4, 4), (6,), (4, 2), (4, 3), (4,), (7,), (3, 3), (0,), (0, 2), (0, 3), (4, 4, 1), (),
                     (1, 2), (1, 3), (3, 2), (5, 2), (5, 3)]),
    hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=9),
)
FLOAT_ARRAYS = hnp.arrays(np.float64, SHAPES, elements=FLOATS)
OTHER_DTYPES = st.sampled_from([np.float32, np.float16, np.int64, np.int8, np.uint8, np.uint32, np.bool_,
                                np.complex128, np.dtype(">f8"), np.dtype("<f8")])
OTHER_ARRAYS = hnp.arrays(OTHER_DTYPES, SHAPES)
NESTED = st.recursive(
    st.one_of(FLOATS, INTS, st.booleans(), st.none(), st.text(max_size=3)),
    lambda inner: st.lists(inner, max_size=8) | st.tuples(inner, inner),
    max_leaves=40,
)
# arrays of the shapes the functions take, with ordinary values and, now and
# then, a hostile one: these reach the numerics rather than the shape checks
NEAR = st.one_of(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), FLOATS)
GOOD_SHAPES = st.sampled_from([(4, 2), (4, 3), (6,), (4,), (3, 2), (3, 3), (5, 2), (5, 3), (1, 2)])
NEAR_ARRAYS = hnp.arrays(np.float64, GOOD_SHAPES, elements=NEAR)
ARRAY_LIKE = st.one_of(
    NEAR_ARRAYS,
    NEAR_ARRAYS,
    NEAR_ARRAYS.map(lambda a: np.asfortranarray(a.T).T),
    NEAR_ARRAYS.map(lambda a: np.repeat(a, 2, axis=-1)[..., ::2]),
    FLOAT_ARRAYS,
    FLOAT_ARRAYS.map(lambda a: a.tolist()),
    FLOAT_ARRAYS.map(lambda a: a.T),
    FLOAT_ARRAYS.map(lambda a: np.asfortranarray(a)),
    FLOAT_ARRAYS.map(lambda a: np.repeat(a, 2, axis=-1)[..., ::2] if a.ndim else a),
    FLOAT_ARRAYS.map(lambda a: a[::-1] if a.ndim else a),
    OTHER_ARRAYS,
    NESTED,
    st.builds(Raises),
    st.none(),
)
SCALAR = st.one_of(FLOATS, INTS, st.builds(Raises), st.booleans(), st.none())
INT_ARG = st.one_of(INTS, FLOATS, st.builds(Raises), st.booleans(), st.none())
POSE6 = hnp.arrays(np.float64, (6,), elements=st.one_of(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0), FLOATS))
POSE_LIKE = st.one_of(ARRAY_LIKE, POSE6, POSE6.map(lambda v: _matrix(v)), st.just(POSE))


def _matrix(v):
    try:
        return vs.pose_matrix(v)
    except vs.Error:
        return v
NAMES = st.one_of(st.sampled_from(list(vs.SCHEMES) + ["ur5", "panda", "", "nope"]), st.text(max_size=20))


def finite(value, depth=0):
    """True when every float in a result (arrays, tuples, lists, dicts, the
    package's objects' properties) is finite."""
    if depth > 4:
        return True
    if isinstance(value, (float, np.floating)):
        return math.isfinite(value)
    if isinstance(value, np.ndarray):
        return value.dtype.kind not in "fc" or bool(np.all(np.isfinite(value)))
    if isinstance(value, (list, tuple)):
        return all(finite(v, depth + 1) for v in value)
    if isinstance(value, dict):
        return all(finite(v, depth + 1) for v in value.values())
    if value is None or isinstance(value, (bool, int, str)):
        return True
    for name in dir(value):
        if name.startswith("_"):
            continue
        try:
            v = getattr(value, name)
        except vs.Error:
            continue
        if not callable(v) and not finite(v, depth + 1):
            return False
    return True


def estimator(scheme="pose_pred_pose_corr"):
    e = vs.Estimator(O_POINTS, scheme, POSE)
    e.correct(vs.project(POSE, O_POINTS)[0])
    return e


def law(**kw):
    return vs.Ibvs(vs.Task.from_pose([0, 0, 0.5, 0, 0, 0], O_POINTS), **kw)


def control(lw, features, t=0.0, **kw):
    out = lw.control(features, t, **kw)
    return out.twist, out.error_norm, out.saturation, out.status, lw.weights


def detector():
    d = vs.Detector(64, 48)
    img = np.full((48, 64), 40, np.uint8)
    img[10:15, 10:15] = 220
    img[30:35, 40:45] = 220
    d.detect(img)
    return d


# (name, strategy of the call's arguments, the call)
CALLS = [
    ("pose_matrix", st.tuples(POSE_LIKE), lambda a: vs.pose_matrix(*a)),
    ("pose_vector", st.tuples(POSE_LIKE), lambda a: vs.pose_vector(*a)),
    ("twist_log", st.tuples(POSE_LIKE), lambda a: vs.twist_log(*a)),
    ("twist_exp", st.tuples(ARRAY_LIKE, SCALAR), lambda a: vs.twist_exp(a[0], dt=a[1])),
    ("project", st.tuples(POSE_LIKE, ARRAY_LIKE), lambda a: vs.project(*a)),
    ("Camera", st.tuples(SCALAR, SCALAR, SCALAR, SCALAR, INT_ARG, INT_ARG), lambda a: vs.Camera(*a)),
    ("Camera.to_pixels", st.tuples(SCALAR, ARRAY_LIKE), lambda a: vs.Camera(px=a[0]).to_pixels(a[1])),
    ("Camera.to_normalized", st.tuples(SCALAR, ARRAY_LIKE), lambda a: vs.Camera(py=a[0]).to_normalized(a[1])),
    ("Measurements", st.tuples(INT_ARG), lambda a: vs.Measurements(*a)),
    ("Measurements.set", st.tuples(ARRAY_LIKE, ARRAY_LIKE), lambda a: vs.Measurements(4).set(*a)),
    ("Measurements.set_pixels", st.tuples(ARRAY_LIKE, ARRAY_LIKE),
     lambda a: vs.Measurements(4).set_pixels(a[0], vs.Camera(), a[1])),
    ("Measurements.hide", st.tuples(INT_ARG), lambda a: vs.Measurements(4).hide(*a)),
    ("Estimator", st.tuples(ARRAY_LIKE, NAMES, POSE_LIKE, INT_ARG, SCALAR, INT_ARG, SCALAR),
     lambda a: vs.Estimator(a[0], a[1], a[2], iterations=a[3], tolerance=a[4], min_points=a[5],
                            min_pivot_ratio=a[6])),
    ("Estimator.correct", st.tuples(st.sampled_from(vs.SCHEMES), ARRAY_LIKE, ARRAY_LIKE),
     lambda a: estimator(a[0]).correct(a[1], a[2])),
    ("Estimator.correct(camera)", st.tuples(st.sampled_from(vs.SCHEMES), ARRAY_LIKE, SCALAR),
     lambda a: estimator(a[0]).correct(a[1], camera=vs.Camera(px=a[2], py=a[2]))),
    ("Estimator.predict", st.tuples(st.sampled_from(vs.SCHEMES), ARRAY_LIKE, SCALAR),
     lambda a: (lambda e: (e.predict(a[1], a[2]), e.estimate(), e.c_m_o_model))(estimator(a[0]))),
    ("Estimator.predict(displacement)", st.tuples(st.sampled_from(vs.SCHEMES), POSE_LIKE),
     lambda a: (lambda e: (e.predict(displacement=a[1]), e.estimate(), e.c_m_o_model))(estimator(a[0]))),
    ("Estimator.reset", st.tuples(POSE_LIKE), lambda a: estimator().reset(*a)),
    ("Task", st.tuples(ARRAY_LIKE, ARRAY_LIKE), lambda a: vs.Task(*a)),
    ("Task.from_pose", st.tuples(POSE_LIKE, ARRAY_LIKE), lambda a: vs.Task.from_pose(*a)),
    ("StopRule", st.tuples(SCALAR, INT_ARG, INT_ARG, SCALAR), lambda a: vs.StopRule(*a)),
    ("Ibvs", st.tuples(SCALAR, SCALAR, SCALAR, SCALAR, SCALAR, INT_ARG, SCALAR),
     lambda a: law(gain=a[0], rcond=a[1], v_max=a[2], w_max=a[3], continuity_mu=a[4], min_points=a[5],
                   weight_border=a[6])),
    ("Ibvs(weight)", st.tuples(ARRAY_LIKE, SCALAR),
     lambda a: law(missing="weight", camera=vs.Camera(), weight_window=a[0], weight_border=a[1])),
    ("Ibvs.control", st.tuples(st.sampled_from(["desired", "current", "mean"]),
                               st.sampled_from(["predict", "drop", "weight"]), ARRAY_LIKE, ARRAY_LIKE, ARRAY_LIKE,
                               SCALAR),
     lambda a: control(law(interaction=a[0], missing=a[1], stop=vs.StopRule(diverge_above=math.inf)),
                       (a[2], a[3], a[4]), a[5])),
    ("Ibvs.control(e_m_c)", st.tuples(POSE_LIKE), lambda a: control(law(), estimator(), 0.0, e_m_c=a[0])),
    ("Robot.fk", st.tuples(st.sampled_from(["ur5", "panda", "iiwa14", "jaco2"]), ARRAY_LIKE),
     lambda a: vs.Robot(a[0]).fk(a[1])),
    ("Robot.jacobian", st.tuples(ARRAY_LIKE, st.sampled_from(["tip", "base", "x"])),
     lambda a: vs.Robot("ur5").jacobian(a[0], frame=a[1])),
    ("EyeInHand", st.tuples(POSE_LIKE, ARRAY_LIKE, ARRAY_LIKE),
     lambda a: (lambda r: (r.b_m_c(a[1]), r.joint_velocity(a[1], a[2]), r.camera_twist(a[1], a[2])))(
         vs.EyeInHand("ur5", a[0]))),
    ("EyeInHand.joint_velocity", st.tuples(ARRAY_LIKE), lambda a: vs.EyeInHand("ur5", POSE).joint_velocity(Q_UR5, a[0])),
    ("EyeToHand", st.tuples(POSE_LIKE, POSE_LIKE, ARRAY_LIKE),
     lambda a: (lambda r: (r.c_m_o(Q_UR5), r.e_m_c(Q_UR5), r.joint_velocity(Q_UR5, a[2]),
                           r.camera_twist(Q_UR5, a[2])))(vs.EyeToHand("ur5", a[0], a[1]))),
    ("Detector", st.tuples(INT_ARG, INT_ARG, INT_ARG, INT_ARG, INT_ARG, INT_ARG, INT_ARG),
     lambda a: vs.Detector(a[0], a[1], threshold=a[2], background=a[3], min_area=a[4], max_area=a[5],
                           max_detections=a[6])),
    ("Detector.detect", st.tuples(st.one_of(hnp.arrays(np.uint8, SHAPES), ARRAY_LIKE)),
     lambda a: vs.Detector(9, 9, dark=True, min_area=0).detect(a[0])),
    ("Tracker", st.tuples(INT_ARG, INT_ARG, SCALAR, SCALAR),
     lambda a: vs.Tracker(a[0], max_detections=a[1], gate_px=a[2], ambiguity_px=a[3])),
    ("Tracker.associate", st.tuples(SCALAR, ARRAY_LIKE, ARRAY_LIKE),
     lambda a: (lambda t: (t.associate(detector(), a[1], a[2]), t.statuses))(vs.Tracker(4, gate_px=a[0]))),
    ("Tracker.associate_around", st.tuples(ARRAY_LIKE), lambda a: vs.Tracker(4).associate_around(detector(), a[0])),
]

ALLOWED = (vs.Error, TypeError, OverflowError, Hostile)
COUNT = {"examples": 0, "raised": 0}


@given(st.data())
def one_call(data):
    name, args, call = data.draw(st.sampled_from(CALLS), label="function")
    a = data.draw(args, label=name)
    COUNT["examples"] += 1
    try:
        result = call(a)
    except ALLOWED:
        COUNT["raised"] += 1
        return
    assert finite(result), f"{name}: non-finite result {result!r}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=600.0)
    parser.add_argument("--round", type=int, default=20000, help="examples per hypothesis run")
    args = parser.parse_args()
    run = settings(max_examples=args.round, deadline=None, database=None,
                   suppress_health_check=list(HealthCheck))(one_call)
    start = time.monotonic()
    rounds = 0
    while time.monotonic() - start < args.seconds:
        rounds += 1
        try:
            run()
        except Exception as e:  # the first failure, shrunk: report and stop
            print(f"FAILED after {COUNT['examples']} examples: {type(e).__name__}: {e}")
            return 1
        print(f"round {rounds}: {COUNT['examples']} examples ({COUNT['raised']} refused) in "
              f"{time.monotonic() - start:.0f} s", flush=True)
    print(f"done: {COUNT['examples']} examples, {COUNT['raised']} refused with an allowed error, "
          f"0 failures, {time.monotonic() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
