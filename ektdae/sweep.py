"""`ektdae.sweep`: solves or traces over a grid of parameters, resumable, on local processes or Dask.

Every point of the outer product of the grid is one `ektdae.solve` (kind "solve") or one
`ektdae.trace` (kind "trace"). Each finished point is written to the store directory as soon as it
completes: one netCDF file per converged point, one JSON record per failed point, both named from a
stable hash of everything that defines the point and both written atomically (temporary file, then
os.replace). An interrupted sweep therefore resumes (resume=True) without recomputing or losing any
finished point. The points are then combined into one Dataset with the swept parameters as dimensions.

The results travel back from the workers to this process, which writes the store: a Dask cluster
needs no file system shared with its workers.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .dataset import KIND_SWEEP, SCALARS, VARIABLES, annotate, base_attrs, clean_attrs, open_dataset
from .params import Params

#: Grid keys: the chute (R), the given flow rate or wall pressure (Q, p) and every Params field.
PARAM_KEYS = tuple(f.name for f in fields(Params))
GRID_KEYS = ("R", "Q", "p", *PARAM_KEYS)
KINDS = ("solve", "trace")
N_R = 101  # common grid of y/R for the profiles of a solve sweep
PROFILES = ("nu", "s", "u", "w", "q", "I")
TRACE_SPECIALS = ("Q_max", "p_fold", "p_onset", "Q_onset")
_TRACE_KW = ("p_start", "Q_end_fraction", "step", "max_points", "segments", "tol")
_SOLVE_KW = ("segments", "tol")
_STORE_VERSION = 1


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
        changes = {k: v for k, v in at.items() if k in PARAM_KEYS}
        if "mu" in changes and "nu_c" not in changes:
            pd["nu_c"] = None  # nu_c follows mu (as Params.replace does)
        pd.update(changes)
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


def _run_point(spec: dict[str, Any]) -> dict[str, Any]:
    """Worker: run one point. Returns {"key", "ok", "ds"} or {"key", "ok": False, "reason", "message"}.

    Top level and with picklable arguments and results, for process pools (spawn) and Dask workers.
    """
    from .errors import SolveError
    from .tolerances import Tolerances

    t0 = time.perf_counter()
    kw = dict(spec["kwargs"])
    if isinstance(kw.get("tol"), dict):
        kw["tol"] = Tolerances(**kw["tol"])
    if kw.get("segments") is not None:
        kw["segments"] = tuple(int(x) for x in kw["segments"])
    out: dict[str, Any] = {"key": spec["key"]}
    try:
        params = Params(**spec["params"])
        if spec["kind"] == "solve":
            from .solver import solve

            ds = solve(spec["R"], Q=spec["Q"], p=spec["p"], params=params, branch=spec["branch"] or "high", **kw)
        else:
            from .families import trace

            ds = trace(spec["R"], params, progress=False, **kw)
        out.update(ok=True, ds=ds)
    except SolveError as exc:
        out.update(ok=False, reason=exc.reason, message=str(exc))
    except ValueError as exc:
        out.update(ok=False, reason="invalid_input", message=str(exc))
    except (KeyboardInterrupt, MemoryError):
        raise
    except Exception as exc:  # a bug or a numerical breakdown: record it, do not lose the sweep
        out.update(ok=False, reason="error", message=f"{type(exc).__name__}: {exc}")
    out["wall_time_s"] = time.perf_counter() - t0
    return out


# --- the store ------------------------------------------------------------------------------------


class _Store:
    """One netCDF per converged point and one JSON per failed point, written atomically."""

    def __init__(self, path: Path):
        self.path = path

    def nc(self, key: str) -> Path:
        return self.path / f"{key}.nc"

    def failed(self, key: str) -> Path:
        return self.path / f"{key}.failed.json"

    def _atomic(self, final: Path, write) -> None:
        tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
        try:
            write(tmp)
            os.replace(tmp, final)
        finally:
            if tmp.exists():
                tmp.unlink()

    def write(self, spec: dict[str, Any], res: dict[str, Any]) -> None:
        key = spec["key"]
        if res["ok"]:
            ds = res["ds"]
            ds.attrs["sweep_point_key"] = key
            ds.attrs["sweep_point"] = json.dumps(_jsonable(spec["at"]))
            self._atomic(self.nc(key), ds.to_netcdf)
            if self.failed(key).exists():  # a retried failure that now converged
                self.failed(key).unlink()
        else:
            record = {
                "store_version": _STORE_VERSION,
                "key": key,
                "point": _jsonable(spec["at"]),
                "spec": _jsonable({k: v for k, v in spec.items() if k not in ("key", "at")}),
                "reason": res["reason"],
                "message": res["message"],
                "wall_time_s": res.get("wall_time_s", math.nan),
            }

            def dump(tmp: Path) -> None:
                tmp.write_text(json.dumps(record, indent=1))

            self._atomic(self.failed(key), dump)

    def finished(self, key: str, retry_failed: bool) -> str | None:
        """Status of a point in the store: "ok", "failed" or None (still to compute)."""
        if self.nc(key).exists():
            return "ok"
        if self.failed(key).exists() and not retry_failed:
            return "failed"
        return None

    def load(self, key: str) -> dict[str, Any]:
        if self.nc(key).exists():
            return {"ok": True, "ds": open_dataset(self.nc(key))}
        rec = json.loads(self.failed(key).read_text())
        return {"ok": False, "reason": rec["reason"], "message": rec["message"]}

    def is_empty(self) -> bool:
        return not any(self.path.iterdir())


# --- progress -------------------------------------------------------------------------------------


def _describe(at: dict[str, float]) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in at.items())


class _Progress:
    def __init__(self, total: int, todo: int, enabled: bool, width: int = 24):
        self.total, self.todo, self.enabled, self.width = total, todo, enabled, width
        self.done = 0
        self.failed = 0
        self.t0 = time.perf_counter()

    def note(self, msg: str) -> None:
        if self.enabled:
            print(msg, file=sys.stderr, flush=True)

    def step(self, spec: dict[str, Any], res: dict[str, Any]) -> None:
        self.done += 1
        self.failed += not res["ok"]
        if not self.enabled:
            return
        n = self.width * self.done // max(self.todo, 1)
        bar = "#" * n + "." * (self.width - n)
        if res["ok"]:
            ds = res["ds"]
            if "Q_max" in ds:
                what = f"{ds.sizes['point']} points, Q_max = {float(ds['Q_max']):.6g}"
            else:
                what = f"Q = {float(ds['Q']):.6g}"
        else:
            what = f"FAILED ({res['reason']})"
        el = time.perf_counter() - self.t0
        print(
            f"[{bar}] {self.done}/{self.todo} ({self.failed} failed, {el:.0f} s) {_describe(spec['at'])}: {what} "
            f"[{res.get('wall_time_s', math.nan):.1f} s]",
            file=sys.stderr,
            flush=True,
        )


# --- running --------------------------------------------------------------------------------------


def _run_inline(todo, on_done) -> None:
    for spec in todo:
        on_done(spec, _run_point(spec))


def _run_pool(todo, jobs: int, on_done) -> None:
    import multiprocessing

    ex = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))
    try:
        pending = {ex.submit(_run_point, spec): spec for spec in todo}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                spec = pending.pop(fut)
                on_done(spec, fut.result())
    except BaseException:
        # stop the running points too (their results would be lost anyway); shutdown() forgets the
        # processes, so take them first
        procs = list((getattr(ex, "_processes", None) or {}).values())
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        ex.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.join(timeout=10)
        raise
    ex.shutdown(wait=True)


def _scheduler_name(scheduler: Any) -> str:
    if isinstance(scheduler, str):
        return scheduler
    try:
        return str(scheduler.scheduler.address)
    except AttributeError:
        return repr(scheduler)


def _run_dask(todo, scheduler, on_done) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - depends on the installed extras
        raise ValueError("a Dask scheduler needs dask.distributed: pip install 'ektdae[dask]'") from exc
    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    futures = []
    try:
        by_key = {}
        for spec in todo:
            fut = client.submit(_run_point, spec, key=f"ektdae-{spec['key']}", pure=False)
            by_key[fut.key] = spec
            futures.append(fut)
        for fut in as_completed(futures):
            on_done(by_key[fut.key], fut.result())
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        if own:
            client.close()


# --- combining ------------------------------------------------------------------------------------


def _profiles_on_r(ds: xr.Dataset, r: np.ndarray) -> dict[str, np.ndarray]:
    rr = ds["r"].values
    out = {k: np.interp(r, rr, ds[k].values) for k in PROFILES}
    bed_r = float(ds["h2"]) / float(ds.attrs["R"])
    out["region"] = np.where(r <= bed_r, "bed", "collisional") if int(ds["has_bed"]) else np.full(len(r), "collisional")
    return out


def _solution_name(k: str, grid) -> str:
    return f"{k}_solution" if k in grid else k


def _combine_solve(grid, results, shape) -> dict[str, Any]:
    r = np.linspace(0.0, 1.0, N_R)
    dims = tuple(grid)
    data: dict[str, Any] = {}
    sc = {k: np.full(shape, np.nan) for k in SCALARS}
    has_bed = np.full(shape, -1, dtype=np.int8)
    resid = np.full(shape, np.nan)
    wall = np.full(shape, np.nan)
    prof = {k: np.full((*shape, N_R), np.nan) for k in PROFILES}
    region = np.full((*shape, N_R), "", dtype=object)
    for idx, res in results:
        if not res["ok"]:
            continue
        ds = res["ds"]
        for k in SCALARS:
            sc[k][idx] = float(ds[k])
        has_bed[idx] = int(ds["has_bed"])
        resid[idx] = float(ds.attrs.get("residual_max", np.nan))
        wall[idx] = float(ds.attrs.get("wall_time_s", np.nan))
        pr = _profiles_on_r(ds, r)
        for k in PROFILES:
            prof[k][idx] = pr[k]
        region[idx] = pr["region"]
    for k in SCALARS:
        # a swept Q or p is a coordinate; the solution's own value (equal to it within the solver
        # tolerance) is kept as Q_solution / p_solution
        data[_solution_name(k, grid)] = (dims, sc[k])
    data["has_bed"] = (dims, has_bed)
    data["residual_max"] = (dims, resid)
    data["wall_time_s"] = (dims, wall)
    for k in PROFILES:
        data[f"{k}_profile"] = ((*dims, "r"), prof[k])
    data["region_profile"] = ((*dims, "r"), region.astype(str))
    return {"data": data, "coords": {"r": r}}


def _combine_trace(grid, results, shape) -> dict[str, Any]:
    dims = tuple(grid)
    oks = [(idx, res["ds"]) for idx, res in results if res["ok"]]
    n_max = max((ds.sizes["point"] for _, ds in oks), default=0)
    data: dict[str, Any] = {}
    templates: dict[str, xr.DataArray] = {}
    r = None
    for _, ds in oks:
        if r is None and "r" in ds.coords:
            r = ds["r"].values
        for name, da in ds.data_vars.items():
            templates.setdefault(name, da)
    arrays: dict[str, np.ndarray] = {}
    for name, da in templates.items():
        extra = tuple(n_max if d == "point" else da.sizes[d] for d in da.dims)
        kind = da.dtype.kind
        if kind in "OUS":
            arrays[name] = np.full((*shape, *extra), "", dtype=object)
        elif kind in "iub":
            arrays[name] = np.full((*shape, *extra), -1, dtype=np.int8 if da.dtype.itemsize == 1 else np.int64)
        else:
            arrays[name] = np.full((*shape, *extra), np.nan)
    n_points = np.zeros(shape, dtype=np.int64)
    stop = np.full(shape, "", dtype=object)
    wall = np.full(shape, np.nan)
    corrections = np.full(shape, -1, dtype=np.int64)
    for idx, ds in oks:
        n = ds.sizes["point"]
        n_points[idx] = n
        stop[idx] = str(ds.attrs.get("stop_reason", ""))
        wall[idx] = float(ds.attrs.get("wall_time_s", np.nan))
        corrections[idx] = int(ds.attrs.get("corrections", -1))
        for name, da in ds.data_vars.items():
            if name not in arrays:
                continue
            target = arrays[name][idx]
            vals = da.values.astype(str) if da.dtype.kind in "OUS" else da.values
            if "point" in da.dims:
                sl = tuple(slice(0, n) if d == "point" else slice(None) for d in da.dims)
                target[sl] = vals
            else:
                arrays[name][idx] = vals
    for name, da in templates.items():
        arr = arrays[name]
        if arr.dtype == object:
            arr = arr.astype(str)
        data[name] = ((*dims, *da.dims), arr, dict(da.attrs))
    for name in TRACE_SPECIALS:  # always present, NaN when no trace converged
        if name not in data:
            data[name] = (dims, np.full(shape, np.nan))
    data["n_points"] = (dims, n_points)
    data["stop_reason"] = (dims, stop.astype(str))
    data["wall_time_s"] = (dims, wall)
    data["corrections"] = (dims, corrections)
    coords: dict[str, Any] = {"point": np.arange(n_max)}
    if r is not None:
        coords["r"] = r
    return {"data": data, "coords": coords}


_OWN_UNITS = {
    "failed": ("1", "1 if the point failed (no solution), 0 if it converged"),
    "failure_reason": ("1", "why the point failed: reason code and message ('' if it converged)"),
    "residual_max": ("1", "max scaled shooting residual of the converged solution"),
    "wall_time_s": ("s", "wall time of the solve or trace"),
    "n_points": ("1", "number of points of the trace (0 if it failed)"),
    "stop_reason": ("1", "why the trace stopped ('' if it failed)"),
    "corrections": ("1", "number of Newton corrections of the trace (-1 if it failed)"),
    "point": ("1", "index of the point along the family (NaN-padded to the longest trace)"),
}


def _annotate_sweep(ds: xr.Dataset, kind: str) -> xr.Dataset:
    for k in (*SCALARS, *TRACE_SPECIALS):
        if k in ds and k in VARIABLES and kind == "trace" and "point" in ds[k].dims:
            ds[k].attrs.setdefault("units", VARIABLES[k][0])
            ds[k].attrs.setdefault("long_name", VARIABLES[k][1] + " along the family")
    for k in PROFILES:
        name = f"{k}_profile"
        if name in ds:
            u, ln = VARIABLES[k]
            ds[name].attrs.setdefault("units", u)
            ds[name].attrs.setdefault("long_name", f"{ln} on the common y/R grid")
    if "region_profile" in ds:
        ds["region_profile"].attrs.setdefault("units", "1")
        ds["region_profile"].attrs.setdefault("long_name", "flow region on the common y/R grid ('' if failed)")
    if "has_bed" in ds:
        ds["has_bed"].attrs.update(
            units="1", long_name="whether the solution has an erodible bed (1 yes, 0 no, -1 no solution)"
        )
    for k in ("Q", "p"):
        if f"{k}_solution" in ds:
            u, ln = VARIABLES[k]
            ds[f"{k}_solution"].attrs.update(
                units=u, long_name=f"{ln} of the solution (the swept {k} to the tolerance)"
            )
    for k, (u, ln) in _OWN_UNITS.items():
        if k in ds.variables:
            ds[k].attrs.update(units=u, long_name=ln)
    for k in PARAM_KEYS:
        if k in ds.coords:
            ds[k].attrs.update(units=_PARAM_UNITS[k][0], long_name=_PARAM_UNITS[k][1] + " (swept)")
    for k in ("R", "Q", "p"):
        if k in ds.coords:
            u, ln = _PARAM_UNITS[k]
            if kind == "solve" and k in ("Q", "p"):
                ln = f"given {ln}"
            ds[k].attrs.update(units=u, long_name=ln + " (swept)")
    annotate(ds)
    return ds


_PARAM_UNITS = {
    "R": ("d", "half width of the chute"),
    "Q": ("(g d)^(1/2) d", "total volume flow rate over the half width"),
    "p": ("rho_s g d", "wall pressure"),
    "e_n": ("1", "normal coefficient of restitution"),
    "mu": ("1", "coefficient of sliding friction"),
    "k_n": ("1", "dimensionless contact stiffness"),
    "theta": ("rad", "wall bumpiness"),
    "nu_c": ("1", "critical volume fraction"),
    "eps_i": ("1", "interface offset at the bed surface"),
}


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
    resume it must be new or empty; with resume the points already in it are reused, not recomputed
    (also the failed ones, unless retry_failed). On KeyboardInterrupt the finished points stay in the
    store and the interrupt is re-raised after the workers are stopped.

    A solve sweep has the SCALARS of every solution over the swept dims (a swept Q or p is the
    coordinate, and the solution's own value is then Q_solution / p_solution) and the profiles
    nu, s, u, w, q, I and region on a common grid of r = y/R (nu_profile, ...). A trace sweep has the
    trace's variables along `point`, NaN-padded (-1 for integers, '' for strings) to the longest trace,
    and Q_max, p_fold, p_onset, Q_onset, n_points, stop_reason over the swept dims.

    Points that fail are kept: failed = 1 and failure_reason = "reason: message". attrs record the
    sweep (sweep_kind, swept_dims, base params) and the counts (n_points, n_failed, computed_points,
    reused_points, reused_failures).
    """
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r} must be 'solve' or 'trace'")
    params = params or Params()
    if not isinstance(params, Params):
        raise ValueError(f"params must be an ektdae.Params, got {type(params).__name__}")
    g = _normalize_grid(grid)
    if "R" not in g:
        raise ValueError("the grid must include R (the half width of the chute)")
    if branch not in ("high", "low"):
        raise ValueError(f"branch = {branch!r} must be 'high' or 'low'")
    if kind == "solve":
        has_Q = "Q" in g or Q is not None
        has_p = "p" in g or p is not None
        if has_Q == has_p:
            raise ValueError("a solve sweep needs exactly one of Q or p (in the grid or as a keyword)")
        if trace_kwargs:
            raise ValueError("trace_kwargs are for kind='trace'")
        kwargs = dict(solve_kwargs or {})
        bad = set(kwargs) - set(_SOLVE_KW)
        if bad:
            raise ValueError(f"unknown solve_kwargs {sorted(bad)}; allowed: {', '.join(_SOLVE_KW)}")
    else:
        if "Q" in g or "p" in g or Q is not None or p is not None:
            raise ValueError("a trace sweep covers all Q and p: do not give Q or p (use trace_kwargs p_start)")
        if solve_kwargs:
            raise ValueError("solve_kwargs are for kind='solve'")
        kwargs = dict(trace_kwargs or {})
        kwargs.pop("progress", None)
        bad = set(kwargs) - set(_TRACE_KW)
        if bad:
            raise ValueError(f"unknown trace_kwargs {sorted(bad)}; allowed: {', '.join(_TRACE_KW)}")
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    kwargs_json = _jsonable(kwargs)
    if jobs is None:
        jobs = os.cpu_count() or 1
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs = {jobs!r} must be a positive integer")

    temp = store is None
    path = Path(tempfile.mkdtemp(prefix="ektdae-sweep-")) if temp else Path(store)
    if path.exists() and not path.is_dir():
        raise ValueError(f"store {path} exists and is not a directory")
    path.mkdir(parents=True, exist_ok=True)
    st = _Store(path)
    if not resume and not st.is_empty():
        raise ValueError(
            f"store {path} already holds results of an earlier sweep: resume it (--resume / resume=True) "
            "or remove the directory"
        )
    try:
        specs = _specs(g, kind, params, Q, p, branch, kwargs_json)
        shape = tuple(len(v) for v in g.values())
        status = {s["key"]: st.finished(s["key"], retry_failed) for s in specs}
        seen: set[str] = set()
        todo = []
        for s in specs:
            if status[s["key"]] is None and s["key"] not in seen:
                todo.append(s)
                seen.add(s["key"])
        reused_ok = sum(1 for v in status.values() if v == "ok")
        reused_failed = sum(1 for v in status.values() if v == "failed")
        prog = _Progress(len(specs), len(todo), progress)
        if reused_ok or reused_failed:
            prog.note(f"sweep: reusing {reused_ok} finished and {reused_failed} failed points from {path}")
        if scheduler is not None:
            where = f"the Dask scheduler {_scheduler_name(scheduler)}"
        else:
            where = f"{min(jobs, max(len(todo), 1))} local process(es)"
        prog.note(f"sweep: {len(todo)} of {len(specs)} {kind} point(s) to compute on {where}")

        def on_done(spec, res):
            st.write(spec, res)  # on disk before anything else
            prog.step(spec, res)

        t0 = time.perf_counter()
        if todo:
            if scheduler is not None:
                _run_dask(todo, scheduler, on_done)
            elif jobs == 1 or len(todo) == 1:
                _run_inline(todo, on_done)
            else:
                _run_pool(todo, min(jobs, len(todo)), on_done)
        wall = time.perf_counter() - t0

        results = []
        for i, s in enumerate(specs):
            idx = np.unravel_index(i, shape) if shape else ()
            results.append((tuple(int(x) for x in idx), st.load(s["key"])))
        ds = _combine(g, kind, results, shape)
    finally:
        if temp:
            shutil.rmtree(path, ignore_errors=True)

    failed = np.zeros(shape, dtype=np.int8)
    reason = np.full(shape, "", dtype=object)
    for idx, res in results:
        if not res["ok"]:
            failed[idx] = 1
            reason[idx] = f"{res['reason']}: {res['message']}"
    dims = tuple(g)
    ds["failed"] = (dims, failed)
    ds["failure_reason"] = (dims, reason.astype(str))
    _annotate_sweep(ds, kind)
    attrs = base_attrs(KIND_SWEEP)
    attrs["title"] = f"ektdae sweep of {kind}: extended kinetic theory of granular flow in a vertical chute"
    attrs.update({f"param_{k}": v for k, v in params.as_dict().items()})
    attrs.update(
        {
            "sweep_kind": kind,
            "swept_dims": list(dims),
            "grid": {k: list(v) for k, v in g.items()},
            "given_Q": Q if kind == "solve" and "Q" not in g else None,
            "given_p": p if kind == "solve" and "p" not in g else None,
            "branch": branch if kind == "solve" and ("Q" in g or Q is not None) else "n/a",
            "point_kwargs": kwargs_json,
            "n_points": len(specs),
            "n_failed": int(failed.sum()),
            "computed_points": len(todo),
            "reused_points": reused_ok,
            "reused_failures": reused_failed,
            "store": "none (temporary)" if temp else str(path),
            "wall_time_s": wall,
            "scheduler": "local processes" if scheduler is None else _scheduler_name(scheduler),
        }
    )
    ds.attrs = clean_attrs(attrs)
    ds.attrs["swept_dims"] = json.dumps(list(dims))
    ds.attrs["params"] = json.dumps(asdict(params))
    prog.note(f"sweep: done, {len(specs)} point(s), {int(failed.sum())} failed, {wall:.1f} s")
    return ds


def _combine(grid: dict[str, list[float]], kind: str, results: Iterable, shape: tuple[int, ...]) -> xr.Dataset:
    results = list(results)
    parts = _combine_solve(grid, results, shape) if kind == "solve" else _combine_trace(grid, results, shape)
    coords = {k: (k, np.asarray(v, dtype=float)) for k, v in grid.items()}
    coords.update(parts["coords"])
    return xr.Dataset(parts["data"], coords=coords)


def summary(ds: xr.Dataset) -> str:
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
        at = ", ".join(f"{d}={float(c[d]):g}" for d in dims)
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
            pv, qv = float(c[_solution_name("p", dims)]), float(c[_solution_name("Q", dims)])
            lines.append(
                f"  {at}: p = {pv:.6g}, Q = {qv:.6g}, h2 = {float(c['h2']):.6g}, nu_bar = {float(c['nu_bar']):.6g}"
            )
    return "\n".join(lines)
