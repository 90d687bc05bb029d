"""The notebook session of docs/python.md runs as written."""

from __future__ import annotations

import re

import pytest

from conftest import ROOT

pytest.importorskip("matplotlib", reason="matplotlib is installed by scripts/setup-python.sh")


def test_notebook_session(tmp_path, monkeypatch, capsys):
    text = (ROOT / "docs" / "python.md").read_text()
    section = text[text.index("## The simulator as a lab"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) < 20  # the target
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "docs/python.md", "exec"), {})
    out = capsys.readouterr().out
    assert "converged 580" in out and "50 episodes" in out
    assert (tmp_path / "features.png").stat().st_size > 10_000
