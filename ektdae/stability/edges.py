"""The edges of a wavepacket: the rays x/t on which its growth rate vanishes (docs/stability.md, "Open flows").

On the ray x = v t the packet grows at lambda(v) = Re[sigma(k*) + i k* v], k* the saddle of sigma + i k v; from
a temporal maximum (where v is the group velocity) k*(v) is continued to each side until lambda changes sign
(`edges`), and a packet of several branches has the outermost of their edges (`union`). `open_flow.analyse`
calls both; `along` continues the edge saddles from one point of a family to the next.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .pencil import Eigenpair, Pencil
from .saddle import BranchLost, Saddle, curvature, find_saddle, follow, ray_growth

#: A flow whose largest temporal growth rate over real k is at most this is `stable` (the mass mode at k = 0 is
#: neutral to the resolution: ~1e-10).
NEUTRAL = 1e-8


@dataclass
class Edges:
    """The rays x/t on which the wavepacket's growth rate vanishes, from the ray saddles of one branch."""

    trailing: float = math.nan
    leading: float = math.nan
    group_velocity: float = math.nan  # at the temporal maximum the rays start from
    rays: list[tuple[float, complex, float]] = field(default_factory=list)  # (v, k*, growth rate) visited
    failure: str = ""
    complete: bool = True  # (a union: every branch's edges found)
    # the ray saddle at each edge, with its pencil's label (Pencil.label) and whether lambda touched zero there
    # without changing sign (the neutral mass mode at k = 0): what `along` continues to the next point of a family
    trailing_ray: tuple[str, Saddle, bool] | None = None
    leading_ray: tuple[str, Saddle, bool] | None = None


def union(parts: list[Edges]) -> Edges:
    """The edges of a packet made of several branches' packets: the outermost of those found (a branch whose
    edges were not found is named in `failure`; `complete` says whether every branch's were)."""
    ok = [e for e in parts if not (math.isnan(e.trailing) or math.isnan(e.leading))]
    out = Edges(min((e.trailing for e in ok), default=math.nan), max((e.leading for e in ok), default=math.nan))
    if ok:
        out.trailing_ray = min(ok, key=lambda e: e.trailing).trailing_ray
        out.leading_ray = max(ok, key=lambda e: e.leading).leading_ray
    out.failure = "; ".join(e.failure for e in parts if e.failure) or ("" if parts else "no temporal maximum")
    out.complete = bool(parts) and len(ok) == len(parts)
    return out


def edges(pencil: Pencil, peak: Eigenpair, scale: float, max_rays: int = 80, directions=(-1.0, 1.0)) -> Edges:
    """The edge speeds of the wavepacket of the branch through the temporal maximum `peak` (real k, growth > 0).

    On the ray x = v t the growth rate is lambda(v) = Re[sigma(k*) + i k* v] at the saddle k* of sigma + i k v
    (d sigma/dk = -i v); at the maximum v is the group velocity -Im sigma' and lambda the maximum growth rate.
    k*(v) is continued from there to each side (dk*/dv = -i / sigma''), with d lambda/dv = -Im k*, until lambda
    changes sign; Newton in v then gives the edge. trailing < leading (x along the flow).
    """
    out = Edges(group_velocity=-peak.slope.imag)
    try:
        start = Saddle(peak, curvature(pencil, peak, scale), 0)
    except (BranchLost, RuntimeError, np.linalg.LinAlgError) as exc:  # no sigma'' at the maximum: no rays
        out.failure = f"the curvature at the maximum k = {peak.k:.6g}: {exc}; "
        return out
    for direction in directions:  # -1: the trailing edge, +1 the leading
        try:
            v, ray, touch = _edge(pencil, start, out.group_velocity, direction, scale, max_rays, out.rays)
        except (BranchLost, RuntimeError, np.linalg.LinAlgError) as exc:
            out.failure += f"{'trailing' if direction < 0 else 'leading'}: {exc}; "
            continue
        if direction < 0:
            out.trailing, out.trailing_ray = v, (pencil.label, ray, touch)
        else:
            out.leading, out.leading_ray = v, (pencil.label, ray, touch)
    return out


def _edge(
    pencil: Pencil, start: Saddle, v0: float, direction: float, scale: float, max_rays: int, rays
) -> tuple[float, Saddle, bool]:
    """One edge: its speed, the ray saddle there, and whether lambda touched zero without changing sign."""
    cur, v = start, v0
    lam = ray_growth(cur, v)
    for _ in range(max_rays):
        dv_step = 0.3 * max(abs(cur.k), scale) * abs(cur.curvature)
        slope = -cur.k.imag  # d lambda / dv
        dv = direction * dv_step
        if direction * slope < 0 and lam > 0:  # Newton towards the zero, no farther than a step beyond it
            dv = direction * min(dv_step, 1.5 * lam / abs(slope))
        try:  # the predictor dk*/dv = -i / sigma'', else Newton from the previous ray's saddle
            pair = follow(pencil, cur.pair, cur.k - 1j * dv / cur.curvature)
        except BranchLost:
            pair = cur.pair
        nxt = _ray_saddle(pencil, pair, scale, v + dv, landing=not _on_axis(pencil, cur, scale))
        v_new, lam_new = v + dv, ray_growth(nxt, v + dv)
        rays.append((v_new, nxt.k, lam_new))
        if lam_new <= 0 < lam or (lam_new < 0 and abs(lam_new) < 1e-10 * max(1.0, abs(v_new))):
            return (*_edge_root(pencil, cur, v, nxt, v_new, scale), False)
        if 0 <= lam_new <= TOUCH * max(1.0, abs(nxt.sigma)):  # the growth rate reaches zero without changing sign:
            return (*_touch(pencil, nxt, v_new, scale), True)  # a neutral mode at k = 0 (the mass mode)
        cur, v, lam = nxt, v_new, lam_new
    raise RuntimeError(f"the growth rate along the rays did not vanish within {max_rays} rays (last v = {v:.6g})")


