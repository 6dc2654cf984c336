"""A write never destroys what its path is (issue 16 items 3 and 7): a regular file or a new path is
replaced atomically, a symlink is followed, anything else is refused in one line (exit 2) before any work;
long names, export to standard output, no lock file left by a finished sweep."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import ektdae
from ektdae.results.dataset import output_path, write_netcdf, write_text

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ektdae", *args], capture_output=True, text=True, cwd=cwd, env=ENV, timeout=300
    )


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("w") / "a.nc"
    write_netcdf(ektdae.solve(5.0, p=2.0), path)
    return path


#: each writer with an output path to put last (the cheap ones: refused before any work)
WRITERS = {
    "solve": lambda src: ["solve", "--R", "5", "--p", "2", "-o"],
    "trace": lambda src: ["trace", "--R", "5", "-o"],
    "sweep": lambda src: ["sweep", "--R", "5,6", "--p", "2", "-o"],
    "plot": lambda src: ["plot", str(src), "-o"],
    "compare": lambda src: ["compare", str(src), str(src), "-o"],
    "export": lambda src: ["export", str(src), "--csv", "-o"],
}


@pytest.mark.parametrize("writer", list(WRITERS))
def test_a_named_pipe_is_refused_before_any_work(writer, solved, tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    proc = run(*WRITERS[writer](solved), str(fifo), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "named pipe, not a regular file" in lines[0], proc.stderr
    assert stat.S_ISFIFO(fifo.lstat().st_mode)  # still the pipe
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]  # no .parts/, no lock, no temporary


def test_a_device_is_refused(solved):
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    with pytest.raises(OSError, match="character device"):
        output_path("/dev/null")
    with pytest.raises(OSError, match="character device"):
        write_text("/dev/null", "x")


def test_a_folder_is_refused(tmp_path):
    with pytest.raises(IsADirectoryError, match="folder"):
        write_text(tmp_path, "x")


@pytest.mark.parametrize("writer", ["solve", "plot", "compare", "export"])
def test_a_symlink_is_followed(writer, solved, tmp_path, cli):
    suffix = {"solve": ".nc", "plot": ".png", "compare": ".png", "export": ".csv"}[writer]
    target = tmp_path / f"target{suffix}"
    target.write_text("old")
    link = tmp_path / f"link{suffix}"
    link.symlink_to(target)
    proc = cli(*WRITERS[writer](solved), str(link), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert link.is_symlink() and link.resolve() == target.resolve()
    assert target.read_bytes() != b"old" and target.stat().st_size > 100
    assert sorted(p.name for p in tmp_path.iterdir()) == [link.name, target.name]


def test_a_sweep_through_a_symlink_and_no_lock_left(tmp_path, cli):
    target = tmp_path / "real.nc"
    link = tmp_path / "link.nc"
    link.symlink_to(target)
    proc = cli("sweep", "--R", "5,6", "--p", "2", "--jobs", "1", "--quiet", "-o", str(link), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert link.is_symlink() and ektdae.open_dataset(target).sizes["R"] == 2
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == ["link.nc", "real.nc", "real.nc.parts"], left  # no .real.nc.lock after the sweep


@pytest.mark.parametrize("n", [245, 250, 255])
def test_a_long_file_name(n, tmp_path):
    name = "x" * (n - 3) + ".nc"
    path = write_text(tmp_path / name, "text")
    assert path.read_text() == "text" and len(os.fsencode(path.name)) == n
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_export_to_standard_output(solved, tmp_path, cli):
    proc = cli("export", str(solved), "--csv", "--scalars", "-o", "-", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert list(tmp_path.iterdir()) == []  # no file named "-"
    header, row = proc.stdout.strip().splitlines()
    assert "p" in header.split(",") and "Q" in header.split(",") and "wrote" not in proc.stdout


def test_compare_prints_the_name_it_wrote(solved, tmp_path, cli):
    proc = cli("compare", str(solved), str(solved), "-o", "cmpout", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "wrote cmpout"
    assert (tmp_path / "cmpout").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
