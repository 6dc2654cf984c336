"""Newton's method on the plane-shear shooting equations, within a bounded amount of work.

`Shooting` evaluates the equations of one case (continuity at the joins, the wall conditions, the mean volume
fraction) and their exact Jacobian; `newton` solves them from a start. Every evaluation counts its IDA residual
calls against a `Work` budget shared by everything one solve tries (its starts, its continuation in the gap), so
that a solve ends in bounded time with a result or a SolveError.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..engine.integrate import integrate_segments
from ..engine.variational import SegmentRuns
from ..errors import SolveError
from ..model.state import State
from .problem import JOIN, MAX_ITER, MIN_STEP, Case, segment_tasks, segments, stall_hint, wall_conditions

#: IDA residual calls one solve may spend over all it tries: a minute or two of one core (measured: H = 18,
#: 3e3 to 5e4 calls in 0.4 to 2 s; H = 100 and 200, by continuation, 7e4 and 1.1e5 calls in 2.6 and 5 s).
MAX_RESIDUAL_CALLS = 2_000_000


@dataclass
class Work:
    """The IDA residual calls a solve has spent, against its budget."""

    calls: int = 0
    limit: int | None = None  # MAX_RESIDUAL_CALLS, read when the solve starts

    def __post_init__(self) -> None:
        if self.limit is None:
            self.limit = MAX_RESIDUAL_CALLS

    def spend(self, calls: int) -> None:
        self.calls += calls
        if self.calls > self.limit:
            raise BudgetExhausted(
                f"plane shear spent its budget of {self.limit} IDA residual calls without converging",
                reason="no_convergence",
            )


class BudgetExhausted(SolveError):
    """The solve's work budget is spent: no start or step may be tried any more."""


class Shooting(SegmentRuns):
    """The plane-shear shooting equations of one case: F(X) (continuity at the joins, the wall conditions, the
    mean volume fraction) and its exact Jacobian, with the chute's treatment of a stalled variational
    integration (`engine.variational`: Torquato's g0 at nu = 0.49)."""

    def __init__(self, case: Case, work: Work):
        super().__init__(case.params, case.tol)
        self.case = case
        self.work = work
        self.closest = math.inf  # the closest approach nu_c - nu of the last evaluation's integrations

    def evaluate(self, X: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """F(X) and, with jacobian, dF/dX. SolveError(guess_failed) if a segment stops before its end;
        BudgetExhausted once the solve's work is spent."""
        before = self.nfev
        try:
            return self._evaluate(X, jacobian)
        finally:
            self.work.spend(self.nfev - before)

    def _evaluate(self, X: np.ndarray, jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        case = self.case
        segs = segments(case, X)
        tasks = segment_tasks(case, X)
        out = integrate_segments(
            tasks, case.params, sensitivities=jacobian, tol=case.tol, sens_max_steps=self._sens_budget()
        )
        self.n_integrations += len(out)
        self.nfev += sum(r.nfev for r in out)
        if not jacobian and all(r.success for r in out):
            self.plain_calls = max(r.nfev for r in out)
        sens = []
        for k, r in enumerate(out):
            S = r.sens
            if jacobian and not r.success:
                r, S = self.stalled_sensitivities(segs[k], r)
                out[k] = r
                if S is None and r.success and not r.stopped_by_event:
                    raise SolveError("the plane-shear sensitivities failed where the state integrates",
                                     reason="guess_failed")  # fmt: skip
            if not r.success or r.stopped_by_event:
                raise SolveError(f"a plane-shear segment did not reach its end: {r.reason}", reason="guess_failed")
            sens.append(S)
        self.closest = min(float(np.exp(np.min(r.Y[:, State.X]))) for r in out)  # min nu_c - nu of the run
        return self._residuals(X, [r.end for r in out], sens if jacobian else None)

    def _residuals(self, X: np.ndarray, ends: list[np.ndarray], sens: list[np.ndarray] | None):
        """F from the segments' end states, and J from their sensitivities d end / d(x, s, u, z, I, ln P)."""
        case = self.case
        n = X.size
        F = np.empty(n)
        J = np.zeros((n, n)) if sens is not None else None
        for k, E in enumerate(ends):
            rows = slice(4 * k, 4 * k + 4) if k < case.m - 1 else slice(n - 3, n)
            if k < case.m - 1:
                F[rows] = E[list(JOIN)] - X[3 + 4 * k : 7 + 4 * k]
            else:
                Fw, Jw = wall_conditions(case.wall, E, case.params)
                F[rows] = [*Fw, E[State.I] / case.half_gap - case.nu_mean]
            if J is None:
                continue
            S = sens[k]  # d E / d(x, s, u, z, I at the start, ln P): the differential components, then the pressure
            dE = np.vstack([S[list(JOIN)]]) if k < case.m - 1 else np.vstack([Jw @ S, S[State.I] / case.half_gap])
            J[rows, 1] += dE[:, 1]  # s0
            J[rows, 2] += dE[:, 5]  # ln P
            if k == 0:
                J[rows, 0] += dE[:, 0]  # x0
            else:
                cols = [3 + 4 * (k - 1) + j for j in range(4)]  # (x, u, z, I) of the join at the segment's start
                J[rows, cols] += dE[:, [0, 2, 3, 4]]
            if k < case.m - 1:
                J[rows, 3 + 4 * k : 7 + 4 * k] -= np.eye(4)
        return F, J


def newton(case: Case, X: np.ndarray, work: Work) -> tuple[np.ndarray, float, int]:
    """Newton's method with the exact Jacobian and a backtracking line search on max |F| (its trials without
    the Jacobian, which is evaluated at the step taken).

    Returns (X, max |F|, iterations); SolveError(no_convergence) when it does not get below root_tol.
    """
    system = Shooting(case, work)
    F, J = system.evaluate(X)
    norm = float(np.max(np.abs(F)))
    for it in range(MAX_ITER):
        if norm < case.tol.root_tol:
            return X, norm, it
        step = np.linalg.solve(J, -F)
        lam = 1.0
        while True:
            trial = X + lam * step
            try:
                Ft, _ = system.evaluate(trial, jacobian=False)
                nt = float(np.max(np.abs(Ft)))
            except BudgetExhausted:
                raise
            except (SolveError, ArithmeticError, ValueError):  # a trial step out of the physical states
                nt = math.inf
            if nt < (1.0 - 1e-4 * lam) * norm or (lam < 1.0 and nt < norm):
                X, F, norm = trial, Ft, nt
                if norm >= case.tol.root_tol:
                    _, J = system.evaluate(X)
                break
            lam /= 2.0
            if lam < MIN_STEP:
                said = f"plane-shear Newton stalled at max |F| = {norm:.3g} after {it} iterations"
                raise SolveError(said + stall_hint(case, norm, system.closest), reason="no_convergence", residual=norm)
    said = f"plane-shear Newton did not converge in {MAX_ITER} iterations: max |F| = {norm:.3g}"
    raise SolveError(said + stall_hint(case, norm, system.closest), reason="no_convergence", residual=norm)
