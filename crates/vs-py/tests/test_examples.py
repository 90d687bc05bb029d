"""The example that draws the paper's Figs 2 and 3 from Python."""

from __future__ import annotations

import pytest

pytest.importorskip("matplotlib", reason="matplotlib is installed by scripts/setup-python.sh")


def test_paper_figures(tmp_path, capsys):
    import paper_figures

    runs = paper_figures.main(["--out", str(tmp_path)])
    # Fig. 2, correction (9): the pose model is never corrected and the servo
    # does not reach the target; Fig. 3, correction (11): it converges
    assert runs["fig2"].outcome != "converged"
    assert runs["fig3"].outcome == "converged"
    h2, h3 = runs["fig2"].history, runs["fig3"].history
    assert abs(h2["z_model"][-1] - h2["z_true"][-1]).max() > 0.1  # the drift of Fig. 2c
    assert abs(h3["z_model"][-1] - h3["z_true"][-1]).max() < 1e-3
    for fig in ("fig2", "fig3"):
        png = tmp_path / f"{fig}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert "converged after 580 frames" in capsys.readouterr().out
