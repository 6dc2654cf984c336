"""Newton drivers for the shooting equations: MINPACK's hybrid method, damped exact Newton, chord."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy import optimize

from ..model.params import Params
from .layout import ShootingProblem
from .shooting import Evaluation, ShootingSystem
from .tolerances import Tolerances


@dataclass
class NewtonResult:
    """The best iterate reached, whether it meets the tolerance, and what it cost."""

    X: np.ndarray
    residual: float  # max |scaled residual| at X
    jacobian_evaluations: int
    residual_evaluations: int
    message: str  # why it was accepted, or why not
    success: bool
    system: ShootingSystem
    #: the plain evaluation at X with dense output, where the driver made it (the drivers' n_out)
    evaluation: Evaluation | None = None
    #: the evaluation with the Jacobian at X, where the driver made one (the tangent there:
    #: `point.FamilyPoint.of`); `newton` (MINPACK) makes none at its solution
    jacobian: Evaluation | None = None


#: A converged iterate whose residual is above root_tol / POLISH gets one more step (kept if it is better):
#: a result accepted at 4.5e-9 (just below root_tol 5e-9) was measured 7.7e-9 off in the bed width h2
#: (R = 14, Q = 250), one that Newton had taken to the integration noise (~1e-10 .. 1e-9) 5e-10. Below
#: root_tol / POLISH the extra step would mostly reshuffle the noise.
POLISH = 2.0

#: `newton_warm` integrates at LOOSE x the tolerances while the residual is above FAR x rtol (1e-4 at the
#: default rtol 1e-11: 1000x the noise of such an integration, ~1e-7 at rtol 1e-9, docs/numerics.md); the
#: steps and their Broyden updates do not need more, and convergence is judged at the full tolerances.
LOOSE = 100.0
FAR = 1e7

#: ... and makes its plain evaluations with dense output (for the Dataset) from residuals below NEAR x
#: root_tol (1e-6 at the default 5e-9), from where its steps converged in one more (they contract by 1e-2
#: .. 1e-3 there); a dense output costs ~0.2x an evaluation, a re-integration for the Dataset one.
NEAR = 200.0


#: Broyden's update is skipped where step . H dF is below this (no information along the step).
DEGENERATE = 1e-300


def broyden_update(H: np.ndarray, step: np.ndarray, dF: np.ndarray) -> np.ndarray:
    """Broyden's ("good") rank-one update of an inverse Jacobian H after a step that changed F by dF: the
    updated H maps dF to step (the secant condition), and agrees with H on directions orthogonal to H^T step.
    The one Broyden core of `newton_chord` and `newton_warm`."""
    HdF = H @ dF
    denom = float(step @ HdF)
    if abs(denom) > DEGENERATE:
        H = H + np.outer(step - HdF, step @ H) / denom
    return H


def _inverse(J: np.ndarray) -> np.ndarray | None:
    """The inverse of a Jacobian for Broyden's iterations; None where it is singular or not finite.

    numpy's inv, not scipy's lu_solve against the identity: that multi-column solve woke scipy's OpenBLAS
    threads, which then spin and took a second core (trace R=12: 10.1 s of process time for 7.1 s of wall
    time).
    """
    try:
        H = np.linalg.inv(J)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return H if np.all(np.isfinite(H)) else None


def _accepted(driver: str, residual: float, tol: Tolerances) -> str:
    return f"converged ({driver}): max scaled residual {residual:.3g} < root_tol {tol.root_tol:g}"


#: `newton`: the residual MINPACK is given for a failed evaluation (it then shortens its step); MINPACK's
#: budget of evaluations; its xtol, far below the residual tolerance (convergence is judged by the residual,
#: not by MINPACK); and the plain Newton steps from the best iterate where hybrj stalls.
FAILED_RESIDUAL = 1e3
MAXFEV = 100
XTOL = 1e-14
STALL_STEPS = 6


class _Converged(Exception):
    """Raised from inside MINPACK's callbacks once an evaluation meets root_tol: stop there."""


