"""`ektdae.stability` and `ektdae.absolute_instability` of a family, as jobs of the runner (docs/stability.md).

A steady solution is computed in this process (`ektdae.stability.api.stability`,
`ektdae.stability.absolute.absolute_instability`). A family is cut into runs of consecutive points, each a job
of `ektdae.runs.runner`: local processes or a dask.distributed scheduler, every finished job written to the
store at once (resume reuses it), a progress bar on a terminal. The jobs' results are joined along `point` in
the family's order. The cut depends on `points_per_job` only, never on the number of workers, so neither does
the result: the absolute instability of a run of points starts with the full search at its first point and
continues from point to point (`ektdae.stability.absolute_family`).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..errors import one_line
from ..results.dataset import KIND_SOLVE
from .runner import run as run_jobs
from .runner import scheduler_name
from .store import Job

#: Points of a family per job: the spectra (independent points) and the absolute instability (a run of
#: points continued one from the next, the first searched in full: ~4-10 times a continued point).
STABILITY_POINTS_PER_JOB = 4
ABSOLUTE_POINTS_PER_JOB = 12


def _count(name: str, v: Any, lo: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
        raise ValueError(f"{name} = {v!r} must be an integer >= {lo}")
    return int(v)


def _chunks(n_points: int, per_job: int) -> list[tuple[int, int]]:
    return [(a, min(n_points, a + per_job)) for a in range(0, n_points, per_job)]


def _tag(*settings: object) -> str:
    """A short fingerprint of a job's settings (part of its key: other settings are another job)."""
    return hashlib.sha1(repr(settings).encode()).hexdigest()[:10]


def stability_job(trace: xr.Dataset, **kwargs: Any) -> xr.Dataset:
    """One job: `ektdae.stability.api.stability` of some points of a trace (module level: it pickles)."""
    from ..stability.api import stability

    return stability(trace, **kwargs)


def absolute_job(trace: xr.Dataset, **kwargs: Any) -> xr.Dataset:
    """One job: the absolute instability of a run of points of a trace, continued from point to point."""
    from ..stability.absolute_family import absolute_along

    return absolute_along(trace, **kwargs)


#: The attrs of a family's spectra that list its points (comma-separated, in the order of the points).
PER_POINT_ATTRS = ("pieces", "degrees")


def _joined_attrs(parts: list[xr.Dataset], seconds: float) -> dict[str, Any]:
    """The attrs of the joined result: those the parts share; per-point lists joined (pieces, degrees); the
    largest resolution difference, the least `converged`, the run's wall time."""
    out: dict[str, Any] = {}
    for key, first in parts[0].attrs.items():
        values = [p.attrs.get(key) for p in parts]
        if key in PER_POINT_ATTRS:
            out[key] = ",".join(str(v) for v in values)
        elif all(np.array_equal(np.asarray(v), np.asarray(first)) for v in values):
            out[key] = first
        elif key == "resolution_difference_max":
            out[key] = float(np.nanmax(np.asarray(values, dtype=float)))
        elif key == "converged":
            out[key] = int(min(int(v) for v in values))
        elif key != "wall_time_s":
            out[key] = ",".join(str(v) for v in values)
    out["wall_time_s"] = seconds
    return out


