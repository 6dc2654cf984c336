"""Absolute or convective instability of every point of a family, in one process (docs/stability.md, "Open flows").

`absolute_along(trace)` runs the points in their order along the family: the first with the full search of
`ektdae.absolute_instability`, each next one continued from the one before (`along.analyse_along`: its
saddles, pinching test and contour check, the full search where they fail). One point's variables are those of
the one-solution call, on a dimension `point`, with how each was found (`continued`, `search_note`,
`edges_continued`, `edges_note`). `ektdae.absolute_instability` of a trace runs contiguous runs of points
as jobs of the runner (`ektdae.runs.stability_runs`), each through this function.
"""

from __future__ import annotations

import hashlib
import math
import time

import numpy as np
import xarray as xr

from ..results.dataset import KIND_ABSOLUTE, KIND_TRACE, base_attrs, clean_attrs, param_attrs
from .absolute import MAX_STEP, SCALE, START_MODES, UNITS, _annotate, _fine_check, _pencils, _variables, _wavenumbers
from .along import analyse_along
from .api import DISCRETISATION, _parities, _resolution
from .base import base_state
from .open_flow import NEUTRAL, PINCH_MARGIN
from .spectrum import one_blas_thread
from .steady import steady_points

FAMILY_UNITS = {
    "continued": ("1", "1 if the pinch point was continued from the previous point (and certified), 0 searched"),
    "search_note": ("1", "why the full saddle search ran at this point (empty where continued)"),
    "edges_continued": ("1", "1 if the edges were continued from the previous point, 0 walked from the maxima"),
    "edges_note": ("1", "why the edges were walked from the temporal maxima (empty where continued)"),
    "edge_failures": ("1", "the edge searches that failed at this point"),
    "n_saddles": ("1", "number of saddles found at this point (the first entries of the saddle dimension)"),
    "wall_time_s": ("s", "wall time of the point's analysis"),
    "phases_s": ("1", "wall time of each step of the point's analysis (s)"),
    "degrees": ("1", "Chebyshev degree of each piece of the point's base state"),
    "has_bed": ("1", "1 if the point has an erodible bed"),
}
#: What a point variable holds where it was not computed: (NaN, "" or -1 by its kind).
_FILL = {"c": complex(math.nan, math.nan), "f": math.nan, "U": "", "i": -1}
#: The trace's scalars kept beside the per-point results (the fold and the bed onset).
TRACE_SCALARS = ("Q_max", "p_fold", "p_onset", "Q_onset")


def trace_digest(trace: xr.Dataset) -> str:
    """A fingerprint of a trace's points (their shooting unknowns and p): a stored result of other points is
    never reused as this one's."""
    h = hashlib.sha1(np.ascontiguousarray(trace["shooting_unknowns"].values, dtype=float).tobytes())
    h.update(np.ascontiguousarray(trace["p"].values, dtype=float).tobytes())
    return h.hexdigest()[:16]


def _point_row(steady, n: int, parities, ks: np.ndarray, check: bool, log, previous, with_edges: bool):
    """One point: the analysis continued from `previous` (an OpenFlow, or None), its variables and the flow."""
    with one_blas_thread():
        t0 = time.perf_counter()
        base = base_state(steady, n)
        step = analyse_along(_pencils(base, parities), ks, SCALE, previous, count=START_MODES, max_step=MAX_STEP,
                             log=log, with_edges=with_edges)  # fmt: skip
        extra = {"degrees": "/".join(str(rb.grid.n) for rb in base.regions), "pieces": len(base.regions)}
        if check and step.flow.relevant is not None:
            extra["sigma0_fine"] = _fine_check(steady, n, base, step.flow)
        seconds = time.perf_counter() - t0
    of = step.flow
    row = {name: v for name, v in _variables(of, extra).items() if not set(v[0]) & {"maximum", "ray"}}
    if "sigma0_fine" not in row and check:
        row.update({"sigma0_fine": ((), _FILL["c"]), "resolution_difference": ((), math.nan),
                    "converged": ((), np.int8(-1))})  # fmt: skip
    row.update({
        "continued": ((), np.int8(step.continued)), "search_note": ((), step.note),
        "edges_continued": ((), np.int8(step.edges_continued)), "edges_note": ((), step.edges_note),
        "edge_failures": ((), of.edges.failure), "n_saddles": ((), np.int32(len(row["saddle_k0"][1]))),
        "wall_time_s": ((), seconds), "degrees": ((), extra["degrees"]),
        "phases_s": ((), "; ".join(f"{a} {b:.3g}" for a, b in of.phases.items())),
    })  # fmt: skip
    return row, of


