"""Nothing a user wrote is lost (issue 12, items 2, 3, 8): atomic writes, outputs checked before the work,
malformed result files refused in one line."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import ektdae
from ektdae.results.dataset import REQUIRED, check_writable, write_netcdf, write_text

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
SOLVE = ("solve", "--R", "5", "--p", "2")  # about a second


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ektdae", *args], capture_output=True, text=True, cwd=cwd or ROOT, env=ENV, timeout=300
    )


def one_error_line(proc: subprocess.CompletedProcess, code: int = 2) -> str:
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    return lines[0]


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> xr.Dataset:
    return ektdae.solve(5.0, p=2.0)


def leftovers(folder: Path) -> list[str]:
    return [f.name for f in folder.iterdir() if f.name.endswith(".tmp")]


# --- atomic writes --------------------------------------------------------------------------------


def _break_to_netcdf(monkeypatch) -> None:
    """to_netcdf writes half a file, then fails (as a full disk would)."""

    def broken(self, path, *a, **kw):
        Path(path).write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
        raise RuntimeError("NetCDF: HDF error")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", broken)


def test_an_interrupted_write_leaves_the_old_file_intact(solved, tmp_path, monkeypatch):
    path = tmp_path / "result.nc"
    write_netcdf(solved, path)
    before = path.read_bytes()
    _break_to_netcdf(monkeypatch)
    with pytest.raises(OSError, match="old file is unchanged"):
        write_netcdf(solved, path)
    assert path.read_bytes() == before
    assert leftovers(tmp_path) == []
    monkeypatch.undo()
    back = ektdae.open_dataset(path)
    assert float(back.Q) == float(solved.Q)


def test_an_interrupted_write_leaves_no_file_under_the_final_name(solved, tmp_path, monkeypatch):
    _break_to_netcdf(monkeypatch)
    with pytest.raises(OSError, match="nothing was written"):
        write_netcdf(solved, tmp_path / "new.nc")
    assert list(tmp_path.iterdir()) == []


def test_an_interrupted_text_write_keeps_the_old_text(tmp_path, monkeypatch):
    path = write_text(tmp_path / "REPORT.md", "old\n")

    def broken(self, text, *a, **kw):
        Path.open(self, "w").write(text[:2])
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_text", broken)
    with pytest.raises(OSError):
        write_text(path, "new text\n")
    monkeypatch.undo()
    assert path.read_text() == "old\n" and leftovers(tmp_path) == []


def test_cli_solve_over_a_file_size_limit_keeps_the_old_file(tmp_path):
    """(ulimit -f; ektdae solve -o existing.nc): exit 2, one line, the old file as it was (issue 12.2)."""
    old = tmp_path / "existing.nc"
    xr.Dataset({"a": ("x", np.arange(10.0))}).to_netcdf(old)
    before = old.read_bytes()
    cmd = f"ulimit -f 30; exec {sys.executable} -m ektdae {' '.join(SOLVE)} -o {old}"
    proc = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, env=ENV, cwd=ROOT, timeout=300)
    line = one_error_line(proc)
    assert line.startswith("ektdae: error: cannot write") and "unchanged" in line
    assert old.read_bytes() == before
    assert leftovers(tmp_path) == []


# --- outputs checked before the work -------------------------------------------------------------


def test_check_writable(tmp_path):
    check_writable(tmp_path / "x.nc")
    assert list(tmp_path.iterdir()) == []  # the probe leaves nothing
    with pytest.raises(FileNotFoundError, match="no such folder"):
        check_writable(tmp_path / "nodir" / "x.nc")
    with pytest.raises(IsADirectoryError, match="folder"):
        check_writable(tmp_path)


@pytest.mark.parametrize("case", ["missing folder", "a folder", "no permission"])
def test_cli_checks_the_output_before_solving(tmp_path, case, cli):
    if case == "missing folder":
        out = tmp_path / "nodir" / "x.nc"
    elif case == "a folder":
        out = tmp_path / "adir"
        out.mkdir()
    else:
        if os.geteuid() == 0:
            pytest.skip("root may write anywhere")
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        out = ro / "x.nc"
    # a flow rate far above the maximum would fail the solve (exit 3): exit 2 shows the output was checked first
    proc = cli("solve", "--R", "5", "--Q", "1e6", "-o", str(out))
    line = one_error_line(proc, 2)
    assert line.startswith("ektdae: error: cannot write") and str(out) in line
    assert proc.stdout == ""


@pytest.mark.parametrize("cmd", [("trace", "--R", "5"), ("sweep", "--R", "5,6", "--p", "2")])
def test_cli_long_commands_check_the_output_first(tmp_path, cmd, cli):
    proc = cli(*cmd, "-o", str(tmp_path / "nodir" / "x.nc"))
    assert "no such folder" in one_error_line(proc, 2)


def test_cli_plot_checks_its_output(solved, tmp_path, cli):
    path = write_netcdf(solved, tmp_path / "s.nc")
    proc = cli("plot", str(path), "-o", str(tmp_path / "nodir" / "s.png"))
    assert "no such folder" in one_error_line(proc, 2)


def test_cli_figures_into_a_file_is_refused(tmp_path, cli):
    f = tmp_path / "afile"
    f.write_text("")
    proc = cli("figures", "--only", "2", "--out", str(f))
    assert "not a folder" in one_error_line(proc, 2)


# --- malformed result files -----------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["solve", "trace", "sweep"])
def test_a_result_without_its_variables_is_refused_in_one_line(tmp_path, kind, cli):
    path = tmp_path / f"{kind}.nc"
    xr.Dataset({"nu": ("y", [0.1, 0.2])}, attrs={"ektdae_kind": kind, "R": 5.0}).to_netcdf(path)
    with pytest.raises(ValueError, match=f"ektdae {kind} result without its variables") as err:
        ektdae.open_dataset(path)
    needed = REQUIRED[kind][0]
    assert all(name in str(err.value) for name in needed if name != "nu")
    for cmd in ("info", "plot"):
        line = one_error_line(cli(cmd, str(path)))
        assert line.startswith("ektdae: error:") and "without its variables" in line


def test_a_solve_missing_one_variable_names_it(solved, tmp_path):
    path = write_netcdf(solved.drop_vars("h2"), tmp_path / "s.nc")
    with pytest.raises(ValueError, match=r"variables h2$"):
        ektdae.open_dataset(path)


def test_a_truncated_file_is_refused_in_one_line(solved, tmp_path, cli):
    path = write_netcdf(solved, tmp_path / "s.nc")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    line = one_error_line(cli("info", str(path)))
    assert "not a readable netCDF file" in line


def test_an_unknown_kind_is_refused(tmp_path, cli):
    path = tmp_path / "x.nc"
    xr.Dataset({"a": ("x", [1.0])}, attrs={"ektdae_kind": "banana"}).to_netcdf(path)
    assert "unknown ektdae_kind" in one_error_line(cli("info", str(path)))


def test_cli_trace_takes_its_step_and_refuses_a_bad_one(tmp_path, cli):
    out = tmp_path / "t.nc"
    proc = cli("trace", "--R", "5", "--max-points", "3", "--step", "0.1", "-o", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert ektdae.open_dataset(out).sizes["point"] == 3
    assert "--step 0.0 must be in (0, 1]" in one_error_line(cli("trace", "--R", "5", "--step", "0"), 2)


def test_ctrl_c_during_a_write_takes_effect_once_the_file_is_complete(solved, tmp_path, monkeypatch):
    """SIGINT inside xarray's netCDF write once left its file lock held and hung `ektdae sweep`."""
    import signal

    real = xr.Dataset.to_netcdf

    def interrupted(self, *a, **kw):
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C arrives mid-write ...
        return real(self, *a, **kw)  # ... and the write goes on

    monkeypatch.setattr(xr.Dataset, "to_netcdf", interrupted)
    out = tmp_path / "s.nc"
    # Python's own Ctrl-C handler, as at a terminal (a suite run as a background job inherits SIGINT ignored)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            write_netcdf(solved, out)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler is restored
    finally:
        signal.signal(signal.SIGINT, previous)
    monkeypatch.setattr(xr.Dataset, "to_netcdf", real)
    back = ektdae.open_dataset(out)  # complete and valid
    assert float(back["p"]) == float(solved["p"])