def _run_family(
    trace: xr.Dataset, func, kwargs: dict[str, Any], what: str, per_job: int, run: dict[str, Any]
) -> xr.Dataset:
    """The jobs of a family (`per_job` points each) on the runner; their results joined along `point`.

    The whole trace is verified here first (`steady_points`): a job sees a part of the family, which names its
    points from 0 and cannot tell a branch without the fold, so the refusal of an edited file and the branch
    labels are the whole family's, as for one process."""
    from ..stability.absolute_family import trace_digest
    from ..stability.steady import steady_points

    _count("points_per_job", per_job)
    n_points = trace.sizes.get("point", 0)
    if n_points == 0:
        raise ValueError("the trace holds no points")
    branches = np.array([s.branch for s in steady_points(trace, progress=run["progress"], extrapolates_the_limit=True)])
    store, temp = run.pop("store"), False
    if store is None:
        if run["resume"]:
            raise ValueError("resume=True needs a store (the folder of an earlier run's finished jobs)")
        store, temp = Path(tempfile.mkdtemp(prefix="ektdae-stability-")), True
    tag = _tag(what, sorted((a, v) for a, v in kwargs.items() if a != "log"))
    model = {"model_hash": str(trace.attrs.get("model_hash", ""))}
    jobs = []
    for a, b in _chunks(n_points, per_job):
        part = trace.isel(point=slice(a, b))
        key = f"{what}_R{float(trace.attrs['R']):g}_{tag}_{trace_digest(part)}_points{a}-{b - 1}"
        jobs.append(Job(key, func, {"trace": part, **kwargs}, label=f"{what} points {a}-{b - 1}", fingerprint=model))
    t0 = time.perf_counter()
    try:
        outcomes = run_jobs(jobs, store, desc=f"{what} of a family", **run)
    finally:
        if temp:
            shutil.rmtree(store, ignore_errors=True)
    failed = [(j, outcomes[j.key]) for j in jobs if not outcomes[j.key].ok]
    if failed:
        j, o = failed[0]
        kept = "" if temp else f"; the finished jobs are kept in {store}"
        raise ValueError(f"{j.label} failed ({o.reason}: {one_line(Exception(o.message), 300)}){kept}")
    parts = [outcomes[j.key].ds for j in jobs]
    if "saddle" in parts[0].dims:  # the absolute instability: the saddles of every part on one dimension
        from ..stability.absolute_family import pad_saddles

        width = max(p.sizes["saddle"] for p in parts)
        parts = [pad_saddles(p, width) for p in parts]
    out = xr.concat(parts, dim="point", data_vars="minimal", coords="minimal", compat="equals", join="exact",
                    combine_attrs="override") if len(parts) > 1 else parts[0].copy()  # fmt: skip
    out = out.assign_coords(point=np.arange(n_points))
    out["branch"] = ("point", branches, dict(out["branch"].attrs))  # verified on the whole family (above)
    out["point"].attrs = dict(parts[0]["point"].attrs)
    attrs = _joined_attrs(parts, time.perf_counter() - t0)
    attrs.update({"trace_digest": trace_digest(trace), "points_per_job": per_job, "jobs": len(jobs),
                  "scheduler": "local processes" if run["scheduler"] is None else scheduler_name(run["scheduler"])})
    out.attrs = attrs
    return out


def _checked_spectra(kw: dict[str, Any], progress: Any) -> None:
    """The spectra's arguments checked before any job starts, as `ektdae.stability.api.stability` checks them
    (the jobs check them again)."""
    from ..stability.api import _counts_and_switches, _parities, _resolution, _wavenumbers

    _wavenumbers(kw["k"]), _resolution(kw["n"]), _parities(kw["parity"])
    _counts_and_switches(modes=kw["modes"], functions=kw["functions"], check=kw["check"], progress=progress)


def _runner_options(jobs, scheduler, store, resume, progress) -> dict[str, Any]:
    return {"workers": _count("jobs", jobs), "scheduler": scheduler, "store": store, "resume": bool(resume),
            "progress": bool(progress)}  # fmt: skip


def stability(
    ds: xr.Dataset,
    k: complex | Sequence[complex] = (0.0, 1e-3, 1e-2, 1e-1, 1.0),
    n: int | None = None,
    parity: str = "both",
    *,
    modes: int = 12,
    functions: int = 3,
    check: bool = True,
    method: str | None = None,
    jobs: int = 1,
    scheduler: Any = None,
    store: str | os.PathLike | None = None,
    resume: bool = False,
    progress: bool = False,
    points_per_job: int = STABILITY_POINTS_PER_JOB,
) -> xr.Dataset:
    """The linear stability of a steady solution, or of every point of a family, to normal modes
    exp(i k x + sigma t) (docs/stability.md).

    Parameters
    ----------
    ds : xarray.Dataset
        A result of `ektdae.solve`, or of `ektdae.trace` (every point of the family, on a dimension `point`).
    k, n, parity, modes, functions, check, method
        As for `ektdae.stability.api.stability`: the wavenumbers (Re k >= 0; complex k continues the spectrum
        in k), the Chebyshev degree per piece, the parities, the modes kept per k, how many with their
        eigenfunctions, the convergence estimate at 1.5 n, the solver ("dense", the one method).
    jobs : int
        A family: local worker processes for its jobs (1: in this process).
    scheduler : dask.distributed.Client or str, optional
        A family: its jobs on this Dask scheduler instead of local processes.
    store : path, optional
        A family: the folder where each finished job is written at once (default a temporary one).
    resume : bool
        A family: reuse the finished jobs in `store` (an interrupted run continues).
    progress : bool
        A family: a progress bar on a terminal.
    points_per_job : int
        A family: consecutive points per job (the result does not depend on it nor on `jobs`).

    Returns
    -------
    xarray.Dataset
        growth_rate, frequency, phase_speed, parity, mass_content on (k, mode), least stable first, the leading
        eigenfunctions, the convergence estimate and the base state's parameters in attrs; for a family every
        variable on (point, ...) with p, Q, nu_bar, h2 and branch per point.

    Examples
    --------
    >>> import ektdae
    >>> st = ektdae.stability(ektdae.solve(5.0, p=2.0), k=[0.0, 0.01])
    >>> bool(abs(st.growth_rate.sel(k=0.0).max()) < 1e-8)  # the mass mode: neutral at k = 0
    True
    """
    from ..stability.api import _kind
    from ..stability.api import stability as one

    options = _runner_options(jobs, scheduler, store, resume, progress)
    kw = {"k": k, "n": n, "parity": parity, "modes": modes, "functions": functions, "check": check, "method": method}
    if _kind(ds) == KIND_SOLVE:
        return one(ds, **kw)
    _checked_spectra(kw, progress)
    return _run_family(ds, stability_job, kw, "stability", points_per_job, options)


