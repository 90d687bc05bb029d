"""Pickle, copy and deepcopy of the value classes and the estimator, and
their use across processes (`multiprocessing`)."""

from __future__ import annotations

import copy
import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import vservo as vs

O_POINTS = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])
START = np.array([-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])
MODEL = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.79])
DESIRED = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])


def round_trips(obj):
    """pickle (every protocol), copy.copy and copy.deepcopy of obj."""
    out = [pickle.loads(pickle.dumps(obj, protocol=p)) for p in range(2, pickle.HIGHEST_PROTOCOL + 1)]
    return out + [copy.copy(obj), copy.deepcopy(obj)]


def test_camera():
    cam = vs.Camera(px=612.5, py=611.25, u0=319.5, v0=241.0, width=648, height=486)
    for c in round_trips(cam):
        assert type(c) is vs.Camera and repr(c) == repr(cam)
        np.testing.assert_array_equal(c.K, cam.K)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(1e-3, 1e6), st.floats(1e-3, 1e6), st.floats(-1e9, 1e9), st.integers(1, 65536))
def test_camera_any_value_round_trips_exactly(px, py, u0, width):
    cam = vs.Camera(px=px, py=py, u0=u0, v0=-u0, width=width, height=width)
    c = pickle.loads(pickle.dumps(cam))
    assert (c.px, c.py, c.u0, c.v0, c.width, c.height) == (px, py, u0, -u0, width, width)


def test_task_and_stop_rule():
    task = vs.Task.from_pose(DESIRED, O_POINTS)
    for t in round_trips(task):
        np.testing.assert_array_equal(t.s_star, task.s_star)
        np.testing.assert_array_equal(t.z_star, task.z_star)
    stop = vs.StopRule(eps=3e-5, frames=7, max_iterations=123, diverge_above=4.5, require_measured=True)
    for r in round_trips(stop):
        assert repr(r) == repr(stop)
        assert (r.eps, r.frames, r.max_iterations, r.diverge_above, r.require_measured) == (
            3e-5, 7, 123, 4.5, True)


def frame(law, scheme="pose_pred_pose_corr"):
    s, z = vs.project(START, O_POINTS)
    return law.control((s, z, np.array([True, True, False, True])), 0.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"gain": {"at_zero": 4.0, "at_infinity": 0.4, "slope_at_zero": 30.0}, "interaction": "mean"},
        {"missing": "drop", "mu": 1e-3, "v_max": 0.2, "continuity_mu": 2.0, "min_points": 2},
        {"missing": "weight", "camera": vs.Camera(), "weight_window": (100, 80, 540, 400), "weight_border": 30.0,
         "stop": vs.StopRule(eps=1e-3)},
    ],
)
def test_ibvs_keeps_its_configuration(kwargs):
    tasks = [vs.Task.from_pose(DESIRED, O_POINTS), vs.Task.from_pose([0, 0, 0.4, 0, 0, 0.1], O_POINTS)]
    law = vs.Ibvs(tasks, **kwargs)
    fresh = vs.Ibvs(tasks, **kwargs)
    frame(law)  # the original has run a frame: copies start at the first one
    want = frame(fresh)
    for c in round_trips(law):
        assert c.iteration == 0 and c.n_tasks == 2 and repr(c).split("iteration")[0] == repr(law).split("iteration")[0]
        got = frame(c)
        np.testing.assert_array_equal(got.twist, want.twist)
        np.testing.assert_array_equal(got.error, want.error)


def test_ibvs_state_that_is_not_its_own_is_refused():
    with pytest.raises(vs.InvalidValueError, match="Ibvs state"):
        vs.Ibvs._from_json("{}")


def test_estimator_pickles_as_constructed_and_copies_with_its_state():
    est = vs.Estimator(O_POINTS, "pose_pred_recovery_corr_tukey", MODEL, min_points=4, min_pivot_ratio=1e-6)
    s, _ = vs.project(START, O_POINTS)
    est.correct(s, np.array([True, True, True, False]))
    est.predict([0.01, 0.0, 0.02, 0.0, 0.01, 0.0], 0.04)
    for e in [pickle.loads(pickle.dumps(est)), pickle.loads(pickle.dumps(est, protocol=2))]:
        assert e.scheme == est.scheme and e.n_features == 4
        np.testing.assert_allclose(e.c_m_o_model, vs.pose_matrix(MODEL), atol=1e-15)
    for how in (copy.copy, copy.deepcopy):
        e = how(est)
        np.testing.assert_array_equal(e.c_m_o_model, est.c_m_o_model)
        for a, b in zip(e.estimate(), est.estimate()):
            np.testing.assert_array_equal(a, b)
        # a branch: both go on the same, independently
        r1, r2 = e.correct(s), est.correct(s)
        assert repr(r1) == repr(r2)
        np.testing.assert_array_equal(e.c_m_o_model, est.c_m_o_model)
        e.predict([0.1, 0, 0, 0, 0, 0], 0.04)
        assert not np.array_equal(e.c_m_o_model, est.c_m_o_model)


def _servo(args):
    """A process's work: a few frames of the law on a pickled estimator."""
    est, law, c_m_o = args
    for k in range(20):
        s, _ = vs.project(c_m_o, O_POINTS)
        est.correct(s)
        out = law.control(est, 0.04 * k)
        motion = vs.twist_exp(out.twist, 0.04)
        c_m_o = np.linalg.inv(motion) @ c_m_o
        est.predict(out.twist, 0.04)
    return c_m_o, out.error_norm


def test_multiprocessing():
    est = vs.Estimator(O_POINTS, "pose_pred_pose_corr", MODEL)
    law = vs.Ibvs(vs.Task.from_pose(DESIRED, O_POINTS), stop=vs.StopRule(eps=1e-9))
    jobs = [(est, law, vs.pose_matrix(START + d)) for d in (0.0, 0.01, -0.01)]
    here = [_servo(copy.deepcopy(j)) for j in jobs]
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        there = list(pool.map(_servo, jobs))
    for (a, ea), (b, eb) in zip(here, there):
        np.testing.assert_array_equal(a, b)  # the same computation, bit for bit
        assert ea == eb


def _run(sim):
    return sim.run(), sim.toml


def test_simulation_pickles_as_a_new_run():
    sim = vs.Simulation("paper-b-fov-pose-correction", {"visibility.window_normalized": [0.15, 0.15]})
    for _ in range(5):
        sim.step()
    for c in round_trips(sim):
        assert c.frames == 0 and not c.finished and c.toml == sim.toml and c.name == sim.name
    whole = copy.deepcopy(sim).run()
    sims = [vs.Simulation("paper-b-fov-pose-correction", period=p) for p in (0.04, 0.02)]
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        there = list(pool.map(_run, sims))
    assert there[0][0] == vs.Simulation("paper-b-fov-pose-correction").run()
    assert there[1][0]["frames"] > there[0][0]["frames"] and there[1][1] == sims[1].toml
    assert whole == sim.run()


def test_simulation_from_a_file_keeps_its_path(tmp_path):
    from conftest import SCENARIOS

    path = tmp_path / "mine.toml"
    path.write_text((SCENARIOS / "free-a-reference.toml").read_text())
    sim = vs.Simulation(path)
    c = pickle.loads(pickle.dumps(sim))
    assert c.name == "mine" and c.run() == sim.run()
