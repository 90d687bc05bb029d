"""The type stubs match the built module: mypy's stubtest compares every name,
signature and default of `vservo._vservo` with `_vservo.pyi`, and mypy reads
the package's own Python (`__init__.py`, `_errors.py`) against them."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest

ALLOWLIST = pathlib.Path(__file__).resolve().parent / "stubtest-allowlist.txt"

pytest.importorskip("mypy", reason="mypy is installed by scripts/setup-python.sh")


def test_stubtest_passes():
    cmd = [sys.executable, "-m", "mypy.stubtest", "vservo", "vservo._vservo", "vservo._errors"]
    if ALLOWLIST.exists():
        cmd += ["--allowlist", str(ALLOWLIST)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
