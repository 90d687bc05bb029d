"""The pieces a ViSP or Corke user calls directly: the interaction matrix,
the error vector, velocity twist matrices, PnP with every candidate, the
camera's K and field of view, the MPC."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import vservo as vs

O_POINTS = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])
START = np.array([-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])  # the paper's x(t0)
DESIRED = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
SETTINGS = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def visjac_p(s, z):
    """Corke's `visjac_p` in normalized coordinates, written from (3)."""
    rows = []
    for (x, y), zi in zip(s, z):
        rows.append([-1 / zi, 0, x / zi, x * y, -(1 + x * x), y])
        rows.append([0, -1 / zi, y / zi, 1 + y * y, -x * y, -x])
    return np.array(rows)


def test_interaction_matrix_is_3_and_predicts_the_motion():
    s, z = vs.project(START, O_POINTS)
    l = vs.interaction_matrix(s, z)
    assert l.shape == (8, 6) and l.dtype == np.float64
    np.testing.assert_allclose(l, visjac_p(s, z), rtol=1e-15)
    # s_dot = L c_v: the projection after a small motion exp(dt c_v^) of the
    # camera, cMo(dt) = exp(dt c_v^)^-1 cMo
    c_v = np.array([0.02, -0.01, 0.03, 0.05, -0.04, 0.1])
    dt = 1e-6
    s1, _ = vs.project(np.linalg.inv(vs.twist_exp(c_v, dt)) @ vs.pose_matrix(START), O_POINTS)
    # central in nothing: first order, error O(dt |v|^2) ~ 1e-8 relative
    np.testing.assert_allclose((s1 - s).ravel() / dt, l @ c_v, rtol=1e-4, atol=1e-9)
    # one depth for all, and pixels with a camera
    np.testing.assert_allclose(vs.interaction_matrix(s, 0.5), visjac_p(s, [0.5] * 4))
    cam = vs.Camera()
    np.testing.assert_allclose(vs.interaction_matrix(cam.to_pixels(s), z, camera=cam), l, atol=1e-14)


@pytest.mark.parametrize(
    "s, z, error, message",
    [
        ([[0.0, 0.0]], 0.0, vs.InvalidValueError, "depths\\[0\\] = 0"),
        ([[0.0, 0.0]], -1.0, vs.InvalidValueError, "in front"),
        ([[0.0, 0.0]], float("nan"), vs.InvalidValueError, "depths"),
        ([[0.0, 0.0], [0.1, 0.1]], [1.0], vs.ShapeError, "depths"),
        ([[1e300, 0.0]], 1.0, vs.InvalidValueError, "points_xy"),
        ([[0.0, 0.0, 0.0]], 1.0, vs.ShapeError, "points_xy"),
        (np.zeros((0, 2)), 1.0, vs.InvalidValueError, "0 points"),
    ],
)
def test_interaction_matrix_refuses(s, z, error, message):
    with pytest.raises(error, match=message):
        vs.interaction_matrix(s, z)


@SETTINGS
@given(
    hnp.arrays(np.float64, st.tuples(st.integers(0, 5), st.integers(1, 3)),
               elements=st.floats(allow_nan=True, allow_infinity=True)),
    st.one_of(st.floats(allow_nan=True), hnp.arrays(np.float64, st.integers(0, 5))),
)
def test_interaction_matrix_any_input(s, z):
    try:
        l = vs.interaction_matrix(s, z)
    except vs.Error:
        return
    assert np.all(np.isfinite(l)) and l.shape == (2 * len(s), 6)


def test_error_vector_of_a_control_output():
    s, z = vs.project(START, O_POINTS)
    task = vs.Task.from_pose(DESIRED, O_POINTS)
    out = vs.Ibvs(task).control((s, z, np.ones(4, bool)), 0.0)
    np.testing.assert_allclose(out.error, (s - task.s_star).ravel(), rtol=1e-15)
    assert np.linalg.norm(out.error) == pytest.approx(out.error_norm, rel=1e-14)
    # the law (14) at the desired interaction: c_v = -lambda L*^+ e
    l_star = vs.interaction_matrix(task.s_star, task.z_star)
    np.testing.assert_allclose(out.twist, -0.5 * np.linalg.pinv(l_star) @ out.error, atol=1e-12)
    # a feature the law drops has no error entry
    measured = np.array([True, True, True, False])
    dropped = vs.Ibvs(task, missing="drop").control((s, z, measured), 0.0)
    assert np.all(dropped.error[6:] == 0.0) and np.all(dropped.error[:6] == out.error[:6])
    assert np.linalg.norm(dropped.error) == pytest.approx(dropped.error_norm, rel=1e-14)


