"""Eye-in-hand visual servoing of a Panda in MuJoCo, with features that disappear.

The loop, one control period at a time, all in Python on the vservo bindings:

    render (MuJoCo, offscreen EGL) -> detect the dark dots -> associate them with the
    estimator's predicted positions -> correct -> control (14) -> joint velocities
    (eJe^+ eVc c_v) -> the engine's velocity actuators (physics sub-steps) -> predict with
    the displacement the encoders report, bMc(q0)^-1 bMc(q1).

A light plate crosses the line of sight for a few seconds and hides the dots (all four
for part of it). With the paper's PREDICT policy the servo goes on on predicted features
and re-acquires the dots around their predictions; with the DROP baseline it stops when
fewer than three are seen. The run reports convergence, frames with predicted features,
wrong associations (against the engine's ground truth), the final pose error, and draws
the paper's Fig. 3 panels for both runs.

Run: ``MUJOCO_GL=egl python crates/vs-py/examples/mujoco_servo.py --out vs-sim-out/mujoco``
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import vservo  # noqa: E402
from mujoco_scene import O_POINTS, Scene, SceneConfig  # noqa: E402

#: the initial configuration: the target seen off-centre, rotated and farther
Q0_OFFSET = np.array([0.10, -0.12, -0.08, -0.15, 0.06, -0.05, 0.30])
#: the initial model error of the target pose (t in m, theta u in rad)
MODEL_ERROR = np.array([0.03, -0.02, 0.10, 0.0, 0.0, 0.15])
#: a detection smaller than this fraction of its feature's last area is a cut dot
AREA_RATIO = 0.8


@dataclass
class Episode:
    """What one run recorded, frame by frame (F frames, N = 4 features)."""

    policy: str
    scheme: str
    t: list = field(default_factory=list)
    s: list = field(default_factory=list)  # (N, 2) the estimator's features
    measured: list = field(default_factory=list)  # (N,) bool
    s_true: list = field(default_factory=list)  # (N, 2) from the engine's poses
    z_model: list = field(default_factory=list)
    z_true: list = field(default_factory=list)
    err_norm: list = field(default_factory=list)
    wrong: int = 0
    partial: int = 0  # associations refused as cut dots
    outcome: str | None = None
    frames: int = 0
    predicted_frames: int = 0
    final_pose_error_m: float = float("nan")
    final_pose_error_rad: float = float("nan")
    s_star: np.ndarray | None = None
    seconds: float = 0.0
    render_ms: float = 0.0

    def summary(self) -> dict:
        keys = ("policy", "scheme", "outcome", "frames", "predicted_frames", "wrong", "partial",
                "final_pose_error_m", "final_pose_error_rad", "seconds", "render_ms")
        d = {k: getattr(self, k) for k in keys}
        d["converged"] = self.outcome == "converged"
        return d


def pose_error(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Translation (m) and rotation angle (rad) between two poses."""
    d = np.linalg.inv(a) @ b
    c = np.clip((np.trace(d[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), float(math.acos(c))


def run(policy: str = "predict", scheme: str = "pose_pred_pose_corr", *, max_seconds: float = 12.0,
        config: SceneConfig | None = None, eps: float = 2e-3, log=print) -> Episode:
    """One closed-loop run in a fresh scene."""
    config = config or SceneConfig()
    scene = Scene(config)
    cam = config.camera()
    tau = config.period
    rig = vservo.EyeInHand(vservo.Robot("panda"), np.array(config.e_m_c))
    q0 = config.q_star + Q0_OFFSET
    scene.reset(q0)

    c_m_o_star = np.linalg.inv(rig.b_m_c(config.q_star)) @ scene.b_m_o
    task = vservo.Task.from_pose(c_m_o_star, O_POINTS)
    law = vservo.Ibvs(task, gain=0.8, missing=policy, v_max=0.25, w_max=0.6,
                      stop=vservo.StopRule(eps=eps, frames=5, max_iterations=int(max_seconds / tau)))
    model0 = scene.c_m_o() @ vservo.twist_exp(MODEL_ERROR)
    est = vservo.Estimator(O_POINTS, scheme, model0)
    det = vservo.Detector(config.width, config.height, dark=True, min_area=4, max_area=2000)
    trk = vservo.Tracker(len(O_POINTS), gate_px=8.0, ambiguity_px=1.5)
    ep = Episode(policy=policy, scheme=scheme, s_star=task.s_star)
    ref_area = np.zeros(len(O_POINTS))

    t_start, render_s = time.perf_counter(), 0.0
    k = 0
    while True:
        t = k * tau
        scene.place_plate(t)
        r0 = time.perf_counter()
        image = scene.render()
        render_s += time.perf_counter() - r0
        detections = det.detect(image)
        # ground truth of this frame, from the engine
        c_m_o_true = scene.c_m_o()
        s_true, z_true = vservo.project(c_m_o_true, O_POINTS)
        true_px = cam.to_pixels(s_true)
        if k == 0:
            # the first frame: the features are given (as a user clicks them)
            idx = trk.associate_around(det, true_px)
        else:
            s_pred, _, _ = est.estimate()
            idx = trk.associate(det, cam.to_pixels(s_pred))
        visible = idx >= 0
        # a dot cut by the plate's edge keeps its label but not its centre: refuse
        # an associated blob much smaller than that feature's last whole one
        areas = det.areas
        for i in np.flatnonzero(visible):
            a = float(areas[idx[i]])
            if ref_area[i] > 0 and a < AREA_RATIO * ref_area[i]:
                visible[i] = False
                ep.partial += 1
            else:
                ref_area[i] = a
        uv = np.full((len(idx), 2), np.nan)
        uv[visible] = detections[idx[visible]]
        for i in np.flatnonzero(visible):
            # a wrong association: the detection is nearer another dot's true position
            d = np.linalg.norm(true_px - uv[i], axis=1)
            if int(np.argmin(d)) != i:
                ep.wrong += 1
        est.correct(uv, visible, camera=cam)
        s_est, z_est, measured = est.estimate()
        out = law.control(est, t)
        ep.t.append(t)
        ep.s.append(s_est)
        ep.measured.append(measured)
        ep.s_true.append(s_true)
        ep.z_model.append(z_est)
        ep.z_true.append(z_true)
        ep.err_norm.append(out.error_norm)
        if not measured.all():
            ep.predicted_frames += 1
        if out.finished:
            ep.outcome = out.outcome
            break
        q_before = scene.q()
        q_dot = rig.joint_velocity(q_before, out.twist)
        scene.step(q_dot)
        q_after = scene.q()
        # the encoders' displacement of the camera over the period
        c0_m_c1 = np.linalg.inv(rig.b_m_c(q_before)) @ rig.b_m_c(q_after)
        est.predict(displacement=c0_m_c1)
        if k % 50 == 0:
            log(f"[{policy}] t = {t:5.2f} s  ||e|| = {out.error_norm:.3e}  measured {int(measured.sum())}/4")
        k += 1
    ep.frames = k + 1
    ep.final_pose_error_m, ep.final_pose_error_rad = pose_error(scene.c_m_o(), c_m_o_star)
    ep.seconds = time.perf_counter() - t_start
    ep.render_ms = 1e3 * render_s / ep.frames
    scene.close()
    log(f"[{policy}] {ep.outcome} after {ep.frames} frames ({ep.frames * tau:.2f} s simulated, "
        f"{ep.seconds:.1f} s wall), {ep.predicted_frames} frames with predicted features, "
        f"{ep.wrong} wrong associations, {ep.partial} cut dots refused, final pose error {ep.final_pose_error_m * 1e3:.2f} mm / "
        f"{math.degrees(ep.final_pose_error_rad):.3f} deg")
    return ep


def draw_fig3(episodes: list[Episode], camera: vservo.Camera, path: str) -> None:
    """The paper's Fig. 3 panels, one row per run: (a) the image, features measured
    (red) and predicted (blue), desired (crosses); (b) e_i(t) = ||s_i - s_i*||, red
    where measured, blue where predicted; (c) |Z_m,i - Z_i|."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(episodes), 3, figsize=(13, 3.8 * len(episodes)), squeeze=False)
    for row, ep in zip(axes, episodes):
        s = np.array(ep.s)
        m = np.array(ep.measured)
        t = np.array(ep.t)
        px = np.stack([camera.to_pixels(si) for si in s])
        star = camera.to_pixels(ep.s_star)
        a, b, c = row
        for i in range(s.shape[1]):
            for mask, colour in ((m[:, i], "tab:red"), (~m[:, i], "tab:blue")):
                a.plot(np.where(mask, px[:, i, 0], np.nan), np.where(mask, px[:, i, 1], np.nan),
                       ".", ms=2, color=colour)
            a.plot(*star[i], "k+", ms=10)
        a.set_xlim(0, camera.width)
        a.set_ylim(camera.height, 0)
        a.set_aspect("equal")
        a.set_title(f"({ep.policy}) image: measured red, predicted blue")
        e = np.linalg.norm(s - ep.s_star[None], axis=2)
        for i in range(s.shape[1]):
            b.plot(t, np.where(m[:, i], e[:, i], np.nan), color="tab:red", lw=1)
            b.plot(t, np.where(~m[:, i], e[:, i], np.nan), color="tab:blue", lw=1)
        b.set_yscale("log")
        b.set_xlabel("t (s)")
        b.set_title("e_i(t) = ||s_i - s_i*||")
        dz = np.abs(np.array(ep.z_model) - np.array(ep.z_true))
        c.plot(t, dz)
        c.set_yscale("log")
        c.set_xlabel("t (s)")
        c.set_title("|Z_m,i - Z_i| (m)")
    fig.suptitle(f"MuJoCo Panda, eye-in-hand: {', '.join(f'{e.policy}: {e.outcome}' for e in episodes)}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="vs-sim-out/mujoco", help="output directory (figure, summary.json; vs-sim-out is ignored by git)")
    p.add_argument("--scheme", default="pose_pred_pose_corr")
    p.add_argument("--max-seconds", type=float, default=12.0)
    args = p.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    config = SceneConfig()
    eps = [run(policy, args.scheme, max_seconds=args.max_seconds, config=config) for policy in ("predict", "drop")]
    draw_fig3(eps, config.camera(), os.path.join(args.out, "fig3.png"))
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump([e.summary() for e in eps], f, indent=2)
    print(json.dumps([e.summary() for e in eps], indent=2))
    return 0 if eps[0].outcome == "converged" else 1


if __name__ == "__main__":
    sys.exit(main())
