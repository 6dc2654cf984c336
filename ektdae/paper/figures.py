"""The paper's EKT figures 2-15: the runs each needs and how it is drawn (each draw returns its Figure)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import xarray as xr

from ..views.plotting import draw_family, plot_families, plot_profiles, pyplot
from .runs import (
    E_N_CASES,
    K_N_CASES,
    MAT_51,
    MU_CASES,
    R_FAMILY,
    SECTION_51,
    VARIANTS,
    Run,
    solve_run,
    trace_run,
)


class RunFailed(RuntimeError):
    """A run a figure needs did not converge (its reason is in REPORT.md)."""


class Results:
    """The computed runs of one invocation: the Dataset of a run, or None if it failed."""

    def __init__(self, datasets: dict[Run, xr.Dataset | None], quick: bool = False):
        self.datasets = datasets
        self.quick = quick

    def get(self, run: Run) -> xr.Dataset | None:
        return self.datasets.get(run.as_quick(self.quick))

    def need(self, run: Run) -> xr.Dataset:
        ds = self.get(run)
        if ds is None:
            raise RunFailed(f"run {run.as_quick(self.quick).name} failed")
        return ds


@dataclass(frozen=True)
class Figure:
    """One of the paper's figures: its title, the runs it needs, and how it is drawn from them."""

    title: str
    runs: tuple[Run, ...]
    draw: Callable[[Results], object]  # -> matplotlib Figure


def _colors() -> list[str]:
    return pyplot().rcParams["axes.prop_cycle"].by_key()["color"]


def _profiles(runs: tuple[Run, ...], labels: list[str], title: str) -> Callable[[Results], object]:
    def draw(results: Results):
        return plot_profiles([results.need(r) for r in runs], labels, title)

    return draw


FIG02 = (solve_run(14, 250), solve_run(16, 250))
FIG06 = (solve_run(12, 150), solve_run(14, 150))
FIG07 = (solve_run(12, 150, "low"), solve_run(14, 150, "low"))
FIG08 = (solve_run(14, 150, "low"), solve_run(14, 150, "high"))
FAMILY = tuple(trace_run(R) for R in R_FAMILY)
FIG09 = tuple(trace_run(20.0, e_n=e) for e in E_N_CASES)
FIG10 = tuple(solve_run(20, Q, **MAT_51) for Q, _ in SECTION_51)
#: the same flows at the limit of the interface offset (eps_i = 0, docs/model.md), drawn dashed beside them
FIG10_LIMIT = tuple(solve_run(20, Q, eps_i=0.0, **MAT_51) for Q, _ in SECTION_51)
FIG11 = (solve_run(15, 105, **MAT_51), solve_run(20, 105, **MAT_51)) + tuple(
    trace_run(R, **MAT_51) for R in (15.0, 20.0)
)
FIG12 = tuple(trace_run(20.0, k_n=k) for k in K_N_CASES)
FIG13 = tuple(solve_run(20, 600, b, k_n=k) for k in K_N_CASES for b in ("high", "low"))
FIG14 = tuple(solve_run(20, Q, mu=mu, e_n=0.7, k_n=3e6) for mu, _ in MU_CASES for Q, _ in SECTION_51)
FIG15 = (
    tuple(solve_run(R, 105, mu=mu, e_n=0.7, k_n=3e6) for R in (15.0, 20.0) for mu in (0.32, 0.1105))
    + tuple(solve_run(R, 105, **MAT_51) for R in (15.0, 20.0))
    + tuple(trace_run(R, mu=mu, e_n=0.7, k_n=3e6) for R in (15.0, 20.0) for mu in (0.32, 0.1105))
)


def _fig03(results: Results):
    trs = [results.need(r) for r in FAMILY]
    beds = [tr.isel(point=np.flatnonzero(tr["has_bed"].values == 1)) for tr in trs]
    panels = (
        ("p", r"$p$"),
        ("nu_bar_coll", r"$\bar\nu_{coll}$"),
        ("u_bar_coll", r"$\bar u_{coll}$"),
        ("h1", r"$h_1$"),
        ("w_bar_coll", r"$\bar w_{coll}$"),
        ("u_bar_bed", r"$\bar u_{bed}$"),
    )
    keep = [(b, f"R = {R:g}") for b, R in zip(beds, R_FAMILY, strict=True) if b.sizes["point"] > 1]
    if not keep:
        raise RunFailed("no trace of figure 3 reached the branch with a bed")
    return plot_families([k[0] for k in keep], [k[1] for k in keep], panels, "Figure 3: flows with a bed")


