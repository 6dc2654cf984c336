"""Integrations of single segments for a shooting system: counted, with the step budget of the variational
equations, and their sensitivities where the variational equations stall.

The variational equations stall where the state alone integrates, at a kink of the closures whose derivative
jumps (Torquato's g0 at nu = 0.49: dp/dnu jumps there, so the algebraic row's sensitivity jumps, and IDA's error
test cannot step over a jump in a solution component). `SegmentRuns` is what the chute's `ShootingSystem` and the
plane shear's Newton share: the budget that bounds the waste of a stall, and the sensitivities by pieces across
it (difference quotients over the kink), or by difference quotients of the whole segment.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..model.params import Params
from ..model.state import N_STATE
from .integrate import (
    COLLISIONAL,
    MAX_NUM_STEPS,
    MAX_SENS_STEPS,
    REGIONS,
    SegmentResult,
    consistent_start,
    integrate_segment,
)
from .tolerances import Tolerances


class Span(Protocol):
    """What a segment needs to be integrated alone: its region, differential start components, pressure, ends."""

    region: str
    start: np.ndarray
    pressure: float
    y_a: float
    y_b: float


class SegmentRuns:
    """Counted integrations of single segments with params and tol. plain_calls: the residual calls of the
    costliest integration of the last successful plain evaluation (given: a neighbour's), the basis of the
    step budget with the variational equations."""

    def __init__(self, params: Params, tol: Tolerances, plain_calls: int | None = None):
        self.params = params
        self.tol = tol
        self.n_integrations = 0
        self.nfev = 0
        self.plain_calls = plain_calls

    def _sens_budget(self) -> int:
        """IDA's step budget per output interval for the integrations with the variational equations.

        They take ~1.2x the residual calls of the state alone where they succeed. Where they stall (at a
        kink of the closures: Torquato's g0 at nu = 0.49, a derivative jump the variational equations
        see as a jump), the full budget cost ~40 000 calls twice per Jacobian; three times the calls of
        the plain run (before one, a neighbour's where given) bounds that waste; `_pieces` then crosses the kink.
        """
        if self.plain_calls is None:
            return MAX_SENS_STEPS
        return int(min(MAX_SENS_STEPS, max(2000, 3 * self.plain_calls)))

    def _run(self, region: str, start: np.ndarray, pressure: float, y_a: float, y_b: float, sens: bool = False):
        """One integration of a region from its differential start components (counted)."""
        Y0 = consistent_start(region, start, pressure, self.params)
        r = integrate_segment(
            region, Y0, y_a, y_b, pressure, self.params, tol=self.tol,
            events=region == COLLISIONAL, sensitivities=sens,
            max_num_steps=self._sens_budget() if sens else MAX_NUM_STEPS,
        )  # fmt: skip
        self.n_integrations += 1
        self.nfev += r.nfev
        return r

    def _pieces(self, sg: Span, stalled: SegmentResult) -> np.ndarray | None:
        """d(end)/d(start, pressure) of a segment whose variational integration stalled, by pieces.

        Up to just before the stall with the variational equations, across it (a piece of 2e-3 of the
        segment) by difference quotients, on from there with them again; the pieces' sensitivities are
        chained. None when a piece fails (difference quotients of the whole segment then).
        """
        diff = list(REGIONS[sg.region].differential)
        start, y0 = sg.start, sg.y_a
        across = 1e-3 * (sg.y_b - sg.y_a)
        S: np.ndarray | None = None  # d Y(y0) / d(start components, pressure) of the segment's start

        def chain(S_prev: np.ndarray | None, S_piece: np.ndarray) -> np.ndarray:
            if S_prev is None:
                return S_piece
            out = S_piece[:, :-1] @ S_prev[diff]  # through the piece's differential start components
            out[:, -1] += S_piece[:, -1]  # and its direct dependence on the pressure
            return out

        for _ in range(4):  # at most a few kinks in one segment
            y_f = float(stalled.y[-1])  # where it stalled: the kink lies just ahead
            if not y_f - across > y0 + across:
                return None
            a = self._run(sg.region, start, sg.pressure, y0, y_f - across, sens=True)
            if not a.success or a.stopped_by_event or a.sens is None:
                return None
            S = chain(S, a.sens)
            y_c = min(y_f + across, sg.y_b)
            b, S_b = self._quotients(sg.region, a.end[diff], sg.pressure, y_f - across, y_c)
            if S_b is None:
                return None
            S = chain(S, S_b)
            if y_c >= sg.y_b:
                return S
            start, y0 = b.end[diff], y_c
            c = self._run(sg.region, start, sg.pressure, y0, sg.y_b, sens=True)
            if c.success and not c.stopped_by_event and c.sens is not None:
                return chain(S, c.sens)
            if c.stopped_by_event or len(c.y) < 2:
                return None
            stalled = c
        return None

    def _quotients(
        self,
        region: str,
        start0: np.ndarray,
        pressure0: float,
        y_a: float,
        y_b: float,
        base: SegmentResult | None = None,
    ) -> tuple[SegmentResult, np.ndarray | None]:
        """An integration from start0 and d(end)/d(start0, pressure0) by forward differences.

        base: that integration, where the caller has just made it.
        """
        base = self._run(region, start0, pressure0, y_a, y_b) if base is None else base
        if not base.success or base.stopped_by_event:
            return base, None
        S = np.zeros((N_STATE, len(start0) + 1))
        for j in range(S.shape[1]):
            start, pressure = start0.copy(), pressure0
            if j < len(start):
                h = 1e-6 * max(1.0, abs(start[j]))
                start[j] += h
            else:
                h = 1e-6 * max(1.0, abs(pressure))
                pressure += h
            r = self._run(region, start, pressure, y_a, y_b)
            if not r.success or r.stopped_by_event:
                return r, None
            S[:, j] = (r.end - base.end) / h
        return base, S

    def stalled_sensitivities(self, sg: Span, stalled: SegmentResult) -> tuple[SegmentResult, np.ndarray | None]:
        """The state alone of a segment whose variational integration failed, and d(end)/d(start, pressure) by
        pieces across the stall or, failing that, by difference quotients of the whole segment (None where the
        state alone fails too)."""
        plain = self._run(sg.region, sg.start, sg.pressure, sg.y_a, sg.y_b)
        S = self._pieces(sg, stalled) if plain.success and not plain.stopped_by_event and len(stalled.y) > 1 else None
        if S is None:  # from the plain run just made, not a second one
            plain, S = self._quotients(sg.region, sg.start, sg.pressure, sg.y_a, sg.y_b, base=plain)
        return plain, S
