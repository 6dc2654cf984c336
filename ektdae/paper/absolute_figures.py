"""Absolute and convective instability of the two flows at R = 14, Q = 150 in `make run`: figures and REPORT.md.

- `wavepacket`: the growth rate of the impulse response along the rays x/t (per temporal growth maximum, from
  its group velocity out to the packet's edges, where it is zero), for both solutions, with x/t = 0 where the
  growth rate is the absolute one, Re sigma0;
- `spatial`: the spatial growth rate -Im k(omega) of a disturbance forced at one station at the real frequency
  omega, for the low (convectively unstable) solution's downstream branches.

The results are `ektdae.absolute_instability` of both solutions and `ektdae.spatial_growth` of the low one, jobs
of `ektdae.runs.runner` stored in <out>/data/ (reused under the solutions' model hash).
"""

from __future__ import annotations

import math

import xarray as xr

from .figures import Figure, Results, RunFailed
from .stability_figures import BRANCHES, HIGH, LOW, _discretisation, _pyplot, _settings_tag

COLORS = {"low": "tab:green", "high": "tab:purple"}


def absolute_job(base: xr.Dataset) -> xr.Dataset:
    """One job: `ektdae.absolute_instability` of a solve (module level: it pickles), the default scan."""
    from ..stability.absolute import absolute_instability

    return absolute_instability(base)


def spatial_job(base: xr.Dataset) -> xr.Dataset:
    """One job: `ektdae.spatial_growth` of a solve, the default frequencies."""
    from ..stability.absolute import spatial_growth

    return spatial_growth(base)


def _key(what: str, run) -> str:
    from ..stability.absolute import K_SCAN

    return f"{what}_{run.name}_{_settings_tag(K_SCAN, _discretisation())}"


def jobs_for(names: list[str], results: Results):
    """The jobs the requested figures need (and REPORT's table, which comes with `wavepacket`)."""
    from ..runs.store import Job

    out = []
    for label, run in BRANCHES:
        ds = results.get(run)
        if ds is None:
            continue
        model = {"model_hash": ds.attrs["model_hash"]}
        if "wavepacket" in names:
            out.append(Job(_key("absolute", run), absolute_job, {"base": ds}, label=f"absolute {label}",
                           fingerprint=model))  # fmt: skip
        if "spatial" in names and label == "low":
            out.append(Job(_key("spatial", run), spatial_job, {"base": ds}, label=f"spatial {label}",
                           fingerprint=model))  # fmt: skip
    return out


def compute_all(names: list[str], results: Results, store, jobs: int | None, progress: bool) -> dict[str, str]:
    """Run the jobs into the store; their Datasets on `results.absolute` ("low", "high", "spatial"); the
    failures (key -> reason) for REPORT.md."""
    from ..runs.runner import run as run_jobs

    todo = jobs_for(names, results)
    results.absolute = {}
    if not todo:
        return {}
    outcomes = run_jobs(todo, store, workers=jobs, resume=True, retry_failed=True, progress=progress,
                        desc="absolute instability")  # fmt: skip
    for label, run in BRANCHES:
        for what, name in (("absolute", label), ("spatial", "spatial")):
            o = outcomes.get(_key(what, run))
            if o is not None and o.ok:
                results.absolute[name] = o.ds
    return {j.key: f"{o.reason}: {o.message}" for j in todo if not (o := outcomes[j.key]).ok}


def _need(results: Results, key: str) -> xr.Dataset:
    a = getattr(results, "absolute", {}).get(key)
    if a is None:
        raise RunFailed(f"the absolute instability of {key} was not computed")
    return a


def _name(label: str, a: xr.Dataset) -> str:
    bed = "bed" if float(a.attrs.get("h2", 0.0)) > 0 else "no bed"
    return f"{label} ({bed}, p = {float(a.attrs['p']):.3g}): {a['regime'].values}"


def draw_packet(ax, a: xr.Dataset, label: str, color: str) -> None:
    """lambda(x/t) per temporal maximum (solid symmetric, dashed antisymmetric), its edges, and Re sigma0 at 0."""
    v, lam, which = a["ray_speed"].values, a["ray_growth_rate"].values, a["ray_maximum"].values
    for m in range(a.sizes.get("maximum", 0)):
        sel = which == m
        style = "-" if str(a["maximum_parity"].values[m]) == "symmetric" else "--"
        ax.plot(v[sel], lam[sel], style, color=color, lw=1.2, label=_name(label, a) if m == 0 else None)
    for edge in ("edge_speed_trailing", "edge_speed_leading"):
        if math.isfinite(float(a[edge])):
            ax.plot(float(a[edge]), 0.0, "|", color=color, ms=14, mew=2)
    ax.plot(0.0, float(a["absolute_growth_rate"]), "*", color=color, ms=11, label=f"{label}: Re sigma0 at x/t = 0")


