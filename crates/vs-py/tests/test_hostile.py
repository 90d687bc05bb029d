"""The reproducers of an independent attack on the bindings (docs/fuzzing.md):
each test is one finding, its assertion the promise of docs/python.md that the
finding broke."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import vservo as vs

O_POINTS = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])
S_STAR = vs.project([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS)[0]
Z_STAR = np.full(4, 0.5)


@pytest.mark.parametrize(
    ("s_star", "z_star", "named"),
    [
        (S_STAR * np.nan, Z_STAR, "s_star[0, 0]"),
        (S_STAR, Z_STAR * np.inf, "z_star[0]"),
        (S_STAR * 1e300, Z_STAR, "s_star[0, 0]"),
        (S_STAR, Z_STAR * 1e300, "z_star[0]"),
        (np.full((4, 2), 1e6 + 1), Z_STAR, "s_star[0, 0]"),
    ],
)
def test_task_bounds_its_features_and_depths(s_star, z_star, named):
    """`Task` took NaN, inf and 1e300 features and depths: NaN was refused
    only by `Ibvs`, 1e300 features with an error about a "matrix to invert",
    and Z* = 1e300 m was accepted (a zero twist, an error norm of 0)."""
    with pytest.raises(vs.InvalidValueError, match=named.replace("[", r"\[").replace("]", r"\]")):
        vs.Task(s_star, z_star)


def test_task_at_the_bounds_is_taken():
    task = vs.Task(np.full((4, 2), 1e6) * np.array([1, -1]), np.full(4, 1e6))
    assert np.all(np.isfinite(task.s_star)) and np.all(np.isfinite(task.z_star))


@pytest.mark.parametrize("kw", [{"gate_px": 1e300}, {"gate_px": 1e7}, {"ambiguity_px": 1e300}])
def test_tracker_refuses_huge_gates(kw):
    """`Tracker(gate_px=1e300)` was taken; its association squared the gate to
    inf (every frame an error), and the simulator's sample image drew gates
    above 1e7 px for ever."""
    with pytest.raises(vs.InvalidValueError, match="gate_px|ambiguity_px"):
        vs.Tracker(4, **kw)


def test_tracker_with_the_widest_gate_associates():
    det = vs.Detector(64, 48)
    img = np.full((48, 64), 40, np.uint8)
    img[10:15, 10:15] = 220
    det.detect(img)
    start = time.monotonic()
    idx = vs.Tracker(1, gate_px=1e6).associate(det, np.array([[12.0, 12.0]]))
    assert list(idx) == [0]
    assert time.monotonic() - start < 5.0


@pytest.mark.parametrize("value", [math.nan, math.inf, -1.0])
def test_unused_weight_border_is_refused(value):
    """`Ibvs(weight_border=nan)` with the default policy (`predict`, which does
    not use it) was taken in silence."""
    task = vs.Task(S_STAR, Z_STAR)
    with pytest.raises(vs.InvalidValueError, match="weight_border"):
        vs.Ibvs(task, weight_border=value)
