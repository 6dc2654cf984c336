"""Continuation along one family of steady solutions: the corrector from a neighbour (chord with an
extrapolated Jacobian, or exact Newton) of the cubic prediction through a point and the one before it
(`point.FamilyPoint.predict`), and the refinement of the fold (dQ/dlnp = 0) and of the bed onset.
`families.trace` drives it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy import optimize

from ..engine.layout import Condition, ShootingProblem, problem
from ..engine.newton import newton_chord, newton_exact
from ..engine.tolerances import GUESS_TOL, Tolerances
from ..errors import SolveError
from ..model.interface import onset_x0
from ..model.params import Params
from .guess import initial_unknowns, single_shoot_given_p, state_scales
from .point import SAME_POINT_LNP, FamilyPoint
from .solution import N_OUT


class Tracer:
    """Corrects predictions onto one family of solutions (R, params fixed), remembering each point's
    predecessor for the cubic predictor and the extrapolated Jacobian."""

    def __init__(self, R: float, params: Params, tol: Tolerances, segments, log: Callable[[str], None]):
        self.R, self.params, self.tol = R, params, tol
        self.m_bed, self.m_coll = segments
        self.log = log
        self.corrections = 0
        self.previous: dict[int, FamilyPoint] = {}  # id(point) -> the point before it on the family

    def problem(self, has_bed: bool, kind: str, value: float = math.nan) -> ShootingProblem:
        return problem(self.R, has_bed, Condition(kind, value), (self.m_bed, self.m_coll))

    def point(
        self,
        prob: ShootingProblem,
        X0: np.ndarray,
        scales: np.ndarray,
        base: FamilyPoint | None = None,
        lnP: float | None = None,
    ) -> FamilyPoint | None:
        """Correct the prediction X0 (at wall pressure ~exp(lnP)) onto the family: quasi-Newton from base."""
        if base is not None and base.has_bed == prob.has_bed:
            # chord iterations on the neighbour's Jacobian, its last row made this problem's condition
            J0, dlnP, dQ = self._jacobian_at(base, lnP, scales)
            kind = prob.condition.kind
            if kind == "p":
                J0[-1] = dlnP
            elif kind == "Q":
                J0[-1] = dQ / prob.condition.value
            else:
                J0[-1] = np.eye(len(J0))[prob.unknowns.index("x0")]
            nr = newton_chord(prob, X0, J0, self.params, self.tol, scales, n_out=N_OUT)
        else:
            nr = newton_exact(prob, X0, self.params, self.tol, scales)
        self.corrections += 1
        if not nr.success or nr.jacobian is None:
            return None
        point = FamilyPoint.of(nr)
        return point if point.tangent is not None else None  # singular there: no tangent to continue along

    def _jacobian_at(
        self, base: FamilyPoint, lnP: float | None, scales: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The shooting Jacobian (rows scaled by scales; and d lnP/dX, dQ/dX) at lnP, extrapolated from
        base and the point before it.

        Linear extrapolation along the family: the chord then starts from a Jacobian with an error
        O(step^2) instead of O(step), and its iterations contract ~10x faster than on base's own.
        """
        J, dlnP, dQ = base.jacobian_in(scales), base.ev.dlnP.copy(), base.ev.dQ.copy()
        prev = self.previous.get(id(base))
        if (
            lnP is None
            or prev is None
            or prev.has_bed != base.has_bed
            or prev.ev.J.shape != J.shape
            or abs(base.lnP - prev.lnP) < SAME_POINT_LNP
        ):
            return J, dlnP, dQ
        c = (lnP - base.lnP) / (base.lnP - prev.lnP)
        J_prev = prev.jacobian_in(scales)
        return J + c * (J - J_prev), dlnP + c * (dlnP - prev.ev.dlnP), dQ + c * (dQ - prev.ev.dQ)

    def cold(self, P: float, hint=None) -> FamilyPoint:
        shot = single_shoot_given_p(P, self.R, self.params, GUESS_TOL, hint=hint)
        prob = self.problem(shot.has_bed, "p", P)
        X0 = initial_unknowns(prob, shot, self.params, self.tol)
        pt = self.point(prob, X0, state_scales(shot))
        if pt is None:
            raise SolveError(f"trace: no converged solution at p = {P:.6g} for R = {self.R:g}", reason="no_convergence")
        return pt

    def _predict(self, base: FamilyPoint, lnP: float) -> np.ndarray:
        """The cubic predictor through base and the point before it on the family (`FamilyPoint.predict`)."""
        return base.predict(lnP - base.lnP, self.previous.get(id(base)))

    def at_p(self, base: FamilyPoint, lnP: float) -> FamilyPoint | None:
        X0 = self._predict(base, lnP)
        return self.point(self.problem(base.has_bed, "p", math.exp(lnP)), X0, base.own_scales, base, lnP)

    def at_Q(self, base: FamilyPoint, lnQ: float) -> FamilyPoint | None:
        lnP = base.lnP + base.dlnp_to_lnQ(lnQ)
        X0 = self._predict(base, lnP)
        return self.point(self.problem(base.has_bed, "Q", math.exp(lnQ)), X0, base.own_scales, base, lnP)

    def at_x0(self, base: FamilyPoint, x0: float) -> FamilyPoint | None:
        """A fully collisional point with the centreline at x0 = ln(nu_c - nu(0)) (p free)."""
        lnP = base.lnP + base.dlnp_to_x0(x0)
        X0 = self._predict(base, lnP)
        return self.point(self.problem(False, "x0", x0), X0, base.own_scales, base, lnP)

    def onset(self, base: FamilyPoint) -> FamilyPoint | None:
        """The bed onset from a fully collisional point: nu(0) = nu_c - eps_i with p free."""
        X0 = base.predict(base.dlnp_to_x0(onset_x0(base.lnP, self.params)))  # along the tangent alone
        return self.point(self.problem(False, "onset"), X0, base.own_scales, base)

    def fold(self, a: FamilyPoint, b: FamilyPoint) -> FamilyPoint | None:
        """dQ/dlnP = 0 between two points where it changes sign (brentq on the exact derivative)."""
        cache: dict[float, FamilyPoint] = {}

        def g(lnP: float) -> float:
            # predict from the nearest point found so far: the chord corrector then takes few steps
            near = sorted([a, b, *cache.values()], key=lambda q: abs(q.lnP - lnP))
            pt = self.at_p(near[0], lnP)
            if pt is None:
                pt = self.at_p(near[1], lnP)
            if pt is None:
                raise SolveError("fold refinement failed", reason="no_convergence")
            cache[lnP] = pt
            return pt.dlnQ_dlnp

        try:
            # p to 1e-9 relative: Q_max (flat there) is then exact to rounding, p_fold to well below 1e-6
            lnP = optimize.brentq(g, a.lnP, b.lnP, xtol=1e-9, rtol=1e-12)
        except (SolveError, ValueError):
            return None
        return cache.get(lnP) or self.at_p(a, lnP)


