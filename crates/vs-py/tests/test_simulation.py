"""`vservo.Simulation`: a scenario by name, file or TOML text, with overrides,
stepped frame by frame; its history is the log `run_scenario` gives."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import vservo as vs
from conftest import SCENARIOS

NAME = "paper-b-fov-pose-correction"
# keys of the per-frame log that a stepped history must reproduce exactly
LOG_KEYS = ("k", "t", "s", "measured", "s_true", "z_true", "z_model", "c_v", "c_m_o",
            "q", "q_dot", "err_norm", "task", "pose_corrected", "s_star")


def test_stepping_by_name_gives_the_log_of_run_scenario():
    log, summary = vs.run_scenario(SCENARIOS / f"{NAME}.toml")
    sim = vs.Simulation(NAME)
    frames = []
    while (frame := sim.step()) is not None:
        frames.append(frame)
    assert sim.finished and sim.step() is None
    assert len(frames) == sim.frames == summary["frames"] == len(log["t"])
    h = sim.history
    for key in LOG_KEYS:
        # the same simulation, stepped: the same numbers to the last bit
        np.testing.assert_array_equal(h[key], log[key], err_msg=key)
    assert sim.summary == summary and sim.outcome == summary["outcome"]["kind"] == "converged"
    # a frame carries the history's row
    f = frames[100]
    np.testing.assert_array_equal(f.s, h["s"][100])
    np.testing.assert_array_equal(f.measured, h["measured"][100])
    np.testing.assert_array_equal(f.twist, h["c_v"][100])
    np.testing.assert_allclose(vs.pose_vector(f.c_m_o), h["c_m_o"][100], atol=1e-12)
    np.testing.assert_allclose(vs.pose_vector(f.c_m_o_model), h["c_m_o_model"][100], atol=1e-12)
    assert f.k == 100 and f.t == pytest.approx(100 * sim.period) and "Frame(k=100" in repr(f)


def test_history_extras():
    sim = vs.Simulation(NAME)
    sim.run()
    h = sim.history
    f, n = h["s"].shape[:2]
    np.testing.assert_array_equal(h["e"], h["s"] - h["s_star"][h["task"]])
    # ||e|| over every feature is the law's error when all are used (predict)
    np.testing.assert_allclose(np.linalg.norm(h["e"].reshape(f, -1), axis=1), h["err_norm"], rtol=1e-12)
    assert h["cond"].shape == (f,) and np.all(np.isfinite(h["cond"])) and np.all(h["cond"] >= 1)
    # the pose model starts at the scenario's wrong x_m(t0) and ends near the truth
    np.testing.assert_allclose(h["c_m_o_model"][0], [0.0, 0.0, 2.0, 0.0, 0.0, 0.79], atol=1e-12)
    assert np.abs(h["c_m_o_model"][-1][:3] - h["c_m_o"][-1][:3]).max() < 1e-3
    assert h["outcome"] == "converged" and h["name"] == NAME
    # image prediction keeps no pose model
    image = vs.Simulation(NAME, scheme={"prediction": "image", "correction": "image"})
    image.step()
    assert image.history["c_m_o_model"] is None


def test_cond_is_the_interaction_matrix_condition():
    sim = vs.Simulation(NAME)
    sim.step()
    h = sim.history
    l = vs.interaction_matrix(h["s"][0], h["z_model"][0])
    assert h["cond"][0] == pytest.approx(np.linalg.cond(l), rel=1e-9)


def test_step_then_run_and_reset():
    sim = vs.Simulation(NAME)
    for _ in range(10):
        sim.step()
    assert sim.frames == 10 and not sim.finished and sim.summary is None and sim.outcome is None
    summary = sim.run()
    whole = vs.Simulation(NAME)
    assert summary == whole.run()
    np.testing.assert_array_equal(sim.history["s"], whole.history["s"])
    sim.reset()
    assert sim.frames == 0 and not sim.finished and sim.history["s"].shape == (0, 4, 2)
    assert sim.step().k == 0


def test_file_name_and_text_are_the_same_scenario():
    path = SCENARIOS / f"{NAME}.toml"
    by_file, by_text = vs.Simulation(path), vs.Simulation.from_toml(path.read_text(), name=NAME)
    by_name = vs.Simulation(f"{NAME}.toml")
    for sim in (by_file, by_text, by_name):
        sim.run()
    for key in ("s", "c_v", "z_model"):
        np.testing.assert_array_equal(by_file.history[key], by_text.history[key])
        np.testing.assert_array_equal(by_file.history[key], by_name.history[key])
    assert by_text.name == by_file.name == NAME
    assert vs.Simulation.from_toml(path.read_text()).name == "scenario"
    _, summary = vs.run_scenario(NAME)
    assert summary == by_file.summary
    vs.check_scenario(NAME)


def test_overrides_by_dict_and_keywords():
    wide = {"visibility.window_normalized": [0.3, 0.3]}
    a = vs.Simulation(NAME, wide)
    b = vs.Simulation(NAME, visibility={"window_normalized": [0.3, 0.3]})
    c = vs.Simulation(NAME, visibility__window_normalized=np.array([0.3, 0.3]))
    for sim in (a, b, c):
        sim.run()
    np.testing.assert_array_equal(a.history["s"], b.history["s"])
    np.testing.assert_array_equal(a.history["s"], c.history["s"])
    # the wider view sees every feature on every frame, the paper's does not
    assert a.history["measured"].all() and a.summary["predicted_frames"] == 0
    assert "window_normalized = [0.3, 0.3]" in a.toml
    # the gain, a table; an array entry by index; the period
    g = vs.Simulation(NAME, {"control.gain.constant": 0.9, "task.0.desired_c_m_o": [0, 0, 0.6, 0, 0, 0]},
                      period=0.02)
    g.run()
    assert g.period == 0.02 and g.outcome == "converged"
    assert g.frames * g.period < a.frames * a.period  # a higher gain converges sooner...
    np.testing.assert_allclose(g.history["c_m_o"][-1][2], 0.6, atol=2e-3)  # ...at the new Z*
    log, _ = vs.run_scenario(NAME, wide)
    np.testing.assert_array_equal(log["s"], a.history["s"])


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"control.gain": 0.5}, "gain"),  # gain is a table, `{ constant = 0.5 }`
        ({"period": -0.04}, "period"),
        ({"stop.epsilon": 1.0}, "epsilon"),  # unknown key, as the CLI says
        ({"target.points.9": 1.0}, "not an index"),
        ({"period.x": 1.0}, "`period` is not a table"),
        ({"a..b": 1.0}, "dot-separated"),
        ({"period": float("nan")}, "not finite"),
        ({"period": object()}, "cannot be written in TOML"),
        ({"period": 2**70}, "64-bit"),
    ],
)
def test_bad_overrides_are_invalid_value_errors(overrides, message):
    with pytest.raises(vs.InvalidValueError, match=message):
        vs.Simulation(NAME, overrides)


def test_bad_sources():
    with pytest.raises(vs.NotFoundError, match="bundled: paper-a-reference"):
        vs.Simulation("paper-z")
    with pytest.raises(vs.NotFoundError, match="no such file"):
        vs.Simulation("no/such/file.toml")
    with pytest.raises(vs.NotFoundError):
        vs.run_scenario("paper-z")
    with pytest.raises(vs.InvalidValueError, match="TOML parse error"):
        vs.Simulation.from_toml("period = ")
    with pytest.raises(vs.InvalidValueError, match="name"):
        vs.Simulation.from_toml("", name="a/b")
    with pytest.raises(vs.InvalidValueError):
        vs.Simulation.from_toml("")  # no target, no task


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(1e-3, 0.2))
def test_period_override_is_taken_as_given(period):
    sim = vs.Simulation(NAME, period=period)
    assert sim.period == period
    frame = sim.step()
    assert frame.k == 0 and np.all(np.isfinite(frame.twist))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.recursive(
        st.one_of(st.floats(allow_nan=True), st.integers(-(2**70), 2**70), st.booleans(),
                  st.none(), st.text(max_size=4), st.builds(object)),
        lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=3), inner, max_size=3),
        max_leaves=12,
    ),
    st.sampled_from(["period", "control.gain", "visibility.window_normalized", "target.c_m_o",
                     "stop.eps", "scheme", "new_key", "task.0.desired_c_m_o"]),
)
def test_any_override_value_runs_or_raises_a_vservo_error(value, key):
    try:
        sim = vs.Simulation(NAME, {key: value})
    except vs.Error:
        return
    frame = sim.step()
    assert frame is None or np.all(np.isfinite(frame.s))


def test_repr():
    sim = vs.Simulation(NAME)
    assert repr(sim) == f'Simulation("{NAME}", frames=0, finished=False)'
    assert sim.camera.px == 800.0 and len(sim.joint_names) == 6


def test_bundled_names():
    assert NAME in vs.bundled_scenarios() and len(vs.bundled_scenarios()) == len(list(SCENARIOS.glob("*.toml")))
    assert "paper-conclusion" in vs.bundled_campaigns()


@pytest.fixture(scope="module")
def ran():
    sim = vs.Simulation(NAME)
    sim.run()
    return sim


class TestPlots:

    @pytest.mark.parametrize("name", ["plot_p", "plot_vel", "plot_pose", "plot_error"])
    def test_each_plot_draws(self, ran, name):
        plt = pytest.importorskip("matplotlib.pyplot", reason="matplotlib: scripts/setup-python.sh")
        ax = getattr(ran, name)()
        assert ax.has_data() and ran.name in ax.get_title()
        assert getattr(vs.plots, name)(ran).has_data()
        fig, given_ax = plt.subplots()
        assert getattr(vs.plots, name)(ran.history, ax=given_ax) is given_ax
        plt.close("all")

    def test_options(self, ran):
        plt = pytest.importorskip("matplotlib.pyplot", reason="matplotlib: scripts/setup-python.sh")
        ax = ran.plot_p(normalized=True, true=True)
        # 4 features: measured and predicted pieces, start markers, true paths, s*
        assert len(ax.lines) > 4 * 3
        assert vs.plots.plot_error(ran, norm=True).get_yscale() == "log"
        assert vs.plots.plot_cond(ran).has_data()
        assert vs.plots.plot_feature_error(ran).has_data()
        assert vs.plots.plot_depth_error(ran).has_data()
        # the paper's colours: measured green, predicted blue, true red
        colors = {line.get_color() for line in vs.plots.plot_p(ran, paper=True).lines}
        assert {"green", "blue", "red"} <= colors
        log, _ = vs.run_scenario(NAME)
        assert vs.plots.plot_pose(log).has_data()  # a run_scenario log, no model
        with pytest.raises(TypeError, match="history"):
            vs.plots.plot_vel(42)
        plt.close("all")

    def test_without_matplotlib_a_clear_import_error(self, ran, monkeypatch):
        for mod in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
            monkeypatch.delitem(sys.modules, mod)
        monkeypatch.setitem(sys.modules, "matplotlib", None)
        with pytest.raises(ImportError, match="pip install matplotlib"):
            ran.plot_p()
