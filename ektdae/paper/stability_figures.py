"""Linear stability in `make run` (issue 17): the figures and the REPORT.md section.

- `stability`: the leading growth rate and the phase speed of that mode against k for the two steady
  solutions at R = 14, Q = 150 (the paper's defaults; low branch without a bed, high branch with one);
- `stability-map`: the leading growth rate over the R = 12 family (wall pressure p against k), the neutral
  curve, the fold and the bed onset;
- `stability-modes`: the leading eigenfunctions of those two solutions at a few k.

The spectra are computed with `ektdae.stability` as jobs of `ektdae.runs.runner` (one netCDF each in
<out>/data/, reused on the next invocation): dense spectra with the convergence estimate for the two
solutions, the leading modes of every point of the family (the library's default solver: dense,
measured faster than shift-invert at these sizes), in chunks of points that run in parallel.
"""

from __future__ import annotations

import hashlib

import numpy as np
import xarray as xr

from ..stability.plot import GROWTH_LABEL, draw_eigenfunction, draw_growth, draw_map, draw_phase_speed, legend
from ..stability.verdict import verdict
from .figures import Figure, Results, RunFailed
from .runs import solve_run, trace_run

#: Wavenumbers of the growth-rate curves (the table in REPORT.md uses K_TABLE among them).
K_LINE = (0.0, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0)
K_TABLE = (0.0, 1e-3, 1e-2, 0.1, 1.0)
#: Wavenumbers of the map over the family, and every how many points of the family it takes: the map's
#: cost is points x k, a point with a bed or 4-5 pieces 0.06-0.35 s of CPU per wavenumber (both parities,
#: dense; the most with 5 pieces), one with one piece ~0.02 s (measured on the R = 12 family): every point at
#: 10 k is ~2 CPU min.
K_MAP = (0.0, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0)
MAP_STRIDE = 1
#: The solver of the map: None is `ektdae.stability`'s default (dense, measured faster than shift-invert).
MAP_METHOD = None
#: Modes kept per (point, k) of the map: only the leading growth rate is drawn.
MAP_MODES = 4
#: Points of the family per job of the map (the jobs run in parallel, each resumable).
MAP_CHUNK = 4
#: Wavenumbers of the eigenfunction figure.
K_MODES = (1e-3, 0.1)
#: Wavenumbers of the high branch at the offset's limit in the REPORT table (its spectrum extrapolated from three
#: fixed offsets: docs/stability.md, "At the offset's limit").
K_LIMIT = (0.0, 1e-3, 1e-2, 0.1)

LOW, HIGH = solve_run(14, 150, "low"), solve_run(14, 150, "high")
HIGH_LIMIT = solve_run(14, 150, "high", eps_i=0.0)
FAMILY = trace_run(12.0)
BRANCHES = (("low", LOW), ("high", HIGH))
#: The label of the limit's spectrum on `results.stability` and in the REPORT table.
AT_LIMIT = "high at eps_i -> 0"


def _settings_tag(*settings: object) -> str:
    """A short fingerprint of a job's settings, part of its key: a stored result of other settings (other
    wavenumbers, points, solver) is then another job and is never reused in their place on resume."""
    return hashlib.sha1(repr(settings).encode()).hexdigest()[:8]


def _discretisation() -> str:
    """The stability discretisation's settings (`ektdae.stability.api.DISCRETISATION`; imported when a job is
    keyed, not with this module)."""
    from ..stability.api import DISCRETISATION

    return DISCRETISATION


def _branch_key(run) -> str:
    return f"stability_{run.name}_{_settings_tag(K_LINE, 'dense', True, _discretisation())}"


def _limit_key() -> str:
    """The limit's job: its states lie next to the singular line, so the layer's pieces' settings are in its key."""
    from ..stability import base, limit

    layer = (base.NEAR_LINE, base.LAYER_RATIO, base.LAYER_LAST, base.LAYER_REACH, base.BEYOND_RATIO)
    tag = _settings_tag(K_LIMIT, "dense", True, _discretisation(), limit.LIMIT_FACTORS, limit.LIMIT_RTOL, layer)
    return f"stability_{HIGH_LIMIT.name}_{tag}"


def compute_stability(
    base: xr.Dataset, k: tuple[float, ...], method: str | None, check: bool, modes: int = 12, functions: int = 3
) -> xr.Dataset:
    """One job: `ektdae.stability` of a solve or of some points of a trace (module level: it pickles)."""
    from ..stability import stability

    return stability(base, k=list(k), method=method, check=check, modes=modes, functions=functions)