def newton(prob: ShootingProblem, X0: np.ndarray, params: Params, tol: Tolerances, scales: np.ndarray) -> NewtonResult:
    """Solve the shooting equations with scipy.optimize.root (MINPACK hybrj) and the exact Jacobian.

    The residual is evaluated without sensitivities (cheap); the Jacobian, from the variational
    equations, only when MINPACK asks for it. Plain Newton steps from the best point follow where
    hybrj stalls on its Broyden-updated Jacobian. The iteration stops at the first evaluation below
    root_tol: MINPACK's own tests (xtol) never pass at the integration noise, so it went on for ~15
    more evaluations that only reshuffled the noise.
    """
    system = ShootingSystem(prob, params, tol, scales)
    count = {"n": 0, "nj": 0, "best": math.inf, "bestX": np.array(X0, dtype=float)}
    # scipy checks fun and jac at X0 before MINPACK evaluates both there again: answer repeats from here
    last: dict[bool, tuple[bytes, np.ndarray]] = {}

    def fun(X: np.ndarray) -> np.ndarray:
        key = X.tobytes()
        if False in last and last[False][0] == key:
            return last[False][1].copy()
        count["n"] += 1
        ev = system.evaluate(X, jac=False)
        F = np.full(system.n, FAILED_RESIDUAL) if ev.failure is not None else ev.F
        last[False] = (key, F)
        if ev.failure is None:
            norm = ev.max_residual
            if norm < count["best"]:
                count["best"], count["bestX"] = norm, X.copy()
            if norm < tol.root_tol:
                raise _Converged
        return F.copy()

    def jac(X: np.ndarray) -> np.ndarray:
        key = X.tobytes()
        if True in last and last[True][0] == key:
            return last[True][1].copy()
        count["nj"] += 1
        ev = system.evaluate(X, jac=True)
        J = np.eye(system.n) if ev.failure is not None else ev.J
        last[True] = (key, J)
        return J.copy()

    driver = "hybrj"
    message = ""
    try:
        sol = optimize.root(fun, X0, jac=jac, method="hybr", options={"xtol": XTOL, "maxfev": MAXFEV})
        message = str(sol.message).strip()
        if count["best"] >= tol.root_tol:
            driver = "hybrj + Newton"
            X = count["bestX"]
            for _ in range(STALL_STEPS):
                J = jac(X)
                try:
                    X = X + np.linalg.solve(J, -fun(X))
                except np.linalg.LinAlgError:
                    break
    except _Converged:
        if count["best"] > tol.root_tol / POLISH and True in last:
            # one more step, with the last Jacobian MINPACK asked for (an iterate nearby)
            try:
                dX = np.linalg.solve(last[True][1], -last[False][1])
            except np.linalg.LinAlgError:
                dX = None
            if dX is not None:
                Xn = count["bestX"] + dX
                count["n"] += 1
                ev = system.evaluate(Xn, jac=False)
                if ev.failure is None and ev.max_residual < count["best"]:
                    count["best"], count["bestX"] = ev.max_residual, Xn
    X, res = count["bestX"], count["best"]
    ok = res < tol.root_tol
    msg = _accepted(driver, res, tol) if ok else f"not converged ({driver}): {message}"
    return NewtonResult(X, res, count["nj"], count["n"], msg, ok, system)


#: `newton_exact` halves a step that does not decrease the residual down to this fraction of a full step.
MIN_DAMPING = 1e-3


def newton_exact(
    prob: ShootingProblem,
    X0: np.ndarray,
    params: Params,
    tol: Tolerances,
    scales: np.ndarray,
    max_iter: int = 12,
    fallback: bool = True,
) -> NewtonResult:
    """Damped Newton with the exact Jacobian (used by continuation, where the predictor is close).

    Convergence is judged on plain evaluations (the state integrated alone): the integration that
    carries the variational equations steps differently and its state is not the reference.
    The result carries the Jacobian evaluation at the solution (for the next tangent). With
    fallback, `newton` (scipy.optimize.root) takes over when the plain iteration does not converge;
    without, the best iterate is returned unconverged (a warm start then starts cold).
    """
    system = ShootingSystem(prob, params, tol, scales)
    X = np.array(X0, dtype=float)
    plain = system.evaluate(X, jac=False)
    n_jac, n_fun = 0, 1
    norm = plain.max_residual
    for _ in range(max_iter):
        if plain.failure is not None:
            break
        ev = system.evaluate(X, jac=True)
        n_jac += 1
        if ev.failure is not None:
            break
        if norm < tol.root_tol:
            return NewtonResult(X, norm, n_jac, n_fun, _accepted("Newton", norm, tol), True, system, jacobian=ev)
        try:
            dX = np.linalg.solve(ev.J, -plain.F)
        except np.linalg.LinAlgError:
            break
        lam = 1.0
        accepted = False
        while lam > MIN_DAMPING:
            Xn = X + lam * dX
            evn = system.evaluate(Xn, jac=False)
            n_fun += 1
            nn = evn.max_residual
            if evn.failure is None and nn < norm:
                X, plain, norm, accepted = Xn, evn, nn, True
                break
            lam *= 0.5
        if not accepted:
            break
    if norm < tol.root_tol:  # converged on the last step: the Jacobian there for the tangent
        ev = system.evaluate(X, jac=True)
        n_jac += 1
        if ev.failure is None:
            return NewtonResult(X, norm, n_jac, n_fun, _accepted("Newton", norm, tol), True, system, jacobian=ev)
    if not fallback:
        return NewtonResult(X, norm, n_jac, n_fun, f"not converged (Newton): residual {norm:.3g}", False, system)
    nr = newton(prob, X0, params, tol, scales)
    if nr.success:
        ev = nr.system.evaluate(nr.X, jac=True)
        nr.jacobian = ev if ev.failure is None else None
    return nr


