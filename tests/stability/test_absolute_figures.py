"""The open-flow figures, the regime map and their REPORT.md tables (paper/absolute_figures.py, paper/regime.py),
on synthetic results: what is drawn and tabulated is the data."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
import xarray as xr

from ektdae.paper import FIGURES, MAIN_JOB
from ektdae.paper import absolute_figures as af
from ektdae.paper import regime as rg
from ektdae.paper.figures import Results, RunFailed
from ektdae.results.dataset import write_netcdf

matplotlib.use("Agg")


def _absolute(p: float, h2: float, s0: complex, regime: str, edges: tuple[float, float]) -> xr.Dataset:
    """An absolute-instability Dataset of one solve: two maxima, lambda(v) = g - (v - vg)^2 / 100 on each."""
    vg, g = np.array([30.0, 60.0]), np.array([0.05, 0.08])
    v = np.concatenate([np.linspace(vg[m] - 20, vg[m] + 20, 9) for m in range(2)])
    which = np.repeat([0, 1], 9)
    data = {
        "k0": ((), complex(0.3, -0.2)), "sigma0": ((), s0), "absolute_growth_rate": ((), s0.real),
        "regime": ((), regime), "edge_speed_trailing": ((), edges[0]), "edge_speed_leading": ((), edges[1]),
        "max_growth_rate": ((), 0.08), "contour_holds": ((), np.int8(1)), "converged": ((), np.int8(1)),
        "resolution_difference": ((), 1e-10),
        "maximum_parity": (("maximum",), np.array(["symmetric", "antisymmetric"])),
        "ray_speed": (("ray",), v), "ray_growth_rate": (("ray",), g[which] - (v - vg[which]) ** 2 / 100),
        "ray_maximum": (("ray",), which),
    }  # fmt: skip
    return xr.Dataset(data, attrs={"ektdae_kind": "absolute-instability", "p": p, "h2": h2, "R": 14.0})


def _spatial() -> xr.Dataset:
    w = np.linspace(1.0, 9.0, 5)
    g = np.array([1e-3 * np.sin(w / 3), -1e-3 * np.ones(5), 1.5e-3 * np.cos(w / 9)])
    return xr.Dataset({
        "omega": (("branch_index", "omega_index"), np.array([w, w, w])),
        "spatial_growth_rate": (("branch_index", "omega_index"), g),
        "downstream": (("branch_index",), np.array([1, 0, 1], dtype=np.int8)),
        "branch_parity": (("branch_index",), np.array(["symmetric", "symmetric", "antisymmetric"])),
        "peak_k": (("branch_index",), np.array([0.05, 0.2, 0.15])),
        "most_amplified_omega": (("branch_index",), np.array([4.7, 1.0, 1.0])),
        "most_amplified_growth": (("branch_index",), np.array([1e-3, -1e-3, 1.5e-3])),
    })  # fmt: skip


@pytest.fixture
def results():
    res = Results({})
    res.absolute = {"low": _absolute(6.16, 0.0, complex(-3.8, 0.0), "convective", (55.0, 72.7)),
                    "high": _absolute(19.7, 1.81, complex(11.1, -207.0), "absolute", (-63.0, 533.2)),
                    "spatial": _spatial()}  # fmt: skip
    return res


def test_the_packet_figure_draws_each_maximum_its_edges_and_re_sigma0(results):
    fig = af.ABSOLUTE_FIGURES["wavepacket"].draw(results)
    for ax, label in zip(fig.axes, ("low", "high"), strict=True):
        a = results.absolute[label]
        lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 1 and ln.get_linestyle() in ("-", "--")]
        curves = [ln for ln in lines if ln.get_color() == af.COLORS[label]]
        assert len(curves) == 2
        for m, ln in enumerate(curves):
            sel = a["ray_maximum"].values == m
            np.testing.assert_array_equal(ln.get_xdata(), a["ray_speed"].values[sel])
            np.testing.assert_array_equal(ln.get_ydata(), a["ray_growth_rate"].values[sel])
            assert ln.get_linestyle() == ("-" if m == 0 else "--")
        marks = {(float(ln.get_xdata()[0]), float(ln.get_ydata()[0])) for ln in ax.get_lines()
                 if len(ln.get_xdata()) == 1}  # fmt: skip
        assert (0.0, float(a["absolute_growth_rate"])) in marks
        assert {(float(a["edge_speed_trailing"]), 0.0), (float(a["edge_speed_leading"]), 0.0)} <= marks
        assert "x/t" in ax.get_xlabel() and "(g d)^{1/2}" in ax.get_xlabel() and "growth rate" in ax.get_ylabel()
        assert str(a["regime"].values) in ax.get_legend().get_texts()[0].get_text()


def test_the_spatial_figure_draws_the_downstream_branches(results):
    fig = af.ABSOLUTE_FIGURES["spatial"].draw(results)
    sp = results.absolute["spatial"]
    drawn = [ln for ln in fig.axes[0].get_lines() if len(ln.get_xdata()) > 2]
    assert len(drawn) == 2  # branch 1 is not a downstream one
    for ln, b in zip(drawn, (0, 2), strict=True):
        np.testing.assert_array_equal(ln.get_ydata(), sp["spatial_growth_rate"].values[b])
    assert "omega" in fig.axes[0].get_xlabel() and "(1/d)" in fig.axes[0].get_ylabel()


def test_the_report_table_holds_each_solutions_class(results):
    lines = af.absolute_section(results)
    rows = {ln.split("|")[1].split()[0]: [c.strip() for c in ln.split("|")[1:-1]] for ln in lines
            if ln.startswith("| low") or ln.startswith("| high")}  # fmt: skip
    for label, row in rows.items():
        a = results.absolute[label]
        assert row[1] == str(a["regime"].values)
        assert float(row[2]) == pytest.approx(float(a["absolute_growth_rate"]), rel=1e-6)
        assert row[6] == f"{float(a['edge_speed_trailing']):.4g} to {float(a['edge_speed_leading']):.4g}"
        assert row[7] == "holds" and row[8] == "yes"
    assert af.absolute_section(Results({})) == []


def test_missing_results_are_named(results):
    with pytest.raises(RunFailed, match="absolute instability of high"):
        del results.absolute["high"]
        af.ABSOLUTE_FIGURES["wavepacket"].draw(results)
    with pytest.raises(RunFailed, match="regime map"):
        rg.REGIME_FIGURES["regime"].draw(Results({}))
    assert {"wavepacket", "spatial", "regime"} <= set(FIGURES) and not {"wavepacket", "regime"} & set(MAIN_JOB)


# --- the regime map -------------------------------------------------------------------------------------


def _family(R: float) -> xr.Dataset:
    """A family: 3 low points, the fold, 3 high ones; classes and certification by point."""
    branch = np.array(["low", "low", "low", "fold", "high", "high", "high"])
    regime = np.array(["stable", "convective", "convective", "convective", "absolute", "absolute", ""])
    holds = np.array([1, 1, 0, 1, 1, 0, 0], dtype=np.int8)
    Q = R**2 * np.array([0.2, 0.5, 0.9, 1.0, 0.8, 0.4, 0.1])
    nan = np.full(7, np.nan)
    return xr.Dataset({"Q": ("point", Q), "p": ("point", np.linspace(1, 9, 7)), "branch": ("point", branch),
                       "k0": ("point", nan + 0j), "sigma0": ("point", nan + 0j), "absolute_growth_rate": ("point", nan),
                       "regime": ("point", regime), "contour_holds": ("point", holds), "Q_max": ((), R**2),
                       "Q_onset": ((), 0.6 * R**2)},
                      attrs={"ektdae_kind": "absolute-instability", "R": R, "base_kind": "trace",
                             "model_hash": "synthetic"})  # fmt: skip


def test_the_map_draws_every_point_by_class_and_certification():
    res = Results({})
    res.regime = {(m, R): _family(R) for m, _ in rg.MATERIALS for R in (6.0, 12.0)}
    fig = rg.REGIME_FIGURES["regime"].draw(res)
    ax = fig.axes[0]  # defaults, low branch
    pts = []
    for col in ax.collections:
        off = col.get_offsets()
        filled = col.get_facecolors().size > 0 and col.get_facecolors()[0][3] > 0
        pts += [(float(x), float(y), filled) for x, y in off]
    want = []
    for R in (6.0, 12.0):
        f = _family(R)
        for i in np.flatnonzero(np.isin(f["branch"].values, ("low", "fold"))):
            filled = bool(f["contour_holds"].values[i]) and f["regime"].values[i] != ""
            want.append((R, float(f["Q"].values[i]), filled))
    assert sorted(pts) == sorted(want)
    fold = [ln for ln in ax.get_lines() if ln.get_label() == "fold Q_max(R)"][0]
    np.testing.assert_array_equal(fold.get_ydata(), [36.0, 144.0])
    assert ax.get_xlabel().startswith("half width R") and ax.get_yscale() == "log"


def test_the_report_counts_each_class_per_branch():
    res = Results({})
    res.regime = {("defaults", 6.0): _family(6.0)}
    rows = [ln for ln in rg.regime_section(res) if ln.startswith("| defaults")]
    low, high = ([c.strip() for c in r.split("|")[1:-1]] for r in rows)
    assert low[4:9] == ["low", "1 (1)", "3 (2)", "0 (0)", "0"] and low[9] == "-"
    assert high[4:9] == ["high", "0 (0)", "1 (1)", "2 (1)", "1"] and high[9] == "14.4-28.8"


def test_the_map_is_read_from_the_store_without_removing_a_stale_result(tmp_path, monkeypatch):
    jobs = rg.regime_jobs((6.0,), rg.MATERIALS[:1])
    store = tmp_path / "data"
    store.mkdir()
    fresh = _family(6.0).assign_attrs(model_hash=jobs[0].fingerprint["model_hash"])
    write_netcdf(fresh, store / f"{jobs[0].key}.nc")
    monkeypatch.setattr(rg, "regime_jobs", lambda: jobs)
    found, missing = rg.stored_map(tmp_path)
    assert list(found) == [("defaults", 6.0)] and not missing
    write_netcdf(fresh.assign_attrs(model_hash="another"), store / f"{jobs[0].key}.nc")
    found, missing = rg.stored_map(tmp_path)
    assert not found and "model_hash 'another'" in missing[jobs[0].key]
    assert (store / f"{jobs[0].key}.nc").exists()  # read only: the stale file stays
    res = Results({})
    assert "make regime" in rg.load_into(res, tmp_path)[jobs[0].key]


def test_every_other_point_keeps_the_fold_and_the_last():
    tr = xr.Dataset({"is_fold": ("point", np.array([0, 0, 0, 1, 0, 0], dtype=np.int8))})
    assert list(rg.every_other(tr, 2)["is_fold"].values) == [0, 0, 1, 0, 0]
    kept = rg.every_other(tr.assign_coords(point=np.arange(6)), 2)["point"].values
    assert list(kept) == [0, 2, 3, 4, 5]