def _jobs(names: list[str], results: Results):
    """The stability jobs the requested figures need, from the computed runs (skipped where a run failed)."""
    from ..runs.store import Job

    jobs = []
    if {"stability", "stability-modes"} & set(names):  # (the REPORT table comes with them)
        for label, run in BRANCHES:
            ds = results.get(run)
            if ds is not None:
                kw = {"base": ds, "k": K_LINE, "method": "dense", "check": True}
                model = {"model_hash": ds.attrs["model_hash"]}  # the base state's: a spectrum of another is stale
                jobs.append(Job(_branch_key(run), compute_stability, kw, label=f"stability {label}", fingerprint=model))
        lim = results.get(HIGH_LIMIT)
        if lim is not None:
            kw = {"base": lim, "k": K_LIMIT, "method": "dense", "check": True, "functions": 0}
            model = {"model_hash": lim.attrs["model_hash"]}
            jobs.append(Job(_limit_key(), compute_stability, kw, label=f"stability {AT_LIMIT}", fingerprint=model))
    tr = results.get(FAMILY) if "stability-map" in names else None
    if tr is not None:
        keep = np.unique(np.r_[np.arange(0, tr.sizes["point"], MAP_STRIDE), tr.sizes["point"] - 1])
        tr = tr.isel(point=keep)
        n = tr.sizes["point"]
        tag = _settings_tag(K_MAP, MAP_STRIDE, MAP_METHOD, MAP_MODES, _discretisation())
        for start in range(0, n, MAP_CHUNK):
            part = tr.isel(point=slice(start, min(n, start + MAP_CHUNK)))
            kw = {"base": part, "k": K_MAP, "method": MAP_METHOD, "check": False, "modes": MAP_MODES,
                  "functions": 0}  # fmt: skip
            first, last = int(keep[start]), int(keep[start + part.sizes["point"] - 1])  # the family's own indices
            key = f"stability_{FAMILY.as_quick(results.quick).name}_{tag}_points{first}-{last}"
            model = {"model_hash": tr.attrs["model_hash"]}
            jobs.append(Job(key, compute_stability, kw, label=f"stability map {start}", fingerprint=model))
    return jobs


def compute_all(names: list[str], results: Results, store, jobs: int | None, progress: bool) -> dict[str, str]:
    """Run the stability jobs into the store; put their Datasets on `results.stability` (by key: the branch
    label or "map"); return the failures (key -> reason) for REPORT.md."""
    from ..runs.runner import run as run_jobs

    todo = _jobs(names, results)
    results.stability = {}
    if not todo:
        return {}
    outcomes = run_jobs(todo, store, workers=jobs, resume=True, retry_failed=True, progress=progress,
                        desc="stability")  # fmt: skip
    failures = {j.key: f"{o.reason}: {o.message}" for j in todo if not (o := outcomes[j.key]).ok}
    for label, run in BRANCHES:
        o = outcomes.get(_branch_key(run))
        if o is not None and o.ok:
            results.stability[label] = o.ds
    o = outcomes.get(_limit_key())
    if o is not None and o.ok:
        results.stability[AT_LIMIT] = o.ds
    parts = [outcomes[j.key].ds for j in todo if j.key.startswith("stability_trace") and outcomes[j.key].ok]
    if parts and len(parts) == sum(j.key.startswith("stability_trace") for j in todo):
        results.stability["map"] = xr.concat(parts, dim="point", join="exact")  # one k grid: never padded
    return failures


def _need(results: Results, key: str) -> xr.Dataset:
    st = getattr(results, "stability", {}).get(key)
    if st is None:
        raise RunFailed(f"the stability of {key} was not computed")
    return st


def _pyplot():
    from ..views.plotting import pyplot

    return pyplot()


def _growth_figure(results: Results):
    fig, (a1, a2) = _pyplot().subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for (label, _run), color in zip(BRANCHES, ("tab:green", "tab:purple"), strict=True):
        st = _need(results, label)
        bed = "bed" if float(st.attrs.get("h2", 0.0)) > 0 else "no bed"
        name = f"{label} ({bed}, p = {float(st.attrs['p']):.3g})"
        draw_growth(a1, st, name, color)
        draw_phase_speed(a2, st, name, color)
    legend(a1, fontsize=7)
    legend(a2, fontsize=7)
    a1.grid(alpha=0.3)
    a2.grid(alpha=0.3)
    fig.suptitle(r"Linear stability of the two flows at R = 14 d, Q = 150 $(g d)^{1/2} d$ (solid: symmetric, "
                 "dashed: antisymmetric)")  # fmt: skip
    return fig


def _map_figure(results: Results):
    st = _need(results, "map")
    tr = results.get(FAMILY)
    marks = {}
    if tr is not None:
        marks = {"fold": float(tr["p_fold"]), "bed onset": float(tr["p_onset"])}
        marks = {k: v for k, v in marks.items() if np.isfinite(v)}
    fig, ax = _pyplot().subplots(figsize=(7, 5.6), layout="constrained")
    mesh = draw_map(ax, st, "p", marks or None)
    fig.colorbar(mesh, ax=ax, label=GROWTH_LABEL + ", both parities")
    ax.set_title("The R = 12 d family: leading growth rate over the wall pressure and the wavenumber", fontsize=10)
    return fig