#: A quasi-Newton step that leaves more than CHORD_SLOW (`newton_chord`) or STALLED (`newton_warm`) of the
#: residual has stopped contracting. The chord starts from a cubic predictor with an extrapolated
#: Jacobian (residuals ~1e-6, steps contracting ~10x) and hands a slow iteration to `newton_exact`; the
#: warm driver starts from a predictor up to a step of the walk away and takes a fresh exact Jacobian.
CHORD_SLOW = 0.7
STALLED = 0.25
#: The chord's residual at the integration noise: below NOISE_FLOOR x root_tol a step that does not
#: contract is retried FLOOR_STEPS times on the current inverse before the exact Newton takes over.
NOISE_FLOOR = 10.0
FLOOR_STEPS = 2
#: `newton_warm` judges convergence at its predictor on a plain integration where the Jacobian's own
#: residual there is below NOISE_JUDGE x root_tol (the two integrations differ by ~1e-9).
NOISE_JUDGE = 100
#: `newton_warm` backtracks on the plain residual by halving down to this fraction of a full step.
MIN_BACKTRACK = 0.2


def newton_chord(
    prob: ShootingProblem,
    X0: np.ndarray,
    J0: np.ndarray,
    params: Params,
    tol: Tolerances,
    scales: np.ndarray,
    max_iter: int = 10,
    n_out: int | None = None,
) -> NewtonResult:
    """Quasi-Newton iterations from a given Jacobian (a neighbour's), then the exact Jacobian at the solution.

    Each iteration costs one residual evaluation without sensitivities. The neighbour's inverse Jacobian
    is corrected by Broyden's ("good") rank-one update after every step, so that the iteration speeds
    up from the linear rate of a plain chord (a factor ~20 per step along a family) instead of keeping
    it. Falls back to `newton_exact` when it does not contract. With n_out, an evaluation after a step
    from a residual below NEAR x root_tol is made with n_out output points, and is the result's
    `evaluation` if it converges (as in `newton_warm`: the Dataset then needs no re-integration).
    Its residual_evaluations count the integration with the Jacobian at the solution too (the trace's
    step-effort table, `families.STEP_GROWTH`, was measured on that count).
    """
    system = ShootingSystem(prob, params, tol, scales)
    X = np.array(X0, dtype=float)
    H = _inverse(J0) if np.all(np.isfinite(J0)) else None
    if H is None:
        return newton_exact(prob, X0, params, tol, scales)
    norm_prev = math.inf
    n_fun = floor_steps = 0
    F_prev = dX = None
    for _ in range(max_iter):
        dense = n_out is not None and norm_prev < NEAR * tol.root_tol  # likely the converging evaluation
        ev = system.evaluate(X, jac=False, n_out=n_out if dense else None)
        n_fun += 1
        if ev.failure is not None:
            break
        norm = ev.max_residual
        if norm < tol.root_tol:
            evj = system.evaluate(X, jac=True)
            if evj.failure is None:
                done = _accepted("Broyden", norm, tol)
                return NewtonResult(X, norm, 1, n_fun + 1, done, True, system, ev if dense else None, evj)
            break
        if norm > CHORD_SLOW * norm_prev:
            if norm < NOISE_FLOOR * tol.root_tol and floor_steps < FLOOR_STEPS:
                # at the integration noise (~1e-9 in the dense flows of wide chutes): the residual no
                # longer contracts but is close. A chord step on the current H samples it again at a
                # fraction of the exact Newton's cost; no Broyden update from noise
                floor_steps += 1
                F_prev = None
                X = X - H @ ev.F
                continue
            break  # too slow or diverging: use the exact Jacobian
        if F_prev is not None:
            H = broyden_update(H, dX, ev.F - F_prev)
        norm_prev, F_prev = norm, ev.F
        dX = -(H @ ev.F)
        X = X + dX
    return newton_exact(prob, X0, params, tol, scales)