def absolute_instability(
    ds: xr.Dataset,
    n: int | None = None,
    parity: str = "both",
    *,
    k=None,
    check: bool = True,
    edges: bool = True,
    log=None,
    jobs: int = 1,
    scheduler: Any = None,
    store: str | os.PathLike | None = None,
    resume: bool = False,
    progress: bool = False,
    points_per_job: int = ABSOLUTE_POINTS_PER_JOB,
) -> xr.Dataset:
    """Absolute or convective instability of a steady solution, or of every point of a family (docs/stability.md,
    "Open flows").

    Parameters
    ----------
    ds : xarray.Dataset
        A result of `ektdae.solve`, or of `ektdae.trace`: then every point, each continued from the one before
        (its saddles, pinching test and contour check; the full search where they fail).
    n : int, optional
        Chebyshev degree per piece (default that of `ektdae.stability`).
    parity : {"both", "symmetric", "antisymmetric"}
        The modes searched.
    k : sequence of float, optional
        The real wavenumbers of the temporal scan and the contour check (default: 0 and 36 from 1e-4 to 3).
    check : bool
        Also the eigenvalue at k0 at 1.5 n (sigma0_fine, converged).
    edges : bool
        A family: also the packet's edges (False leaves them out: NaN).
    log : callable, optional
        Given a line of progress at each step (a family: only with jobs=1 and no scheduler).
    jobs, scheduler, store, resume, progress
        A family: as for `ektdae.stability` (its jobs on local processes or a Dask scheduler, the store that
        resume reuses, a progress bar).
    points_per_job : int
        A family: consecutive points per job, the first of each searched in full (the result depends on it,
        not on `jobs`).

    Returns
    -------
    xarray.Dataset
        k0, sigma0, absolute_growth_rate, regime (stable, convective, absolute), the edge speeds, the mode branch
        of k0, the pinching evidence, the contour check (contour_holds: Re sigma0 certified) and every saddle
        found (on `saddle`); one solution: the packet per temporal maximum (on `maximum`) and the rays visited
        (on `ray`); a family: all on (point, ...) with p, Q, nu_bar, h2, branch and has_bed per point, the
        trace's Q_max, p_fold, p_onset, Q_onset, and how each point was found (continued, search_note,
        edges_continued, edges_note).

    Examples
    --------
    >>> import ektdae
    >>> a = ektdae.absolute_instability(ektdae.solve(5.0, p=0.5), parity="symmetric", k=[0.0, 0.1, 0.3])
    >>> str(a.attrs["ektdae_kind"])
    'absolute-instability'
    """
    from ..stability.absolute import _wavenumbers
    from ..stability.absolute import absolute_instability as one
    from ..stability.api import _kind, _parities, _resolution

    options = _runner_options(jobs, scheduler, store, resume, progress)
    if _kind(ds) == KIND_SOLVE:
        return one(ds, n, parity, k=k, check=check, log=log)
    if log is not None and (options["workers"] > 1 or scheduler is not None):
        raise ValueError("log is called in this process: give it with jobs=1 and no scheduler")
    ks = _wavenumbers(k)
    kw = {"n": _resolution(n), "parity": parity, "k": [float(x) for x in ks], "check": bool(check),
          "edges": bool(edges)}  # fmt: skip
    _parities(parity)
    if log is not None:
        kw["log"] = log
    return _run_family(ds, absolute_job, kw, "absolute", points_per_job, options)


__all__ = ["absolute_instability", "stability"]
