"""`ektdae.sweep`: solves or traces over a grid of parameters, resumable, on local processes or Dask.

Every point of the outer product of the grid is one `ektdae.solve` (kind "solve") or one
`ektdae.trace` (kind "trace"), a job of `ektdae.runs.runner`: each finished point is written to the store
directory as soon as it completes, one netCDF file per converged point and one JSON record per
failed point, both named from a stable hash of everything that defines the point. An interrupted or
killed sweep therefore resumes (resume=True) without recomputing or losing any finished point. The
points are then combined into one Dataset with the swept parameters as dimensions.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import shutil
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..model import inputs
from ..model.params import Params, canonical_model, with_followers
from ..progress import logger
from ..results.dataset import (
    KIND_SWEEP,
    base_attrs,
    clean_attrs,
    param_attrs,
    value_text,
)
from .runner import run as run_jobs
from .runner import scheduler_name
from .store import Job, Outcome
from .sweep_dataset import assembled, solution_name

log = logger(__name__)

#: Grid keys: the chute (R), the given flow rate or wall pressure (Q, p) and every Params field.
PARAM_KEYS = tuple(f.name for f in fields(Params))
GRID_KEYS = ("R", "Q", "p", *PARAM_KEYS)
KINDS = ("solve", "trace")
_TRACE_KW = ("p_start", "Q_end_fraction", "step", "max_points", "segments", "tol")
_SOLVE_KW = ("segments", "tol")


# --- the points -----------------------------------------------------------------------------------


def _jsonable(v: Any) -> Any:
    """A canonical JSON form of a keyword value (numbers as floats, dataclasses as dicts)."""
    if is_dataclass(v) and not isinstance(v, type):
        return {k: _jsonable(x) for k, x in asdict(v).items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in sorted(v.items())}
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, int | float | np.integer | np.floating):
        return float(v)
    return v


def _normalize_grid(grid: dict[str, Any]) -> dict[str, list[float]]:
    if not isinstance(grid, dict) or not grid:
        raise ValueError("grid must be a non-empty dict of parameter name -> sequence of values")
    out: dict[str, list[float]] = {}
    for name, values in grid.items():
        if name not in GRID_KEYS:
            raise ValueError(f"cannot sweep {name!r}: grid keys must be among {', '.join(GRID_KEYS)}")
        if name == "model":  # closure variants: names, not numbers
            names = [values] if isinstance(values, str) else list(values)
            models = [canonical_model(v) for v in names]
            if not models or len(set(models)) != len(models):
                raise ValueError(f"grid['model'] = {values!r} must be distinct model names")
            out[name] = models
            continue
        if isinstance(values, int | float | np.integer | np.floating):
            values = [values]
        try:
            vals = [float(v) for v in values]
        except (TypeError, ValueError) as exc:
            raise ValueError(f"grid[{name!r}] = {values!r} must be a sequence of numbers") from exc
        if not vals:
            raise ValueError(f"grid[{name!r}] is empty")
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f"grid[{name!r}] = {vals!r} must hold finite numbers")
        if len(set(vals)) != len(vals):
            raise ValueError(f"grid[{name!r}] = {vals!r} has repeated values")
        out[name] = vals
    return out


def _specs(
    grid: dict[str, list[float]],
    kind: str,
    params: Params,
    Q: float | None,
    p: float | None,
    branch: str,
    kwargs: dict[str, Any],
) -> list[dict[str, Any]]:
    """One picklable, JSON-able spec per grid point, in C order of the grid."""
    names = list(grid)
    base = asdict(params)
    specs = []
    for values in itertools.product(*(grid[n] for n in names)):
        at = dict(zip(names, values, strict=True))
        pd = dict(base)
        pd.update(with_followers({k: v for k, v in at.items() if k in PARAM_KEYS}))  # as Params.replace does
        spec: dict[str, Any] = {"kind": kind, "R": at["R"] if "R" in at else None, "params": pd}
        if kind == "solve":
            spec["Q"] = at.get("Q", Q)
            spec["p"] = at.get("p", p)
            spec["branch"] = branch if spec["Q"] is not None else None
        spec["kwargs"] = kwargs
        spec["key"] = _key(spec)
        spec["at"] = at
        specs.append(spec)
    return specs


def _key(spec: dict[str, Any]) -> str:
    """A stable hash of everything that defines a point (not of where it sits in the grid)."""
    canon = {k: spec[k] for k in ("kind", "R", "Q", "p", "branch", "params", "kwargs") if k in spec}
    text = json.dumps(_jsonable(canon), sort_keys=True)
    return f"{spec['kind']}-{hashlib.sha256(text.encode()).hexdigest()[:20]}"


def run_point(spec: dict[str, Any]) -> xr.Dataset:
    """One point of a sweep (a job of the runner): its solve or trace, tagged with its key and grid point.

    Module level and with a JSON-able spec, for process pools (spawn) and Dask workers.
    """
    from ..chute.families import trace
    from ..engine.tolerances import Tolerances
    from ..solver import solve

    kw = dict(spec["kwargs"])
    if isinstance(kw.get("tol"), dict):
        kw["tol"] = Tolerances(**kw["tol"])
    if kw.get("segments") is not None:
        kw["segments"] = tuple(int(x) for x in kw["segments"])
    params = Params(**spec["params"])
    if spec["kind"] == "solve":
        ds = solve(spec["R"], Q=spec["Q"], p=spec["p"], params=params, branch=spec["branch"] or "high", **kw)
    else:
        ds = trace(spec["R"], params, **kw)
    ds.attrs["sweep_point_key"] = spec["key"]
    ds.attrs["sweep_point"] = json.dumps(_jsonable(spec["at"]))
    return ds


def _job(spec: dict[str, Any]) -> Job:
    record = {
        "point": _jsonable(spec["at"]),
        "spec": _jsonable({k: v for k, v in spec.items() if k not in ("key", "at")}),
    }
    model = {"model_hash": Params(**spec["params"]).kernels.model_hash}  # a point of another model is not reused
    return Job(spec["key"], run_point, {"spec": spec}, label=_describe(spec["at"]), record=record, fingerprint=model)


def _describe(at: dict[str, float]) -> str:
    return ", ".join(f"{k}={v}" if isinstance(v, str) else f"{k}={v:g}" for k, v in at.items())


# --- the API --------------------------------------------------------------------------------------


def sweep(
    grid: dict[str, Sequence[float]],
    kind: str = "solve",
    *,
    params: Params | None = None,
    Q: float | None = None,
    p: float | None = None,
    branch: str = "high",
    trace_kwargs: dict[str, Any] | None = None,
    solve_kwargs: dict[str, Any] | None = None,
    jobs: int | None = None,
    scheduler: Any = None,
    store: str | os.PathLike | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
) -> xr.Dataset:
    """Run `solve` or `trace` at every point of the outer product of grid; one Dataset over the grid.

    grid: name -> values for any of R, Q, p, e_n, mu, k_n, theta, nu_c, eps_i (its order is the order
    of the dimensions). Names not in the grid take Q/p/branch from the keywords and the material from
    params (default Params()); sweeping mu without nu_c lets nu_c follow mu. kind "solve" needs R and
    one of Q or p; kind "trace" needs R and takes trace_kwargs (p_start, Q_end_fraction, step,
    max_points, segments, tol); solve_kwargs (segments, tol) go to every solve.

    jobs: local processes (default os.cpu_count(); 1 runs inline). scheduler: a dask.distributed
    Client or scheduler address ("tcp://..."), instead of local processes.
    store: directory of the finished points (None: a temporary one, removed at the end). Without
    resume it must be new or empty; with resume the points already in it are read back and reused,
    not recomputed (also the failed ones, unless retry_failed); an unreadable one is computed again
    with a warning. A store in use by another sweep raises runner.Busy. On KeyboardInterrupt the
    finished points stay in the store and the interrupt is re-raised after the workers are stopped.
    progress: a progress bar on stderr when it is a terminal.

    A solve sweep has the SCALARS of every solution over the swept dims (a swept Q or p is the
    coordinate, and the solution's own value is then Q_solution / p_solution) and the profiles
    nu, s, u, w, q, I and region on a common grid of r = y/R (nu_profile, ...). A trace sweep has the
    trace's variables along `point`, NaN-padded (-1 for integers, '' for strings) to the longest trace,
    and Q_max, p_fold, p_onset, Q_onset, n_points, stop_reason over the swept dims.

    Points that fail are kept: failed = 1 and failure_reason = "reason: message". attrs record the
    sweep (sweep_kind, swept_dims, grid, the base material as param_<name>; a swept parameter is a
    coordinate instead) and the counts (n_points, n_failed, computed_points, reused_points,
    reused_failures).

    Examples
    --------
    >>> import ektdae
    >>> sw = ektdae.sweep({"R": [5.0, 6.0]}, kind="solve", p=2.0, jobs=1, progress=False)
    >>> sw["Q"].dims, int(sw.attrs["n_failed"])
    (('R',), 0)
    """
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r} must be 'solve' or 'trace'")
    params = params or Params()
    if not isinstance(params, Params):
        raise ValueError(f"params must be an ektdae.Params, got {type(params).__name__}")
    g = _normalize_grid(grid)
    kwargs = _point_kwargs(g, kind, Q, p, branch, trace_kwargs, solve_kwargs)
    kwargs_json = _jsonable(kwargs)
    jobs = _checked_jobs(jobs, resume, retry_failed)
    specs = _valid_specs(g, kind, params, Q, p, branch, kwargs_json)
    run = dict(workers=jobs, scheduler=scheduler, resume=resume, retry_failed=retry_failed, progress=progress)
    outcomes, where = _run_points(specs, kind, store, run)
    ds = assembled(g, kind, specs, outcomes)
    attrs = _sweep_attrs(g, kind, params, Q, p, branch, kwargs_json)
    unique = {s["key"]: outcomes[s["key"]] for s in specs}
    ds.attrs = clean_attrs(attrs | _counts(unique.values(), len(specs), int(ds["failed"].sum())) | where)
    return ds


def _checked_jobs(jobs: int | None, resume: bool, retry_failed: bool) -> int:
    """The number of local processes (default os.cpu_count()), after checking it and retry_failed."""
    if jobs is None:
        jobs = os.cpu_count() or 1
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs = {jobs!r} must be a positive integer")
    if retry_failed and not resume:
        raise ValueError("retry_failed re-runs the failed points of an earlier sweep: it needs resume")
    return jobs


def _run_points(
    specs: list[dict[str, Any]], kind: str, store: str | os.PathLike | None, run: dict[str, Any]
) -> tuple[dict[str, Outcome], dict[str, Any]]:
    """Every point's outcome (`runner.run` with run's workers, scheduler, resume, retry_failed and
    progress) in store, a temporary directory removed at the end where None; and where and how long it ran."""
    temp = store is None
    path = Path(tempfile.mkdtemp(prefix="ektdae-sweep-")) if temp else Path(store)
    t0 = time.perf_counter()
    try:
        outcomes = run_jobs([_job(s) for s in specs], path, desc=f"sweep of {kind}", **run)
    finally:
        if temp:
            shutil.rmtree(path, ignore_errors=True)
    scheduler = run["scheduler"]
    where = {
        "store": "none (temporary)" if temp else str(path),
        "wall_time_s": time.perf_counter() - t0,
        "scheduler": "local processes" if scheduler is None else scheduler_name(scheduler),
    }
    return outcomes, where


def _point_kwargs(g, kind: str, Q, p, branch: str, trace_kwargs, solve_kwargs) -> dict[str, Any]:
    """The keywords every point's solve or trace takes, after checking what the sweep was given."""
    if "R" not in g:
        raise ValueError("the grid must include R (the half width of the chute)")
    for R in g["R"]:
        inputs.check_R(R)
    inputs.check_branch(branch)
    if kind == "solve":
        has_Q = "Q" in g or Q is not None
        has_p = "p" in g or p is not None
        if has_Q == has_p:
            raise ValueError("a solve sweep needs exactly one of Q or p (in the grid or as a keyword)")
        for name, value in (("Q", Q), ("p", p)):
            if value is not None:
                inputs.positive(name, value)
        for name in ("Q", "p"):
            for value in g.get(name, []):
                inputs.positive(name, value)
        if trace_kwargs:
            raise ValueError("trace_kwargs are for kind='trace'")
        kwargs = dict(solve_kwargs or {})
        allowed = _SOLVE_KW
    else:
        if "Q" in g or "p" in g or Q is not None or p is not None:
            raise ValueError("a trace sweep covers all Q and p: do not give Q or p (use trace_kwargs p_start)")
        if solve_kwargs:
            raise ValueError("solve_kwargs are for kind='solve'")
        kwargs = dict(trace_kwargs or {})
        kwargs.pop("progress", None)
        allowed = _TRACE_KW
    bad = set(kwargs) - set(allowed)
    if bad:
        which = "solve_kwargs" if kind == "solve" else "trace_kwargs"
        raise ValueError(f"unknown {which} {sorted(bad)}; allowed: {', '.join(allowed)}")
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    inputs.check_p_start(kwargs.get("p_start"))
    return kwargs


