"""The paper's Figs 2 and 3 from Python: experiment IV-B (a UR5 with a camera
on its flange, the field of view cut to +-0.12 normalized) with the pose
prediction (8) and the image correction (9) (Fig. 2: the prediction drifts
and the servo fails) or the image and pose correction (11) (Fig. 3: it
converges).

Each scenario is stepped frame by frame with `vservo.Simulation`, as a
notebook would, and drawn with matplotlib: (a) the image plane at the end
(measured paths green, predicted blue, the true ones red, the reduced view
the black frame), (b) the feature errors `||s_i - s_i*||` (red measured,
blue predicted), (c) the depth errors `|Z_m - Z|`.

Run: ``python crates/vs-py/examples/paper_figures.py --out /tmp/vservo-figs``
(writes fig2.png and fig3.png there; default: vs-sim-out/python-figures,
ignored by git). ``tests/test_examples.py`` runs it.
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

import vservo as vs

#: figure: (scenario, what the paper reports)
FIGURES = {
    "fig2": ("paper-b-fov-image-correction", "correction (9): the prediction drifts, the servo fails"),
    "fig3": ("paper-b-fov-pose-correction", "correction (11): the camera converges"),
}


def simulate(name: str) -> vs.Simulation:
    """Steps the bundled scenario to its end, frame by frame."""
    sim = vs.Simulation(name)
    predicted = 0
    while (frame := sim.step()) is not None:
        predicted += int(not frame.measured.all())
    print(f"{name}: {sim.outcome} after {sim.frames} frames, {predicted} with predicted features")
    return sim


def draw(sim: vs.Simulation, title: str, path: pathlib.Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    vs.plots.plot_p(sim, ax=axes[0], paper=True)
    vs.plots.plot_feature_error(sim, ax=axes[1])
    vs.plots.plot_depth_error(sim, ax=axes[2])
    for ax, panel in zip(axes, "abc"):
        ax.set_title(f"({panel}) " + ax.get_title().split(": ", 1)[-1])
    fig.suptitle(f"{sim.name}: {title}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, vs.Simulation]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("vs-sim-out/python-figures"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    runs = {}
    for fig, (name, title) in FIGURES.items():
        sim = simulate(name)
        h = sim.history
        final = np.abs(h["z_model"][-1] - h["z_true"][-1]).max()
        print(f"  final ||e|| = {h['err_norm'][-1]:.2e}, max |Z_m - Z| = {final * 1000:.1f} mm")
        draw(sim, title, args.out / f"{fig}.png")
        runs[fig] = sim
    print(f"figures in {args.out}")
    return runs


if __name__ == "__main__":
    main()