def newton_warm(
    prob: ShootingProblem,
    X0: np.ndarray,
    params: Params,
    tol: Tolerances,
    scales: np.ndarray,
    max_iter: int = 10,
    n_out: int | None = None,
    plain_calls: int | None = None,
) -> NewtonResult:
    """Newton from a predictor (a neighbour's solution moved along its tangent): the exact Jacobian at
    the predictor, Broyden's ("good") updates of its inverse after every step, a fresh exact Jacobian
    where they stop contracting, and the exact Jacobian at the solution (for the tangent there). No
    fallback: an unconverged result means "start cold". max_iter bounds the plain evaluations.

    A step is steered by the residual of the Jacobian's own integration where one was just made (the
    state integrated with its variational equations, ~1e-9 off the plain one, far below a predictor's
    residual); convergence is judged on plain integrations only. Against `newton_exact` this saves most
    Jacobian evaluations after the first (each costs ~1.5 plain ones): a predictor 5 % away in p
    converged with 2 Jacobians and 4 plain evaluations instead of 4 and 4.

    With n_out, a plain evaluation that may well converge (a full step from a residual below NEAR x
    root_tol) is made with n_out output points and returned as the result's `evaluation`: the Dataset's
    profiles then need no re-integration (the same integration, whose end states do not depend on the
    output points).

    plain_calls: the neighbour's `ShootingSystem.plain_calls`, where the caller has it. The first Jacobian
    is made before any plain run of this system, so without it the variational equations get the full
    step budget (MAX_SENS_STEPS); at a kink of the closures (Torquato's g0) each such Jacobian stalled
    after ~40 000 residual calls before integrating across it by pieces.
    """
    return _WarmNewton(prob, X0, params, tol, scales, max_iter, n_out, plain_calls).run()


