"""Benchmarks that cannot rot: every benchmarks/bench_*.py runs in its --smoke form (one tiny case of each of
its paths, nothing timed against a target), and report.py merges what they wrote. `python benchmarks/
bench_solve.py` stopped with KeyError '_ell' in the compiled-peer comparison (the compiled kernels' module had
changed) and bench_startup.py called a helper that no longer existed; nothing ran them.

Each runs as `make bench` runs it, in a process of its own, with its results in a temporary folder
(EKTDAE_BENCH_OUT), never over the committed benchmarks/results_*.json."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = sorted((ROOT / "benchmarks").glob("bench_*.py"))


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("bench")


def _run(script: Path, out: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "EKTDAE_BENCH_OUT": str(out), "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(script), *args], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=600)  # fmt: skip


def test_every_benchmark_is_here():
    names = {p.stem for p in SCRIPTS}
    wanted = ("solve", "engine", "startup", "stability", "stability_family", "absolute")
    assert {f"bench_{name}" for name in wanted} <= names


@pytest.mark.parametrize("script", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_a_benchmark_runs_in_its_smoke_form(script, out):
    before = {p: p.stat().st_mtime for p in (ROOT / "benchmarks").glob("results*.json")}
    run = _run(script, out, "--smoke")
    assert run.returncode == 0, run.stderr[-3000:]
    written = sorted(p.name for p in out.glob("results_*.json"))
    assert written, "the benchmark wrote no results"
    assert {p: p.stat().st_mtime for p in (ROOT / "benchmarks").glob("results*.json")} == before


def test_the_compiled_peer_is_measured(out):
    """bench_solve's solve_bvp comparison on the package's compiled kernels: the row that had vanished."""
    path = out / "results_solve.json"
    if not path.exists():
        assert _run(ROOT / "benchmarks" / "bench_solve.py", out, "--smoke").returncode == 0
    rows = json.loads(path.read_text())["rows"]
    peer = [r for r in rows if r["case"].startswith("solve_bvp") and r.get("kernels", "").startswith("numba")]
    assert peer and peer[0]["points_converged"] == peer[0]["points_asked"] > 0


def test_the_report_merges_the_sections(out):
    for script in SCRIPTS:
        if not (out / f"results_{script.stem.removeprefix('bench_')}.json").exists():
            assert _run(script, out, "--smoke").returncode == 0
    run = _run(ROOT / "benchmarks" / "report.py", out)
    assert run.returncode == 0, run.stderr[-3000:]
    text = (out / "RESULTS.md").read_text()
    assert "--smoke: not a measurement" in text and "solve_bvp" in text