def _valid_specs(g, kind: str, params: Params, Q, p, branch: str, kwargs_json) -> list[dict[str, Any]]:
    """The points' specs; the whole grid is valid (its Params) before any point runs."""
    specs = _specs(g, kind, params, Q, p, branch, kwargs_json)
    for s in specs:
        try:
            Params(**s["params"])
        except ValueError as exc:
            at = ", ".join(f"{k}={value_text(v)}" for k, v in s["at"].items())
            raise ValueError(f"grid point {at}: {exc}") from None
    return specs


def _counts(unique: Iterable[Outcome], n_points: int, n_failed: int) -> dict[str, int]:
    """How many points were computed now and how many reused from the store."""
    outcomes = list(unique)
    reused_ok = sum(1 for o in outcomes if o.reused and o.ok)
    reused_failed = sum(1 for o in outcomes if o.reused and not o.ok)
    return {
        "n_points": n_points,
        "n_failed": n_failed,
        "computed_points": len(outcomes) - reused_ok - reused_failed,
        "reused_points": reused_ok,
        "reused_failures": reused_failed,
    }


def _sweep_attrs(g, kind: str, params: Params, Q, p, branch: str, kwargs_json) -> dict[str, Any]:
    """What a sweep records of itself: its kind, dims, grid, base material and the given Q, p, branch."""
    attrs = base_attrs(KIND_SWEEP)
    attrs["title"] = f"ektdae sweep of {kind}: extended kinetic theory of granular flow in a vertical chute"
    attrs.update(param_attrs(params))
    attrs.update(
        {
            "sweep_kind": kind,
            "swept_dims": json.dumps(list(g)),
            "grid": {k: list(v) for k, v in g.items()},
            "given_Q": Q if kind == "solve" and "Q" not in g else None,
            "given_p": p if kind == "solve" and "p" not in g else None,
            "branch": branch if kind == "solve" and ("Q" in g or Q is not None) else "n/a",
            "point_kwargs": kwargs_json,
        }
    )
    return attrs


