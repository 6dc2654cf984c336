"""The command line: solve, info, plot, and one-line errors with non-zero exits."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import ektdae
from ektdae.cli.app import main

ROOT = Path(__file__).resolve().parents[2]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ektdae", *args], capture_output=True, text=True, cwd=ROOT)


@pytest.fixture(scope="module")
def solved(tmp_path_factory, cli):
    out = tmp_path_factory.mktemp("cli") / "out.nc"
    proc = cli("solve", "--R", "14", "--p", "20", "-o", str(out), cwd=ROOT)
    return out, proc


COMMANDS = ("solve", "info", "check", "plot", "figures", "trace", "sweep", "compare", "export", "validate", "stability",
            "absolute")


def test_help_lists_the_commands(cli):
    """Exactly the commands there are, in the usage line and each with its summary line (the top-level help
    from a fresh process, with nothing on stderr; the commands' helps from the same parser in this one)."""
    proc = run("--help")
    assert proc.returncode == 0 and proc.stderr == ""
    listed = re.findall(r"\{([a-z,]+)\}", proc.stdout)
    assert listed and all(tuple(x.split(",")) == COMMANDS for x in listed)
    described = dict(re.findall(r"^    ([a-z]+) +(\S.*)$", proc.stdout, flags=re.M))
    assert tuple(described) == COMMANDS
    for cmd in COMMANDS:
        sub = cli(cmd, "--help", cwd=ROOT)
        assert sub.returncode == 0 and sub.stdout.startswith(f"usage: ektdae {cmd}"), cmd


def test_solve_prints_a_summary_and_writes_the_file(solved):
    out, proc = solved
    assert proc.returncode == 0, proc.stderr
    for word in ("wall pressure p", "flow rate Q", "h1", "h2", "nu_bar", "u at centre / wall"):
        assert word in proc.stdout
    ds = ektdae.open_dataset(out)
    assert float(ds.p) == pytest.approx(20.0, rel=1e-9)
    assert int(ds.has_bed) == 1


def test_info_prints_the_same_summary(solved, cli):
    out, proc = solved
    info = cli("info", str(out), cwd=ROOT)
    assert info.returncode == 0
    assert info.stdout.strip().splitlines()[2:] == proc.stdout.strip().splitlines()[2:-1]


def test_plot_writes_a_png_of_the_profiles(solved, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image

    out, _ = solved
    png = tmp_path / "p.png"
    assert main(["plot", str(out), "-o", str(png)]) == 0
    img = matplotlib.image.imread(png)
    assert img.shape[:2] == (770, 990) and img[..., :3].std() > 0.05  # 9 x 7 in at 110 dpi, not blank
    ds = ektdae.open_dataset(out)
    fig = ektdae.plot(ds)
    bed = ds["region"].values == "bed"
    for ax, name in zip(fig.axes, ("nu", "s", "u", "w"), strict=True):
        thick = [ln for ln in ax.get_lines() if ln.get_linewidth() >= 2]
        (line,) = thick  # this solution has a bed, drawn thick
        assert list(line.get_xdata()) == list(ds["r"].values[bed])
        assert list(line.get_ydata()) == list(ds[name].values[bed])


def test_plot_of_a_foreign_netcdf_fails_in_one_line(tmp_path, cli):
    import xarray as xr

    path = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(path)
    proc = cli("plot", str(path), cwd=ROOT)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "not an ektdae result" in proc.stderr


@pytest.mark.parametrize(
    "args",
    [
        ("solve", "--R", "-3", "--Q", "100"),
        ("solve", "--R", "14"),
        ("solve", "--R", "14", "--Q", "100", "--e-n", "1.5"),
        ("info", "/nonexistent/file.nc"),
    ],
)
def test_bad_arguments_exit_non_zero_with_one_line(args, cli):
    proc = cli(*args, cwd=ROOT)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ektdae: error:")


def test_flow_rate_above_the_maximum_exits_with_one_line(cli):
    proc = cli("solve", "--R", "14", "--Q", "5000", cwd=ROOT)
    assert proc.returncode == 3
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "maximum" in lines[0]


def test_check_command_verifies_and_fires(tmp_path, capsys):
    """`ektdae check FILE`: exit 0 for a verified solve, 3 with one line naming what failed otherwise."""
    import xarray as xr

    from ektdae.cli.app import main

    good = tmp_path / "good.nc"
    assert main(["solve", "--R", "5", "--p", "2", "-o", str(good)]) == 0
    capsys.readouterr()
    assert main(["check", str(good)]) == 0
    assert "verified" in capsys.readouterr().out
    with xr.open_dataset(good) as ds:
        bad = ds.load()
    bad["u"].values[-1] *= 1.01
    bad_path = tmp_path / "bad.nc"
    bad.to_netcdf(bad_path)
    assert main(["check", str(bad_path)]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "wall conditions" in err[0] and "Traceback" not in err[0]
    assert main(["check", str(tmp_path / "missing.nc")]) == 2
