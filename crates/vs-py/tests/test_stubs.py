"""The type stubs match the built module: mypy's stubtest compares every name,
signature and default of `vservo._vservo` with `_vservo.pyi`, and mypy reads
the package's own Python (`__init__.py`, `_errors.py`) against them."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytest.importorskip("mypy", reason="mypy is installed by scripts/setup-python.sh")


def test_stubtest_passes(tmp_path):
    # the package and its submodules (_vservo against _vservo.pyi, _errors);
    # no allowlist: stubtest sees every name, signature and default
    cmd = [sys.executable, "-m", "mypy.stubtest", "vservo"]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
