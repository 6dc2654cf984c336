"""The regime map of the vertical chute: which steady flows are stable, convectively or absolutely unstable.

For the paper's defaults and the section 5.1 material (mu 0.5, e_n 0.7, k_n 1.2e6), one family per R in
R_REGIME, traced at a coarse step (TRACE_KW), and the open-flow analysis of each of its points continued along it
(`ektdae.stability.absolute_family`, without the packet's edges: the class needs the pinch point and the
temporal growth only), one job per family. The figure draws, per material and branch, each point in the
(R, Q) plane by its class, filled where the contour check certifies its absolute growth rate, with the fold
Q_max(R) and the bed onset Q_onset(R).

The jobs are stored in <out>/data/ (regime_*.nc, committed): `make regime` (`ektdae figures --regime`) computes
the missing or stale ones, on local processes or a Dask scheduler; `make run` draws the figure from the stored
ones only and, where one is missing or was computed with another model, says so in REPORT.md.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import xarray as xr

from .figures import Figure, Results, RunFailed
from .runs import MAT_51
from .stability_figures import _discretisation, _pyplot, _settings_tag

#: The half widths (per particle diameter), the materials, and the trace of each family: a coarse step from
#: the dilute end to Q_end_fraction of Q_max on the dense branch (ektdae.trace's defaults otherwise).
R_REGIME = (6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 30.0, 40.0)
MATERIALS = (("defaults", ()), ("section 5.1", tuple(sorted(MAT_51.items()))))
TRACE_KW = {"step": 0.3, "Q_end_fraction": 0.1, "max_points": 40}
#: Every how many points of the trace are analysed (the fold and the last point always): ~10 per family.
POINT_STRIDE = 2
#: The temporal scan (and contour check) of each point: 0 and 18 real k from 1e-4 to 3, half of
#: `ektdae.absolute_instability`'s default (docs/stability.md: the classes it gives on the R = 12 family).
K_REGIME = (0.0, *np.logspace(-4.0, math.log10(3.0), 18).tolist())
CLASSES = ("stable", "convective", "absolute")
STYLE = {"stable": ("tab:green", "o"), "convective": ("tab:blue", "s"), "absolute": ("tab:red", "^"),
         "": ("0.5", "x")}  # fmt: skip


def every_other(tr: xr.Dataset, stride: int) -> xr.Dataset:
    """Every `stride`-th point of a trace, with its fold point and its last point."""
    n = tr.sizes["point"]
    keep = set(range(0, n, stride)) | {n - 1} | set(np.flatnonzero(tr["is_fold"].values == 1).tolist())
    return tr.isel(point=sorted(keep))


def compute_regime(R: float, params: tuple, trace_kw: dict, k: tuple[float, ...], stride: int) -> xr.Dataset:
    """One job: the family at R (ektdae.trace with trace_kw), every `stride`-th point of it (`every_other`) and
    the open-flow analysis of those points, continued along them."""
    import ektdae

    from ..stability.absolute_family import absolute_along

    tr = ektdae.trace(R, ektdae.Params(**dict(params)), **trace_kw)
    out = absolute_along(every_other(tr, stride), k=list(k), edges=False)
    out.attrs.update({"trace_points": tr.sizes["point"], "point_stride": stride})
    return out


def _material_tag(params: tuple) -> str:
    return "_".join(f"{k}{v:g}" for k, v in params) or "defaults"


def regime_jobs(R_values=R_REGIME, materials=MATERIALS) -> list:
    """The jobs of the map: one per (material, R), keyed by its settings, fingerprinted by the model hash."""
    import ektdae

    from ..runs.store import Job

    tag = _settings_tag(TRACE_KW, K_REGIME, POINT_STRIDE, _discretisation())
    out = []
    for name, params in materials:
        model = {"model_hash": ektdae.Params(**dict(params)).kernels.model_hash}
        for R in R_values:
            key = f"regime_R{R:g}_{_material_tag(params)}_{tag}"
            kw = {"R": R, "params": params, "trace_kw": TRACE_KW, "k": K_REGIME, "stride": POINT_STRIDE}
            out.append(Job(key, compute_regime, kw,
                           label=f"regime {name} R = {R:g}", record={"material": name, "R": R},
                           fingerprint=model))  # fmt: skip
    return out


def compute_map(out: str | Path, jobs: int | None, scheduler=None, progress: bool = True) -> dict[str, str]:
    """`make regime`: the missing or stale jobs computed into <out>/data/; returns the failures (key -> reason)."""
    from ..runs.runner import run as run_jobs

    todo = regime_jobs()
    outcomes = run_jobs(todo, Path(out) / "data", workers=jobs, scheduler=scheduler, resume=True,
                        retry_failed=True, progress=progress, desc="regime map")  # fmt: skip
    return {j.key: f"{o.reason}: {o.message}" for j in todo if not (o := outcomes[j.key]).ok}


def stored_map(out: str | Path) -> tuple[dict[tuple[str, float], xr.Dataset], dict[str, str]]:
    """The map's stored results, read without computing or removing anything: (material, R) -> Dataset, and
    what is missing or stale (key -> why)."""
    from ..runs.store import Store

    store, found, missing = Store(Path(out) / "data"), {}, {}
    for job in regime_jobs():
        got, why = store.fresh(job)
        if got is None:
            missing[job.key] = why
        else:
            found[job.record["material"], job.record["R"]] = got.ds
    return found, missing


def load_into(results: Results, out: str | Path) -> dict[str, str]:
    """The stored map on `results.regime` (for the figure and REPORT.md); what is missing, as failures."""
    results.regime, missing = stored_map(out)
    return {k: f"not stored ({why}): run `make regime`" for k, why in missing.items()}


def draw_branch(ax, families: dict[float, xr.Dataset], branch: str) -> None:
    """One panel: the points of one branch ("low": up to the fold, "high": from it) of every R in the (R, Q)
    plane by class; filled where certified (contour check), hollow where not."""
    names = ("low", "fold") if branch == "low" else ("fold", "high")
    for R, a in sorted(families.items()):
        on = np.isin(a["branch"].values.astype(str), names)
        for cls, (color, marker) in STYLE.items():
            for certified in (1, 0):
                sel = on & (a["regime"].values.astype(str) == cls) & (a["contour_holds"].values == certified)
                if sel.any() and marker == "x":  # (an unfilled marker: no pinch point found)
                    ax.scatter(np.full(int(sel.sum()), R), a["Q"].values[sel], s=22, marker=marker, c=color,
                               linewidths=0.9)  # fmt: skip
                elif sel.any():
                    ax.scatter(np.full(int(sel.sum()), R), a["Q"].values[sel], s=22, marker=marker,
                               facecolors=color if certified else "none", edgecolors=color, linewidths=0.9)
    Rs = sorted(families)
    ax.plot(Rs, [float(families[R]["Q_max"]) for R in Rs], "k-", lw=1, label="fold Q_max(R)")
    ax.plot(Rs, [float(families[R]["Q_onset"]) for R in Rs], "k--", lw=1, label="bed onset Q_onset(R)")


def _legend(ax) -> None:
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], ls="", marker=m, color=c, mfc=c if cls else "none", label=cls or "no pinch point")
               for cls, (c, m) in STYLE.items()]  # fmt: skip
    handles += [Line2D([], [], ls="", marker="o", color="0.3", mfc="none", label="hollow: not certified")]
    ax.legend(handles=handles + ax.get_legend_handles_labels()[0], fontsize=7, loc="lower right")


def _map_figure(results: Results):
    got = getattr(results, "regime", {})
    if not got:
        raise RunFailed("the regime map's results are not stored (make regime)")
    fig, axes = _pyplot().subplots(2, 2, figsize=(11, 8.5), layout="constrained", sharex=True)
    for row, (name, _) in zip(axes, MATERIALS, strict=True):
        families = {R: a for (m, R), a in got.items() if m == name}
        for ax, branch in zip(row, ("low", "high"), strict=True):
            if families:
                draw_branch(ax, families, branch)
            ax.set_yscale("log")
            ax.set(xlabel="half width R (d)", ylabel="flow rate Q")
            side = "dilute, up to the fold" if branch == "low" else "dense, from the fold"
            ax.set_title(f"{name}: {branch} branch ({side})", fontsize=9)
            ax.grid(alpha=0.3, which="both")
    _legend(axes[0, 0])
    fig.suptitle("Regime map of the vertical chute: stable, convectively or absolutely unstable steady flows "
                 "(filled: Re sigma0 certified by the contour check)", fontsize=10)  # fmt: skip
    return fig


REGIME_FIGURES = {"regime": Figure("regime map over R and Q, both branches, two materials", (), _map_figure)}


def regime_section(results: Results) -> list[str]:
    """REPORT.md: per family the fold, the bed onset and how many points fall in each class (certified)."""
    got = getattr(results, "regime", {})
    if not got:
        return []
    L = ["", "## Regime map (docs/stability.md, \"Open flows\"): the class of each steady flow", ""]
    L += [
        f"Families at step {TRACE_KW['step']} in ln p, {len(K_REGIME)} real k per scan; per branch the number of "
        "points of each class, with how many of them the contour check certifies, and the flow rates where the "
        "absolutely unstable points lie.",
        "",
        "| material | R | Q_max | Q_onset | branch | stable | convective | absolute | none | Q of the absolute |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (name, R), a in sorted(got.items(), key=lambda t: ([m for m, _ in MATERIALS].index(t[0][0]), t[0][1])):
        for branch, names in (("low", ("low", "fold")), ("high", ("fold", "high"))):
            on = np.isin(a["branch"].values.astype(str), names)
            cls, ok = a["regime"].values.astype(str), a["contour_holds"].values == 1
            cells = [f"{int((on & (cls == c)).sum())} ({int((on & (cls == c) & ok).sum())})" for c in CLASSES]
            q = a["Q"].values[on & (cls == "absolute")]
            span = f"{q.min():.4g}-{q.max():.4g}" if q.size else "-"
            L.append(f"| {name} | {R:g} | {float(a['Q_max']):.5g} | {float(a['Q_onset']):.5g} | {branch} | "
                     f"{' | '.join(cells)} | {int((on & (cls == '')).sum())} | {span} |")  # fmt: skip
    return L