class _WarmNewton:
    """The state of one `newton_warm` iteration: the iterate X, its plain residual F and norm, the inverse
    Jacobian H (exact, or updated since; None: take a fresh one) and what it cost."""

    def __init__(
        self, prob, X0, params: Params, tol: Tolerances, scales, max_iter: int, n_out: int | None, plain_calls=None
    ):
        self.tol, self.max_iter, self.n_out = tol, max_iter, n_out
        self.system = ShootingSystem(prob, params, tol, scales, plain_calls=plain_calls)
        # far from the solution a residual needs no 1e-9 accuracy: integrate there at LOOSE x rtol and atol
        # (noise ~1e-7 against residuals above 1e-4; ~0.65x the time). Convergence is judged at tol.
        self.loose = ShootingSystem(prob, params, replace(tol, rtol=tol.rtol * LOOSE, atol=tol.atol * LOOSE), scales)
        self.X = np.array(X0, dtype=float)
        self.F: np.ndarray | None = None  # the plain residual at X, once known
        self.H: np.ndarray | None = None
        self.norm = math.inf
        self.n_jac = self.n_fun = 0
        self.dense: Evaluation | None = None  # the plain evaluation at X, if it was made with n_out

    def run(self) -> NewtonResult:
        """Steps until converged, or max_iter plain evaluations."""
        while self.n_fun < self.max_iter:
            done = self._fresh_jacobian() if self.H is None else None
            if done is None:
                done = self._step()
            if done is not None:
                return done
        return self._result(False, f"not converged (Broyden): {self.n_fun} residual evaluations")

    def _result(self, ok: bool, message: str, jacobian: Evaluation | None = None) -> NewtonResult:
        system, loose = self.system, self.loose
        system.n_integrations += loose.n_integrations  # the work of both, on the one system reported
        system.nfev += loose.nfev
        loose.n_integrations = loose.nfev = 0
        dense = self.dense if ok else None
        return NewtonResult(self.X, self.norm, self.n_jac, self.n_fun, message, ok, system, dense, jacobian)

    def _plain(self, Xn: np.ndarray, full_step: bool) -> Evaluation:
        """The residual at Xn without sensitivities: loose while far, with n_out output points where a full
        step from near the solution may well converge."""
        self.n_fun += 1
        if self.norm > FAR * self.tol.rtol:
            return self.loose.evaluate(Xn, jac=False)
        near = full_step and self.norm < NEAR * self.tol.root_tol
        return self.system.evaluate(Xn, jac=False, n_out=self.n_out if near else None)

    def _made_dense(self, ev: Evaluation) -> Evaluation | None:
        n_out = self.n_out
        return ev if n_out and ev.failure is None and len(ev.segments[-1].y) == n_out else None

    def _fresh_jacobian(self) -> NewtonResult | None:
        """The exact Jacobian at X and its inverse H (at the predictor: the residual there, too). A result
        where that ends the iteration, else None."""
        ev = self.system.evaluate(self.X, jac=True)  # at LOOSE it took nearly as long (the variational columns)
        self.n_jac += 1
        if ev.failure is not None:
            return self._result(False, f"not converged (Broyden): {ev.failure}")
        self.H = _inverse(ev.J)
        if self.H is None:
            return self._result(False, "not converged (Broyden): singular Jacobian")
        return self._residual_at_predictor(ev) if self.F is None else None

    def _residual_at_predictor(self, ev: Evaluation) -> NewtonResult | None:
        """F at the predictor: the Jacobian's own residual, or near the integration noise a plain one (which
        may already be converged)."""
        self.norm = ev.max_residual
        if not self.norm < NOISE_JUDGE * self.tol.root_tol:
            self.F = ev.F
            return None
        first = self._plain(self.X, True)
        if first.failure is not None:
            return self._result(False, f"not converged (Broyden): {first.failure}")
        self.F, self.norm = first.F, first.max_residual
        self.dense = self._made_dense(first)
        if self.norm < self.tol.root_tol:
            return self._result(True, _accepted("Broyden", self.norm, self.tol), jacobian=ev)
        return None

    def _step(self) -> NewtonResult | None:
        """One step along -H F, backtracked; then converged, a fresh Jacobian (stalled), or Broyden's update."""
        moved = self._backtracked(-(self.H @ self.F))
        if moved is None:
            return self._result(False, "not converged (Broyden): no decrease of the residual")
        Xn, evn = moved
        step, dF = Xn - self.X, evn.F - self.F
        ratio = evn.max_residual / self.norm
        self.X, self.F, self.norm = Xn, evn.F, evn.max_residual
        self.dense = self._made_dense(evn)
        root_tol = self.tol.root_tol
        if self.norm < root_tol and (self.norm <= root_tol / POLISH or ratio > STALLED):
            return self._at_solution()
        if ratio > STALLED:
            self.H = None  # Broyden's updates stopped contracting: a fresh Jacobian here
            return None
        self.H = broyden_update(self.H, step, dF)
        if self.norm < root_tol:  # converged, but not to the noise: one more step (POLISH), kept if better
            self._polish()
            return self._at_solution()
        return None

    def _backtracked(self, dX: np.ndarray) -> tuple[np.ndarray, Evaluation] | None:
        """X + lam dX with the largest lam = 1, 1/2, ... that decreases the plain residual (a far predictor
        can overshoot with a full step); None below MIN_BACKTRACK or past max_iter."""
        lam = 1.0
        while True:
            Xn = self.X + lam * dX
            evn = self._plain(Xn, lam == 1.0)
            if evn.failure is None and evn.max_residual < self.norm:
                return Xn, evn
            if lam < MIN_BACKTRACK or self.n_fun >= self.max_iter:
                return None
            lam *= 0.5

    def _polish(self) -> None:
        Xn = self.X - self.H @ self.F
        evn = self._plain(Xn, True)
        if evn.failure is None and evn.max_residual < self.norm:
            self.X, self.norm = Xn, evn.max_residual
            self.dense = self._made_dense(evn)

    def _at_solution(self) -> NewtonResult:
        """The exact Jacobian at the converged X (for the tangent there)."""
        evj = self.system.evaluate(self.X, jac=True)
        self.n_jac += 1
        if evj.failure is not None:
            return self._result(False, f"not converged (Broyden): the Jacobian at the solution: {evj.failure}")
        return self._result(True, _accepted("Broyden", self.norm, self.tol), jacobian=evj)
