"""The per-frame step from Python: the Rust example `eye_in_hand_loop` written
with the bindings gives the same trajectory, and the step's pieces agree with
exact motion."""

from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest

import vservo as vs

O_POINTS = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])


def python_eye_in_hand_loop() -> list[str]:
    """examples/eye_in_hand_loop.rs, line by line, with the bindings; returns what it prints."""
    lines = []
    period = 0.04
    camera = vs.Camera()
    rig = vs.EyeInHand("ur5", [0.0, 0.0, 0.05, 0.0, 0.0, 0.0])
    est = vs.Estimator(O_POINTS, "pose_pred_pose_corr", [0.0, 0.0, 2.0, 0.0, 0.0, 0.79])
    law = vs.Ibvs(vs.Task.from_pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS), stop=vs.StopRule(eps=5e-5))
    q = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])
    b_m_o = rig.b_m_c(q) @ vs.pose_matrix([-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])
    # the reduced field of view, +-0.12 normalized, in pixels
    u_lo, u_hi = camera.u0 - camera.px * 0.12, camera.u0 + camera.px * 0.12
    v_lo, v_hi = camera.v0 - camera.py * 0.12, camera.v0 + camera.py * 0.12
    predicted_frames = 0
    for k in range(2000):
        t = k * period
        # 1. measurements: what the tracker sees, in pixels
        c_m_o = np.linalg.inv(rig.b_m_c(q)) @ b_m_o
        s, _ = vs.project(c_m_o, O_POINTS)
        uv = camera.to_pixels(s)
        visible = (uv[:, 0] >= u_lo) & (uv[:, 0] <= u_hi) & (uv[:, 1] >= v_lo) & (uv[:, 1] <= v_hi)
        # 2. correct
        est.correct(uv, visible, camera=camera)
        _, _, measured = est.estimate()
        n_measured = est.n_measured
        if not measured.all():
            predicted_frames += 1
        # 3. the law (14)
        out = law.control(est, t)
        if out.finished:
            lines.append(f"frame {k}: {out.outcome}, ||e|| = {out.error_norm:.2e}, "
                         f"{predicted_frames} frames with predicted features")
            return lines
        # 4. the rig map and the robot
        q_dot = rig.joint_velocity(q, out.twist)
        b_m_c_before = rig.b_m_c(q)
        q = q + period * q_dot
        # 5. predict with the encoders' displacement
        est.predict(displacement=np.linalg.inv(b_m_c_before) @ rig.b_m_c(q))
        if k % 100 == 0:
            lines.append(f"frame {k:4}: ||e|| = {out.error_norm:.3e}, {n_measured} of 4 features measured")
    raise AssertionError("no convergence in 2000 frames")


def test_matches_the_rust_example(example_bin):
    rust = subprocess.run([str(example_bin("eye_in_hand_loop"))], check=True, capture_output=True, text=True)
    rust_lines = [l.strip() for l in rust.stdout.splitlines() if l.strip()]
    py_lines = python_eye_in_hand_loop()
    # Rust prints the outcome as `Converged` (the bindings: `converged`) and
    # exponents without padding (`2.186e-1`, Python `2.186e-01`)
    def normal(line):
        return re.sub(r"e([+-]?)0*(\d)", r"e\1\2", line.replace("Converged", "converged"))

    rust_lines = [normal(l) for l in rust_lines]
    py_lines = [normal(l) for l in py_lines]
    # The printed values (4 significant digits) and the frame counts must be the
    # same: a different trajectory changes the frame at which it converges.
    # (The Python loop composes poses with numpy 4 x 4 products where Rust uses
    # quaternions: differences of 1e-16, far below the printed digits.)
    assert py_lines == rust_lines, "\n".join(["python:", *py_lines, "rust:", *rust_lines])
    assert len(py_lines) >= 3 and "converged" in py_lines[-1]


def test_predict_twist_and_displacement_agree():
    """(8) with a twist over tau and with its exponential as a displacement."""
    c_v = np.array([0.02, -0.01, 0.03, 0.05, -0.02, 0.1])
    tau = 0.04
    a = vs.Estimator(O_POINTS, "pose_pred_pose_corr", [0.01, 0.02, 0.6, 0.1, -0.05, 0.2])
    b = vs.Estimator(O_POINTS, "pose_pred_pose_corr", [0.01, 0.02, 0.6, 0.1, -0.05, 0.2])
    a.predict(c_v, tau)
    b.predict(displacement=vs.twist_exp(c_v, tau))
    # exp(tau v^) computed twice (once here, once in the estimator): rounding only
    np.testing.assert_allclose(a.c_m_o_model, b.c_m_o_model, atol=1e-14)
    # and the model moved by exactly that: cMo(t + tau) = exp(-tau v^) cMo(t)
    expected = np.linalg.inv(vs.twist_exp(c_v, tau)) @ vs.pose_matrix([0.01, 0.02, 0.6, 0.1, -0.05, 0.2])
    np.testing.assert_allclose(a.c_m_o_model, expected, atol=1e-14)


