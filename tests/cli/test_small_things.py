"""The smaller items of issue 16 (item 7), from the command line: each refused at once in one line (exit 2)
or done as asked."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s"}


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ektdae", *args], capture_output=True, text=True, cwd=cwd, env=ENV, timeout=300
    )


def refused(proc: subprocess.CompletedProcess, *words: str) -> str:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("value", ["-1", "0"])
def test_trace_p_start_must_be_positive(value, tmp_path, cli):
    refused(cli("trace", "--R", "5", "--p-start", value, cwd=tmp_path), "p_start", "must be positive")


def test_the_whole_sweep_grid_is_validated_first(tmp_path, cli):
    t0 = time.perf_counter()
    line = refused(cli("sweep", "--R", "5", "--p", "2", "--e-n", "0.8,1.2", "-o", "s.nc", cwd=tmp_path), "e_n")
    assert "1.2" in line and time.perf_counter() - t0 < 30
    assert list(tmp_path.iterdir()) == []


def test_retry_failed_needs_resume(tmp_path, cli):
    refused(cli("sweep", "--R", "5,6", "--p", "2", "--retry-failed", "-o", "s.nc", cwd=tmp_path), "--resume")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("cmd", ["solve", "sweep"])
def test_branch_with_a_given_p_is_refused(cmd, tmp_path, cli):
    refused(cli(cmd, "--R", "5", "--p", "2", "--branch", "low", "-o", "x.nc", cwd=tmp_path), "--branch")


def test_an_unreachable_scheduler_leaves_nothing(tmp_path):
    proc = run("sweep", "--R", "5,6", "--p", "2", "--scheduler", "tcp://127.0.0.1:1", "-o", "s.nc", cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert list(tmp_path.iterdir()) == []  # no s.nc.parts/, no lock file


def test_quiet_prints_nothing_and_info_names_the_model(tmp_path, cli):
    proc = cli("solve", "--R", "5", "--p", "2", "--model", "kt", "--quiet", "-o", "kt.nc", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout == "" and proc.stderr == "", (proc.stdout, proc.stderr)
    info = cli("info", "kt.nc", cwd=tmp_path)
    assert info.returncode == 0 and "model = kt" in info.stdout, info.stdout


def test_a_reader_that_goes_away_stops_the_output_quietly(tmp_path, cli):
    """Found beyond the issue: `ektdae export f.nc --csv -o - | head` said "error: [Errno 32] Broken pipe"."""
    assert cli("solve", "--R", "5", "--p", "2", "--quiet", "-o", "a.nc", cwd=tmp_path).returncode == 0
    r, w = os.pipe()
    os.close(r)  # the reader is gone before the first line
    proc = subprocess.run(
        [sys.executable, "-m", "ektdae", "export", "a.nc", "--csv", "-o", "-"],
        stdout=w, stderr=subprocess.PIPE, text=True, cwd=tmp_path, env=ENV, timeout=300,
    )  # fmt: skip
    os.close(w)
    assert proc.returncode == 141 and proc.stderr == "", proc.stderr


def test_a_symlink_that_loops_is_refused(tmp_path, cli):
    """Found beyond the issue: a link to itself cannot be followed; it was replaced by a regular file."""
    (tmp_path / "loop").symlink_to("loop")
    refused(cli("solve", "--R", "5", "--p", "2", "-o", "loop", cwd=tmp_path), "symbolic link that loops")
    assert (tmp_path / "loop").is_symlink()
