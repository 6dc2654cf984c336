"""The multiple-shooting system: the unknown vector, the segments it defines, the matching equations.

Layout, from the centreline y = 0 to the wall y = R:

    with a bed:    bed [0, h2] in m_bed segments, then collisional [h2, R] in m_coll segments
    without:       collisional [0, R] in m_coll segments

Unknowns (the vector X, laid out by `UnknownLayout` and nowhere else):
    no bed:  x0 = ln(nu_c - nu(0)), u0, lnP, then (x, s, u, z, I) at each inner join
    bed:     lw0 = ln w(0), u0, h2, lw_i = ln w at the bed surface, then (s, u, z, lw, I) at each inner
             join of the bed, (s, u, z, I) at the start of the collisional flow, (x, s, u, z, I) at
             each inner join of the collisional flow.
At the centreline s = z = I = 0. The bed surface is where nu = nu_c (lw = lw_i); the collisional flow
starts at nu = nu_c - eps_i (x = ln eps_i) with s, u, q, w, I continuous (ERRATA 5). The pressures follow
from lw_i: P_bed = p_bed(nu_c, w_i), P = p_coll(nu_c - eps_i, w_i).

Equations: continuity at every join, the bed-surface conditions, the wall slip (4.1) and energy (4.3)
conditions, and one parametrising `Condition`: I(R) = Q, ln p = ln P, the centreline volume fraction, or
(no bed) the bed onset nu(0) = nu_c - eps_i. The Jacobian is exact: the variational equations are
integrated beside each segment (difference quotients where they fail).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.interface import Surface, onset_residual, surface
from ..model.params import Params
from ..model.state import N_STATE, State
from ..model.walls import wall_jacobian, wall_residuals
from .integrate import (
    BED,
    COLLISIONAL,
    MAX_SENS_STEPS,
    REGIONS,
    SegmentResult,
    SegmentTask,
    consistent_start,
    integrate_segments,
)
from .layout import ShootingProblem, UnknownLayout
from .tolerances import Tolerances
from .variational import SegmentRuns


@dataclass
class Segment:
    """One segment of an iterate: its start (differential components), pressure and extent, and their
    derivatives with respect to X."""

    region: str
    start: np.ndarray  # the 5 differential components, ordered as REGIONS[region].differential
    dstart: np.ndarray  # (5, n)
    pressure: float  # ln P (collisional) or P_bed (bed)
    dpressure: np.ndarray  # (n,)
    y_a: float
    y_b: float
    dlength: np.ndarray  # d(y_b - y_a)/dX


@dataclass
class Evaluation:
    """The shooting residuals F(X) (and Jacobian) with the segment integrations behind them."""

    F: np.ndarray
    J: np.ndarray | None
    segments: list[SegmentResult]
    failure: str | None = None
    Q: float = math.nan  # I(R)
    dQ: np.ndarray | None = None  # dI(R)/dX
    lnP: float = math.nan  # ln of the wall pressure
    dlnP: np.ndarray | None = None  # d lnP / dX

    @property
    def max_residual(self) -> float:
        return float(np.max(np.abs(self.F))) if self.failure is None else math.inf


class ShootingSystem(SegmentRuns):
    """Residuals and exact Jacobian of the multiple-shooting equations of one problem. plain_calls: the residual
    calls of the costliest integration of its last successful plain evaluation (given: a neighbour's)."""

    def __init__(
        self,
        problem: ShootingProblem,
        params: Params,
        tol: Tolerances,
        scales: np.ndarray,
        plain_calls: int | None = None,
    ):
        super().__init__(params, tol, plain_calls)
        self.problem = problem
        self.scales = np.asarray(scales, dtype=float)  # per state component (6,), for continuity residuals
        self.n = problem.n
        self._surface: tuple[float, Surface] | None = None  # (lw_i, the bed surface's collisional side)

    @property
    def unknowns(self) -> UnknownLayout:
        return self.problem.unknowns

    def wall_pressure(self, X: np.ndarray) -> tuple[float, np.ndarray, float]:
        """(ln P, d lnP/dX, P_bed or NaN) of an iterate."""
        lay, eye = self.unknowns, np.eye(self.n)
        if lay.has_bed:
            i = lay.index("lw_i")
            srf = self.surface(X)
            return srf.lnP, srf.dlnP_dlw * eye[i], srf.P_bed
        i = lay.index("lnP")
        return float(X[i]), eye[i], math.nan

    def surface(self, X: np.ndarray) -> Surface:
        """The collisional side of the bed surface of an iterate with a bed (model/interface.py), kept for the last
        lw_i: the limit surface (eps_i = 0) is a root search."""
        lw_i = float(X[self.unknowns.index("lw_i")])
        if self._surface is None or self._surface[0] != lw_i:
            self._surface = (lw_i, surface(lw_i, self.params))
        return self._surface[1]

    def segments(self, X: np.ndarray) -> list[Segment]:
        """The segments that the unknowns X define, from the centreline to the wall."""
        lay, n = self.unknowns, self.n
        R = self.problem.R
        eye = np.eye(n)
        lnP, dlnP, P_bed = self.wall_pressure(X)
        segs: list[Segment] = []
        for i in range(lay.n_segments):
            region = lay.region(i)
            diff = REGIONS[region].differential
            if i == 0:
                full = np.zeros(N_STATE)
                dfull = np.zeros((N_STATE, n))
                full[State.U] = X[lay.index("u0")]
                dfull[State.U, lay.index("u0")] = 1.0
                head_v = State.LW if lay.has_bed else State.V  # lw0 (bed) or x0 (collisional)
                i_head = lay.index("lw0" if lay.has_bed else "x0")
                full[head_v] = X[i_head]
                dfull[head_v, i_head] = 1.0
                start, dstart = full[list(diff)], dfull[list(diff)]
            else:
                join = lay.joins[i - 1]
                if join.surface:  # x of the collisional side: ln eps_i, or the limit surface's x(lw_i)
                    srf = self.surface(X)
                    start = np.concatenate([[srf.x], X[join.unknowns]])
                    dstart = np.zeros((len(diff), n))
                    dstart[0] = srf.dx_dlw * eye[lay.index("lw_i")]
                    dstart[1:] = eye[join.unknowns]
                else:
                    start, dstart = X[join.unknowns].copy(), eye[join.unknowns]
            if lay.has_bed:
                h2 = float(X[lay.index("h2")])
                dh2 = eye[lay.index("h2")]
                if region == BED:
                    y_a, y_b = h2 * i / lay.m_bed, h2 * (i + 1) / lay.m_bed
                    dlength = dh2 / lay.m_bed
                    pressure, dpressure = P_bed, P_bed * eye[lay.index("lw_i")]  # P_bed is linear in w_i
                else:
                    j = i - lay.m_bed
                    h1 = R - h2
                    y_a, y_b = h2 + h1 * j / lay.m_coll, h2 + h1 * (j + 1) / lay.m_coll
                    dlength = -dh2 / lay.m_coll
                    pressure, dpressure = lnP, dlnP
            else:
                y_a, y_b = R * i / lay.m_coll, R * (i + 1) / lay.m_coll
                dlength = np.zeros(n)
                pressure, dpressure = lnP, dlnP
            segs.append(Segment(region, np.asarray(start, float), dstart, pressure, dpressure, y_a, y_b, dlength))
        return segs

    def task(self, sg: Segment, events: bool | None = None) -> SegmentTask:
        """The integration of one segment (collisional segments watch their failure events)."""
        Y0 = consistent_start(sg.region, sg.start, sg.pressure, self.params)
        ev = sg.region == COLLISIONAL if events is None else events  # the bed surface is an unknown, not an event
        return SegmentTask(sg.region, Y0, sg.y_a, sg.y_b, sg.pressure, ev)

    def _integrate(self, tasks: list[SegmentTask], sensitivities: bool, n_out: int | None) -> list[SegmentResult]:
        budget = self._sens_budget() if sensitivities else MAX_SENS_STEPS
        results = integrate_segments(
            tasks,
            self.params,
            sensitivities=sensitivities,
            tol=self.tol,
            n_out=n_out,
            # a failure event ends the evaluation as a failure: watched by the residual, root-found only
            # in the rare run where one fires (the same results at ~40 % fewer callbacks)
            watch_events=True,
            sens_max_steps=budget,
        )
        self.n_integrations += len(tasks)
        self.nfev += sum(r.nfev for r in results)
        if not sensitivities and all(r.success for r in results):
            self.plain_calls = max(r.nfev for r in results)
        return results

    def evaluate(self, X: np.ndarray, jac: bool = True, n_out: int | None = None) -> Evaluation:
        """F(X) and, with jac, dF/dX; a failed integration or an iterate outside the domain is a failure."""
        try:
            return self._evaluate(np.asarray(X, dtype=float), jac, n_out)
        except (ValueError, OverflowError, ZeroDivisionError, np.linalg.LinAlgError) as exc:
            # an iterate outside the physical domain (e.g. overflow of exp(lw)): a failed evaluation
            return Evaluation(np.full(self.n, np.nan), None, [], f"invalid iterate: {exc}")

    def _evaluate(self, X: np.ndarray, jac: bool, n_out: int | None) -> Evaluation:
        lay, prm, n = self.unknowns, self.params, self.n
        if not np.all(np.isfinite(X)):
            return Evaluation(np.full(n, np.nan), None, [], "non-finite unknowns")
        segs = self.segments(X)
        if any(not sg.y_b > sg.y_a for sg in segs):
            return Evaluation(np.full(n, np.nan), None, [], "non-positive region width")
        results = self._integrate([self.task(sg) for sg in segs], jac, n_out)
        ends: list[np.ndarray] = []
        dends: list[np.ndarray] = []
        for i, (sg, r) in enumerate(zip(segs, results, strict=True)):
            S = r.sens
            if jac and not r.success:
                # the variational equations can stall where the state alone integrates (at a kink of
                # the closures): the state alone, and its sensitivities by pieces across the stall or,
                # failing that, by difference quotients of the whole segment
                plain, S = self.stalled_sensitivities(sg, r)
                r = results[i] = plain
            if not r.success or r.stopped_by_event:
                return Evaluation(np.full(n, np.nan), None, results[: i + 1], f"{sg.region}: {r.reason}")
            ends.append(r.end)
            if jac:
                # S (6, 6): d end / d (5 differential start components, pressure)
                d = S[:, :-1] @ sg.dstart + np.outer(S[:, -1], sg.dpressure) + np.outer(r.end_derivative, sg.dlength)
                dends.append(d)
        eye = np.eye(n)
        F: list[float] = []
        Jrows: list[np.ndarray] = []
        sc = self.scales

        def add(value: float, drow: np.ndarray | None) -> None:
            F.append(value)
            if jac:
                Jrows.append(drow)

        for join in lay.joins:
            e = ends[join.segment]
            de = dends[join.segment] if jac else None
            if join.surface:  # the bed surface: nu = nu_c on the bed side <=> lw = lw_i
                i_lwi = lay.index("lw_i")
                add(e[State.LW] - X[i_lwi], (de[State.LW] - eye[i_lwi]) if jac else None)
            for c, comp in enumerate(join.components):
                k = join.unknowns.start + c
                add((e[comp] - X[k]) / sc[comp], ((de[comp] - eye[k]) / sc[comp]) if jac else None)
        # the wall: slip (4.1) and energy (4.3)
        e = ends[-1]
        slip, energy = wall_residuals(e, prm)
        WJ = wall_jacobian(e, prm) @ dends[-1] if jac else None
        add(slip, WJ[0] if jac else None)
        add(energy, WJ[1] if jac else None)
        # the parametrising condition
        lnP, dlnP, _ = self.wall_pressure(X)
        dQ = dends[-1][State.I] if jac else None
        cond = self.problem.condition
        if cond.kind == "Q":
            add(e[State.I] / cond.value - 1.0, (dQ / cond.value) if jac else None)
        elif cond.kind == "p":
            add(lnP - math.log(cond.value), dlnP)
        elif cond.kind == "x0":
            add(X[lay.index("x0")] - cond.value, eye[lay.index("x0")])
        else:  # onset: nu(0) = nu_c - eps_i, or the limit's centreline state next to the singular line
            i0 = lay.index("x0")
            r, r_x0, r_lnP = onset_residual(float(X[i0]), lnP, prm)
            add(r, r_x0 * eye[i0] + r_lnP * dlnP)
        J = np.vstack(Jrows) if jac else None
        return Evaluation(np.asarray(F), J, results, Q=float(e[State.I]), dQ=dQ, lnP=lnP, dlnP=dlnP)


def pressure_tangent(ev: Evaluation) -> tuple[np.ndarray, float]:
    """dX/dlnP along the family through a solution, and d lnQ / d lnP there.

    The Jacobian with its parametrising row replaced by d lnP/dX, solved against the unit vector of
    that row: the direction in which the solution moves when only the wall pressure changes.
    """
    J = ev.J.copy()
    J[-1] = ev.dlnP
    rhs = np.zeros(len(J))
    rhs[-1] = 1.0
    t = np.linalg.solve(J, rhs)
    return t, float(ev.dQ @ t) / ev.Q