def _modes_figure(results: Results):
    fig, axes = _pyplot().subplots(len(K_MODES), 4, figsize=(13, 3.2 * len(K_MODES)), layout="constrained")
    axes = np.atleast_2d(axes)
    for row, k in zip(axes, K_MODES, strict=True):
        for (label, _run), color in zip(BRANCHES, ("tab:green", "tab:purple"), strict=True):
            st = _need(results, label)
            ik = int(np.argmin(np.abs(st["k"].values - k)))
            s = complex(float(st.growth_rate[ik, 0]), float(st.frequency[ik, 0]))
            par = str(st.parity.values[ik, 0])
            draw_eigenfunction(row, st, k, 0, f"{label}: sigma = {s.real:.3g}{s.imag:+.3g}i, {par}", color)
        row[0].set_title(f"k = {k:g}: least stable mode", fontsize=9, loc="left")
        row[0].legend(fontsize=7)
        for ax in row:
            ax.grid(alpha=0.3)
    fig.suptitle(r"Leading eigenfunctions at R = 14 d, Q = 150 $(g d)^{1/2} d$ (moduli, each scaled by its maximum; "
                 r"$\sigma$ in $(g/d)^{1/2}$)")  # fmt: skip
    return fig


STABILITY_FIGURES = {
    "stability": Figure("leading growth rate against k, R = 14, Q = 150, both branches", (LOW, HIGH, HIGH_LIMIT),
                        _growth_figure),  # (HIGH_LIMIT: for the REPORT table)
    "stability-map": Figure("leading growth rate over the R = 12 family", (FAMILY,), _map_figure),
    "stability-modes": Figure("leading eigenfunctions, R = 14, Q = 150", (LOW, HIGH), _modes_figure),
}


def stability_section(results: Results) -> list[str]:
    """REPORT.md: the least stable mode at K_TABLE for each of the two solutions, and whether it is stable; the
    high branch at the offset's limit (K_LIMIT), with the extrapolation's estimate, where it was computed."""
    spectra = getattr(results, "stability", {})
    got = [(label, spectra.get(label), K_TABLE) for label, _ in BRANCHES]
    if all(st is None for _, st, _ in got):
        return []
    if spectra.get(AT_LIMIT) is not None:
        got.append((AT_LIMIT, spectra[AT_LIMIT], K_LIMIT))
    L = ["", "## Linear stability at R = 14, Q = 150 (issue 17; docs/stability.md)", ""]
    L += [
        "The least stable mode (both parities) of each steady solution, from `ektdae.stability` (dense "
        "spectrum); 'converged' compares the 5 least stable eigenvalues at n and 1.5 n.",
        "",
        "| branch | k | growth rate | phase speed | parity | stable | converged |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, st, ks in got:
        if st is None:
            L.append(f"| {label} | failed | | | | | |")
            continue
        head = f"{label} (p = {float(st.attrs['p']):.4g}, {'bed' if float(st.attrs.get('h2', 0)) > 0 else 'no bed'})"
        for k in ks:
            ik = int(np.argmin(np.abs(st["k"].values - k)))
            g = float(st.growth_rate[ik, 0])
            c = float(st.phase_speed[ik, 0])
            diff = float(st["resolution_difference"].values[ik, 0]) if "resolution_difference" in st else 0.0
            conv = "yes" if "converged" not in st or int(st["converged"].values[ik]) else f"no ({diff:.1g})"
            if "limit_error" in st:  # the extrapolation's estimate of the least stable mode (stability/limit.py)
                known = "known" if int(st["limit_known"].values[ik, 0]) else "not known"
                conv += f"; limit est. {float(st['limit_error'].values[ik, 0]):.2g} ({known})"
            speed = "-" if not np.isfinite(c) else f"{c:.5g}"
            said = str(st["verdict"].values[ik]) if "verdict" in st else verdict(g, diff)  # (older files: from g)
            L.append(f"| {head} | {k:g} | {g:.6g} | {speed} | {st.parity.values[ik, 0]} | "
                     f"{stable_word(said)} | {conv} |")  # fmt: skip
    if len(got) > len(BRANCHES):
        L += ["", f"'{AT_LIMIT}': the high branch at the limit of the interface offset, its spectrum extrapolated "
              f"from the offsets {spectra[AT_LIMIT].attrs.get('limit_offsets')} at the limit's p (docs/stability.md, "
              "\"At the offset's limit\"); 'limit est.' is the extrapolation's error estimate of the least stable "
              "mode, known where it is within 1e-3 of it, and a verdict needs its modes known."]  # fmt: skip
    return L


def stable_word(said: str) -> str:
    """The REPORT's 'stable' column from a verdict (`stability.verdict`): yes, no (grows), neutral, unresolved."""
    return {"unstable": "no (grows)", "stable": "yes"}.get(said, said)
