"""The open-flow analysis along a family: each point's saddles continued from the previous point's, the full
search of `open_flow.analyse` only where that fails (docs/stability.md, "Open flows").

At each point, as `analyse`: the temporal scan (every eigenvalue on the real k). Then Newton on d sigma/dk = 0
(`saddle.find_saddle`) from each saddle the previous point kept, the relevant one and those below it (which
shape the contour), each started on the eigenvalue nearest the previous sigma0 among every eigenvalue at the
previous k0; the pinching test and the contour check are those of `analyse` (`pinch_point`, `contour_maximum`).
Where no continued saddle pinches, or the contour check does not hold on them, the point gets the full search
(`analyse` on the same scan). Both checks certify the result whichever way it was found: a pinching saddle that
is the highest point of a contour from the real axis's ends is the absolute growth rate.

The edges: each of the packet's two edge rays continued from the previous point's (`continue_edge`: Newton in
v on lambda(v) = 0 along its ray saddle; where lambda touched zero at the neutral mass mode, v = i sigma'(0) =
dQ/dM of the mode at k = 0). The full walk from the temporal maxima (`edges.edges`) where the maxima changed
(their number per parity), a continued edge failed, or a maximum's group velocity lies outside the continued
edges (a packet grows along its group velocity, so that ray lies inside it).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np

from .edges import NEUTRAL, Edges, _on_axis, _ray_saddle, edges, union
from .open_flow import OpenFlow, Scan, Start, analyse, contour_maximum, pinch_point, regime, search, temporal_scan
from .pencil import Pencil
from .saddle import BranchLost, Saddle, curvature, follow, ray_growth

#: Newton iterations in v of a continued edge.
EDGE_ITERATIONS = 30
#: A continued edge has converged where |lambda| is below this (relative to max(1, |sigma|): `_edge_root`'s).
EDGE_TOL = 1e-12
_FAILURES = (BranchLost, RuntimeError, np.linalg.LinAlgError)


@dataclass
class Step:
    """One point of a family: what the analysis found, and how."""

    flow: OpenFlow
    continued: bool  # the pinch point continued from the previous point (and certified), not searched for
    note: str  # why the full search ran ("" where continued)
    edges_continued: bool
    edges_note: str  # why the edges were walked from the maxima ("" where continued)


def _nearest_pair_start(pencil: Pencil, k: complex, sigma: complex) -> complex:
    """The eigenvalue at k nearest sigma, among every eigenvalue (the start of a continued branch)."""
    sig = pencil.eigenvalues(k)
    return complex(sig[int(np.argmin(np.abs(sig - sigma)))])


def continued_starts(pencils: dict[str, Pencil], previous: OpenFlow) -> list[Start]:
    """The previous point's relevant saddle and those below it, as starts on this point's pencils."""
    rel = previous.relevant
    keep = [rel] + [c for c in previous.candidates if c is not rel and c.saddle is not None
                    and c.saddle.sigma.real <= rel.saddle.sigma.real]  # fmt: skip
    out = []
    for c in keep:
        s = c.saddle
        sigma = _nearest_pair_start(pencils[c.start.label], s.k, s.sigma)
        origin = c.start.origin if c.start.origin.startswith("continued") else f"continued ({c.start.origin})"
        out.append(Start(c.start.label, s.k, sigma, 0, origin))
    return out


def continue_edge(pencil: Pencil, ray: Saddle, v: float, touch: bool, scale: float) -> tuple[float, Saddle, bool]:
    """An edge ray of the previous point continued: the speed v with lambda(v) = 0 and its ray saddle here."""
    if touch:  # the neutral mass mode at k = 0: lambda(v) = Re sigma(0) = 0 at d sigma/dk(0) = -i v
        pair = pencil.eigenpair(0.0, _nearest_pair_start(pencil, 0.0, 0.0))
        if abs(pair.sigma) > NEUTRAL:
            raise RuntimeError(f"no neutral mode at k = 0 (nearest sigma {pair.sigma:.3g})")
        return float((1j * pair.slope).real), Saddle(pair, curvature(pencil, pair, scale), 0), True
    pair = pencil.eigenpair(ray.k, _nearest_pair_start(pencil, ray.k, ray.sigma))
    on_axis = pencil.real and abs(ray.k.real) <= 1e-9 * max(abs(ray.k), scale)
    cur = _ray_saddle(pencil, pair, scale, v, landing=not on_axis)
    for _ in range(EDGE_ITERATIONS):
        lam, slope = ray_growth(cur, v), -cur.k.imag  # d lambda/dv = -Im k*
        if abs(lam) <= EDGE_TOL * max(1.0, abs(cur.sigma)):
            return v, cur, False
        if slope == 0:
            raise RuntimeError(f"d lambda/dv = 0 at v = {v:.6g}")
        step = 0.3 * max(abs(cur.k), scale) * abs(cur.curvature)  # no longer than a step of the walk
        dv = float(np.clip(-lam / slope, -step, step))
        if abs(dv) <= EDGE_TOL * max(1.0, abs(v)):  # lambda at its rounding: converged (as `_edge_root`)
            return v, cur, False
        try:
            guess = follow(pencil, cur.pair, cur.k - 1j * dv / cur.curvature)
        except BranchLost:
            guess = cur.pair
        cur = _ray_saddle(pencil, guess, scale, v + dv, landing=not _on_axis(pencil, cur, scale))
        v += dv
    raise RuntimeError(f"the continued edge did not converge in {EDGE_ITERATIONS} steps (v = {v:.6g})")


def _peak_counts(scan: Scan) -> Counter:
    return Counter(label for label, _ in scan.peaks)


def continued_edges(pencils: dict[str, Pencil], scan: Scan, previous: OpenFlow, scale: float) -> tuple[Edges, str]:
    """The packet's edges continued from the previous point's; ("" or why not: then the edges are NaN)."""
    prev = previous.edges
    before, now = _peak_counts(previous.scan), _peak_counts(scan)
    if before != now:
        return Edges(), f"the temporal maxima changed ({dict(before)} -> {dict(now)})"
    if prev.trailing_ray is None or prev.leading_ray is None:
        return Edges(), "no edges at the previous point"
    out = Edges(complete=prev.complete, failure=prev.failure)
    for name, (label, ray, touch), v in (("trailing", prev.trailing_ray, prev.trailing),
                                         ("leading", prev.leading_ray, prev.leading)):  # fmt: skip
        if label not in pencils:
            return Edges(), f"no pencil labelled {label!r} (the {name} edge's)"
        try:
            v_new, s, t = continue_edge(pencils[label], ray, v, touch, scale)
        except _FAILURES as exc:
            return Edges(), f"the {name} edge not continued: {exc}"
        setattr(out, name, v_new)
        setattr(out, f"{name}_ray", (label, s, t))
    if not out.trailing < out.leading:
        return Edges(), f"the continued edges cross ({out.trailing:.6g}, {out.leading:.6g})"
    for label, pair in scan.peaks:
        vg = -pair.slope.imag
        if not out.trailing < vg < out.leading:
            return Edges(), f"the group velocity {vg:.6g} of the {label} maximum at k = {pair.k.real:.4g} lies outside"
    return out, ""


def _timed(of: OpenFlow, t_scan: float) -> OpenFlow:
    """`analyse` given the scan: its phases with the scan's time, and the total with it."""
    of.phases["temporal scan"] = t_scan
    of.seconds = sum(of.phases.values())
    return of


