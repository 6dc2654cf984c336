"""`ektdae figures --quick` and `ektdae plot` on every kind of result: what is drawn is the data (issue 5, 8)."""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib
import numpy as np
import pytest
import xarray as xr

import ektdae
from ektdae.cli.app import main
from ektdae.paper import FIGURES, run_figures
from ektdae.paper.report import _figure9_check, pressure_at

matplotlib.use("Agg")  # the tests draw into files


@pytest.fixture(scope="module")
def figures_dir(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("figs")
    drawn = run_figures(out, only=["2", "7", "8"], quick=True, jobs=2, progress=False)
    return out, drawn


def lines_of(ax) -> list[tuple[np.ndarray, np.ndarray, float, str]]:
    return [(np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float), ln.get_linewidth(), ln.get_label())
            for ln in ax.get_lines()]


def assert_profile_drawn(ax, ds: xr.Dataset, name: str, label: str) -> None:
    """The thin line labelled `label` is the collisional part of ds[name]; a bed is drawn thick."""
    r, v = ds["r"].values, ds[name].values
    bed = ds["region"].values == "bed"
    got = {lab: (x, y) for x, y, lw, lab in lines_of(ax) if lw < 2}
    x, y = got[label]
    coll = ~bed
    if bed.any():
        coll[np.flatnonzero(bed)[-1]] = True  # the surface point belongs to both pieces
    np.testing.assert_array_equal(x, r[coll])
    np.testing.assert_array_equal(y, v[coll])
    thick = [(x, y) for x, y, lw, _ in lines_of(ax) if lw >= 2]
    if bed.any():
        assert any(np.array_equal(x, r[bed]) and np.array_equal(y, v[bed]) for x, y in thick), name


@pytest.mark.parametrize("num", ["2", "7", "8"])
def test_quick_figures_draw_the_profiles_of_their_runs(figures_dir, num):
    out, drawn = figures_dir
    fig = drawn[num]
    runs = FIGURES[num].runs
    dss = [ektdae.open_dataset(out / "data" / f"{r.name}.nc") for r in runs]
    labels = {"2": ["R = 14", "R = 16"], "7": ["R = 12", "R = 14"], "8": ["low", "high"]}[num]
    axes = fig.axes
    assert [ax.get_ylabel() for ax in axes] == [r"$\nu$", r"$s$", r"$u$", r"$w$"]
    assert all(ax.get_xlabel() == r"$y/R$" for ax in axes)
    for ax, name in zip(axes, ("nu", "s", "u", "w"), strict=True):
        for ds, lab in zip(dss, labels, strict=True):
            assert_profile_drawn(ax, ds, name, lab)
    png = matplotlib.image.imread(out / f"fig{int(num):02d}.png")
    w, h = fig.get_size_inches() * 110
    assert png.shape[:2] == (round(h), round(w))
    assert png[..., :3].std() > 0.05  # not a blank image


def test_figure_8_draws_the_two_branches(figures_dir):
    out, _ = figures_dir
    lo = ektdae.open_dataset(out / "data" / "solve_R14_Q150_low.nc")
    hi = ektdae.open_dataset(out / "data" / "solve_R14_Q150_high.nc")
    assert float(hi.p) > float(lo.p)
    assert float(lo.Q) == pytest.approx(150.0, rel=1e-6) and float(hi.Q) == pytest.approx(150.0, rel=1e-6)


def test_figure_data_reopen_with_the_right_variables(figures_dir):
    out, _ = figures_dir
    files = sorted((out / "data").glob("*.nc"))
    assert len(files) == 5  # R=14/16 at Q=250; R=12/14 low and R=14 high at Q=150
    for f in files:
        ds = ektdae.open_dataset(f)
        assert ds.attrs["ektdae_kind"] == "solve"
        for name in ("nu", "s", "u", "w", "q", "I", "p", "Q", "h2", "nu_bar"):
            assert name in ds and "units" in ds[name].attrs
    assert not list((out / "data").glob("*.failed.json"))
    assert not [f for f in out.rglob("*") if f.name.endswith(".tmp")]


def test_report_numbers_come_from_the_data(figures_dir):
    out, _ = figures_dir
    text = (out / "REPORT.md").read_text()
    d14 = ektdae.open_dataset(out / "data" / "solve_R14_Q250_high.nc")
    d16 = ektdae.open_dataset(out / "data" / "solve_R16_Q250_high.nc")
    m = re.search(r"h2\(14\) = ([0-9.]+), h2\(16\) = ([0-9.]+) \| (yes|no)", text)
    assert m, text
    assert float(m.group(1)) == pytest.approx(float(d14.h2), abs=5e-4)
    assert float(m.group(2)) == pytest.approx(float(d16.h2), abs=5e-4)
    assert m.group(3) == ("yes" if float(d16.h2) > float(d14.h2) else "no")
    lo = ektdae.open_dataset(out / "data" / "solve_R14_Q150_low.nc")
    assert f"{float(lo.p):.3f}" in text
    for mu in ("0.5", "0.32", "0.1105"):
        assert f"| {mu} |" in text