def test_velocity_twist_matrix():
    a_m_b = vs.pose_matrix([0.1, -0.2, 0.3, 0.4, -0.5, 0.6])
    v = vs.velocity_twist_matrix(a_m_b)
    r, t = a_m_b[:3, :3], a_m_b[:3, 3]
    skew = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    np.testing.assert_allclose(v[:3, :3], r, atol=1e-15)
    np.testing.assert_allclose(v[:3, 3:], skew @ r, atol=1e-15)
    np.testing.assert_allclose(v[3:, 3:], r, atol=1e-15)
    assert np.all(v[3:, :3] == 0.0)
    # the inverse pose gives the inverse matrix
    np.testing.assert_allclose(vs.velocity_twist_matrix(np.linalg.inv(a_m_b)) @ v, np.eye(6), atol=1e-14)
    # a motion seen from a: aMb exp(b_v^) aMb^-1 = exp((aVb b_v)^)
    b_v = np.array([0.3, -0.1, 0.2, 0.5, 0.2, -0.4])
    np.testing.assert_allclose(a_m_b @ vs.twist_exp(b_v) @ np.linalg.inv(a_m_b), vs.twist_exp(v @ b_v), atol=1e-13)
    with pytest.raises(vs.InvalidValueError):
        vs.velocity_twist_matrix(np.ones((4, 4)))
    with pytest.raises(vs.ShapeError):
        vs.velocity_twist_matrix([1.0, 2.0])


def test_solve_pnp_every_candidate():
    s, _ = vs.project(START, O_POINTS)
    candidates = vs.solve_pnp(O_POINTS, s)
    # a planar target: the pose and the other side of the planar ambiguity
    assert 1 <= len(candidates) <= 2
    best, rms = candidates[0]
    np.testing.assert_allclose(best, vs.pose_matrix(START), atol=1e-9)
    assert rms < 1e-12 and [c[1] for c in candidates] == sorted(c[1] for c in candidates)
    # pixels through the camera
    cam = vs.Camera()
    np.testing.assert_allclose(vs.solve_pnp(O_POINTS, cam.to_pixels(s), camera=cam)[0][0], best, atol=1e-9)
    # 3 points: P3P, every candidate reprojects exactly, the truth among them
    three = vs.solve_pnp(O_POINTS[:3], s[:3])
    assert 1 <= len(three) <= 4
    for c_m_o, r in three:
        s3, z3 = vs.project(c_m_o, O_POINTS[:3])
        np.testing.assert_allclose(s3, s[:3], atol=1e-9)
        assert r < 1e-9 and np.all(z3 > 0)
    assert min(np.abs(c - vs.pose_matrix(START)).max() for c, _ in three) < 1e-9
    # a non-coplanar target
    cube = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1], [0.1, 0.1, 0.1]], float)
    sc, _ = vs.project(START, cube)
    np.testing.assert_allclose(vs.solve_pnp(cube, sc)[0][0], vs.pose_matrix(START), atol=1e-8)


@pytest.mark.parametrize(
    "o_points, s, error",
    [
        (O_POINTS[:2], np.zeros((2, 2)), vs.InvalidValueError),  # too few
        ([[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]], np.zeros((3, 2)), vs.InvalidValueError),  # collinear
        (O_POINTS, np.zeros((3, 2)), vs.ShapeError),
        (O_POINTS, np.full((4, 2), np.nan), vs.InvalidValueError),
    ],
)
def test_solve_pnp_refuses(o_points, s, error):
    with pytest.raises(error):
        vs.solve_pnp(np.asarray(o_points, float), s)


def test_camera_k_and_fov():
    cam = vs.Camera(px=600.0, py=500.0, u0=300.0, v0=200.0, width=640, height=480)
    k = cam.K
    np.testing.assert_array_equal(k, [[600, 0, 300], [0, 500, 200], [0, 0, 1]])
    s = np.array([[0.1, -0.2], [0.0, 0.3]])
    uv1 = (k @ np.c_[s, np.ones(2)].T).T
    np.testing.assert_allclose(uv1[:, :2], cam.to_pixels(s), rtol=1e-15)
    h, v = cam.fov
    assert h == pytest.approx(np.arctan(300 / 600) + np.arctan(340 / 600))
    assert v == pytest.approx(np.arctan(200 / 500) + np.arctan(280 / 500))
    assert vs.Camera().fov[0] == pytest.approx(2 * np.arctan(320 / 800))