def _packet_figure(results: Results):
    fig, axes = _pyplot().subplots(1, 2, figsize=(12, 4.4), layout="constrained")
    for ax, (label, _run) in zip(axes, BRANCHES, strict=True):
        a = _need(results, label)
        draw_packet(ax, a, label, COLORS[label])
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.axvline(0.0, color="0.5", lw=0.8, ls=":")
        ax.set(xlabel=r"ray speed $x/t$ ($(g d)^{1/2}$)", ylabel=r"growth rate along the ray ($(g/d)^{1/2}$)")
        ax.set_title(f"{label}: packet edges {float(a['edge_speed_trailing']):.4g} to "
                     f"{float(a['edge_speed_leading']):.4g} (bars)", fontsize=9)  # fmt: skip
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Impulse response at R = 14, Q = 150: growth rate along x/t per temporal maximum "
                 "(solid: symmetric, dashed: antisymmetric)", fontsize=10)  # fmt: skip
    return fig


def _spatial_figure(results: Results):
    sp = _need(results, "spatial")
    fig, ax = _pyplot().subplots(figsize=(7, 4.6), layout="constrained")
    for b in range(sp.sizes["branch_index"]):
        if not int(sp["downstream"].values[b]):
            continue
        par = str(sp["branch_parity"].values[b])
        w, g = sp["omega"].values[b], sp["spatial_growth_rate"].values[b]
        ax.plot(w, g, "-" if par == "symmetric" else "--", lw=1.3,
                label=f"{par}, from the maximum at k = {float(sp['peak_k'].values[b]):.3g}: largest "
                      f"{float(sp['most_amplified_growth'].values[b]):.3g} at omega = "
                      f"{float(sp['most_amplified_omega'].values[b]):.3g}")  # fmt: skip
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set(xlabel=r"forcing frequency $\omega$ ($(g/d)^{1/2}$)", ylabel=r"spatial growth rate $-\mathrm{Im}\,k$ (1/d)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Low solution at R = 14, Q = 150 (convectively unstable): growth along the chute of a "
                 "disturbance forced at one station", fontsize=9)  # fmt: skip
    return fig


ABSOLUTE_FIGURES = {
    "wavepacket": Figure("wavepacket growth rate against x/t, R = 14, Q = 150, both branches", (LOW, HIGH),
                         _packet_figure),  # fmt: skip
    "spatial": Figure("spatial growth rates of the low branch, R = 14, Q = 150", (LOW,), _spatial_figure),
}


def _z(v) -> str:
    z = complex(v)
    return "-" if not math.isfinite(z.real) else f"{z.real:.5g} {'+-'[z.imag < 0]} {abs(z.imag):.5g}i"


def absolute_section(results: Results) -> list[str]:
    """REPORT.md: per solution at R = 14, Q = 150 the class, the pinch point and the absolute growth rate."""
    got = [(label, getattr(results, "absolute", {}).get(label)) for label, _ in BRANCHES]
    if all(a is None for _, a in got):
        return []
    L = ["", "## Absolute or convective instability at R = 14, Q = 150 (docs/stability.md, \"Open flows\")", ""]
    L += [
        "`ektdae.absolute_instability` of each steady solution: the class, the pinch point k0 and sigma0 = "
        "sigma(k0) (the absolute growth rate is Re sigma0), the largest temporal growth rate, the packet's edges "
        "x/t and the checks (the contour check certifies Re sigma0; sigma0 at 1.5 n).",
        "",
        "| branch | class | absolute growth rate | k0 | sigma0 | largest temporal growth | packet edges x/t | "
        "contour check | converged |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, a in got:
        if a is None:
            L.append(f"| {label} | failed | | | | | | | |")
            continue
        head = f"{label} (p = {float(a.attrs['p']):.4g}, {'bed' if float(a.attrs.get('h2', 0)) > 0 else 'no bed'})"
        edges = f"{float(a['edge_speed_trailing']):.4g} to {float(a['edge_speed_leading']):.4g}"
        conv = "-" if "converged" not in a else ("yes" if int(a["converged"]) == 1 else
                                                 f"no ({float(a['resolution_difference']):.1g})")  # fmt: skip
        L.append(f"| {head} | {a['regime'].values} | {float(a['absolute_growth_rate']):.6g} | {_z(a['k0'])} | "
                 f"{_z(a['sigma0'])} | {float(a['max_growth_rate']):.4g} | {edges} | "
                 f"{'holds' if int(a['contour_holds']) else 'does not hold'} | {conv} |")  # fmt: skip
    return L
