"""The tutorial runs as a newcomer runs it: a script in a fresh working directory (quick mode), writing
its netCDF files and plots and printing the comparison with section 5.1 of the paper."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import ektdae

ROOT = Path(__file__).resolve().parents[2]
TUTORIAL = ROOT / "examples" / "tutorial.py"


@pytest.fixture(scope="module")
def ran(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    cwd = tmp_path_factory.mktemp("tutorial")
    env = dict(os.environ, EKTDAE_TUTORIAL_QUICK="1", MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    proc = subprocess.run([sys.executable, str(TUTORIAL)], capture_output=True, text=True, cwd=cwd, env=env)
    return cwd, proc


def test_the_tutorial_is_a_percent_format_script():
    cells = [line for line in TUTORIAL.read_text().splitlines() if line.startswith("# %%")]
    assert len(cells) >= 10
    assert sum(line.startswith("# %% [markdown]") for line in cells) >= 5


def test_the_tutorial_runs(ran):
    cwd, proc = ran
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    assert "quick run: True" in proc.stdout
    for name in ("high.nc", "low.nc", "family.nc", "by_width.nc", "high.png", "family.png", "high_vs_low.png"):
        assert (cwd / name).stat().st_size > 0, name


def test_it_solves_both_branches_of_one_flow_rate(ran):
    cwd, _ = ran
    high, low = ektdae.open_dataset(cwd / "high.nc"), ektdae.open_dataset(cwd / "low.nc")
    assert float(high.Q) == pytest.approx(float(low.Q), rel=1e-6)
    assert float(high.p) > float(low.p) and float(high.nu_bar) > float(low.nu_bar)
    assert int(high.has_bed) == 1


def test_it_traces_and_sweeps(ran):
    cwd, _ = ran
    family, by_width = ektdae.open_dataset(cwd / "family.nc"), ektdae.open_dataset(cwd / "by_width.nc")
    assert family.attrs["ektdae_kind"] == "trace" and family.sizes["point"] >= 2
    assert by_width.attrs["ektdae_kind"] == "sweep" and by_width.sizes["R"] >= 2
    assert int(by_width.failed.sum()) == 0


def test_it_states_our_value_against_the_paper(ran):
    cwd, proc = ran
    high = ektdae.open_dataset(cwd / "high.nc")
    row = next(line.split() for line in proc.stdout.splitlines() if line.split()[:2] == ["147", "0.608"])
    nu_bar = float(high.nu_bar)
    assert row[2] == f"{nu_bar:.4f}"
    assert row[3] == f"{nu_bar - 0.608:+.4f}"