def mpc_case():
    cam = vs.Camera()
    window = (320 - 96, 240 - 96, 320 + 96, 240 + 96)  # +-0.12 normalized
    mpc = vs.Mpc(O_POINTS, camera=cam, window=window, period=0.04)
    s_star, _ = vs.project(DESIRED, O_POINTS)
    return mpc, s_star, window, cam


def test_mpc_keeps_the_plan_in_the_window():
    mpc, s_star, window, cam = mpc_case()
    out = mpc.control(START, s_star)
    assert out.solved and out.fallback_reason is None and out.sqp_iterations >= 1
    assert out.twist[2] > 0  # towards the target
    assert out.max_violation_px < 1.0
    plan = cam.to_pixels(mpc.planned_features()[-1])
    assert np.all((plan[:, 0] > window[0] - 1) & (plan[:, 0] < window[2] + 1))
    assert mpc.n_features == 4 and mpc.period == 0.04 and mpc.window == window
    assert mpc.config["np"] == 10 and "Mpc(n_features=4" in repr(mpc)


def test_mpc_pickles_and_refuses():
    mpc, s_star, _, _ = mpc_case()
    copy = pickle.loads(pickle.dumps(mpc))
    np.testing.assert_array_equal(copy.control(START, s_star).twist, mpc.control(START, s_star).twist)
    assert copy.config == mpc.config
    with pytest.raises(vs.InvalidValueError, match="npp"):
        vs.Mpc(O_POINTS, config={"npp": 3})
    with pytest.raises(vs.InvalidValueError):
        vs.Mpc(O_POINTS, config={"np": 0})
    with pytest.raises(vs.InvalidValueError):
        vs.Mpc(O_POINTS, period=0.0)
    with pytest.raises(vs.ShapeError):
        mpc.control(START, s_star[:3])
    with pytest.raises(vs.InvalidValueError):
        vs.Mpc(O_POINTS, window=(10, 10, 5, 5))


@SETTINGS
@given(hnp.arrays(np.float64, 6, elements=st.floats(-3, 3)), hnp.arrays(np.float64, (4, 2), elements=st.floats(-1, 1)))
def test_mpc_any_pose_gives_a_finite_twist_or_an_error(pose, s_star):
    mpc, _, _, _ = mpc_case()
    try:
        out = mpc.control(pose, s_star, fallback=np.ones(6))
    except vs.Error:
        return
    assert np.all(np.isfinite(out.twist)) and (out.solved or out.fallback_reason)


ANY_ARRAY = st.one_of(
    hnp.arrays(np.float64, st.tuples(st.integers(0, 6), st.integers(0, 4)),
               elements=st.floats(allow_nan=True, allow_infinity=True)),
    hnp.arrays(np.float64, st.tuples(st.integers(3, 6), st.just(3)), elements=st.floats(-1, 1)),
    st.lists(st.lists(st.floats(-2, 2), min_size=2, max_size=3), max_size=6),
    hnp.arrays(np.int64, (4, 2)),
    st.none(),
)


@SETTINGS
@given(ANY_ARRAY, ANY_ARRAY)
def test_solve_pnp_any_input(o_points, s):
    try:
        candidates = vs.solve_pnp(o_points, s)
    except vs.Error:
        return
    assert 1 <= len(candidates) <= 4
    for c_m_o, rms in candidates:
        assert np.all(np.isfinite(c_m_o)) and np.isfinite(rms) and rms >= 0


@SETTINGS
@given(st.one_of(ANY_ARRAY, hnp.arrays(np.float64, 6, elements=st.floats(allow_nan=True, allow_infinity=True))))
def test_velocity_twist_matrix_any_input(pose):
    try:
        v = vs.velocity_twist_matrix(pose)
    except vs.Error:
        return
    assert v.shape == (6, 6) and np.all(np.isfinite(v))


@SETTINGS
@given(st.floats(1e-3, 1e6), st.floats(-1e9, 1e9), st.integers(1, 65536))
def test_camera_k_and_fov_any_camera(f, u0, width):
    cam = vs.Camera(px=f, py=f, u0=u0, v0=u0, width=width, height=width)
    assert np.all(np.isfinite(cam.K)) and all(np.isfinite(a) and abs(a) < np.pi for a in cam.fov)
