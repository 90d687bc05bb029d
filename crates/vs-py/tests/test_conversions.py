"""Property tests of the argument conversions: poses, points, features, twists
and joint vectors given as arrays of any shape and dtype, nested lists, NaN,
inf and huge values, or other objects. Whatever comes in, a call returns
finite numbers or raises a vservo exception: never another exception, never
a crash of the interpreter."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import vservo as vs

O_POINTS = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])
MODEL = np.array([0.0, 0.0, 0.6, 0.0, 0.0, 0.1])

# the values that break numerics: NaN, infinities, the extremes, subnormals
FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1.0, 1e-300, 5e-324, 1e300, -1e300, 1.7976931348623157e308]),
    st.floats(-10.0, 10.0),
)
# shapes near the expected ones ((4, 4), (6,), (N, 2), (N, 3), (7,)) and others
SHAPES = st.one_of(
    st.sampled_from([(4, 4), (6,), (4, 2), (4, 3), (7,), (4,), (3, 3), (0,), (0, 2), (4, 4, 1), ()]),
    hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=8),
)
FLOAT_ARRAYS = hnp.arrays(np.float64, SHAPES, elements=FLOATS)
OTHER_ARRAYS = hnp.arrays(
    st.sampled_from([np.float32, np.int64, np.uint8, np.bool_, np.complex128]), SHAPES
)
NESTED = st.recursive(
    st.one_of(FLOATS, st.integers(-(2**70), 2**70), st.booleans(), st.none(), st.text(max_size=3)),
    lambda inner: st.lists(inner, max_size=8) | st.tuples(inner, inner),
    max_leaves=40,
)
# anything a caller may pass where an array is expected
ARRAY_LIKE = st.one_of(
    FLOAT_ARRAYS,
    FLOAT_ARRAYS.map(lambda a: a.tolist()),
    FLOAT_ARRAYS.map(lambda a: a.T),  # not contiguous
    OTHER_ARRAYS,
    NESTED,
    st.builds(object),
    st.dictionaries(st.text(max_size=2), FLOATS, max_size=2),
)
# float arguments take numbers (a str or None there is Python's TypeError, as
# for any function taking a float)
SCALAR = st.one_of(FLOATS, st.integers(-(2**70), 2**70))

SETTINGS = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


def finite_leaves(value):
    """True when every float in a result (arrays, tuples, reports) is finite
    (NaN is allowed where documented: the unlimited joints' limits)."""
    if isinstance(value, np.ndarray):
        return value.dtype.kind != "f" or bool(np.isfinite(value).all())
    if isinstance(value, (tuple, list)):
        return all(finite_leaves(v) for v in value)
    if isinstance(value, float):
        return np.isfinite(value)
    return True


def call(f, *args, **kwargs):
    """Calls f; a vservo exception is an answer, the result must be finite."""
    try:
        out = f(*args, **kwargs)
    except vs.Error:
        return None
    assert finite_leaves(out), out
    return out


@SETTINGS
@given(ARRAY_LIKE)
def test_pose_functions(a):
    call(vs.pose_matrix, a)
    call(vs.pose_vector, a)
    call(vs.twist_log, a)


@SETTINGS
@given(ARRAY_LIKE, st.one_of(FLOATS, st.integers(-(2**70), 2**70)))
def test_twist_exp(v, dt):
    call(vs.twist_exp, v)
    call(vs.twist_exp, v, dt)


@SETTINGS
@given(ARRAY_LIKE, ARRAY_LIKE)
def test_project(pose, points):
    call(vs.project, pose, points)
    call(vs.project, MODEL, points)
    call(vs.project, pose, O_POINTS)


@SETTINGS
@given(ARRAY_LIKE)
def test_camera_conversions(a):
    cam = vs.Camera()
    call(cam.to_pixels, a)
    call(cam.to_normalized, a)


@SETTINGS
@given(ARRAY_LIKE, ARRAY_LIKE, ARRAY_LIKE)
def test_estimator(points, model, measurements):
    call(vs.Estimator, points, "pose_pred_pose_corr", model)
    est = vs.Estimator(O_POINTS, "pose_pred_pose_corr", MODEL)
    call(est.correct, measurements)
    call(est.correct, measurements, camera=vs.Camera())
    call(est.correct, np.zeros((4, 2)), measurements)
    call(est.reset, model)
    call(est.predict, displacement=model)
    call(est.estimate)


@SETTINGS
@given(ARRAY_LIKE, SCALAR)
def test_estimator_predict_twist(c_v, tau):
    est = vs.Estimator(O_POINTS, "pose_pred_pose_corr", MODEL)
    call(est.predict, c_v, tau)
    call(est.predict, np.zeros(6), tau)
    call(est.estimate)


@SETTINGS
@given(ARRAY_LIKE, ARRAY_LIKE, ARRAY_LIKE, SCALAR)
def test_task_and_control(s, z, measured, t):
    call(vs.Task, s, z)
    call(vs.Task.from_pose, s, O_POINTS)
    law = vs.Ibvs(vs.Task.from_pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS))
    call(law.control, (s, z, measured), 0.0)
    call(law.control, (s, np.full(4, 0.5), np.ones(4, dtype=bool)), 0.0)
    call(law.control, (np.zeros((4, 2)), np.full(4, 0.5), np.ones(4, dtype=bool)), t)
    call(law.control, (np.zeros((4, 2)), np.full(4, 0.5), np.ones(4, dtype=bool)), 1e9, e_m_c=s)


PANDA = vs.Robot("panda")
RIG = vs.EyeInHand(PANDA, np.eye(4))


@SETTINGS
@given(ARRAY_LIKE, ARRAY_LIKE)
def test_robot_and_rig(q, v):
    call(PANDA.fk, q)
    call(PANDA.jacobian, q)
    call(RIG.b_m_c, q)
    call(RIG.joint_velocity, q, v)
    call(RIG.joint_velocity, np.zeros(7), v)
    call(RIG.camera_twist, np.zeros(7), q)
    call(vs.EyeInHand, PANDA, v)


@SETTINGS
@given(ARRAY_LIKE, ARRAY_LIKE)
def test_measurements_and_tracker(s, visible):
    m = vs.Measurements(4)
    call(m.set, s)
    call(m.set, np.zeros((4, 2)), visible)
    call(m.set_pixels, s, vs.Camera())
    det = vs.Detector(32, 24)
    det.detect(np.zeros((24, 32), dtype=np.uint8))
    trk = vs.Tracker(4)
    call(trk.associate, det, s)
    call(trk.associate, det, np.zeros((4, 2)), visible)
    call(trk.associate_around, det, s)
    call(det.detect, s)


@pytest.mark.parametrize("image", [np.zeros((24, 32), dtype=np.uint8), np.full((24, 32, 3), 255, dtype=np.uint8)])
def test_detect_fixed_images(image):
    det = vs.Detector(32, 24)
    assert call(det.detect, image).shape[1] == 2
