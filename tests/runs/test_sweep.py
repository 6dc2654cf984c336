"""`ektdae.sweep`: points equal single runs, resume after an interruption recomputes nothing finished, Dask
equals local processes, failures are recorded; killed, corrupted and concurrent sweeps (through the command
line, which is how a sweep is killed). The output of `ektdae sweep|trace` is tested in tests/cli/."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import ektdae
from ektdae.runs.store import Outcome
from ektdae.runs.sweep import sweep_summary
from ektdae.runs.sweep_dataset import combine

# solves at a given wall pressure, about a second each
GRID = {"R": [5.0, 6.0], "p": [2.0, 4.0]}
TRACE3 = {"max_points": 3}  # a trace of 3 points: ~1.5 s


def run_cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ektdae", *args], capture_output=True, text=True, timeout=600, **kw)


def data_only(ds: xr.Dataset) -> xr.Dataset:
    """The computed values (no wall times, no attrs) for comparing sweeps."""
    out = ds.drop_vars([v for v in ("wall_time_s",) if v in ds])
    out.attrs = {}
    return out


def assert_same_data(a: xr.Dataset, b: xr.Dataset) -> None:
    a, b = data_only(a), data_only(b)
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        if a[name].dtype.kind in "OUS":
            np.testing.assert_array_equal(a[name].values.astype(str), b[name].values.astype(str), err_msg=name)
        else:
            xr.testing.assert_allclose(a[name], b[name], rtol=1e-10, atol=0.0)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory) -> xr.Dataset:
    """The full solve grid on two local processes."""
    store = tmp_path_factory.mktemp("fresh") / "parts"
    return ektdae.sweep(GRID, "solve", jobs=2, store=store, progress=False)


def test_solve_sweep_points_equal_single_runs(fresh):
    assert fresh.attrs["ektdae_kind"] == "sweep" and fresh.attrs["sweep_kind"] == "solve"
    assert json.loads(fresh.attrs["swept_dims"]) == ["R", "p"]
    assert dict(fresh.sizes) == {"R": 2, "p": 2, "r": 101}
    assert fresh.attrs["n_points"] == 4 and fresh.attrs["n_failed"] == 0
    assert (fresh["failed"] == 0).all() and (fresh["failure_reason"] == "").all()
    for R in GRID["R"]:
        for p in GRID["p"]:
            single = ektdae.solve(R, p=p)
            pt = fresh.sel(R=R, p=p)
            assert "p" not in fresh.data_vars  # the swept p is a coordinate; the solution's p is p_solution
            for k, ks in (("p", "p_solution"), ("Q", "Q"), ("h2", "h2"), ("nu_bar", "nu_bar"), ("u_slip", "u_slip")):
                np.testing.assert_allclose(float(pt[ks]), float(single[k]), rtol=1e-9, atol=1e-12, err_msg=k)
            assert int(pt["has_bed"]) == int(single["has_bed"])
            nu = np.interp(fresh["r"].values, single["r"].values, single["nu"].values)
            np.testing.assert_allclose(pt["nu_profile"].values, nu, rtol=1e-9)


def test_sweep_dataset_is_annotated_and_round_trips(fresh, tmp_path):
    for name in fresh.variables:
        assert "units" in fresh[name].attrs, name
        assert "long_name" in fresh[name].attrs, name
    assert fresh["failed"].dtype == np.int8
    out = tmp_path / "sweep.nc"
    fresh.to_netcdf(out)
    back = ektdae.open_dataset(out)
    assert back.attrs["ektdae_kind"] == "sweep"
    assert_same_data(fresh, back)
    text = sweep_summary(back)
    assert "points: 4, failed: 0" in text and "R=6, p=4" in text


#: the interrupted sweep: enough points (~0.1-0.3 s each) that SIGINT after the first finished one lands
#: while others are still to compute, even on a loaded machine
INTERRUPTED = {"R": [5.0, 6.0, 7.0, 8.0], "p": [2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5]}


def test_resume_after_interruption_recomputes_nothing_finished(tmp_path):
    """Kill `ektdae sweep` midway (SIGINT after the first finished point), then --resume."""
    out = tmp_path / "s.nc"
    parts = tmp_path / "s.nc.parts"
    n = len(INTERRUPTED["R"]) * len(INTERRUPTED["p"])
    grid = [",".join(f"{v:g}" for v in INTERRUPTED[k]) for k in ("R", "p")]
    args = ["sweep", "--R", grid[0], "--p", grid[1], "--jobs", "1", "--quiet", "-o", str(out)]
    # Ctrl-C acts as at a terminal even where this suite runs in the background: a shell starts background
    # jobs with SIGINT ignored, the child would inherit that, and the sweep ran to its end
    proc = subprocess.Popen(
        [sys.executable, "-m", "ektdae", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    t0 = time.time()
    while time.time() - t0 < 300 and proc.poll() is None:
        if parts.is_dir() and any(parts.glob("*.nc")):
            break
        time.sleep(0.1)
    assert proc.poll() is None, "the sweep finished before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "--resume" in err.decode()
    finished = {f.name: f.stat().st_mtime_ns for f in parts.glob("*.nc")}
    assert 1 <= len(finished) < n
    assert not out.exists()
    assert not list(parts.glob(".*.tmp"))
    # without --resume the store is refused
    again = run_cli(*args)
    assert again.returncode == 2 and "--resume" in again.stderr and again.stderr.count("\n") == 1
    resumed = run_cli(*(x for x in args if x != "--quiet"), "--resume")  # --quiet would not print the summary
    assert resumed.returncode == 0, resumed.stderr
    assert f"reused: {len(finished)} " in resumed.stdout
    for name, mtime in finished.items():
        assert (parts / name).stat().st_mtime_ns == mtime, "a finished point was recomputed"
    assert len(list(parts.glob("*.nc"))) == n
    ds = ektdae.open_dataset(out)
    assert ds.attrs["reused_points"] == len(finished)
    assert ds.attrs["computed_points"] == n - len(finished)
    assert_same_data(ektdae.sweep(INTERRUPTED, "solve", jobs=1, progress=False), ds)


def test_trace_sweep_resumes_from_a_partial_store(tmp_path):
    store = tmp_path / "parts"
    part = ektdae.sweep({"R": [10.0]}, "trace", trace_kwargs=TRACE3, jobs=1, store=store, progress=False)
    assert part.attrs["computed_points"] == 1
    with pytest.raises(ValueError, match="resume"):
        ektdae.sweep({"R": [10.0, 12.0]}, "trace", trace_kwargs=TRACE3, store=store, progress=False)
    mtimes = {f: f.stat().st_mtime_ns for f in store.glob("*.nc")}
    full = ektdae.sweep(
        {"R": [10.0, 12.0]}, "trace", trace_kwargs=TRACE3, jobs=1, store=store, resume=True, progress=False
    )
    assert full.attrs["reused_points"] == 1 and full.attrs["computed_points"] == 1
    assert all(f.stat().st_mtime_ns == m for f, m in mtimes.items())
    fresh = ektdae.sweep({"R": [10.0, 12.0]}, "trace", trace_kwargs=TRACE3, jobs=2, progress=False)
    assert_same_data(fresh, full)
    assert dict(full.sizes) == {"R": 2, "point": 3, "r": 101}
    single = ektdae.trace(12.0, max_points=3)
    np.testing.assert_allclose(full["Q"].sel(R=12.0).values, single["Q"].values, rtol=1e-9)
    for k in ("Q_max", "p_fold", "p_onset", "Q_onset"):
        assert full[k].dims == ("R",)


def test_traces_of_different_lengths_are_padded_with_nan():
    short = ektdae.trace(10.0, max_points=2)
    long = ektdae.trace(10.0, max_points=3)
    results = [((0,), Outcome(True, short)), ((1,), Outcome(True, long))]
    ds = combine({"k_n": [1.0, 2.0]}, "trace", results, (2,))
    assert ds.sizes["point"] == 3
    assert list(ds["n_points"].values) == [2, 3]
    assert np.isnan(ds["Q"].values[0, 2]) and np.isfinite(ds["Q"].values[1]).all()
    assert np.isnan(ds["nu_profile"].values[0, 2]).all()
    assert ds["has_bed"].values[0, 2] == -1 and ds["branch"].values[0, 2] == ""


def test_dask_local_cluster_equals_local_processes(fresh):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        ds = ektdae.sweep({"R": GRID["R"], "p": [4.0]}, "solve", scheduler=cluster.scheduler_address, progress=False)
    assert ds.attrs["scheduler"].startswith("tcp://")
    assert_same_data(fresh.sel(p=[4.0]), ds)


def test_a_point_that_cannot_converge_is_recorded_as_failed(tmp_path):
    store = tmp_path / "parts"
    ds = ektdae.sweep({"R": [14.0], "Q": [5000.0]}, "solve", jobs=1, store=store, progress=False)
    assert int(ds["failed"].sel(R=14.0, Q=5000.0)) == 1
    reason = str(ds["failure_reason"].sel(R=14.0, Q=5000.0).values)
    assert reason and "maximum" in reason
    assert np.isnan(float(ds["Q_solution"].sel(R=14.0, Q=5000.0)))
    assert ds.attrs["n_failed"] == 1
    records = list(store.glob("*.failed.json"))
    assert len(records) == 1
    rec = json.loads(records[0].read_text())
    assert rec["reason"] == "above_max_flow_rate" and rec["point"] == {"R": 14.0, "Q": 5000.0}
    # resuming reuses the failure instead of running it again
    again = ektdae.sweep({"R": [14.0], "Q": [5000.0]}, "solve", store=store, resume=True, progress=False)
    assert again.attrs["reused_failures"] == 1 and again.attrs["computed_points"] == 0
    assert str(again["failure_reason"].values.item()) == reason
    assert "FAILED" in sweep_summary(again)


def test_bad_grids_are_rejected():
    with pytest.raises(ValueError, match="cannot sweep"):
        ektdae.sweep({"R": [10.0], "height": [1.0]}, progress=False)
    with pytest.raises(ValueError, match="exactly one of Q or p"):
        ektdae.sweep({"R": [10.0]}, "solve", progress=False)
    with pytest.raises(ValueError, match="do not give Q or p"):
        ektdae.sweep({"R": [10.0], "p": [1.0]}, "trace", progress=False)
    with pytest.raises(ValueError, match="must include R"):
        ektdae.sweep({"e_n": [0.8]}, "trace", progress=False)


# --- killed, corrupted and concurrent sweeps (issue 12, item 7) ------------------------------------

# enough points that the sweep is still running when it is killed (a solve here takes ~0.3 s)
KILL_ARGS = ("sweep", "--R", "5,6,7,8", "--p", "2,3,4,5,6,7", "--jobs", "2", "--quiet")
KILL_GRID = {"R": [5.0, 6.0, 7.0, 8.0], "p": [2.0, 3.0, 4.0, 5.0, 6.0, 7.0]}
N_KILL = 24
ENV = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}


def _children(pid: int) -> list[int]:
    """The processes whose parent is pid (from /proc)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has exited


