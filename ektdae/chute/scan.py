"""The scan of Q(p) for a given flow rate: single shots up from a dilute flow until two bracket I(R) = Q on
the branch asked for, on which side of the fold they lie, or why there is none (Q above Q_max, the singular
line). The cold solve given Q uses it where the walk along the family (`walk`) does not get there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from ..engine.tolerances import Tolerances
from ..errors import SolveError
from ..model.params import Params
from .guess import SingleShot, hint_of, single_shoot_given_p

#: The largest factor between two pressures of the scan of Q(p) (where no solution is found, the step shrinks).
SCAN_FACTOR = 1.25


@dataclass
class FlowRateGuess:
    """A start for a given Q: two single shots a, b on one side of the fold with Q between their flow rates,
    and the branch the scan found them on ("low" before the first maximum of Q(p), "high" after it)."""

    Q: float
    branch: str
    a: SingleShot
    b: SingleShot
    R: float
    params: Params
    tol: Tolerances

    @property
    def p_range(self) -> tuple[float, float]:
        return min(self.a.P, self.b.P), max(self.a.P, self.b.P)

    def interpolated(self, rtol: float = 0.02, max_shots: int = 6) -> SingleShot:
        """A single shot with Q within rtol of the target: regula falsi (Illinois) in (ln p, ln Q) between
        a and b; a rough start is enough, multiple shooting with I(R) = Q polishes it."""
        target = math.log(self.Q)
        a, b = self.a, self.b
        fa, fb = math.log(a.Q) - target, math.log(b.Q) - target
        best = a if abs(fa) < abs(fb) else b
        side = 0
        for _ in range(max_shots):
            la, lb = math.log(a.P), math.log(b.P)
            lnP = lb - fb * (lb - la) / (fb - fa) if fb != fa else 0.5 * (la + lb)
            near = a if abs(lnP - la) < abs(lnP - lb) else b
            m = single_shoot_given_p(math.exp(lnP), self.R, self.params, self.tol, hint=hint_of(near))
            fm = math.log(m.Q) - target
            if abs(fm) < abs(math.log(best.Q) - target):
                best = m
            if abs(fm) < rtol:
                return m
            if np.sign(fm) == np.sign(fb):  # m replaces b; a stays: halve its weight (Illinois)
                b, fb = m, fm
                if side == -1:
                    fa /= 2.0
                side = -1
            else:
                a, fa = m, fm
                if side == 1:
                    fb /= 2.0
                side = 1
        return best

    def refined(self) -> SingleShot:
        """The single shot at the p where Q(p) = Q to 1e-4 in ln p (brentq over single shots; slower)."""
        return _refine_Q(self.a, self.b, self.Q, self.R, self.params, self.tol)


#: The scan of Q(p) for a given Q (`single_shot_for_Q`). It starts at a dilute flow, p = SCAN_START x R,
#: halving p (at most MAX_HALVINGS times) until Q(p) is below the target.
SCAN_START = 0.1
MAX_HALVINGS = 30
#: Where a shot fails the step in ln p is divided by SHRINK, at most MAX_SHRINKS times in a row: on the
#: dense branch p saturates (Q falling steeply, no solution beyond) and the family ends just above the
#: last sample. Past that a gap is stepped over; after MAX_GAPS gaps in a row the scan ends.
SHRINK = 4.0
MAX_SHRINKS = 6
MAX_GAPS = 3
#: The search step of the 1-d shooting unknown around its hint: from the last sample, or (tighter) from
#: the extrapolation of the last two samples along ln p.
HINT_STEP = 0.05
HINT_STEP_EXTRAPOLATED = 0.01
#: Two samples closer than this in ln p do not extrapolate.
MIN_DLNP = 1e-9
#: Past the fold the scan ends where Q(p) falls below SCAN_END_FRACTION of the target, or after MAX_SAMPLES.
SCAN_END_FRACTION = 0.05
MAX_SAMPLES = 80


def single_shot_for_Q(Q: float, R: float, params: Params, tol: Tolerances, branch: str) -> FlowRateGuess:
    """Two single shots that bracket I(R) = Q on the requested branch, found along Q(p).

    The scan starts at a dilute flow and steps up in ln p; it records on which side of the first
    maximum of Q(p) (the fold) the bracket lies. Where it finds no bracket it raises a SolveError naming
    why: Q above the largest flow rate found (Q_max), the singular line, or no solution.
    """
    scan = _FlowRateScan(Q, R, params, tol, branch, [_dilute_end(Q, R, params, tol)])
    guess = scan.run() or scan.near_fold()
    if guess is None:
        raise scan.refusal()
    return guess


def _dilute_end(Q: float, R: float, params: Params, tol: Tolerances) -> SingleShot:
    """A dilute single shot with Q(p) below Q: from p = SCAN_START R, halving p."""
    P = SCAN_START * R
    hint = None
    for _ in range(MAX_HALVINGS):
        shot = single_shoot_given_p(P, R, params, tol, hint=hint)
        if shot.Q < Q:
            return shot
        hint = hint_of(shot)
        P /= 2.0
    raise SolveError(f"no dilute solution with Q below {Q:g} found for R = {R:g}", reason="no_solution")


@dataclass
class _FlowRateScan:
    """The scan of Q(p) up from the dilute end: its samples, whether it passed the fold, and why shots failed."""

    Q: float
    R: float
    params: Params
    tol: Tolerances
    branch: str
    samples: list[SingleShot]
    fold_passed: bool = False
    reasons: list[SolveError] = field(default_factory=list)
    top: SingleShot | None = None  # the maximum of Q(p) near the fold, where `near_fold` located it

    def found(self, a: SingleShot, b: SingleShot, side: str) -> FlowRateGuess:
        return FlowRateGuess(self.Q, side, a, b, self.R, self.params, self.tol)

    def run(self) -> FlowRateGuess | None:
        """Step up in ln p (at most ln SCAN_FACTOR, shrinking where shots fail) until a bracket of Q on the
        branch asked for; None where the scan ends without one."""
        Q, samples = self.Q, self.samples
        hint = hint_of(samples[-1])
        max_step = math.log(SCAN_FACTOR)  # the largest step of the scan in ln p
        step = max_step
        failures = shrinks = 0
        P_from = samples[-1].P
        hint_step = HINT_STEP
        while True:
            P_next = P_from * math.exp(step)
            s0, s1 = (samples[-2], samples[-1]) if len(samples) >= 2 else (None, None)
            if s0 is not None and s1.has_bed == s0.has_bed and abs(math.log(s1.P / s0.P)) > MIN_DLNP:
                # extrapolate the 1-d unknown along ln p from the last two samples: a tight bracket
                slope = (s1.shooting_unknown - s0.shooting_unknown) / math.log(s1.P / s0.P)
                hint = (s1.has_bed, s1.shooting_unknown + slope * math.log(P_next / s1.P))
                hint_step = HINT_STEP_EXTRAPOLATED
            try:
                nxt = single_shoot_given_p(P_next, self.R, self.params, self.tol, hint=hint, hint_step=hint_step)
            except SolveError as exc:
                self.reasons.append(exc)
                if shrinks < MAX_SHRINKS:
                    step /= SHRINK  # approach the end of the family in shorter steps
                    shrinks += 1
                    continue
                failures += 1  # a gap in the scan; the family may continue at higher p
                if failures > MAX_GAPS:
                    return None
                P_from, step, shrinks = P_next, max_step, 0
                continue
            failures = shrinks = 0
            step = min(max_step, 2.0 * step)
            P_from = nxt.P
            samples.append(nxt)
            hint = hint_of(nxt)
            hint_step = HINT_STEP
            bracket = self._bracket(nxt)
            if bracket is not None:
                return bracket
            if self.fold_passed and nxt.Q < SCAN_END_FRACTION * Q:
                return None
            if len(samples) > MAX_SAMPLES:
                return None

    def _bracket(self, nxt: SingleShot) -> FlowRateGuess | None:
        """The bracket the newest sample closes on the branch asked for (noting the fold when Q(p) falls)."""
        Q, samples = self.Q, self.samples
        if self.branch == "low" and nxt.Q >= Q:
            return self.found(samples[-2], samples[-1], "high" if self.fold_passed else "low")
        if nxt.Q < samples[-2].Q:
            self.fold_passed = True
        if self.fold_passed and self.branch == "high" and nxt.Q <= Q and samples[-2].Q >= Q:
            return self.found(samples[-2], samples[-1], "high")
        return None

    def near_fold(self) -> FlowRateGuess | None:
        """Q near the fold, above every sample: locate the maximum of Q(p) between the neighbours of the best
        sample, then bracket Q on the requested side of it."""
        samples, Q = self.samples, self.Q
        i = int(np.argmax([s.Q for s in samples]))
        if not (self.fold_passed and 0 < i < len(samples) - 1):
            return None
        self.top = _maximise_Q(samples[i - 1], samples[i], samples[i + 1], self.R, self.params, self.tol)
        if Q <= self.top.Q:
            if self.branch == "low":
                below = [s for s in samples if s.P < self.top.P and s.Q < Q]
                if below:
                    return self.found(below[-1], self.top, "low")
            else:
                above = [s for s in samples if s.P > self.top.P and s.Q < Q]
                if above:
                    return self.found(self.top, above[0], "high")
        return None

    def refusal(self) -> SolveError:
        """Why the scan found no bracket: Q above the largest flow rate it found, the singular line, or none."""
        Q, R, params = self.Q, self.R, self.params
        Qmax = max(s.Q for s in self.samples)
        if self.top is not None:
            Qmax = max(Qmax, self.top.Q)
        if Q > Qmax:
            return SolveError(
                f"Q = {Q:g} is above the maximum steady flow rate Q_max ~ {Qmax:.4g} for R = {R:g} "
                f"(e_n = {params.e_n}, mu = {params.mu}, k_n = {params.k_n:g}): no steady solution exists",
                reason="above_max_flow_rate",
            )
        singular = [e for e in self.reasons if e.reason == "singular_line"]
        if singular:
            return SolveError(
                f"no solution with Q = {Q:g} on the {self.branch} branch for R = {R:g}: {singular[0]}",
                reason="singular_line",
            )
        return SolveError(
            f"no solution with Q = {Q:g} found on the {self.branch} branch for R = {R:g}", reason="no_solution"
        )


def _maximise_Q(a: SingleShot, m: SingleShot, b: SingleShot, R: float, params: Params, tol: Tolerances) -> SingleShot:
    """The single shot at the maximum of Q(p) between a and b (m the best sample between them)."""
    store: dict[float, SingleShot] = {}

    def negQ(lnP: float) -> float:
        s = single_shoot_given_p(math.exp(lnP), R, params, tol, hint=hint_of(m))
        store[lnP] = s
        return -s.Q

    res = optimize.minimize_scalar(
        negQ, bounds=(math.log(a.P), math.log(b.P)), method="bounded", options={"xatol": 1e-7}
    )
    best = store.get(res.x) or min(store.values(), key=lambda s: -s.Q)
    return best if best.Q >= m.Q else m


def _refine_Q(a: SingleShot, b: SingleShot, Q: float, R: float, params: Params, tol: Tolerances) -> SingleShot:
    """Bisect ln p between two single shots that bracket Q (brentq on Q(p) - Q)."""
    store = {}

    def f(lnP: float) -> float:
        near = a if abs(lnP - math.log(a.P)) < abs(lnP - math.log(b.P)) else b
        s = single_shoot_given_p(math.exp(lnP), R, params, tol, hint=hint_of(near))
        store[lnP] = s
        return s.Q - Q

    # a rough p is enough: the Q-given multiple shooting finds the exact one
    try:
        lnP = optimize.brentq(f, math.log(a.P), math.log(b.P), xtol=1e-4, rtol=1e-6)
    except ValueError as exc:  # a NaN from a failed shot inside the bracket
        raise SolveError(
            f"could not bracket Q = {Q:g} between p = {a.P:.6g} and {b.P:.6g} ({exc})", reason="no_convergence"
        ) from exc
    return store.get(lnP) or single_shoot_given_p(math.exp(lnP), R, params, tol)