def test_cli_figures_reuses_the_data_and_redraws(figures_dir):
    out, _ = figures_dir
    png = out / "fig02.png"
    before = png.stat().st_mtime_ns
    data = {f.name: f.stat().st_mtime_ns for f in (out / "data").glob("*.nc")}
    assert main(["figures", "--quick", "--only", "2", "--out", str(out), "--quiet"]) == 0
    assert png.stat().st_mtime_ns > before
    assert {f.name: f.stat().st_mtime_ns for f in (out / "data").glob("*.nc")} == data


def _toy_trace(p: np.ndarray, Q: np.ndarray, branch: list[str], Q_max: float) -> xr.Dataset:
    return xr.Dataset(
        {"p": ("point", p), "Q": ("point", Q), "branch": ("point", np.array(branch)), "Q_max": ((), Q_max)}
    )


def test_branch_pressure_interpolates_along_each_branch():
    # dilute branch up to the fold (p = 10, Q = 100), dense branch from it down to Q = 20 at p = 30
    p = np.array([2.0, 6.0, 10.0, 15.0, 20.0, 30.0])
    Q = np.array([40.0, 90.0, 100.0, 80.0, 60.0, 20.0])
    tr = _toy_trace(p, Q, ["low", "low", "fold", "high", "high", "high"], 100.0)
    assert pressure_at(tr, 70.0, "high") == pytest.approx(10.0 + 30.0 / 4.0)
    assert pressure_at(tr, 90.0, "high") == pytest.approx(12.5)  # not the dilute point at Q = 90
    assert pressure_at(tr, 65.0, "low") == pytest.approx(2.0 + 4.0 * 25.0 / 50.0)
    assert np.isnan(pressure_at(tr, 10.0, "high")) and np.isnan(pressure_at(tr, 30.0, "low"))


@pytest.mark.parametrize(("dilute", "dense"), [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0)])
def test_figure9_row_is_measured_on_both_branches(dilute, dense):
    traces = []
    for shift in (0.0, 1.0, 2.0):  # one trace per e_n, in the order of E_N_CASES
        p = np.array([5.0 + dilute * shift, 10.0, 20.0 + dense * shift, 40.0 + dense * shift])
        traces.append(_toy_trace(p, np.array([50.0, 100.0, 60.0, 10.0]), ["low", "fold", "high", "high"], 100.0))
    statement, measured, holds = _figure9_check(traces)
    assert "e_n" in statement and "dilute" in measured and "dense" in measured
    assert holds == ("yes" if dilute > 0 and dense > 0 else "no")


def test_figure9_row_without_a_fold_is_not_measured():
    tr = _toy_trace(np.array([1.0, 2.0]), np.array([10.0, 20.0]), ["unknown", "unknown"], float("nan"))
    assert _figure9_check([tr, tr, tr])[2] == "not measured"


def test_plot_a_solve_and_a_trace(figures_dir, tmp_path):
    out, _ = figures_dir
    solve_file = out / "data" / "solve_R14_Q150_high.nc"
    png = tmp_path / "solve.png"
    assert main(["plot", str(solve_file), "-o", str(png)]) == 0
    assert matplotlib.image.imread(png)[..., :3].std() > 0.05
    ds = ektdae.open_dataset(solve_file)
    fig = ektdae.plot(ds)
    assert_profile_drawn(fig.axes[0], ds, "nu", f"R = 14, Q = {float(ds.Q):.4g}, p = {float(ds.p):.4g}")

    tr = ektdae.trace(12.0, max_points=4)
    tfile = tmp_path / "trace.nc"
    ektdae.results.dataset.write_netcdf(tr, tfile)
    png = tmp_path / "trace.png"
    assert main(["plot", str(tfile), "-o", str(png)]) == 0
    fig = ektdae.plot(ektdae.open_dataset(tfile))
    assert [ax.get_ylabel() for ax in fig.axes[:4]] == [r"$p$", r"$\bar\nu_{coll}$", r"$\bar u_{coll}$", r"$h_1$"]
    for ax, name in zip(fig.axes[:4], ("p", "nu_bar_coll", "u_bar_coll", "h1"), strict=True):
        drawn = {(x, y) for xs, ys, _, _ in lines_of(ax) for x, y in zip(xs, ys, strict=True)}
        assert drawn == set(zip(tr["Q"].values, tr[name].values, strict=True)), name


def test_plot_a_sweep(tmp_path):
    sw = ektdae.sweep({"R": [5.0, 6.0]}, kind="solve", p=2.0, jobs=1, progress=False)
    path = tmp_path / "sweep.nc"
    ektdae.results.dataset.write_netcdf(sw, path)
    png = tmp_path / "sweep.png"
    assert main(["plot", str(path), "-o", str(png)]) == 0
    assert matplotlib.image.imread(png)[..., :3].std() > 0.05
    fig = ektdae.plot(ektdae.open_dataset(path))
    for ax, name in zip(fig.axes, ("p", "Q", "nu_bar", "h2"), strict=True):
        (x, y, _, _), = lines_of(ax)
        np.testing.assert_array_equal(x, sw["R"].values)
        np.testing.assert_allclose(y, sw[name].values, rtol=1e-12)