@pytest.fixture(scope="module")
def kill_reference() -> xr.Dataset:
    return ektdae.sweep(KILL_GRID, "solve", jobs=1, progress=False)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_a_sigkilled_sweep_leaves_no_worker_and_resumes_to_the_same_result(kill_reference, tmp_path):
    out = tmp_path / "k.nc"
    parts = tmp_path / "k.nc.parts"
    proc = subprocess.Popen(
        [sys.executable, "-m", "ektdae", *KILL_ARGS, "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=ENV,
    )
    t0 = time.time()
    while time.time() - t0 < 300 and proc.poll() is None:
        if parts.is_dir() and any(parts.glob("*.nc")):
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep finished before it could be killed"
    workers = _children(proc.pid)
    assert workers, "no worker processes found"
    # while it runs, a second sweep on the same output (and store) is refused
    second = run_cli(*KILL_ARGS, "-o", str(out), "--resume", env=ENV)
    assert second.returncode == 2, second.stderr
    assert "busy" in second.stderr and second.stderr.count("\n") == 1 and "Traceback" not in second.stderr
    proc.kill()
    proc.communicate(timeout=60)
    t1 = time.time()
    while time.time() - t1 < 20 and any(_alive(w) for w in workers):
        time.sleep(0.1)
    assert not [w for w in workers if _alive(w)], "workers outlived their killed parent"
    finished = sorted(parts.glob("*.nc"))
    assert 1 <= len(finished) < N_KILL
    for f in finished:  # every point on disk is complete
        ektdae.open_dataset(f)
    resumed = run_cli(*KILL_ARGS, "-o", str(out), "--resume", env=ENV)
    assert resumed.returncode == 0, resumed.stderr
    ds = ektdae.open_dataset(out)
    assert ds.attrs["reused_points"] == len(finished)
    assert ds.attrs["computed_points"] == N_KILL - len(finished)
    assert_same_data(kill_reference, ds)


def test_a_truncated_store_file_is_computed_again_with_a_warning(tmp_path, caplog):
    store = tmp_path / "parts"
    grid = {"R": [5.0], "p": [2.0, 4.0]}
    first = ektdae.sweep(grid, "solve", jobs=1, store=store, progress=False)
    files = sorted(store.glob("*.nc"))
    assert len(files) == 2
    data = files[0].read_bytes()
    files[0].write_bytes(data[: len(data) // 2])
    untouched = files[1].stat().st_mtime_ns
    stale = store / f".{files[0].name}.99999.tmp"  # what a write killed midway leaves
    stale.write_bytes(data[:100])
    with caplog.at_level("WARNING", logger="ektdae"):
        again = ektdae.sweep(grid, "solve", jobs=1, store=store, resume=True, progress=False)
    warned = [r for r in caplog.records if r.levelname == "WARNING"]
    assert len(warned) == 1 and files[0].name in warned[0].getMessage()
    assert "computing it again" in warned[0].getMessage()
    assert again.attrs["computed_points"] == 1 and again.attrs["reused_points"] == 1
    assert files[1].stat().st_mtime_ns == untouched
    assert not stale.exists()
    ektdae.open_dataset(files[0])  # rewritten whole
    assert_same_data(first, again)


def test_a_truncated_failure_record_is_computed_again(tmp_path, caplog):
    store = tmp_path / "parts"
    grid = {"R": [14.0], "Q": [5000.0]}
    ektdae.sweep(grid, "solve", jobs=1, store=store, progress=False)
    (record,) = store.glob("*.failed.json")
    record.write_text(record.read_text()[:20])
    with caplog.at_level("WARNING", logger="ektdae"):
        again = ektdae.sweep(grid, "solve", jobs=1, store=store, resume=True, progress=False)
    assert any(record.name in r.getMessage() for r in caplog.records if r.levelname == "WARNING")
    assert again.attrs["computed_points"] == 1 and int(again["failed"].sum()) == 1
    assert json.loads(record.read_text())["reason"] == "above_max_flow_rate"


def test_a_store_or_output_in_use_is_refused(tmp_path):
    from ektdae.errors import Busy
    from ektdae.runs.store import lock

    out = tmp_path / "s.nc"
    store = tmp_path / "s.nc.parts"
    store.mkdir()
    with lock(store / ".lock", f"store {store}"):
        with pytest.raises(Busy, match="busy"):
            ektdae.sweep({"R": [5.0]}, "solve", p=2.0, store=store, progress=False)
        proc = run_cli("sweep", "--R", "5", "--p", "2", "-o", str(out), env=ENV)
        assert proc.returncode == 2 and "busy" in proc.stderr and proc.stderr.count("\n") == 1
    with lock(tmp_path / ".s.nc.lock", f"output {out}"):
        proc = run_cli("sweep", "--R", "5", "--p", "2", "--store", str(tmp_path / "other"), "-o", str(out), env=ENV)
        assert proc.returncode == 2 and f"output {out} is busy" in proc.stderr
    assert not out.exists()
    proc = run_cli("sweep", "--R", "5", "--p", "2", "-o", str(out), env=ENV)  # free again
    assert proc.returncode == 0, proc.stderr
