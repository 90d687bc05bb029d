"""The closed loop in MuJoCo: the engine's Panda agrees with the controller's,
its camera images give the projected dots, and a short episode with an
occluder converges with PREDICT and stops with DROP."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

import vservo as vs
from mujoco_scene import O_POINTS, Scene, SceneConfig


@pytest.fixture(scope="module")
def scene():
    s = Scene(SceneConfig())
    yield s
    s.close()


def test_fk_agrees_with_the_engine(scene):
    """bMe of the tool centre point: MuJoCo's bodies generated from the URDF
    against vs-robot's chain, at random joint angles within the limits."""
    robot = vs.Robot("panda")
    lim = robot.position_limits
    rng = np.random.default_rng(20261218)
    worst = 0.0
    for _ in range(50):
        q = rng.uniform(lim[:, 0], lim[:, 1])
        scene.reset(q)
        worst = max(worst, float(np.abs(scene.tip_pose() - robot.fk(q)).max()))
    # both chain the same URDF transforms in float64: a few ulps per joint
    assert worst < 1e-12, worst


def test_camera_pose_agrees_with_the_rig(scene):
    rig = vs.EyeInHand(vs.Robot("panda"), np.array(scene.config.e_m_c))
    q = scene.config.q_star + np.array([0.1, -0.1, 0.05, 0.1, -0.05, 0.1, 0.2])
    scene.reset(q)
    # MuJoCo's camera frame turned to ours (z forward, y down) is the rig's bMc
    np.testing.assert_allclose(scene.w_m_c(), rig.b_m_c(q), atol=1e-12)


def test_rendered_dots_are_the_projected_points(scene):
    """The detector's centroids in the rendered image sit on the pinhole
    projections of the dots' centres (the camera's intrinsics are the
    renderer's: fovy from the focal length, principal point at the centre)."""
    cam = scene.config.camera()
    det = vs.Detector(cam.width, cam.height, dark=True, min_area=4, max_area=2000)
    for q in (scene.config.q_star, scene.config.q_star + np.array([0.05, -0.05, 0.0, -0.08, 0.0, 0.05, 0.2])):
        scene.reset(q)
        image = scene.render()
        assert image.shape == (cam.height, cam.width, 3) and image.dtype == np.uint8
        found = det.detect(image)
        s, _ = vs.project(scene.c_m_o(), O_POINTS)
        truth = cam.to_pixels(s)
        assert len(found) == 4
        d = np.linalg.norm(found[:, None, :] - truth[None, :, :], axis=2).min(axis=0)
        # a disk's image centroid is off its centre's projection by the
        # perspective of the disk (second order in its radius): < 0.1 px here,
        # plus the renderer's 4x multisampling
        assert d.max() < 0.15, d


def test_short_episode_predict_and_drop():
    """A bounded episode (at most 10 s simulated at 160 x 120) of each policy."""
    from mujoco_servo import run

    quiet = lambda *_: None  # noqa: E731
    predict = run("predict", max_seconds=10.0, log=quiet)
    assert predict.outcome == "converged", predict.summary()
    assert predict.predicted_frames >= 10  # the plate really hid dots
    assert predict.wrong == 0
    # sub-pixel convergence (eps = 2e-3 normalized, about 0.4 px at f = 200 px)
    # leaves millimetres at 0.5 m and a fraction of a degree
    assert predict.final_pose_error_m < 5e-3 and math.degrees(predict.final_pose_error_rad) < 1.0
    drop = run("drop", max_seconds=10.0, log=quiet)
    assert drop.outcome == "too_few_features", drop.summary()
    assert drop.frames < predict.frames
