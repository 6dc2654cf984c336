"""`ektdae figures --quick` and `ektdae plot` on every kind of result (issue 5)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import ektdae
from ektdae.cli import main
from ektdae.families import trace


@pytest.fixture(scope="module")
def figures_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("figs")
    assert main(["figures", "--quick", "--only", "2,7,8", "--out", str(out), "--jobs", "2"]) == 0
    return out


@pytest.mark.parametrize("num", ["02", "07", "08"])
def test_quick_figures_write_pngs(figures_dir, num):
    png = figures_dir / f"fig{num}.png"
    assert png.exists() and png.stat().st_size > 20_000


def test_figure_data_reopen_with_the_right_variables(figures_dir):
    files = sorted((figures_dir / "data").glob("*.nc"))
    assert len(files) == 5  # R=14/16 at Q=250; R=12/14 low and R=14 high at Q=150
    for f in files:
        ds = ektdae.open_dataset(f)
        assert ds.attrs["ektdae_kind"] == "solve"
        for name in ("nu", "s", "u", "w", "q", "I", "p", "Q", "h2", "nu_bar"):
            assert name in ds and "units" in ds[name].attrs


def test_report_numbers_come_from_the_data(figures_dir):
    text = (figures_dir / "REPORT.md").read_text()
    d14 = ektdae.open_dataset(figures_dir / "data" / "solve_R14_Q250_high.nc")
    d16 = ektdae.open_dataset(figures_dir / "data" / "solve_R16_Q250_high.nc")
    m = re.search(r"h2\(14\) = ([0-9.]+), h2\(16\) = ([0-9.]+) \| (yes|no)", text)
    assert m, text
    assert float(m.group(1)) == pytest.approx(float(d14.h2), abs=5e-4)
    assert float(m.group(2)) == pytest.approx(float(d16.h2), abs=5e-4)
    assert m.group(3) == ("yes" if float(d16.h2) > float(d14.h2) else "no")
    lo = ektdae.open_dataset(figures_dir / "data" / "solve_R14_Q150_low.nc")
    assert f"{float(lo.p):.3f}" in text
    for mu in ("0.5", "0.32", "0.1105"):
        assert f"| {mu} |" in text


def test_plot_a_solve_and_a_trace(figures_dir, tmp_path):
    solve_file = figures_dir / "data" / "solve_R14_Q150_high.nc"
    png = tmp_path / "solve.png"
    assert main(["plot", str(solve_file), "-o", str(png)]) == 0
    assert png.stat().st_size > 20_000
    tr = trace(12.0, max_points=4)
    tfile = tmp_path / "trace.nc"
    tr.to_netcdf(tfile)
    png = tmp_path / "trace.png"
    assert main(["plot", str(tfile), "-o", str(png)]) == 0
    assert png.stat().st_size > 20_000
    fig = ektdae.plot(ektdae.open_dataset(tfile))
    assert len(fig.axes) >= 4
    assert np.all(np.isfinite(tr["p"].values))


def test_plot_a_sweep(tmp_path):
    sw = ektdae.sweep({"R": [12.0, 14.0]}, kind="solve", p=10.0, jobs=1, progress=False)
    path = tmp_path / "sweep.nc"
    sw.to_netcdf(path)
    png = tmp_path / "sweep.png"
    assert main(["plot", str(path), "-o", str(png)]) == 0
    assert png.stat().st_size > 20_000