def onset_by_bisection(tr: Tracer, below: FamilyPoint, above: FamilyPoint, rtol: float = 1e-7) -> FamilyPoint | None:
    """The bed onset between a fully collisional point and one with a bed, by bisection in ln p."""
    lo, hi = below, above
    while hi.lnP - lo.lnP > rtol:
        mid = 0.5 * (lo.lnP + hi.lnP)
        try:
            m = tr.cold(math.exp(mid))
        except SolveError:
            return None
        if m.has_bed:
            hi = m
        else:
            lo = m
    # the last fully collisional point: nu(0) within rounding of nu_c - eps_i; polish it exactly
    return tr.onset(lo) or lo


def fold_past_onset(tr: Tracer, onset: FamilyPoint, started: FamilyPoint) -> FamilyPoint | None:
    """The fold between the bed onset and the first point with a bed: refined on the bed branch."""
    for frac in (1e-5, 1e-4):
        P = math.exp(onset.lnP) * (1.0 + frac)
        if P >= math.exp(started.lnP):
            break
        try:
            lo = tr.cold(P)
        except SolveError:
            continue
        if lo.has_bed and lo.dlnQ_dlnp > 0:
            tr.previous[id(started)] = lo
            return tr.fold(lo, started)
    return onset if abs(onset.dlnQ_dlnp) < 1e-6 else None
