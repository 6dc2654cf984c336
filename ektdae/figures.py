"""The paper's EKT figures (2-15) and the main job: which runs make which figure, and REPORT.md.

Each figure names the runs it needs (solves and traces); the runs are computed once per invocation,
in parallel processes, written to `<out>/data/` as netCDF, and shared between figures.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from .dataset import open_dataset
from .params import Params
from .plotting import draw_family, plot_families, plot_profiles
from .shooting import SolveError

SECTION_51 = ((147.0, 0.608), (105.0, 0.612), (65.0, 0.616))  # (Q, the paper's nu_bar_total)
MU_CASES = ((0.5, 0.5929), (0.32, 0.6003), (0.1105, 0.6211))  # (mu, the paper's nu_c)
MAT_51 = {"mu": 0.5, "e_n": 0.7, "k_n": 1.2e6}  # section 5.1
E_N_CASES = (0.75, 0.85, 0.95)  # figure 9 (the paper does not list its three values)
K_N_CASES = (3e6, 3e8, 3e12)  # figures 12-13


@dataclass(frozen=True)
class Run:
    """A solve or a trace, identified by its JSON key."""

    kind: str  # "solve" | "trace"
    R: float
    params: tuple = ()  # sorted (name, value) pairs changed from the defaults
    Q: float | None = None
    branch: str = "high"
    quick: bool = False

    @property
    def key(self) -> str:
        return json.dumps([self.kind, self.R, list(self.params), self.Q, self.branch, self.quick])

    @property
    def name(self) -> str:
        pp = "_".join(f"{k}{v:g}" for k, v in self.params)
        q = f"_Q{self.Q:g}_{self.branch}" if self.kind == "solve" else ""
        return f"{self.kind}_R{self.R:g}{q}{'_' + pp if pp else ''}{'_quick' if self.quick else ''}"


def solve_run(R: float, Q: float, branch: str = "high", **params) -> Run:
    return Run("solve", float(R), tuple(sorted(params.items())), float(Q), branch)


def trace_run(R: float, **params) -> Run:
    return Run("trace", float(R), tuple(sorted(params.items())))


def compute(run: Run) -> xr.Dataset:
    """Worker: one run (module level, so that it pickles into a process pool)."""
    from .families import trace
    from .solver import solve

    params = Params(**dict(run.params))
    if run.kind == "solve":
        return solve(run.R, Q=run.Q, params=params, branch=run.branch)
    if run.quick:
        return trace(run.R, params, step=0.3, Q_end_fraction=0.35, max_points=40)
    return trace(run.R, params)


def _compute_to_file(run: Run, path: str) -> tuple[str, str | None]:
    try:
        ds = compute(run)
    except Exception as exc:  # one failed run must not stop the others; the failure is reported
        return path, f"{type(exc).__name__}: {exc}"
    tmp = path + ".tmp"
    ds.to_netcdf(tmp)
    os.replace(tmp, path)
    return path, None


@dataclass
class Figure:
    number: str
    title: str
    runs: Callable[[bool], list[Run]]
    draw: Callable[[dict[Run, xr.Dataset], Path, bool], dict]


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _get(results, run):
    ds = results.get(run)
    if ds is None:
        raise SolveError(f"run {run.name} failed", reason="run_failed")
    return ds


# --- the figures ----------------------------------------------------------------------------------


def _profiles_figure(num: str, runs: list[Run], labels: list[str], title: str):
    def draw(results, out: Path, quick: bool) -> dict:
        dss = [_get(results, r) for r in runs]
        fig = plot_profiles(dss, labels, title)
        fig.savefig(out / f"fig{int(num):02d}.png", dpi=110)
        plt.close(fig)
        return {"datasets": dss}

    return draw


def _fig02_runs(quick):
    return [solve_run(14, 250), solve_run(16, 250)]


def _fig06_runs(quick):
    return [solve_run(12, 150), solve_run(14, 150)]


def _fig07_runs(quick):
    return [solve_run(12, 150, "low"), solve_run(14, 150, "low")]


def _fig08_runs(quick):
    return [solve_run(14, 150, "low"), solve_run(14, 150, "high")]


R_FAMILY = (10.0, 12.0, 14.0, 16.0)


def _family_runs(quick):
    return [Run("trace", R, (), quick=quick) for R in R_FAMILY]


def _fig03(results, out, quick):
    trs = [_get(results, r) for r in _family_runs(quick)]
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
    fig = plot_families([k[0] for k in keep], [k[1] for k in keep], panels, "Figure 3: flows with a bed")
    fig.savefig(out / "fig03.png", dpi=110)
    plt.close(fig)
    return {"traces": trs}


def _fig04(results, out, quick):
    trs = [_get(results, r) for r in _family_runs(quick)]
    panels = (("nu_bar_coll", r"$\bar\nu_{coll}$"), ("u_bar_coll", r"$\bar u_{coll}$"))
    fig = plot_families(trs, [f"R = {R:g}" for R in R_FAMILY], panels, "Figure 4: with (thick) and without a bed")
    fig.savefig(out / "fig04.png", dpi=110)
    plt.close(fig)
    return {"traces": trs}


def _pressure_curves(trs, labels, title: str, path: Path) -> None:
    """p against Q, one curve per trace; thick where there is a bed, a star at the fold."""
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (tr, lab) in enumerate(zip(trs, labels, strict=True)):
        draw_family(ax, tr, "p", colors[i], lab)
    ax.set(xlabel=r"$Q$", ylabel=r"$p$")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig05(results, out, quick):
    trs = [_get(results, r) for r in _family_runs(quick)]
    title = "Figure 5: wall pressure; thick: with a bed; star: the fold Q_max"
    _pressure_curves(trs, [f"R = {R:g}" for R in R_FAMILY], title, out / "fig05.png")
    return {"traces": trs}


def _fig09_runs(quick):
    return [Run("trace", 20.0, (("e_n", e),), quick=quick) for e in E_N_CASES]


def _fig09(results, out, quick):
    trs = [_get(results, r) for r in _fig09_runs(quick)]
    _pressure_curves(trs, [f"e_n = {e:g}" for e in E_N_CASES], "Figure 9: R = 20", out / "fig09.png")
    return {"traces": trs}


def _fig10_runs(quick):
    return [solve_run(20, Q, **MAT_51) for Q, _ in SECTION_51]


def _uv_profiles(dss, labels, title, path):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (ds, lab) in enumerate(zip(dss, labels, strict=True)):
        R = ds.attrs["R"]
        bed = ds["region"].values == "bed"
        for ax, v in zip(axes, (ds["u"].values / math.sqrt(R), ds["nu"].values), strict=True):
            ax.plot(ds["r"].values, v, color=colors[i % 10], lw=1.2, label=lab)
            if bed.any():
                ax.plot(ds["r"].values[bed], v[bed], color=colors[i % 10], lw=3)
    axes[0].set(xlabel=r"$y/R$", ylabel=r"$u/\sqrt{R}$")
    axes[1].set(xlabel=r"$y/R$", ylabel=r"$\nu$")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig10(results, out, quick):
    dss = [_get(results, r) for r in _fig10_runs(quick)]
    labels = [f"Q = {Q:g}: nu_bar = {float(d.nu_bar):.4f}" for (Q, _), d in zip(SECTION_51, dss, strict=True)]
    _uv_profiles(dss, labels, "Figure 10: R = 20, mu = 0.5, e_n = 0.7, k_n = 1.2e6", out / "fig10.png")
    return {"datasets": dss}


def _fig11_runs(quick):
    return [solve_run(15, 105, **MAT_51), solve_run(20, 105, **MAT_51)] + [
        Run("trace", R, tuple(sorted(MAT_51.items())), quick=quick) for R in (15.0, 20.0)
    ]


def _shear_and_pressure(results, runs, out: Path, name: str, title: str, labels):
    """-s/R profiles (a, b) and p/R, h1 against nu_bar from traces (c, d)."""
    fig, axes = plt.subplots(2, 2, figsize=(9, 7), constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    solves = [r for r in runs if r.kind == "solve"]
    traces = [r for r in runs if r.kind == "trace"]
    for run, lab in zip(solves, labels["solve"], strict=True):
        ds = _get(results, run)
        ax = axes[0, 0] if run.R == 15.0 else axes[0, 1]
        i = [k for k, _ in MU_CASES].index(dict(run.params).get("mu", 0.5)) if run.params else 0
        ax.plot(ds["r"], -ds["s"] / run.R, color=colors[i], label=lab)
        ax.set(xlabel=r"$y/R$", ylabel=r"$-s/R$", title=f"R = {run.R:g}")
    for run, lab in zip(traces, labels["trace"], strict=True):
        tr = _get(results, run)
        i = [k for k, _ in MU_CASES].index(dict(run.params).get("mu", 0.5))
        ls = "--" if run.R == 15.0 else "-"
        bed = tr.isel(point=np.flatnonzero(tr["has_bed"].values == 1))
        axes[1, 0].plot(bed["nu_bar"], bed["p"] / run.R, ls=ls, color=colors[i], label=lab)
        axes[1, 1].plot(bed["nu_bar"], bed["h1"], ls=ls, color=colors[i], label=lab)
    axes[1, 0].set(xlabel=r"$\bar\nu_{total}$", ylabel=r"$p/R$")
    axes[1, 1].set(xlabel=r"$\bar\nu_{total}$", ylabel=r"$h_1$")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.savefig(out / name, dpi=110)
    plt.close(fig)


def _fig11(results, out, quick):
    runs = _fig11_runs(quick)
    _shear_and_pressure(
        results,
        runs,
        out,
        "fig11.png",
        "Figure 11: mu = 0.5, e_n = 0.7, k_n = 1.2e6 (dashed R = 15, solid R = 20)",
        {"solve": ["Q = 105", "Q = 105"], "trace": ["R = 15", "R = 20"]},
    )
    return {"datasets": [_get(results, r) for r in runs]}


def _fig12_runs(quick):
    return [Run("trace", 20.0, (("k_n", k),), quick=quick) for k in K_N_CASES]


def _fig12(results, out, quick):
    trs = [_get(results, r) for r in _fig12_runs(quick)]
    panels = (("nu_bar", r"$\bar\nu$"), ("u_bar", r"$\bar u$"), ("p", r"$p$"), ("h1", r"$h_1$"))
    fig = plot_families(trs, [f"k_n = {k:g}" for k in K_N_CASES], panels, "Figure 12: R = 20")
    fig.savefig(out / "fig12.png", dpi=110)
    plt.close(fig)
    return {"traces": trs}


def _fig13_runs(quick):
    return [solve_run(20, 600, b, k_n=k) for k in K_N_CASES for b in ("high", "low")]


def _fig13(results, out, quick):
    runs = _fig13_runs(quick)
    dss, labels = [], []
    for r in runs:
        ds = results.get(r)
        if ds is not None:
            dss.append(ds)
            labels.append(f"k_n = {dict(r.params)['k_n']:g}, {r.branch}")
    if not dss:
        raise SolveError("no solution for figure 13", reason="run_failed")
    fig = plot_profiles(dss, labels, "Figure 13: Q = 600, R = 20")
    fig.savefig(out / "fig13.png", dpi=110)
    plt.close(fig)
    return {"datasets": dss}


def _fig14_runs(quick):
    return [solve_run(20, Q, mu=mu, e_n=0.7, k_n=3e6) for mu, _ in MU_CASES for Q, _ in SECTION_51]


def _fig14(results, out, quick):
    runs = [r for r in _fig14_runs(quick) if results.get(r) is not None]  # failures are listed in REPORT.md
    if not runs:
        raise SolveError("no solution for figure 14", reason="run_failed")
    dss = [results[r] for r in runs]
    labels = [f"mu = {dict(r.params)['mu']:g}, Q = {r.Q:g}" for r in runs]
    _uv_profiles(dss, labels, "Figure 14: R = 20, e_n = 0.7, k_n = 3e6", out / "fig14.png")
    return {"datasets": dss}


def _fig15_runs(quick):
    solves = [solve_run(R, 105, mu=mu, e_n=0.7, k_n=3e6) for R in (15.0, 20.0) for mu in (0.32, 0.1105)]
    solves += [solve_run(R, 105, **MAT_51) for R in (15.0, 20.0)]
    traces = [
        Run("trace", R, tuple(sorted({"mu": mu, "e_n": 0.7, "k_n": 3e6}.items())), quick=quick)
        for R in (15.0, 20.0)
        for mu in (0.32, 0.1105)
    ]
    return solves + traces


def _fig15(results, out, quick):
    runs = _fig15_runs(quick)
    solves = [r for r in runs if r.kind == "solve"]
    traces = [r for r in runs if r.kind == "trace"]
    _shear_and_pressure(
        results,
        runs,
        out,
        "fig15.png",
        "Figure 15: e_n = 0.7; mu = 0.32, 0.1105 (k_n = 3e6) and 0.5 (k_n = 1.2e6)",
        {
            "solve": [f"mu = {dict(r.params)['mu']:g}" for r in solves],
            "trace": [f"mu = {dict(r.params)['mu']:g}, R = {r.R:g}" for r in traces],
        },
    )
    return {"datasets": [_get(results, r) for r in runs]}


FIGURES: dict[str, Figure] = {
    "2": Figure(
        "2",
        "profiles at Q = 250, R = 14 and 16",
        _fig02_runs,
        _profiles_figure("2", _fig02_runs(False), ["R = 14", "R = 16"], "Figure 2: Q = 250"),
    ),
    "3": Figure("3", "flows with a bed against Q, R = 10-16", _family_runs, _fig03),
    "4": Figure("4", "nu_bar_coll and u_bar_coll against Q", _family_runs, _fig04),
    "5": Figure("5", "wall pressure against Q with the fold", _family_runs, _fig05),
    "6": Figure(
        "6",
        "profiles at Q = 150, high branch",
        _fig06_runs,
        _profiles_figure("6", _fig06_runs(False), ["R = 12", "R = 14"], "Figure 6: Q = 150, high"),
    ),
    "7": Figure(
        "7",
        "profiles at Q = 150, low branch",
        _fig07_runs,
        _profiles_figure("7", _fig07_runs(False), ["R = 12", "R = 14"], "Figure 7: Q = 150, low"),
    ),
    "8": Figure(
        "8",
        "profiles at Q = 150, R = 14, both branches",
        _fig08_runs,
        _profiles_figure("8", _fig08_runs(False), ["low", "high"], "Figure 8: Q = 150, R = 14"),
    ),
    "9": Figure("9", "pressure against Q for three e_n", _fig09_runs, _fig09),
    "10": Figure("10", "section 5.1 profiles", _fig10_runs, _fig10),
    "11": Figure("11", "shear stress, p/R and h1 for mu = 0.5", _fig11_runs, _fig11),
    "12": Figure("12", "families for three k_n", _fig12_runs, _fig12),
    "13": Figure("13", "profiles at Q = 600, R = 20, three k_n", _fig13_runs, _fig13),
    "14": Figure("14", "profiles for three mu", _fig14_runs, _fig14),
    "15": Figure("15", "shear stress, p/R and h1 for three mu", _fig15_runs, _fig15),
}
MAIN_JOB = ("2", "5", "10")  # figure 2 profiles, figure 5 pressure curves with the fold, section 5.1


# --- running and REPORT.md ----------------------------------------------------------------------


def run_all(runs: list[Run], data_dir: Path, jobs: int | None = None) -> dict[Run, xr.Dataset | None]:
    """Compute the runs not already in data_dir (in parallel), load all; failures map to None."""
    data_dir.mkdir(parents=True, exist_ok=True)
    unique = list(dict.fromkeys(runs))
    paths = {r: str(data_dir / f"{r.name}.nc") for r in unique}
    todo = [r for r in unique if not Path(paths[r]).exists()]
    failed: dict[Run, str] = {}
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo) or 1))
    if todo:
        _log(f"computing {len(todo)} run(s) on {jobs} process(es) ({len(unique) - len(todo)} reused)")
        t0 = time.perf_counter()
        if jobs == 1:
            for i, r in enumerate(todo, 1):
                _, err = _compute_to_file(r, paths[r])
                if err:
                    failed[r] = err
                _log(
                    f"  [{i}/{len(todo)}] {r.name} {'FAILED: ' + err if err else 'done'} "
                    f"({time.perf_counter() - t0:.0f} s)"
                )
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futs = {pool.submit(_compute_to_file, r, paths[r]): r for r in todo}
                for i, fut in enumerate(as_completed(futs), 1):
                    r = futs[fut]
                    _, err = fut.result()
                    if err:
                        failed[r] = err
                    status = "FAILED: " + err if err else "done"
                    _log(f"  [{i}/{len(todo)}] {r.name} {status} ({time.perf_counter() - t0:.0f} s)")
    out: dict[Run, xr.Dataset | None] = {}
    for r in unique:
        out[r] = open_dataset(paths[r]) if r not in failed and Path(paths[r]).exists() else None
    return out


def _row(cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def write_report(
    out: Path, results: dict[str, dict], runs: dict[Run, xr.Dataset | None], quick: bool = False
) -> Path:
    """REPORT.md: the paper's numbers next to ours and its qualitative statements, all computed here."""
    L = [
        "# ektdae against the paper",
        "",
        "Generated by `ektdae figures` from the computed data; nothing here is typed by hand.",
        "",
    ]
    L += [
        "## Critical volume fraction (section 5, appendix B)",
        "",
        _row(["mu", "paper nu_c", "ektdae nu_c"]),
        "|---|---|---|",
    ]
    L += [_row([mu, ref, f"{Params(mu=mu).nu_c:.4f}"]) for mu, ref in MU_CASES]
    checks: list[tuple[str, str, str]] = []
    r10 = [runs.get(r) for r in _fig10_runs(False)]
    if all(d is not None for d in r10):
        eps_i = r10[0].attrs["eps_i"]
        L += ["", f"## Section 5.1 (figure 10): R = 20, mu = 0.5, e_n = 0.7, k_n = 1.2e6, eps_i = {eps_i:g}", ""]
        L += [
            _row(["Q", "paper nu_bar", "ektdae nu_bar", "difference", "h2", "p", "pressure jump"]),
            "|---|---|---|---|---|---|---|",
        ]
        for (Q, ref), d in zip(SECTION_51, r10, strict=True):
            nb = float(d.nu_bar)
            L.append(
                _row(
                    [
                        f"{Q:g}",
                        ref,
                        f"{nb:.4f}",
                        f"{nb - ref:+.4f}",
                        f"{float(d.h2):.3f}",
                        f"{float(d.p):.3f}",
                        f"{float(d.pressure_jump):.3f}",
                    ]
                )
            )
        L += [
            "",
            "The paper does not state its interface offset eps_i; ours is the documented default (docs/model.md",
            "gives the eps_i dependence). No closure was adjusted to match.",
        ]
        checks.append(
            (
                "every section 5.1 case has a bed",
                ", ".join(f"h2 = {float(d.h2):.2f}" for d in r10),
                _yes(all(int(d.has_bed) == 1 for d in r10)),
            )
        )
    f11 = runs.get(solve_run(20, 105, **MAT_51))
    if f11 is not None:
        L += ["", "## Figures 11 and 15: R = 20, Q = 105, mu = 0.5, e_n = 0.7, k_n = 1.2e6", ""]
        L += [_row(["quantity", "paper", "ektdae"]), "|---|---|---|"]
        L.append(_row(["nu_bar_total", 0.6119, f"{float(f11.nu_bar):.4f}"]))
    f2 = [runs.get(r) for r in _fig02_runs(False)]
    if all(d is not None for d in f2):
        checks.append(
            (
                "h2 increases with R at Q = 250 (figure 2)",
                f"h2(14) = {float(f2[0].h2):.3f}, h2(16) = {float(f2[1].h2):.3f}",
                _yes(float(f2[1].h2) > float(f2[0].h2)),
            )
        )
        checks.append(
            (
                "u and w decrease with R at Q = 250 (figure 2)",
                f"u(0): {float(f2[0].u_centre):.2f} -> {float(f2[1].u_centre):.2f}; "
                f"w(R): {float(f2[0].w_wall):.2f} -> {float(f2[1].w_wall):.2f}",
                _yes(float(f2[1].u_centre) < float(f2[0].u_centre) and float(f2[1].w_wall) < float(f2[0].w_wall)),
            )
        )
    f8 = [runs.get(r) for r in _fig08_runs(False)]
    if all(d is not None for d in f8):
        lo, hi = f8
        checks.append(
            (
                "two solutions at Q = 150, R = 14: the high-pressure one denser, slower, with a bed (figure 8)",
                f"p = {float(lo.p):.3f} / {float(hi.p):.3f}; nu_bar = {float(lo.nu_bar):.3f} / {float(hi.nu_bar):.3f}; "
                f"h2 = {float(lo.h2):.2f} / {float(hi.h2):.2f}",
                _yes(
                    float(hi.p) > float(lo.p)
                    and float(hi.nu_bar) > float(lo.nu_bar)
                    and int(hi.has_bed)
                    and not int(lo.has_bed)
                ),
            )
        )
    fam = [runs.get(r) for r in _family_runs(quick)]
    if all(d is not None for d in fam):
        L += ["", "## Families (figures 3-5): the fold and the bed onset, defaults", ""]
        L += [
            _row(["R", "Q_max", "p at the fold", "bed onset p", "bed onset Q", "fold on the fully collisional part"]),
            "|---|---|---|---|---|---|",
        ]
        for R, tr in zip(R_FAMILY, fam, strict=True):
            L.append(
                _row(
                    [
                        f"{R:g}",
                        f"{float(tr.Q_max):.6g}",
                        f"{float(tr.p_fold):.6g}",
                        f"{float(tr.p_onset):.6g}",
                        f"{float(tr.Q_onset):.6g}",
                        _yes(float(tr.p_fold) < float(tr.p_onset)),
                    ]
                )
            )
        for R, tr in zip(R_FAMILY, fam, strict=True):
            bed = tr.isel(point=np.flatnonzero(tr["has_bed"].values == 1)).sortby("Q")
            if bed.sizes["point"] > 2:
                dec = lambda v: bool(np.all(np.diff(v) < 0))  # noqa: E731
                inc = lambda v: bool(np.all(np.diff(v) > 0))  # noqa: E731
                ok = (
                    dec(bed.p.values)
                    and dec(bed.nu_bar_coll.values)
                    and inc(bed.h1.values)
                    and inc(bed.u_bar_coll.values)
                    and inc(bed.u_bar_bed.values)
                )
                checks.append(
                    (
                        f"R = {R:g}, with a bed: p, nu_bar_coll fall and h1, u_bar_coll, u_bar_bed rise "
                        "with Q (figure 3)",
                        f"{bed.sizes['point']} points, Q {float(bed.Q.min()):.1f}-{float(bed.Q.max()):.1f}",
                        _yes(ok),
                    )
                )
                checks.append(
                    (
                        f"R = {R:g}: u_bar_bed > u_bar_coll (figure 3)",
                        f"min difference {float((bed.u_bar_bed - bed.u_bar_coll).min()):.3g}",
                        _yes(bool((bed.u_bar_bed > bed.u_bar_coll).all())),
                    )
                )
    f9 = [runs.get(r) for r in _fig09_runs(quick)]
    if all(d is not None for d in f9):
        qmax = [float(t.Q_max) for t in f9]
        checks.append(
            (
                "lower e_n, lower pressure at fixed Q (figure 9): Q_max by e_n",
                ", ".join(f"e_n {e:g}: Q_max {q:.1f}" for e, q in zip(E_N_CASES, qmax, strict=True)),
                "see fig09.png",
            )
        )
    if checks:
        L += ["", "## Qualitative statements", "", _row(["statement", "measured", "holds"]), "|---|---|---|"]
        L += [_row(c) for c in checks]
    missing = [r.name for r, d in runs.items() if d is None]
    if missing:
        L += ["", "## Runs that did not converge", ""] + [f"- {m}" for m in missing]
    path = out / "REPORT.md"
    path.write_text("\n".join(L) + "\n")
    return path


def _yes(b: bool) -> str:
    return "yes" if b else "no"


def run_figures(out: Path, only: list[str] | None = None, quick: bool = False, jobs: int | None = None) -> dict:
    """Compute and draw the figures (all, or `only`), write their data and REPORT.md into out/."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = only or list(FIGURES)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"figure(s) {', '.join(unknown)} not available; available: {', '.join(FIGURES)}")
    runs = [r for n in names for r in FIGURES[n].runs(quick)]
    results = run_all(runs, out / "data", jobs)
    drawn = {}
    for n in names:
        t0 = time.perf_counter()
        try:
            drawn[n] = FIGURES[n].draw(results, out, quick)
            _log(f"figure {n}: {FIGURES[n].title} -> fig{int(n):02d}.png ({time.perf_counter() - t0:.1f} s)")
        except SolveError as exc:
            _log(f"figure {n}: not drawn ({exc})")
    report = write_report(out, drawn, results, quick)
    _log(f"wrote {report}")
    return drawn


__all__ = ["FIGURES", "MAIN_JOB", "Run", "run_figures", "write_report"]
