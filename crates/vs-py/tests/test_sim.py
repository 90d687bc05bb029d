"""The simulator from Python gives the log `vs-sim run` writes."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

import vservo as vs
from conftest import ROOT, SCENARIOS

# CSV holds Rust's shortest round-trip decimal of every float, so the parsed
# values are the binary ones: the logs agree to the last bit; 1e-12 leaves room
# for nothing but a genuine difference.
TOL = 1e-12


def read_csv(path):
    header = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, j] for j, name in enumerate(header)}


@pytest.mark.parametrize(
    "scenario",
    ["paper-b-fov-pose-correction.toml", "paper-c-eye-to-hand-grasp.toml", "free-b-fov-image-correction.toml"],
)
def test_same_log_as_vs_sim_run(scenario, vs_sim_bin, tmp_path):
    path = SCENARIOS / scenario
    rc = subprocess.run(
        [str(vs_sim_bin), "run", "--quiet", "--no-figures", "--out", str(tmp_path), str(path)],
        cwd=ROOT,
    ).returncode
    # exit code 1: the run did not end as its scenario expects (its outputs
    # are written); 2 would be an error
    assert rc in (0, 1), rc
    log, summary = vs.run_scenario(path)
    run_dir = tmp_path / log["name"]
    csv = read_csv(run_dir / "log.csv")
    rust_summary = json.loads((run_dir / "summary.json").read_text())

    f, n = log["s"].shape[:2]
    assert f == len(csv["k"]) > 10 and n == 4
    np.testing.assert_array_equal(log["k"], csv["k"])
    np.testing.assert_allclose(log["t"], csv["t"], rtol=0, atol=TOL)
    for i in range(n):
        for key, col in (("x", log["s"][:, i, 0]), ("y", log["s"][:, i, 1]),
                         ("xt", log["s_true"][:, i, 0]), ("yt", log["s_true"][:, i, 1]),
                         ("Z", log["z_true"][:, i]), ("Zm", log["z_model"][:, i])):
            np.testing.assert_allclose(col, csv[f"{key}{i}"], rtol=0, atol=TOL, err_msg=f"{key}{i}")
        np.testing.assert_array_equal(log["measured"][:, i], csv[f"meas{i}"] == 1)
    for j, key in enumerate(("vx", "vy", "vz", "wx", "wy", "wz")):
        np.testing.assert_allclose(log["c_v"][:, j], csv[key], rtol=0, atol=TOL, err_msg=key)
    for j, key in enumerate(("tx", "ty", "tz", "tux", "tuy", "tuz")):
        np.testing.assert_allclose(log["c_m_o"][:, j], csv[key], rtol=0, atol=TOL, err_msg=key)
    dof = log["q"].shape[1]
    assert dof == sum(1 for key in csv if key.startswith("qd"))
    for j in range(dof):
        np.testing.assert_allclose(log["q"][:, j], csv[f"q{j}"], rtol=0, atol=TOL, err_msg=f"q{j}")
        np.testing.assert_allclose(log["q_dot"][:, j], csv[f"qd{j}"], rtol=0, atol=TOL, err_msg=f"qd{j}")
    np.testing.assert_allclose(log["err_norm"], csv["err_norm"], rtol=0, atol=TOL)
    np.testing.assert_array_equal(log["task"], csv["task"])
    np.testing.assert_array_equal(log["pose_corrected"], csv["pose_corrected"] == 1)
    assert summary == rust_summary
    # free-b-fov-image-correction fails as the paper says, and expects it
    as_expected = summary["outcome"]["kind"] in summary["expected"]
    assert rc == (0 if as_expected else 1), (rc, summary["outcome"], summary["expected"])


def test_summary_and_log_shapes():
    log, summary = vs.run_scenario(SCENARIOS / "paper-b-fov-pose-correction.toml")
    assert summary["converged"] is True and summary["frames"] == len(log["t"])
    assert summary["predicted_frames"] > 0  # the field of view hides features
    assert log["s_star"].shape == (1, 4, 2) and log["period"] == 0.04
    assert not log["measured"].all()


def test_campaign(tmp_path):
    text = (ROOT / "crates/vs-sim/campaigns/paper-conclusion.toml").read_text()
    # a short version of the bundled campaign: 2 episodes
    import re

    small = re.sub(r"(?m)^episodes\s*=.*$", "episodes = 2", text)
    base = re.search(r'(?m)^base\s*=\s*"([^"]+)"', small)
    if base:
        small = small.replace(base.group(0), f'base = "{(ROOT / "crates/vs-sim/campaigns" / base.group(1)).as_posix()}"')
    path = tmp_path / "small.toml"
    path.write_text(small)
    out = vs.run_campaign(path, threads=1, out=tmp_path / "out")
    rows = out["rows"]
    strategies = {r["strategy"] for r in rows}
    assert len(rows) == 2 * len(strategies) and len(strategies) >= 2
    assert "|" in out["table"] and (tmp_path / "out").is_dir()


def test_campaign_by_name_with_episodes_and_seed():
    out = vs.run_campaign("paper-conclusion", episodes=3, threads=1)
    strategies = {r["strategy"] for r in out["rows"]}
    assert {r["episode"] for r in out["rows"]} == {0, 1, 2}
    assert len(out["rows"]) == 3 * len(strategies)
    assert "3 episodes" in out["table"]
    again = vs.run_campaign("paper-conclusion", episodes=3, threads=2)
    assert again["rows"] == out["rows"]  # the threads change nothing
    other = vs.run_campaign("paper-conclusion", episodes=3, seed=12345, threads=1)
    assert other["rows"] != out["rows"]


def test_shards_merge_to_the_whole_campaign(tmp_path):
    whole = vs.run_campaign("paper-conclusion", episodes=5, threads=1, out=tmp_path / "whole")
    dirs = []
    for i in (1, 2):
        d = tmp_path / f"shard-{i}"
        part = vs.run_campaign("paper-conclusion", episodes=5, shard=(i, 2), threads=1, out=d)
        assert 0 < len(part["rows"]) < len(whole["rows"])
        dirs.append(d)
    merged = vs.merge_campaign(dirs, out=tmp_path / "merged")
    assert merged["rows"] == whole["rows"] and merged["table"] == whole["table"]
    a = (tmp_path / "whole" / "episodes.csv").read_bytes()
    assert a == (tmp_path / "merged" / "episodes.csv").read_bytes()


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"episodes": 0}, vs.InvalidValueError, "episodes"),
        ({"shard": (3, 2)}, vs.InvalidValueError, "shard index"),
        ({"shard": (1, 0)}, vs.InvalidValueError, "shard count"),
        ({"seed": -1}, vs.InvalidValueError, "seed"),
        ({"threads": 0}, vs.InvalidValueError, "threads"),
    ],
)
def test_campaign_bad_arguments(kwargs, error, message):
    with pytest.raises(error, match=message):
        vs.run_campaign("paper-conclusion", **kwargs)


def test_campaign_and_merge_not_found(tmp_path):
    with pytest.raises(vs.NotFoundError, match="bundled: paper-conclusion"):
        vs.run_campaign("paper-conclsion")
    with pytest.raises(vs.NotFoundError):
        vs.run_campaign(tmp_path / "none.toml")
    with pytest.raises(vs.NotFoundError):
        vs.merge_campaign([tmp_path / "none"])
