"""Where Newton starts: single shooting at a given wall pressure and the unknowns of a multiple-shooting
problem filled from a single shot (the scan of Q(p) for a given flow rate: `scan`).

A fully collisional flow is found by bracketing the wall energy residual in x0 = ln(nu_c - nu(0)); a flow
with a bed by bracketing it in ln w(0), the bed integrated outward until nu reaches nu_c (docs/numerics.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from ..engine.integrate import BED, COLLISIONAL, SINGULAR_RATIO_MIN, SegmentResult, consistent_start, integrate_segment
from ..engine.layout import ShootingProblem
from ..engine.shooting import ShootingSystem
from ..engine.tolerances import GUESS_TOL, Tolerances
from ..errors import SolveError
from ..model.interface import interface_singular_ratio, interface_w, onset_x0, surface
from ..model.params import Params
from ..model.state import N_STATE, State
from ..model.walls import slip_velocity, wall_residuals


@dataclass
class SingleShot:
    """One integration from the centreline to the wall at wall pressure P, u shifted to satisfy the slip."""

    has_bed: bool
    P: float
    energy: float | None  # the wall energy residual (4.3); None when the integration did not reach the wall
    reason: str
    segments: list[SegmentResult] = field(default_factory=list)
    u0: float = 0.0
    Q: float = math.nan
    h2: float = 0.0
    lw_i: float = math.nan

    @property
    def shooting_unknown(self) -> float:
        """The 1-d unknown: ln w(0) with a bed, x0 = ln(nu_c - nu(0)) without."""
        head = self.segments[0].Y[0]
        return float(head[State.LW] if self.has_bed else head[State.V])


def shoot_collisional(x0: float, P: float, R: float, params: Params, tol: Tolerances) -> SingleShot:
    """Integrate a fully collisional flow from the centreline for nu(0) = nu_c - exp(x0) and pressure P."""
    lnP = math.log(P)
    Y0 = consistent_start(COLLISIONAL, np.array([x0, 0.0, 0.0, 0.0, 0.0]), lnP, params)
    r = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, params, tol=tol, max_num_steps=PROBE_STEPS)
    return _finish(False, P, [r], params)


def shoot_bed(lw0: float, lw_i: float, R: float, params: Params, tol: Tolerances) -> SingleShot:
    """Integrate a bed from the centreline (w(0) = exp(lw0)) to its surface, then the collisional flow."""
    srf = surface(lw_i, params)
    lnP, P_bed = srf.lnP, srf.P_bed
    Y0 = consistent_start(BED, np.array([0.0, 0.0, 0.0, lw0, 0.0]), P_bed, params)
    rb = integrate_segment(BED, Y0, 0.0, R, P_bed, params, tol=tol, max_num_steps=PROBE_STEPS)
    if not rb.success:
        return SingleShot(True, math.exp(lnP), None, f"bed: {rb.reason}", [rb], lw_i=lw_i)
    if not rb.stopped_by_event:
        return SingleShot(True, math.exp(lnP), None, "bed_reaches_wall", [rb], lw_i=lw_i)
    h2 = float(rb.y[-1])
    eb = rb.end
    start = np.array([srf.x, eb[State.S], eb[State.U], eb[State.Z], eb[State.I]])
    Yc = consistent_start(COLLISIONAL, start, lnP, params)
    rc = integrate_segment(COLLISIONAL, Yc, h2, R, lnP, params, tol=tol, max_num_steps=PROBE_STEPS)
    out = _finish(True, math.exp(lnP), [rb, rc], params)
    out.h2 = h2
    out.lw_i = lw_i
    return out


def _finish(has_bed: bool, P: float, segs: list[SegmentResult], params: Params) -> SingleShot:
    """Shift u so that the wall slip (4.1) holds; the wall energy residual is then the 1-d residual."""
    r = segs[-1]
    if not r.success or r.stopped_by_event:
        return SingleShot(has_bed, P, None, f"{r.region}: {r.reason}", segs)
    e = r.end.copy()
    ub = slip_velocity(e, params)
    shift = ub - e[State.U]
    e[State.U] = ub
    _, energy = wall_residuals(e, params)
    # shift u by a constant: u -> u + shift, I -> I + shift * int(nu) = I - shift * s
    Q = float(r.end[State.I] - shift * r.end[State.S])
    for sgm in segs:
        sgm.Y[:, State.U] += shift
        sgm.Y[:, State.I] -= shift * sgm.Y[:, State.S]
    return SingleShot(has_bed, P, float(energy), "ok", segs, u0=shift, Q=Q)


def _edge(
    fun: Callable[[float], float | None], a: float, va: float, b: float, steps: int
) -> tuple[float, float] | None:
    """Bisect between a defined point (a, va) and an undefined one b for a sign change next to the edge."""
    for _ in range(steps):
        mid = 0.5 * (a + b)
        vm = fun(mid)
        if vm is None:
            b = mid
            continue
        if np.sign(vm) != np.sign(va):
            return (a, mid) if a < mid else (mid, a)
        a, va = mid, vm
    return None


def _brackets(fun: Callable[[float], float | None], grid: np.ndarray, edge_steps: int = 10):
    """Sign changes of fun along grid, in grid order, never across a point where fun is undefined (None).

    A sign change across an undefined gap is not a root (the residual jumps there). The edges of every
    gap are bisected instead: roots often sit just before the integration starts to fail (e.g. the flow
    hitting nu_c).
    """
    prev = None  # the last defined (g, v) with nothing undefined after it
    hole = None  # the last undefined point, when nothing defined came after it
    for g in grid:
        v = fun(g)
        if v is None:
            if prev is not None:
                br = _edge(fun, prev[0], prev[1], g, edge_steps)
                if br is not None:
                    yield br
            prev, hole = None, g
            continue
        if hole is not None:
            br = _edge(fun, g, v, hole, edge_steps)
            if br is not None:
                yield br
            hole = None
        if prev is not None and np.sign(v) != np.sign(prev[1]):
            yield (prev[0], g)
        prev = (g, v)


def _bracket_root(fun, grid: np.ndarray, edge_steps: int = 10) -> tuple[float, float] | None:
    """The first bracket of `_brackets`, or None."""
    return next(_brackets(fun, grid, edge_steps), None)


def _local_bracket(fun, center: float, lo: float, hi: float, step: float) -> tuple[float, float] | None:
    """Expand around center (within [lo, hi]) until fun changes sign; None where nothing is found."""
    pts = [min(max(center, lo), hi)]
    d = step
    while d < (hi - lo) * 2:
        cand = sorted({max(lo, center - d), min(hi, center + d), *pts})
        br = _bracket_root(fun, np.array(cand))
        if br is not None:
            return br
        pts = cand
        d *= 2.5
    return None


#: IDA steps allowed to a single-shooting probe: probes that wander into a stiff corner (nu near nu_c
#: with a steep g0) are abandoned early; the multiple shooting's integrations get integrate.MAX_NUM_STEPS.
PROBE_STEPS = 20_000

#: Accuracy of the 1-d shooting unknown (x0 or ln w0): single shots only seed the multiple shooting.
POLISH_XTOL = 1e-7


def _brentq(f: Callable[[float], float], a: float, b: float, xtol: float = 1e-9) -> float:
    """brentq whose failures (an integration failing inside the bracket: NaN) are a SolveError."""
    try:
        return optimize.brentq(f, a, b, xtol=xtol, rtol=xtol)
    except ValueError as exc:
        raise SolveError(f"single shooting failed inside its bracket ({exc})", reason="no_convergence") from exc


def _nan(v: float | None) -> float:
    return np.nan if v is None else v


def single_shoot_given_p(
    P: float,
    R: float,
    params: Params,
    tol: Tolerances = GUESS_TOL,
    hint: tuple[bool, float] | None = None,
    hint_step: float = 0.05,
) -> SingleShot:
    """The single-shooting solution at wall pressure P: fully collisional if possible, else with a bed.

    hint = (has_bed, x0 or lw0 of a nearby solution) narrows the search to a bracket grown from
    hint_step (twice that for lw0) around it.
    """
    cache: dict = {}

    def coll(x0: float) -> float | None:
        key = ("c", x0)
        if key not in cache:
            cache[key] = shoot_collisional(x0, P, R, params, tol)
        return cache[key].energy

    lw_i = math.log(interface_w(P, params))

    def bed(lw0: float) -> float | None:
        key = ("b", lw0)
        if key not in cache:
            cache[key] = shoot_bed(lw0, lw_i, R, params, tol)
        return cache[key].energy

    x_lo, x_hi = onset_x0(math.log(P), params), math.log(params.nu_c - 1e-3)
    lw_lo, lw_hi = lw_i - 40.0, lw_i - 1e-9

    # the 1-d roots only seed multiple shooting, which polishes them: a loose tolerance is enough
    def polish_coll(a: float, b: float) -> SingleShot:
        x0 = _brentq(lambda x: _nan(coll(x)), a, b, xtol=POLISH_XTOL)
        return shoot_collisional(x0, P, R, params, tol)

    def polish_bed(a: float, b: float) -> SingleShot:
        lw0 = _brentq(lambda v: _nan(bed(v)), min(a, b), max(a, b), xtol=POLISH_XTOL)
        return shoot_bed(lw0, lw_i, R, params, tol)

    def first_root(brackets, polish) -> SingleShot | None:
        # a bracket whose interior cannot be integrated is no root: go on to the next one
        for br in brackets:
            try:
                return polish(*br)
            except SolveError:
                continue
        return None

    if hint is not None:
        has_bed, v = hint
        if not has_bed:
            br = _local_bracket(coll, v, x_lo, x_hi, hint_step)
            found = first_root([br] if br is not None else [], polish_coll)
        else:
            br = _local_bracket(bed, v, lw_lo, lw_hi, 2 * hint_step)
            found = first_root([br] if br is not None else [], polish_bed)
        if found is not None:
            return found
    grid = np.concatenate([np.linspace(x_hi, math.log(0.02), 12)[::-1], np.linspace(x_hi, x_lo, 14)[1:]])
    grid = np.sort(grid)[::-1]  # from dilute (large x) to dense (small x)
    found = first_root(_brackets(coll, grid), polish_coll)
    if found is not None:
        return found
    grid = lw_i - np.concatenate([np.geomspace(1e-6, 1.0, 8), np.linspace(1.5, 40.0, 40)])
    found = first_root(_brackets(bed, grid), polish_bed)
    if found is None:
        ratio = interface_singular_ratio(lw_i, params)
        if ratio <= SINGULAR_RATIO_MIN:
            raise SolveError(
                f"at wall pressure p = {P:.6g} the collisional side of the bed surface (nu = nu_c - eps_i, "
                f"eps_i = {params.eps_i:g}) lies on or past the singular line of (3.11): relative denominator "
                f"{ratio:.3g}; use a larger eps_i, or eps_i = 0 for the limit (docs/model.md)",
                reason="singular_line",
            )
        raise SolveError(f"no steady solution found at wall pressure p = {P:.6g} for R = {R:g}", reason="no_solution")
    return found


def hint_of(s: SingleShot) -> tuple[bool, float]:
    """The 1-d shooting unknown of a single shot, to seed a neighbouring pressure."""
    return (s.has_bed, s.shooting_unknown)


# --- multiple-shooting unknowns from a single shot ------------------------------------------------


def state_scales(s: SingleShot) -> np.ndarray:
    """Scales of the six state components for the continuity residuals, from a guess profile."""
    return profile_scales(s.segments)


def profile_scales(segments: Sequence[SegmentResult]) -> np.ndarray:
    """Scales of the six state components for the continuity residuals: their magnitudes along segments."""
    Y = np.vstack([sg.Y for sg in segments])
    sc = np.maximum(1.0, np.max(np.abs(Y), axis=0))
    sc[State.V] = 1.0  # x or nu: order one
    sc[State.LW] = 1.0  # lw: a logarithm
    return sc


def initial_unknowns(prob: ShootingProblem, s: SingleShot, params: Params, tol: Tolerances) -> np.ndarray:
    """X from a single-shooting profile: head unknowns from it, joins filled by sequential integration."""
    lay = prob.unknowns
    X = np.zeros(lay.n)
    first = s.segments[0].Y[0]
    X[lay.index("u0")] = first[State.U]
    if lay.has_bed:
        X[lay.index("lw0")], X[lay.index("h2")], X[lay.index("lw_i")] = first[State.LW], s.h2, s.lw_i
    else:
        X[lay.index("x0")], X[lay.index("lnP")] = first[State.V], math.log(s.P)
    system = ShootingSystem(prob, params, tol, np.ones(N_STATE))
    # fill the joins one segment at a time: each start is the previous segment's end
    for join in lay.joins:
        sg = system.segments(X)[join.segment]
        t = system.task(sg, events=True)
        r = integrate_segment(t.region, t.Y0, t.y_a, t.y_b, t.pressure, params, tol=tol)
        if not r.success:
            raise SolveError(f"initial guess failed: {sg.region}: {r.reason}", reason="guess_failed")
        X[join.unknowns] = r.end[list(join.components)]
    return X