def sweep_summary(ds: xr.Dataset) -> str:
    """A one-screen summary of a sweep Dataset: counts, failures with reasons, Q_max per trace."""
    a = ds.attrs
    dims = json.loads(a["swept_dims"]) if isinstance(a.get("swept_dims"), str) else list(a.get("swept_dims", []))
    kind = a.get("sweep_kind", "?")
    n = int(a.get("n_points", ds["failed"].size))
    nf = int(ds["failed"].sum())
    lines = [
        f"ektdae {a.get('ektdae_version', '?')} sweep of {kind} over "
        + " x ".join(f"{d} ({ds.sizes[d]})" for d in dims),
        f"  points: {n}, failed: {nf}, computed now: {a.get('computed_points', '?')}, "
        f"reused: {a.get('reused_points', 0)} (+{a.get('reused_failures', 0)} failed)",
    ]
    stacked = ds.stack(case=dims) if dims else ds.expand_dims(case=[0])
    for i in range(stacked.sizes["case"]):
        c = stacked.isel(case=i)
        at = ", ".join(f"{d}={value_text(c[d])}" for d in dims)
        if int(c["failed"]):
            lines.append(f"  {at}: FAILED: {str(c['failure_reason'].values)}")
        elif kind == "trace":
            fold = (
                f"Q_max = {float(c['Q_max']):.6g} at p = {float(c['p_fold']):.6g}"
                if math.isfinite(float(c["Q_max"]))
                else "fold not reached"
            )
            onset = (
                f"bed onset at p = {float(c['p_onset']):.6g}, Q = {float(c['Q_onset']):.6g}"
                if math.isfinite(float(c["p_onset"]))
                else "no bed onset"
            )
            lines.append(
                f"  {at}: {fold}, {onset}; {int(c['n_points'])} points (stopped: {str(c['stop_reason'].values)})"
            )
        else:
            pv, qv = float(c[solution_name("p", dims)]), float(c[solution_name("Q", dims)])
            lines.append(
                f"  {at}: p = {pv:.6g}, Q = {qv:.6g}, h2 = {float(c['h2']):.6g}, nu_bar = {float(c['nu_bar']):.6g}"
            )
    return "\n".join(lines)