def _fig04(results: Results):
    trs = [results.need(r) for r in FAMILY]
    panels = (("nu_bar_coll", r"$\bar\nu_{coll}$"), ("u_bar_coll", r"$\bar u_{coll}$"))
    return plot_families(trs, [f"R = {R:g}" for R in R_FAMILY], panels, "Figure 4: with (thick) and without a bed")


#: the closure variants on the section 5.1 case (R = 20, Q = 105) and their families at R = 14 (defaults)
VARIANT_51 = tuple(
    solve_run(20, 105, **MAT_51) if m == "ekt" else solve_run(20, 105, **MAT_51, model=m) for m in VARIANTS
)
VARIANT_FAMILIES = tuple(trace_run(14.0) if m == "ekt" else trace_run(14.0, model=m) for m in VARIANTS)


def _variant_profiles(results: Results):
    """u, nu and w across the chute for each closure variant, section 5.1 case."""
    got = [(m, results.get(r)) for m, r in zip(VARIANTS, VARIANT_51, strict=True)]
    got = [(m, d) for m, d in got if d is not None]
    if not got:
        raise RunFailed("no solution for the variant comparison")
    fig, axes = pyplot().subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    colors = _colors()
    for i, (m, ds) in enumerate(got):
        bed = ds["region"].values == "bed"
        label = f"{m}: p = {float(ds.p):.3g}, h2 = {float(ds.h2):.3g}, nu_bar = {float(ds.nu_bar):.4f}"
        for ax, name in zip(axes, ("u", "nu", "w"), strict=True):
            v = ds[name].values
            ax.plot(ds["r"].values, v, color=colors[i % len(colors)], lw=1.2, label=label)
            if bed.any():
                ax.plot(ds["r"].values[bed], v[bed], color=colors[i % len(colors)], lw=3)
    for ax, lab in zip(axes, (r"$u$", r"$\nu$", r"$w = T^{1/2}$"), strict=True):
        ax.set(xlabel=r"$y/R$", ylabel=lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Closure variants: R = 20, Q = 105, mu = 0.5, e_n = 0.7, k_n = 1.2e6 (thick: the bed)")
    return fig


def _variant_families(results: Results):
    pairs = [(m, results.get(r)) for m, r in zip(VARIANTS, VARIANT_FAMILIES, strict=True) if m in ("ekt", "kt")]
    got = [(m, d) for m, d in pairs if d is not None]
    if not got:
        raise RunFailed("no family for the variant comparison")
    return pressure_curves([d for _, d in got], [m for m, _ in got], "ekt and kt: wall pressure against Q, R = 14")


def pressure_curves(trs: list[xr.Dataset], labels: list[str], title: str):
    """p against Q, one curve per trace; thick where there is a bed, a star at the fold."""
    fig, ax = pyplot().subplots(figsize=(6, 4.5), constrained_layout=True)
    colors = _colors()
    for i, (tr, lab) in enumerate(zip(trs, labels, strict=True)):
        draw_family(ax, tr, "p", colors[i % len(colors)], lab)
    ax.set(xlabel=r"$Q$", ylabel=r"$p$")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _fig05(results: Results):
    trs = [results.need(r) for r in FAMILY]
    title = "Figure 5: wall pressure; thick: with a bed; star: the fold Q_max"
    return pressure_curves(trs, [f"R = {R:g}" for R in R_FAMILY], title)


def _fig09(results: Results):
    trs = [results.need(r) for r in FIG09]
    return pressure_curves(trs, [f"e_n = {e:g}" for e in E_N_CASES], "Figure 9: R = 20")


def uv_profiles(dss: list[xr.Dataset], labels: list[str], title: str):
    """u/sqrt(R) and nu against y/R, the bed drawn thicker (figures 10 and 14)."""
    fig, axes = pyplot().subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    colors = _colors()
    for i, (ds, lab) in enumerate(zip(dss, labels, strict=True)):
        R = ds.attrs["R"]
        bed = ds["region"].values == "bed"
        c = colors[i % len(colors)]
        for ax, v in zip(axes, (ds["u"].values / math.sqrt(R), ds["nu"].values), strict=True):
            ax.plot(ds["r"].values, v, color=c, lw=1.2, label=lab)
            if bed.any():
                ax.plot(ds["r"].values[bed], v[bed], color=c, lw=3)
    axes[0].set(xlabel=r"$y/R$", ylabel=r"$u/\sqrt{R}$")
    axes[1].set(xlabel=r"$y/R$", ylabel=r"$\nu$")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    return fig


def _fig10(results: Results):
    dss = [results.need(r) for r in FIG10]
    eps_i = dss[0].attrs["param_eps_i"]
    labels = [f"Q = {Q:g}: nu_bar = {float(d.nu_bar):.4f}" for (Q, _), d in zip(SECTION_51, dss, strict=True)]
    fig = uv_profiles(dss, labels, f"Figure 10: R = 20, mu = 0.5, e_n = 0.7, k_n = 1.2e6; solid eps_i = {eps_i:g}, "
                      "dashed the limit eps_i -> 0")  # fmt: skip
    colors = _colors()
    for i, run in enumerate(FIG10_LIMIT):
        ds = results.need(run)
        R = ds.attrs["R"]
        for ax, v in zip(fig.axes, (ds["u"].values / math.sqrt(R), ds["nu"].values), strict=True):
            ax.plot(ds["r"].values, v, color=colors[i % len(colors)], lw=1.0, ls="--")
    return fig


def _mu_index(run: Run) -> int:
    return [k for k, _ in MU_CASES].index(dict(run.params).get("mu", 0.5))


def shear_and_pressure(results: Results, runs: tuple[Run, ...], title: str, labels: dict[str, list[str]]):
    """-s/R profiles (a, b) and p/R, h1 against nu_bar from traces (c, d) (figures 11 and 15)."""
    fig, axes = pyplot().subplots(2, 2, figsize=(9, 7), constrained_layout=True)
    colors = _colors()
    solves = [r for r in runs if r.kind == "solve"]
    traces = [r for r in runs if r.kind == "trace"]
    for run, lab in zip(solves, labels["solve"], strict=True):
        ds = results.need(run)
        ax = axes[0, 0] if run.R == 15.0 else axes[0, 1]
        ax.plot(ds["r"], -ds["s"] / run.R, color=colors[_mu_index(run)], label=lab)
        ax.set(xlabel=r"$y/R$", ylabel=r"$-s/R$", title=f"R = {run.R:g}")
    for run, lab in zip(traces, labels["trace"], strict=True):
        tr = results.need(run)
        ls = "--" if run.R == 15.0 else "-"
        bed = tr.isel(point=np.flatnonzero(tr["has_bed"].values == 1))
        axes[1, 0].plot(bed["nu_bar"], bed["p"] / run.R, ls=ls, color=colors[_mu_index(run)], label=lab)
        axes[1, 1].plot(bed["nu_bar"], bed["h1"], ls=ls, color=colors[_mu_index(run)], label=lab)
    axes[1, 0].set(xlabel=r"$\bar\nu_{total}$", ylabel=r"$p/R$")
    axes[1, 1].set(xlabel=r"$\bar\nu_{total}$", ylabel=r"$h_1$")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    return fig


def _fig11(results: Results):
    return shear_and_pressure(
        results,
        FIG11,
        "Figure 11: mu = 0.5, e_n = 0.7, k_n = 1.2e6 (dashed R = 15, solid R = 20)",
        {"solve": ["Q = 105", "Q = 105"], "trace": ["R = 15", "R = 20"]},
    )


def _fig12(results: Results):
    trs = [results.need(r) for r in FIG12]
    panels = (("nu_bar", r"$\bar\nu$"), ("u_bar", r"$\bar u$"), ("p", r"$p$"), ("h1", r"$h_1$"))
    return plot_families(trs, [f"k_n = {k:g}" for k in K_N_CASES], panels, "Figure 12: R = 20")


def _fig13(results: Results):
    got = [(r, results.get(r)) for r in FIG13]
    got = [(r, d) for r, d in got if d is not None]  # failures are listed in REPORT.md
    if not got:
        raise RunFailed("no solution for figure 13")
    labels = [f"k_n = {dict(r.params)['k_n']:g}, {r.branch}" for r, _ in got]
    return plot_profiles([d for _, d in got], labels, "Figure 13: Q = 600, R = 20")


def _fig14(results: Results):
    got = [(r, results.get(r)) for r in FIG14]
    got = [(r, d) for r, d in got if d is not None]  # failures are listed in REPORT.md
    if not got:
        raise RunFailed("no solution for figure 14")
    labels = [f"mu = {dict(r.params)['mu']:g}, Q = {r.Q:g}" for r, _ in got]
    return uv_profiles([d for _, d in got], labels, "Figure 14: R = 20, e_n = 0.7, k_n = 3e6")


def _fig15(results: Results):
    solves = [r for r in FIG15 if r.kind == "solve"]
    traces = [r for r in FIG15 if r.kind == "trace"]
    return shear_and_pressure(
        results,
        FIG15,
        "Figure 15: e_n = 0.7; mu = 0.32, 0.1105 (k_n = 3e6) and 0.5 (k_n = 1.2e6)",
        {
            "solve": [f"mu = {dict(r.params)['mu']:g}" for r in solves],
            "trace": [f"mu = {dict(r.params)['mu']:g}, R = {r.R:g}" for r in traces],
        },
    )


FIGURES: dict[str, Figure] = {
    "2": Figure(
        "profiles at Q = 250, R = 14 and 16", FIG02, _profiles(FIG02, ["R = 14", "R = 16"], "Figure 2: Q = 250")
    ),
    "3": Figure("flows with a bed against Q, R = 10-16", FAMILY, _fig03),
    "4": Figure("nu_bar_coll and u_bar_coll against Q", FAMILY, _fig04),
    "5": Figure("wall pressure against Q with the fold", FAMILY, _fig05),
    "6": Figure(
        "profiles at Q = 150, high branch", FIG06, _profiles(FIG06, ["R = 12", "R = 14"], "Figure 6: Q = 150, high")
    ),
    "7": Figure(
        "profiles at Q = 150, low branch", FIG07, _profiles(FIG07, ["R = 12", "R = 14"], "Figure 7: Q = 150, low")
    ),
    "8": Figure(
        "profiles at Q = 150, R = 14, both branches",
        FIG08,
        _profiles(FIG08, ["low", "high"], "Figure 8: Q = 150, R = 14"),
    ),
    "9": Figure("pressure against Q for three e_n", FIG09, _fig09),
    "10": Figure("section 5.1 profiles", FIG10 + FIG10_LIMIT, _fig10),
    "11": Figure("shear stress, p/R and h1 for mu = 0.5", FIG11, _fig11),
    "12": Figure("families for three k_n", FIG12, _fig12),
    "13": Figure("profiles at Q = 600, R = 20, three k_n", FIG13, _fig13),
    "14": Figure("profiles for three mu", FIG14, _fig14),
    "15": Figure("shear stress, p/R and h1 for three mu", FIG15, _fig15),
}
FIGURES["variants"] = Figure("closure variants: u, nu, w at section 5.1's Q = 105", VARIANT_51, _variant_profiles)
FIGURES["variant-families"] = Figure(
    "closure variants: p(Q) families at R = 14 (ekt, kt)", VARIANT_FAMILIES, _variant_families
)
MAIN_JOB = ("2", "5", "10")  # figure 2 profiles, figure 5 pressure curves with the fold, section 5.1


def png_name(number: str) -> str:
    """figNN.png for the paper's figures, fig_<name>.png for ours (the variant comparison)."""
    return f"fig{int(number):02d}.png" if number.isdigit() else f"fig_{number}.png"
