"""Plots of a simulated run, in the spirit of Corke's `IBVS.plot_p`,
`plot_vel`, `plot_pose` and `plot_error`, drawn with matplotlib (an optional
dependency, imported when a plot is drawn).

Each function takes a `vservo.Simulation` (its `history`) or a history /
`run_scenario` log dict, draws on `ax` (a new figure's axes when None) and
returns the axes. Features are drawn in pixels (the run's camera) unless
`normalized=True`; a predicted feature is drawn dashed, as in the Rust
figures (`vs-sim run`'s `image_plane.svg`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "plot_cond",
    "plot_depth_error",
    "plot_error",
    "plot_feature_error",
    "plot_p",
    "plot_pose",
    "plot_vel",
]

#: the paper's colours (Figs 2 and 3): measured, predicted, true paths
MEASURED, PREDICTED, TRUE = "green", "blue", "red"


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ImportError(
            "vservo's plots need matplotlib, which is not installed: "
            "pip install matplotlib (scripts/setup-python.sh installs it)"
        ) from e
    return plt


def _history(run: Any) -> dict[str, Any]:
    if isinstance(run, dict):
        return run
    history = getattr(run, "history", None)
    if isinstance(history, dict):
        return history
    raise TypeError(f"expected a vservo.Simulation or a history dict, got {type(run).__name__}")


def _axes(ax: Any) -> Any:
    if ax is not None:
        return ax
    _, ax = _pyplot().subplots()
    return ax


def _segments(x: np.ndarray, y: np.ndarray, mask: np.ndarray):
    """The runs of consecutive frames where `mask` holds, as (x, y) pieces,
    each extended by one frame so that the pieces join."""
    idx = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(np.int8), [0]))))
    for a, b in zip(idx[::2], idx[1::2]):
        yield x[a : min(b + 1, len(x))], y[a : min(b + 1, len(y))]


def plot_p(
    run: Any, ax: Any = None, *, normalized: bool = False, true: bool = False, paper: bool = False
) -> Any:
    """The image-plane trajectories of the features (`IBVS.plot_p`): solid
    where measured, dashed where predicted, a circle at the start, a cross
    at the desired position; `true=True` adds the true projections, dotted.
    `paper=True` draws the paper's Figs 2a and 3a: measured paths green,
    predicted blue, the true ones red (dotted)."""
    h = _history(run)
    ax = _axes(ax)
    s, measured = np.asarray(h["s"]), np.asarray(h["measured"])
    px, py, u0, v0, width, height = h["camera"]

    def image(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if normalized:
            return p[..., 0], p[..., 1]
        return u0 + px * p[..., 0], v0 + py * p[..., 1]

    n = s.shape[1]
    for i in range(n):
        u, v = image(s[:, i])
        color = f"C{i}"
        seen, hidden = (MEASURED, PREDICTED) if paper else (color, color)
        for a, b in _segments(u, v, measured[:, i]):
            ax.plot(a, b, "-", color=seen)
        for a, b in _segments(u, v, ~measured[:, i]):
            ax.plot(a, b, "--", color=hidden)
        if len(u):
            ax.plot(u[0], v[0], "o", color=color, fillstyle="none")
        if true or paper:
            ut, vt = image(np.asarray(h["s_true"])[:, i])
            ax.plot(ut, vt, ":", color=TRUE if paper else color, linewidth=0.8)
    window = h.get("window")
    if window is not None:
        u_min, v_min, u_max, v_max = window
        if normalized:
            u_min, u_max = (u_min - u0) / px, (u_max - u0) / px
            v_min, v_max = (v_min - v0) / py, (v_max - v0) / py
        ax.plot([u_min, u_max, u_max, u_min, u_min], [v_min, v_min, v_max, v_max, v_min], "k-", linewidth=0.8)
    for star in np.asarray(h["s_star"]):
        us, vs = image(star)
        ax.plot(us, vs, "kx")
    if normalized:
        ax.set_xlabel("x (normalized)")
        ax.set_ylabel("y (normalized)")
        ax.invert_yaxis()
    else:
        ax.set_xlim(0, width)
        ax.set_ylim(height, 0)
        ax.set_xlabel("u (px)")
        ax.set_ylabel("v (px)")
    ax.set_aspect("equal", adjustable="box")
    ax.set_title(f"{h['name']}: features (dashed: predicted)")
    return ax


def plot_vel(run: Any, ax: Any = None) -> Any:
    """The camera twist against time (`IBVS.plot_vel`): m/s and rad/s."""
    h = _history(run)
    ax = _axes(ax)
    t, v = np.asarray(h["t"]), np.asarray(h["c_v"])
    for j, name in enumerate(("vx", "vy", "vz", "wx", "wy", "wz")):
        ax.plot(t, v[:, j], "-" if j < 3 else "--", label=name)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("twist (m/s, rad/s)")
    ax.legend(ncol=2, fontsize="small")
    ax.set_title(f"{h['name']}: camera twist")
    return ax


def plot_pose(run: Any, ax: Any = None) -> Any:
    """The true pose `cMo` (t, theta u) against time (`IBVS.plot_pose`),
    solid, and the estimator's pose model, dashed, when the scheme keeps one."""
    h = _history(run)
    ax = _axes(ax)
    t, p = np.asarray(h["t"]), np.asarray(h["c_m_o"])
    model = h.get("c_m_o_model")
    for j, name in enumerate(("tx", "ty", "tz", "tux", "tuy", "tuz")):
        ax.plot(t, p[:, j], "-", color=f"C{j}", label=name)
        if model is not None:
            ax.plot(t, np.asarray(model)[:, j], "--", color=f"C{j}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("cMo (m, rad)")
    ax.legend(ncol=2, fontsize="small")
    ax.set_title(f"{h['name']}: pose (dashed: model)")
    return ax


def plot_error(run: Any, ax: Any = None, *, norm: bool = False) -> Any:
    """The feature error `s - s*` per coordinate against time
    (`IBVS.plot_error`); `norm=True` draws `||s - s*||` on a log scale."""
    h = _history(run)
    ax = _axes(ax)
    t = np.asarray(h["t"])
    if norm or "e" not in h:
        ax.semilogy(t, np.asarray(h["err_norm"]))
        ax.set_ylabel("||s - s*||")
    else:
        e = np.asarray(h["e"])
        for i in range(e.shape[1]):
            ax.plot(t, e[:, i, 0], "-", color=f"C{i}", label=f"x{i}")
            ax.plot(t, e[:, i, 1], "--", color=f"C{i}", label=f"y{i}")
        ax.set_ylabel("s - s* (normalized)")
        ax.legend(ncol=2, fontsize="small")
    ax.set_xlabel("t (s)")
    ax.set_title(f"{h['name']}: feature error")
    return ax


def plot_cond(run: Any, ax: Any = None) -> Any:
    """The condition number of the interaction matrix against time."""
    h = _history(run)
    ax = _axes(ax)
    ax.semilogy(np.asarray(h["t"]), np.asarray(h["cond"]))
    ax.set_xlabel("t (s)")
    ax.set_ylabel("cond L(s, Z_m)")
    ax.set_title(f"{h['name']}: conditioning")
    return ax


def plot_feature_error(run: Any, ax: Any = None) -> Any:
    """Per feature, `e_i(t) = ||s_i(t) - s_i*||` against time, as the paper's
    Figs 2b and 3b: red where the feature is measured, blue where the law
    uses its prediction `s_m`."""
    h = _history(run)
    ax = _axes(ax)
    t = np.asarray(h["t"])
    s, measured = np.asarray(h["s"]), np.asarray(h["measured"])
    star = np.asarray(h["s_star"])[np.asarray(h["task"])]
    e = np.linalg.norm(s - star, axis=2)
    for i in range(e.shape[1]):
        for a, b in _segments(t, e[:, i], measured[:, i]):
            ax.plot(a, b, "-", color=TRUE)
        for a, b in _segments(t, e[:, i], ~measured[:, i]):
            ax.plot(a, b, "-", color=PREDICTED)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("||s_i - s_i*|| (normalized)")
    ax.set_title(f"{h['name']}: feature errors (blue: predicted)")
    return ax


def plot_depth_error(run: Any, ax: Any = None) -> Any:
    """Per feature, `|Z_m_i(t) - Z_i(t)|` against time, m (the paper's Figs
    2c and 3c)."""
    h = _history(run)
    ax = _axes(ax)
    t = np.asarray(h["t"])
    dz = np.abs(np.asarray(h["z_model"]) - np.asarray(h["z_true"]))
    for i in range(dz.shape[1]):
        ax.plot(t, dz[:, i], "-", color=f"C{i}", label=f"feature {i}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|Z_m - Z| (m)")
    ax.legend(fontsize="small")
    ax.set_title(f"{h['name']}: depth error")
    return ax
