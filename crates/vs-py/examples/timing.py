"""Per-frame cost from Python: one frame correct + estimate + control + predict at
N = 4 with numpy inputs, and, in the same run, the IBVS step of Corke's Machine
Vision Toolbox for Python (``machinevision-toolbox-python``) on the same machine.

Run: ``python crates/vs-py/examples/timing.py`` (the toolbox is installed by
``scripts/setup-python.sh --with-toolbox``; without it only vservo is timed).

The vservo frames are those of the paper's IV-B run (``vs-sim`` scenario
``paper-b-fov-pose-correction``: its true features and visibility, precomputed),
so the step does what it does in a servo: features leave the field of view and
are predicted. Each sample times a whole run (or a batch of toolbox steps) with
``time.perf_counter_ns`` and divides; the median over the samples is reported,
with the quartiles (the machine is shared: the spread says how noisy it was).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

import vservo as vs

O_POINTS = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])


def measure(fn, batch: int, samples: int) -> dict:
    """Median and quartiles of the per-call time of ``fn`` (microseconds)."""
    for _ in range(batch):  # warm-up
        fn()
    per_call = []
    for _ in range(samples):
        t0 = time.perf_counter_ns()
        for _ in range(batch):
            fn()
        per_call.append((time.perf_counter_ns() - t0) / batch / 1e3)
    q = statistics.quantiles(per_call, n=4)
    return {"median_us": statistics.median(per_call), "q1_us": q[0], "q3_us": q[2], "samples": samples, "batch": batch}


def vservo_frames(scheme: str):
    """The per-frame step over the frames of the paper's IV-B run (UR5,
    field of view +-0.12: features leave and come back), numpy in and out.
    Returns (reset, frame, n_frames)."""
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "vs-sim", "scenarios")
    log, _ = vs.run_scenario(os.path.join(root, "paper-b-fov-pose-correction.toml"))
    frames = [(np.ascontiguousarray(s), np.ascontiguousarray(m)) for s, m in zip(log["s_true"], log["measured"])]
    model0 = [0.0, 0.0, 2.0, 0.0, 0.0, 0.79]
    est = vs.Estimator(O_POINTS, scheme, model0)
    law = vs.Ibvs(vs.Task.from_pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS), stop=vs.StopRule(eps=5e-5))
    tau = log["period"]
    state = {"k": 0}

    def reset():
        est.reset(model0)
        law.reset()
        state["k"] = 0

    def frame():
        k = state["k"]
        s, visible = frames[k]
        est.correct(s, visible)
        est.estimate()
        out = law.control(est, k * tau)
        est.predict(out.twist, tau)
        state["k"] = k + 1

    return reset, frame, len(frames)


def measure_frames(reset, frame, n: int, samples: int) -> dict:
    """Median and quartiles of the per-frame time over whole runs of n frames."""
    per_call = []
    for i in range(samples + 1):
        reset()
        t0 = time.perf_counter_ns()
        for _ in range(n):
            frame()
        dt = (time.perf_counter_ns() - t0) / n / 1e3
        if i > 0:  # the first run warms up
            per_call.append(dt)
    q = statistics.quantiles(per_call, n=4)
    return {"median_us": statistics.median(per_call), "q1_us": q[0], "q3_us": q[2], "samples": samples, "batch": n}


def corke_step():
    """The toolbox's own IBVS step (project, image Jacobian, pinv, pose update,
    history), and its core alone (image Jacobian + pinv + product)."""
    from machinevisiontoolbox import IBVS, CentralCamera, mkgrid
    from spatialmath import SE3

    camera = CentralCamera.Default(pose=SE3.Trans(0.05, 0.02, -0.6) * SE3.Rz(0.1))
    P = mkgrid(2, side=0.1, pose=SE3.Tz(0.0))
    pd = 80 * np.array([[-1, -1, 1, 1], [-1, 1, 1, -1]]) + np.c_[camera.pp]
    ibvs = IBVS(camera, P=P, p_d=pd, depth=0.6, lmbda=0.5)
    ibvs.init()
    state = {"t": 0.0}

    def step():
        ibvs.step(state["t"])
        state["t"] += 0.04
        if len(ibvs.history) > 1000:
            ibvs.history.clear()

    uv = camera.project_point(P)

    def core():
        J = camera.visjac_p(uv, 0.6)
        e = (uv - pd).flatten(order="F")
        return -0.5 * np.linalg.pinv(J) @ e

    return step, core


def machine() -> dict:
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": model,
        "load": os.getloadavg(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "vservo": vs.__version__,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="per-frame cost from Python")
    p.add_argument("--samples", type=int, default=51)
    p.add_argument("--batch", type=int, default=2000)
    p.add_argument("--json", help="also write the numbers here")
    args = p.parse_args(argv)
    result = {"machine": machine(), "vservo": {}}
    for scheme in ("pose_pred_pose_corr", "image_pred_image_corr"):
        result["vservo"][scheme] = measure_frames(*vservo_frames(scheme), args.samples)
    try:
        step, core = corke_step()
    except ImportError as e:
        result["corke"] = f"not installed ({e})"
    else:
        result["corke"] = {
            "IBVS.step": measure(step, max(args.batch // 20, 10), args.samples),
            "visjac_p + pinv": measure(core, max(args.batch // 10, 10), args.samples),
        }
    m = result["machine"]
    print(f"CPU {m['cpu']}, load {m['load'][0]:.2f} {m['load'][1]:.2f} {m['load'][2]:.2f}, "
          f"Python {m['python']}, numpy {m['numpy']}")
    for scheme, r in result["vservo"].items():
        print(f"vservo frame ({scheme}, N = 4): median {r['median_us']:.2f} us "
              f"(quartiles {r['q1_us']:.2f} .. {r['q3_us']:.2f})")
    if isinstance(result["corke"], dict):
        base = result["vservo"]["pose_pred_pose_corr"]["median_us"]
        for name, r in result["corke"].items():
            print(f"machinevision-toolbox {name}: median {r['median_us']:.2f} us "
                  f"(quartiles {r['q1_us']:.2f} .. {r['q3_us']:.2f}), {r['median_us'] / base:.1f} x the vservo frame")
    else:
        print(f"machinevision-toolbox: {result['corke']}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