#: A growth rate along a ray below this (relative to max(1, |sigma|)) is zero: the packet's edge.
TOUCH = 1e-8
#: A ray saddle within this of max(|k|, scale) of the imaginary axis is on it.
ON_AXIS = 1e-9
AXIS_SAMPLES = 16


def _touch(pencil: Pencil, s: Saddle, v: float, scale: float) -> tuple[float, Saddle]:
    """An edge where lambda reaches zero without changing sign, at the ray saddle s near k = 0: where the branch
    is neutral at k = 0 (the mass mode, sigma(0) = 0), its ray saddle is k* = 0 at v = i sigma'(0) (d sigma/dk =
    -i v), lambda(v) = 0 there: that v (dQ/dM) exactly; else (v, s) as found."""
    try:
        pair = follow(pencil, s.pair, 0.0)
    except BranchLost:
        return v, s
    if abs(pair.sigma) > NEUTRAL:
        return v, s
    return float((1j * pair.slope).real), Saddle(pair, curvature(pencil, pair, scale), 0)


def _on_axis(pencil: Pencil, s: Saddle, scale: float) -> bool:
    return pencil.real and abs(s.k.real) <= ON_AXIS * max(abs(s.k), scale)


def _ray_saddle(pencil: Pencil, pair: Eigenpair, scale: float, v: float, landing: bool = True) -> Saddle:
    """The saddle of sigma + i k v reached by Newton from `pair`. For a pencil with real coefficients, where it
    lands on the imaginary axis (a ray saddle meets its mirror image there, and two saddles go on along the
    axis, one up and one down), the saddle on the axis between 0 and twice its height with the largest growth
    rate Re[sigma + i k v] (the larger of the two contributions); once on the axis, continued."""
    s = find_saddle(pencil, pair, scale, v=v)
    if not (landing and _on_axis(pencil, s, scale)):
        return s
    best = s
    for end in (0.0, 2j * s.k.imag):
        path: list[Eigenpair] = [s.pair]
        try:
            follow(pencil, s.pair, end, max_steps=4 * AXIS_SAMPLES, path=path, longest=1.0 / AXIS_SAMPLES)
        except BranchLost:
            pass
        gap = [(1j * p.slope).real - v for p in path]  # d/dy [sigma(i y) - v y] along the axis
        for a, b, ga, gb in zip(path[:-1], path[1:], gap[:-1], gap[1:], strict=True):
            if ga * gb < 0:
                try:
                    other = find_saddle(pencil, a if abs(ga) < abs(gb) else b, scale, v=v)
                except (BranchLost, RuntimeError):
                    continue
                if ray_growth(other, v) > ray_growth(best, v):
                    best = other
    return best


def _edge_root(pencil: Pencil, a: Saddle, va: float, b: Saddle, vb: float, scale: float) -> tuple[float, Saddle]:
    """The zero of lambda(v) between va (lambda > 0) and vb (lambda <= 0): Newton (d lambda/dv = -Im k*),
    bisection where a Newton step leaves the bracket; each ray's saddle continued from the nearer end."""
    pos, neg = (a, va), (b, vb)
    cur = neg
    for _ in range(60):
        s, v = cur
        lam, slope = ray_growth(s, v), -s.k.imag
        v_new = v - lam / slope if slope != 0 else math.nan
        if not min(pos[1], neg[1]) < v_new < max(pos[1], neg[1]):
            v_new = 0.5 * (pos[1] + neg[1])
        near = pos if abs(v_new - pos[1]) < abs(v_new - neg[1]) else neg
        try:
            pair = follow(pencil, near[0].pair, near[0].k - 1j * (v_new - near[1]) / near[0].curvature)
        except BranchLost:
            pair = near[0].pair
        nxt = _ray_saddle(pencil, pair, scale, v_new, landing=not _on_axis(pencil, near[0], scale))
        lam_new = ray_growth(nxt, v_new)
        cur = (nxt, v_new)
        if lam_new > 0:
            pos = cur
        else:
            neg = cur
        if abs(lam_new) <= 1e-12 * max(1.0, abs(nxt.sigma)) or abs(pos[1] - neg[1]) <= 1e-12 * max(1.0, abs(v_new)):
            return v_new, nxt
    return cur[1], cur[0]