def _padded(rows: list[dict], dim: str) -> dict:
    """The rows stacked on `point`; arrays on `dim` (the saddles, whose number differs) padded to the longest."""
    width = max((len(v[1]) for r in rows for v in r.values() if v[0] == (dim,)), default=0)
    out = {}
    for name, (dims, first) in rows[0].items():
        vals = []
        for r in rows:
            v = np.asarray(r[name][1])
            if dims == (dim,):
                kind = v.dtype.kind if v.size else np.asarray(first).dtype.kind
                pad = np.full(width - len(v), _FILL.get(kind, math.nan), dtype=v.dtype if v.size else None)
                v = np.concatenate([v, pad]) if v.size else pad
            vals.append(v)
        common = np.result_type(*[v.dtype for v in vals]) if vals[0].dtype.kind != "U" else str
        out[name] = (("point", *dims), np.array(vals, dtype=common))
    return out


def pad_saddles(ds: xr.Dataset, width: int) -> xr.Dataset:
    """A family's result with its saddle dimension padded to `width` (NaN, "" or -1 by the variable's kind)."""
    if ds.sizes.get("saddle", 0) >= width:
        return ds
    fill = {name: _FILL.get(ds[name].dtype.kind, math.nan) for name in ds.data_vars if "saddle" in ds[name].dims}
    out = ds.reindex(saddle=np.arange(width), fill_value=fill)
    for name in fill:  # reindex may widen a string or integer type: back to the stored one
        out[name] = out[name].astype(ds[name].dtype) if ds[name].dtype.kind != "U" else out[name].astype(str)
    return out


def absolute_along(
    trace: xr.Dataset,
    n: int | None = None,
    parity: str = "both",
    *,
    k=None,
    check: bool = True,
    edges: bool = True,
    log=None,
) -> xr.Dataset:
    """The open-flow analysis of every point of a trace, continued from point to point (module doc).

    The arguments are those of `ektdae.absolute_instability`; edges=False leaves the packet's edges out (NaN:
    the class needs the pinch point and the temporal growth only). Returns its variables on (point, ...), with the
    points' p, Q, nu_bar, h2, branch and has_bed, the trace's fold and bed onset, and how each point was found.
    """
    if not isinstance(trace, xr.Dataset) or trace.attrs.get("ektdae_kind") != KIND_TRACE:
        kind = trace.attrs.get("ektdae_kind") if isinstance(trace, xr.Dataset) else type(trace).__name__
        raise ValueError(f"trace must be a family of ektdae.trace (got {kind!r})")
    n, parities, ks = _resolution(n), _parities(parity), _wavenumbers(k)
    steadies = steady_points(trace)
    if not steadies:
        raise ValueError("trace holds no points")
    say = log or (lambda line: None)
    t0 = time.perf_counter()
    rows, previous = [], None
    for i, steady in enumerate(steadies):
        row, previous = _point_row(steady, n, parities, ks, check, lambda line, i=i: say(f"point {i}: {line}"),
                                   previous, edges)  # fmt: skip
        rows.append(row)
    out = xr.Dataset(_padded(rows, "saddle"))
    out = out.assign_coords(point=np.arange(len(steadies)), saddle=np.arange(out.sizes.get("saddle", 0)),
                            side=np.arange(2))  # fmt: skip
    for name in ("p", "Q", "nu_bar", "h2"):
        out[name] = ("point", np.array([getattr(s, name) for s in steadies]))
    out["branch"] = ("point", np.array([s.branch for s in steadies]))
    out["has_bed"] = ("point", np.array([int(s.has_bed) for s in steadies], dtype=np.int8))
    for name in TRACE_SCALARS:
        if name in trace:
            out[name] = ((), float(trace[name]))
    attrs = base_attrs(KIND_ABSOLUTE)
    attrs.update(param_attrs(steadies[0].params))
    attrs.update({"base_kind": KIND_TRACE, "R": steadies[0].R, "n": n,
                  "n_fine": int(math.ceil(1.5 * n)) if check else 0, "parities": ",".join(parities),
                  "discretisation": DISCRETISATION, "k_scan": f"{len(ks)} real k from {ks[0]:g} to {ks[-1]:g}",
                  "neutral_growth": NEUTRAL, "pinch_margin": PINCH_MARGIN, "wall_time_s": time.perf_counter() - t0,
                  "trace_digest": trace_digest(trace), "edges": int(edges)})  # fmt: skip
    out.attrs = clean_attrs(attrs)
    for name, (u, ln) in FAMILY_UNITS.items():
        if name in out:
            out[name].attrs.update(units=u, long_name=ln)
    return _annotate(out)


__all__ = ["UNITS", "absolute_along", "pad_saddles", "trace_digest"]