@pytest.mark.parametrize("scheme", vs.SCHEMES)
def test_every_scheme_predicts_exact_motion(scheme):
    """With all features measured at t and an exact model, the prediction at
    t + tau of a known camera motion is the projection at the new pose, to the
    order of the scheme's integrator (the image schemes are first order)."""
    c_m_o = vs.pose_matrix([0.02, -0.01, 0.55, 0.05, 0.1, -0.2])
    est = vs.Estimator(O_POINTS, scheme, c_m_o)
    s, _ = vs.project(c_m_o, O_POINTS)
    est.correct(s)
    c_v = np.array([0.01, 0.005, -0.02, 0.02, -0.01, 0.03])
    tau = 0.04
    est.predict(c_v, tau)
    s_pred, z_pred, measured = est.estimate()
    s_true, z_true = vs.project(np.linalg.inv(vs.twist_exp(c_v, tau)) @ c_m_o, O_POINTS)
    assert not measured.any()
    # exact pose integrator (8): the motion itself (rounding); image schemes
    # (one Euler step of (4)(5)) and the Euler pose integrator: first order,
    # error O(tau^2 |v|^2) ~ 1e-6 here
    tol = 1e-12 if scheme.startswith("pose_pred") else 2e-5
    np.testing.assert_allclose(s_pred, s_true, atol=tol)
    np.testing.assert_allclose(z_pred, z_true, atol=tol)


def test_control_from_arrays_equals_control_from_estimator():
    c_m_o = vs.pose_matrix([0.02, -0.01, 0.7, 0.05, 0.1, -0.2])
    est = vs.Estimator(O_POINTS, "pose_pred_pose_corr", c_m_o)
    s, _ = vs.project(c_m_o, O_POINTS)
    est.correct(s, np.array([True, False, True, True]))
    task = vs.Task.from_pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS)
    for missing in ("predict", "drop", "weight"):
        a = vs.Ibvs(task, missing=missing, interaction="current").control(est, 0.0)
        b = vs.Ibvs(task, missing=missing, interaction="current").control(est.estimate(), 0.0)
        np.testing.assert_array_equal(a.twist, b.twist)
        assert a.used_features == b.used_features == (4 if missing == "predict" else 3)


def test_control_law_is_eq_14():
    """c_v = -lambda L*^+ (s - s*) with L* of (3) at the desired features."""
    task = vs.Task.from_pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS)
    s, z = vs.project([0.01, 0.0, 0.6, 0.0, 0.0, 0.1], O_POINTS)
    out = vs.Ibvs(task, gain=0.5, v_max=0.0, w_max=0.0).control((s, z, np.ones(4, bool)), 0.0)
    rows = []
    for (x, y), zz in zip(task.s_star, task.z_star):
        rows.append([-1 / zz, 0, x / zz, x * y, -(1 + x * x), y])
        rows.append([0, -1 / zz, y / zz, 1 + y * y, -x * y, -x])
    l_star = np.array(rows)
    expected = -0.5 * np.linalg.pinv(l_star) @ (s - task.s_star).ravel()
    np.testing.assert_allclose(out.twist, expected, atol=1e-12)
    assert out.status == "running" and out.error_norm == pytest.approx(np.linalg.norm(s - task.s_star))


def test_rig_maps_against_finite_differences():
    """eye-in-hand: the camera twist of q_dot is the finite difference of bMc(q)."""
    rig = vs.EyeInHand("panda", [0.0, 0.0, 0.05, 0.0, 0.0, 0.1])
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7])
    c_v = np.array([0.02, -0.01, 0.03, 0.1, -0.05, 0.08])
    q_dot = rig.joint_velocity(q, c_v)
    back = rig.camera_twist(q, q_dot)
    np.testing.assert_allclose(back, c_v, atol=1e-9)  # 7 dof: exact inverse on the range
    h = 1e-6
    fd = vs.twist_log(np.linalg.inv(rig.b_m_c(q)) @ rig.b_m_c(q + h * q_dot)) / h
    # central differences would be O(h^2); forward ones are O(h |q_dot|^2) ~ 1e-7
    np.testing.assert_allclose(fd, c_v, atol=1e-6)
    robot = vs.Robot("panda")
    jac = robot.jacobian(q, frame="tip")
    fd_cols = np.stack([vs.twist_log(np.linalg.inv(robot.fk(q)) @ robot.fk(q + h * e)) / h for e in np.eye(7)], axis=1)
    np.testing.assert_allclose(jac, fd_cols, atol=1e-5)


def test_eye_to_hand_rig():
    b_m_c = vs.pose_matrix([0.6, 0.0, 0.8, np.pi, 0.0, 0.0])
    rig = vs.EyeToHand("ur5", b_m_c, [0.0, 0.0, 0.02, 0.0, 0.0, 0.0])
    q = np.array([0.1, -1.2, 1.3, -0.4, 1.5, 0.6])
    e_v = np.array([0.01, -0.02, 0.03, 0.05, 0.0, -0.1])
    q_dot = rig.joint_velocity(q, e_v)
    v_c = rig.camera_twist(q, q_dot)
    # (16): v_c = -cVe e_v, cVe from cMe = (eMc)^-1
    c_m_e = np.linalg.inv(rig.e_m_c(q))
    r, t = c_m_e[:3, :3], c_m_e[:3, 3]
    tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    c_v_e = np.block([[r, tx @ r], [np.zeros((3, 3)), r]])
    np.testing.assert_allclose(v_c, -c_v_e @ e_v, atol=1e-12)