def analyse_along(
    pencils: dict[str, Pencil],
    k_real: np.ndarray,
    scale: float,
    previous: OpenFlow | None,
    *,
    count: int = 3,
    max_step: float = math.inf,
    log=None,
    with_edges: bool = True,
) -> Step:
    """One point of a family (module doc); previous: the last point's analysis (None: the full search);
    with_edges: False leaves the edges out (as `analyse`)."""
    full = {"count": count, "max_step": max_step, "log": log, "with_edges": with_edges}
    say = log or (lambda line: None)
    t0 = time.perf_counter()
    scan = temporal_scan(pencils, k_real, count, scale)
    t_scan = time.perf_counter() - t0
    if previous is None or previous.relevant is None:
        why = "the first point" if previous is None else "no pinch point at the previous point"
        return Step(_timed(analyse(pencils, k_real, scale, scan=scan, **full), t_scan), False, why, False, why)
    say(f"temporal scan: largest growth rate {scan.growth_max:.6g} at k = {scan.k_max:.6g} ({scan.label_max})")
    found = search(pencils, continued_starts(pencils, previous), scale, max_step, say)
    relevant = pinch_point(pencils, scan, found, scale, say)
    t_saddles = time.perf_counter()
    note = "no continued saddle pinches" if relevant is None else ""
    if relevant is not None:
        a = relevant.saddle.sigma.real
        out = OpenFlow(scan, found, relevant, regime(scan.growth_max, a), Edges())
        out.contour = contour_maximum(pencils, found, relevant, k_real)
        if not out.contour_holds:
            note = (f"the contour check fails on the continued saddles (Re sigma {out.contour[0]:.6g} at "
                    f"k = {out.contour[1]:.6g} above Re sigma0 {a:.6g})")  # fmt: skip
    t_contour = time.perf_counter()
    if note:
        say(f"full search: {note}")
        of = analyse(pencils, k_real, scale, scan=scan, **full)
        of.phases["saddles and pinching"] += t_contour - t0 - t_scan  # the continuation tried first
        return Step(_timed(of, t_scan), False, note, False, note)
    edges_note = ""
    if not with_edges:
        out.edges, edges_note = Edges(failure="not computed", complete=False), "not computed"
    elif scan.growth_max > NEUTRAL:
        out.edges, edges_note = continued_edges(pencils, scan, previous, scale)
        if edges_note:
            say(f"edges walked from the maxima: {edges_note}")
            out.peak_edges = [edges(pencils[label], pair, scale) for label, pair in scan.peaks]
            out.edges = union(out.peak_edges)
    out.phases = {"temporal scan": t_scan, "saddles and pinching": t_saddles - t0 - t_scan,
                  "contour check": t_contour - t_saddles, "edges": time.perf_counter() - t_contour}  # fmt: skip
    out.seconds = time.perf_counter() - t0
    return Step(out, True, "", scan.growth_max > NEUTRAL and not edges_note, edges_note)
