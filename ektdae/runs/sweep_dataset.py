"""The Dataset of a sweep: the outcomes of its points (`runner.Outcome`, one solve or trace each) combined
over the grid, the swept parameters as dimensions, with failed and failure_reason for the points that failed.

A solve sweep has the SCALARS of every solution over the swept dims (a swept Q or p is the coordinate, and
the solution's own value is then Q_solution / p_solution) and the profiles on a common grid of r = y/R; a
trace sweep has the trace's variables along `point`, NaN-padded (-1 for integers, '' for strings) to the
longest trace. `sweep.sweep` runs the points and adds the attrs.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
import xarray as xr

from ..results.dataset import (
    N_R,
    PROFILES,
    SCALARS,
    VARIABLES,
    annotate,
    common_r,
    profiles_on_r,
    without_solver_state,
)
from .store import Outcome

#: The 0-d results of a trace, present over the dims of every trace sweep (NaN where no trace converged).
TRACE_SPECIALS = ("Q_max", "p_fold", "p_onset", "Q_onset")


def solution_name(k: str, grid) -> str:
    return f"{k}_solution" if k in grid else k


def _combine_solve(grid, results: list[tuple[tuple[int, ...], Outcome]], shape) -> dict[str, Any]:
    r = common_r()
    dims = tuple(grid)
    data: dict[str, Any] = {}
    sc = {k: np.full(shape, np.nan) for k in SCALARS}
    has_bed = np.full(shape, -1, dtype=np.int8)
    resid = np.full(shape, np.nan)
    wall = np.full(shape, np.nan)
    prof = {k: np.full((*shape, N_R), np.nan) for k in PROFILES}
    region = np.full((*shape, N_R), "", dtype=object)
    for idx, res in results:
        if not res.ok:
            continue
        ds = res.ds
        for k in SCALARS:
            sc[k][idx] = float(ds[k])
        has_bed[idx] = int(ds["has_bed"])
        resid[idx] = float(ds.attrs.get("residual_max", np.nan))
        wall[idx] = float(ds.attrs.get("wall_time_s", np.nan))
        pr = profiles_on_r(ds, r)
        for k in PROFILES:
            prof[k][idx] = pr[k]
        region[idx] = pr["region"]
    for k in SCALARS:
        # a swept Q or p is a coordinate; the solution's own value (equal to it within the solver
        # tolerance) is kept as Q_solution / p_solution
        data[solution_name(k, grid)] = (dims, sc[k])
    data["has_bed"] = (dims, has_bed)
    data["residual_max"] = (dims, resid)
    data["wall_time_s"] = (dims, wall)
    for k in PROFILES:
        data[f"{k}_profile"] = ((*dims, "r"), prof[k])
    data["region_profile"] = ((*dims, "r"), region.astype(str))
    return {"data": data, "coords": {"r": r}}


def _combine_trace(grid, results: list[tuple[tuple[int, ...], Outcome]], shape) -> dict[str, Any]:
    dims = tuple(grid)
    oks = [(idx, without_solver_state(res.ds)) for idx, res in results if res.ok]  # per-point solver state: not swept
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


def combine(grid: dict[str, list[float]], kind: str, results: Iterable, shape: tuple[int, ...]) -> xr.Dataset:
    """One Dataset over the grid from the (index, Outcome) of every point."""
    results = list(results)
    parts = _combine_solve(grid, results, shape) if kind == "solve" else _combine_trace(grid, results, shape)
    coords = {k: (k, np.asarray(v, dtype=str if k == "model" else float)) for k, v in grid.items()}
    coords.update(parts["coords"])
    return xr.Dataset(parts["data"], coords=coords)


def _failures(results, shape) -> tuple[np.ndarray, np.ndarray]:
    """failed (1/0) and failure_reason ("reason: message") over the grid."""
    failed = np.zeros(shape, dtype=np.int8)
    reason = np.full(shape, "", dtype=object)
    for idx, res in results:
        if not res.ok:
            failed[idx] = 1
            reason[idx] = f"{res.reason}: {res.message}"
    return failed, reason


def _annotate_sweep(ds: xr.Dataset, kind: str, dims: tuple[str, ...]) -> xr.Dataset:
    """Units and long names from the one schema; a given (swept) Q or p of a solve sweep says so."""
    for k in ("Q", "p"):
        if kind == "solve" and k in ds.coords:
            units, long_name = VARIABLES[k]
            ds[k].attrs.update(units=units, long_name=f"given {long_name} (swept)")
    return annotate(ds, swept=dims)


def assembled(g, kind: str, specs: list[dict[str, Any]], outcomes: dict[str, Outcome]) -> xr.Dataset:
    """The points' outcomes as one Dataset over the grid, with failed and failure_reason."""
    shape = tuple(len(v) for v in g.values())
    results = []
    for i, s in enumerate(specs):
        idx = np.unravel_index(i, shape) if shape else ()
        results.append((tuple(int(x) for x in idx), outcomes[s["key"]]))
    ds = combine(g, kind, results, shape)
    dims = tuple(g)
    failed, reason = _failures(results, shape)
    ds["failed"] = (dims, failed)
    ds["failure_reason"] = (dims, reason.astype(str))
    return _annotate_sweep(ds, kind, dims)
