"""The `ektdae trace` and `ektdae sweep` commands: what they print and write, one-line refusals of bad
arguments (the sweep itself: tests/runs/test_sweep.py). The commands run in the test process
(tests/cli/conftest.py), a sweep's workers in their own."""

from __future__ import annotations

import os
from pathlib import Path

import ektdae


def test_cli_trace_writes_a_file(tmp_path, cli):
    out = tmp_path / "curve.nc"
    proc = cli("trace", "--R", "12", "--max-points", "3", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    for word in ("trace: R = 12, 3 points", "fold:", "bed onset:", "stopped: max_points"):
        assert word in proc.stdout
    assert proc.stderr == ""  # no progress bar where stderr is not a terminal
    ds = ektdae.open_dataset(out)
    assert ds.attrs["ektdae_kind"] == "trace" and ds.sizes["point"] == 3


def test_cli_sweep_bad_arguments_exit_2(tmp_path, cli):
    proc = cli("sweep", "--R", "10,x", "-o", str(tmp_path / "s.nc"))
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith("ektdae: error:") and proc.stderr.count("\n") == 1
    proc = cli("sweep", "--R", "10", "--p", "5", "--kind", "trace", "-o", str(tmp_path / "s.nc"))
    assert proc.returncode == 2 and "Q or p" in proc.stderr


def test_cli_sweep_of_traces(tmp_path, cli):
    out = tmp_path / "t.nc"
    proc = cli("sweep", "--R", "10,12", "--max-points", "3", "--jobs", "2", "-o", str(out), cwd=Path(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert "points: 2, failed: 0" in proc.stdout and "R=12: fold not reached" in proc.stdout
    assert proc.stderr == ""  # no progress bar when stderr is not a terminal, no diagnostics without -v
    ds = ektdae.open_dataset(out)
    assert ds.attrs["sweep_kind"] == "trace" and dict(ds.sizes) == {"R": 2, "point": 3, "r": 101}
    assert os.path.isdir(f"{out}.parts")
