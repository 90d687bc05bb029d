"""Shared fixtures: the repository's paths and the `vs-sim` binary."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "crates" / "vs-py" / "examples"
SCENARIOS = ROOT / "crates" / "vs-sim" / "scenarios"

sys.path.insert(0, str(EXAMPLES))
# figures are drawn off screen
os.environ.setdefault("MPLBACKEND", "Agg")


def _cargo_bin(name: str, args: list[str]) -> pathlib.Path:
    """Builds a release binary of the workspace (a no-op when it is fresh) and
    returns its path."""
    subprocess.run(["cargo", "build", "--release", "--quiet", *args], cwd=ROOT, check=True)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / name


@pytest.fixture(scope="session")
def vs_sim_bin() -> pathlib.Path:
    """The `vs-sim` command line (VS_SIM_BIN, else built with cargo)."""
    if "VS_SIM_BIN" in os.environ:
        return pathlib.Path(os.environ["VS_SIM_BIN"])
    return _cargo_bin("vs-sim", ["-p", "vs-sim", "--bin", "vs-sim"])


@pytest.fixture(scope="session")
def example_bin():
    """Builds a Rust example of the facade and returns its path."""

    def build(name: str) -> pathlib.Path:
        return _cargo_bin(f"examples/{name}", ["--example", name])

    return build
