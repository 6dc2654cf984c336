"""Which branch a solution is on: its side of the fold, found by a short walk along its family.

A family of one chute (fixed R and material) runs from the dilute end, where Q and p rise together
(d ln Q / d ln p > 0), to the fold Q_max; everything past the fold is the dense ("high") branch, on
which neither p nor Q need be monotone (with k_n = 3e12 at R = 20, p rises past the fold to a maximum
and falls again, so d ln Q / d ln p changes sign through infinity there). The labels are defined that
way (docs/numerics.md, "Branch labels"):

- "low": the part of the family between the dilute end and the first maximum of Q, on which Q and p
  rise together;
- "high": the rest of the family, past the fold.

So a solution with d ln Q / d ln p < 0 is on the high branch. One with d ln Q / d ln p > 0 is low, or
high past a maximum of p; the two are told apart by walking from it in the direction of increasing Q
until the slope first changes sign:

- where |d ln Q / d ln p| <= STEEP the walk steps in ln p (p increases along the step): a sign change
  there is a maximum of Q crossed with p increasing, the fold approached from the low side;
- where it is steeper the walk steps in ln Q (Q increases along the step): a sign change there is a
  maximum of p crossed with Q increasing, which the low branch does not have: the high side.

Both parametrisations are regular where they are used (p is a good parameter at the fold of Q, Q at a
maximum of p), so each step's Newton converges through the turning point it crosses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..engine.layout import Condition
from ..engine.tolerances import Tolerances
from ..errors import SolveError
from ..model.params import Params
from .point import FamilyPoint
from .walk import STEEP, solve_given_p, step

#: The largest step of the walk: in ln p (where the slope is at most STEEP) or in ln Q (where steeper).
MAX_STEP_LNP = 0.3
MAX_STEP_LNQ = 0.3
#: Near a turning point the step is a multiple of the distance to it that the local slope predicts
#: (|s| / (2 c) to the fold with curvature c ~ 2, (1/|s|) / (2 c) to a maximum of p), so that one step
#: crosses it; never below MIN_STEP.
CROSSING_FACTOR = 2.0
CURVATURE = 2.0
MIN_STEP = 0.01
#: Halvings of a step that does not converge, and steps of the walk, before the label is "unverified".
MAX_HALVINGS = 4
MAX_STEPS = 30
#: A cold solve given p that replaces a failed step (the bed appearing on the way) must continue the
#: family: |ln Q - predicted ln Q| below this fraction of the step's predicted change (plus an offset).
CONTINUITY = 0.5
CONTINUITY_OFFSET = 1e-3
#: The walk needs only the sign of the slope at each point: integrations 1000x looser than a solve's
#: (the slope moves by ~1e-6 between the two; past a turning point it is of order 0.01 or more).
WALK_TOL = Tolerances(rtol=1e-8, atol=1e-11, root_tol=1e-6)


@dataclass(frozen=True)
class Side:
    """The branch of a solution and the first point of the walk past the turning point (None where the
    slope alone decided)."""

    branch: str
    crossed: FamilyPoint | None
    steps: int


def _step_size(slope: float, kind: str) -> float:
    if kind == "p":
        h = min(MAX_STEP_LNP, CROSSING_FACTOR * abs(slope) / (2 * CURVATURE))
    else:
        h = min(MAX_STEP_LNQ, CROSSING_FACTOR / (abs(slope) * 2 * CURVATURE))
    return max(h, MIN_STEP)


def _next(point: FamilyPoint, kind: str, h: float, params: Params, tol: Tolerances) -> FamilyPoint | None:
    """The neighbour h further along in ln p (kind "p") or ln Q (kind "Q"); None where it cannot be had."""
    value = math.exp((point.lnP if kind == "p" else point.lnQ) + h)
    # the step's first Jacobian gets the step budget of this point's plain runs, not the full MAX_SENS_STEPS:
    # on Torquato's g0 kink each such Jacobian stalled after ~40 000 residual calls (`newton.newton_warm`)
    nxt = step(point, Condition(kind, value), params, tol, plain_calls=point.plain_calls)
    if nxt is not None or kind != "p":
        return nxt
    # most often the bed appears (or vanishes) on the way: a cold solve at that p picks the layout; it
    # must continue the family (the same Q to first order), not be another solution with that p
    try:
        cold = solve_given_p(
            value, point.problem.R, params, tol, (point.problem.unknowns.m_bed, point.problem.unknowns.m_coll)
        )
    except SolveError:
        return None
    predicted = point.lnQ + point.dlnQ_dlnp * h
    if abs(cold.lnQ - predicted) <= CONTINUITY * abs(point.dlnQ_dlnp * h) + CONTINUITY_OFFSET:
        return cold
    return None


def side_of_fold(point: FamilyPoint, params: Params, tol: Tolerances = WALK_TOL) -> Side:
    """The branch of a converged solution with its tangent (`point.FamilyPoint`), verified on its family.

    Raises SolveError(reason="wrong_branch") where the side cannot be established (a singular slope,
    or a walk that does not get to a turning point).
    """
    s = point.dlnQ_dlnp
    if not math.isfinite(s) or s == 0.0:
        raise SolveError(
            f"the branch cannot be verified: d ln Q / d ln p = {s!r} at the solution", reason="wrong_branch"
        )
    if s < 0:
        return Side("high", None, 0)
    start = point
    for taken in range(1, MAX_STEPS + 1):
        kind = "p" if abs(point.dlnQ_dlnp) <= STEEP else "Q"
        h = _step_size(point.dlnQ_dlnp, kind)
        nxt = None
        for _ in range(MAX_HALVINGS + 1):
            nxt = _next(point, kind, h, params, tol)
            if nxt is not None and math.isfinite(nxt.dlnQ_dlnp):
                break
            nxt, h = None, h / 2
        if nxt is None:
            # the family cannot be followed further towards higher Q (often: the bed's surface meets the
            # singular line of (3.11)): the solution is low if it is joined to the dilute end with Q and p
            # rising together, which is the definition of the low branch
            dilute = _joined_to_dilute_end(start, params, tol)
            if dilute is not None:
                return Side("low", None, taken + dilute)
            break
        if nxt.dlnQ_dlnp <= 0:
            return Side("low" if kind == "p" else "high", nxt, taken)
        point = nxt
    raise SolveError(
        f"the branch cannot be verified: the walk towards higher Q from p = {math.exp(point.lnP):.6g} "
        f"found no turning point of the family",
        reason="wrong_branch",
    )


#: The dilute end of a family, as a trace starts it (families.P_START): p = DILUTE_END x R.
DILUTE_END = 0.1


def _joined_to_dilute_end(point: FamilyPoint, params: Params, tol: Tolerances) -> int | None:
    """Steps in ln p from point down to the dilute end (p <= DILUTE_END R) along which d ln Q / d ln p stays
    positive and at most STEEP (so p is a regular parameter and no turning point is passed); None where a
    step fails or the slope leaves that range."""
    for taken in range(MAX_STEPS + 1):
        if math.exp(point.lnP) <= DILUTE_END * point.problem.R:
            return taken
        if not (0.0 < point.dlnQ_dlnp <= STEEP) or taken == MAX_STEPS:
            return None
        h = -min(MAX_STEP_LNP, point.lnP - math.log(DILUTE_END * point.problem.R))
        nxt = None
        for _ in range(MAX_HALVINGS + 1):
            nxt = _next(point, "p", h, params, tol)
            if nxt is not None and math.isfinite(nxt.dlnQ_dlnp):
                break
            nxt, h = None, h / 2
        if nxt is None:
            return None
        point = nxt
    return None


#: The fold is bracketed in ln p to this width (the bound on Q_max below is then ~1e-5 above the maximum).
FOLD_XTOL = 1e-3
MAX_FOLD_ITERATIONS = 8


@dataclass(frozen=True)
class Fold:
    """The maximum of Q nearest a solution towards higher Q, bracketed in ln p: p and Q at its best point
    (Q <= Q_max), and Q_upper >= Q_max (where the slope decreases monotonically across the bracket)."""

    p: float
    Q: float
    Q_upper: float


def _halving_step(point: FamilyPoint, kind: str, h: float, params: Params, tol: Tolerances) -> FamilyPoint:
    for _ in range(MAX_HALVINGS + 1):
        nxt = _next(point, kind, h, params, tol)
        if nxt is not None and math.isfinite(nxt.dlnQ_dlnp) and nxt.dlnQ_dlnp != 0.0:
            return nxt
        h /= 2
    raise SolveError(f"the walk along the family stopped at p = {math.exp(point.lnP):.6g}", reason="no_convergence")


def nearest_fold(point: FamilyPoint, params: Params, tol: Tolerances = WALK_TOL) -> Fold:
    """Walk from point towards higher Q to the first maximum of Q (steps in ln p, p moving the way Q rises,
    where |slope| <= STEEP; in ln Q where steeper, through a maximum of p), then bracket it in ln p.

    Where d ln Q / d ln p decreases monotonically across the final bracket [a, b] of width d (it does near
    a simple fold), ln Q_max <= ln Q(a) + |s(a)| d and <= ln Q(b) + |s(b)| d: Q_upper is the smaller.
    Raises SolveError where the walk stops.
    """
    for _ in range(MAX_STEPS):
        s = point.dlnQ_dlnp
        kind = "p" if abs(s) <= STEEP else "Q"
        h = _step_size(s, kind) * (math.copysign(1.0, s) if kind == "p" else 1.0)
        nxt = _halving_step(point, kind, h, params, tol)
        if kind == "p" and (nxt.dlnQ_dlnp > 0) != (s > 0):
            return _bracketed(point, nxt, params, tol)
        point = nxt
    raise SolveError("no maximum of Q found along the family", reason="no_convergence")


def _bracketed(a: FamilyPoint, b: FamilyPoint, params: Params, tol: Tolerances) -> Fold:
    """Regula falsi on the slope in ln p between a and b (slopes of opposite signs), kept off the ends."""
    for _ in range(MAX_FOLD_ITERATIONS):
        width = b.lnP - a.lnP
        if abs(width) <= FOLD_XTOL:
            break
        x = a.lnP - a.dlnQ_dlnp * width / (b.dlnQ_dlnp - a.dlnQ_dlnp)
        x = min(max(x, a.lnP + 0.1 * width if width > 0 else a.lnP + 0.9 * width),
                a.lnP + 0.9 * width if width > 0 else a.lnP + 0.1 * width)  # fmt: skip
        near = a if abs(x - a.lnP) <= abs(x - b.lnP) else b
        m = _halving_step(near, "p", x - near.lnP, params, tol)
        if (m.dlnQ_dlnp > 0) == (a.dlnQ_dlnp > 0):
            a = m
        else:
            b = m
    d = abs(b.lnP - a.lnP)
    best = a if a.lnQ >= b.lnQ else b
    upper = min(a.lnQ + abs(a.dlnQ_dlnp) * d, b.lnQ + abs(b.dlnQ_dlnp) * d)
    return Fold(math.exp(best.lnP), math.exp(best.lnQ), math.exp(max(upper, best.lnQ)))
