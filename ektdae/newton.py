"""Newton drivers for the shooting equations: MINPACK's hybrid method, damped exact Newton, chord."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy import optimize

from .params import Params
from .shooting import Evaluation, ShootingProblem, ShootingSystem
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
    #: the plain evaluation at X with dense output, where the driver made it (`newton_warm`'s n_out)
    evaluation: Evaluation | None = None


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


def _accepted(driver: str, residual: float, tol: Tolerances) -> str:
    return f"converged ({driver}): max scaled residual {residual:.3g} < root_tol {tol.root_tol:g}"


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
    big = 1e3  # residual returned for a failed evaluation: MINPACK then shortens its step
    # scipy checks fun and jac at X0 before MINPACK evaluates both there again: answer repeats from here
    last: dict[bool, tuple[bytes, np.ndarray]] = {}

    def fun(X: np.ndarray) -> np.ndarray:
        key = X.tobytes()
        if False in last and last[False][0] == key:
            return last[False][1].copy()
        count["n"] += 1
        ev = system.evaluate(X, jac=False)
        F = np.full(system.n, big) if ev.failure is not None else ev.F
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
        # xtol far below the residual tolerance: convergence is judged by the residual, not by MINPACK
        sol = optimize.root(fun, X0, jac=jac, method="hybr", options={"xtol": 1e-14, "maxfev": 100})
        message = str(sol.message).strip()
        if count["best"] >= tol.root_tol:
            driver = "hybrj + Newton"
            X = count["bestX"]
            for _ in range(6):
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


def newton_exact(
    prob: ShootingProblem,
    X0: np.ndarray,
    params: Params,
    tol: Tolerances,
    scales: np.ndarray,
    max_iter: int = 12,
    fallback: bool = True,
) -> tuple[NewtonResult, Evaluation | None]:
    """Damped Newton with the exact Jacobian (used by continuation, where the predictor is close).

    Convergence is judged on plain evaluations (the state integrated alone): the integration that
    carries the variational equations steps differently and its state is not the reference.
    Returns the result and the Jacobian evaluation at the solution (for the next tangent). With
    fallback, `newton` (scipy.optimize.root) takes over when the plain iteration does not converge;
    without, the best iterate is returned unconverged (a warm start then starts cold).
    """
    system = ShootingSystem(prob, params, tol, scales)
    X = np.array(X0, dtype=float)
    plain = system.evaluate(X, jac=False)
    n_jac, n_fun = 0, 1
    norm = plain.max_residual
    ev: Evaluation | None = None
    for _ in range(max_iter):
        if plain.failure is not None:
            break
        ev = system.evaluate(X, jac=True)
        n_jac += 1
        if ev.failure is not None:
            break
        if norm < tol.root_tol:
            return NewtonResult(X, norm, n_jac, n_fun, _accepted("Newton", norm, tol), True, system), ev
        try:
            dX = np.linalg.solve(ev.J, -plain.F)
        except np.linalg.LinAlgError:
            break
        lam = 1.0
        accepted = False
        while lam > 1e-3:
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
            return NewtonResult(X, norm, n_jac, n_fun, _accepted("Newton", norm, tol), True, system), ev
    if not fallback:
        return NewtonResult(X, norm, n_jac, n_fun, f"not converged (Newton): residual {norm:.3g}", False, system), None
    nr = newton(prob, X0, params, tol, scales)
    ev = nr.system.evaluate(nr.X, jac=True) if nr.success else None
    return nr, ev


def newton_chord(
    prob: ShootingProblem,
    X0: np.ndarray,
    J0: np.ndarray,
    params: Params,
    tol: Tolerances,
    scales: np.ndarray,
    max_iter: int = 10,
    n_out: int | None = None,
) -> tuple[NewtonResult, Evaluation | None]:
    """Quasi-Newton iterations from a given Jacobian (a neighbour's), then the exact Jacobian at the solution.

    Each iteration costs one residual evaluation without sensitivities. The neighbour's inverse Jacobian
    is corrected by Broyden's ("good") rank-one update after every step, so that the iteration speeds
    up from the linear rate of a plain chord (a factor ~20 per step along a family) instead of keeping
    it. Falls back to `newton_exact` when it does not contract. With n_out, an evaluation after a step
    from a residual below NEAR x root_tol is made with n_out output points, and is the result's
    `evaluation` if it converges (as in `newton_warm`: the Dataset then needs no re-integration).
    """
    system = ShootingSystem(prob, params, tol, scales)
    X = np.array(X0, dtype=float)
    if not np.all(np.isfinite(J0)):
        return newton_exact(prob, X0, params, tol, scales)
    try:
        # the inverse of the neighbour's Jacobian. numpy's inv, not scipy's lu_solve against the identity:
        # that multi-column solve woke scipy's OpenBLAS threads, which then spin and took a second core
        # (trace R=12: 10.1 s of process time for 7.1 s of wall time)
        H = np.linalg.inv(J0)
    except (np.linalg.LinAlgError, ValueError):
        return newton_exact(prob, X0, params, tol, scales)
    if not np.all(np.isfinite(H)):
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
                return NewtonResult(X, norm, 1, n_fun + 1, done, True, system, ev if dense else None), evj
            break
        if norm > 0.7 * norm_prev:
            if norm < 10.0 * tol.root_tol and floor_steps < 2:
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
) -> tuple[NewtonResult, Evaluation | None]:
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
    """
    system = ShootingSystem(prob, params, tol, scales)
    # far from the solution a residual needs no 1e-9 accuracy: integrate there at LOOSE x rtol and atol
    # (noise ~1e-7 against residuals above 1e-4; ~0.65x the time). Convergence is judged at tol.
    loose = ShootingSystem(prob, params, replace(tol, rtol=tol.rtol * LOOSE, atol=tol.atol * LOOSE), scales)
    X = np.array(X0, dtype=float)
    n_jac = n_fun = 0
    norm = math.inf
    dense: Evaluation | None = None  # the plain evaluation at X, if it was made with n_out

    def result(ok: bool, message: str) -> NewtonResult:
        system.n_integrations += loose.n_integrations  # the work of both, on the one system reported
        system.nfev += loose.nfev
        loose.n_integrations = loose.nfev = 0
        return NewtonResult(X, norm, n_jac, n_fun, message, ok, system, dense if ok else None)

    def plain(Xn: np.ndarray, full_step: bool) -> Evaluation:
        nonlocal n_fun
        n_fun += 1
        if norm > FAR * tol.rtol:
            return loose.evaluate(Xn, jac=False)
        return system.evaluate(Xn, jac=False, n_out=n_out if full_step and norm < NEAR * tol.root_tol else None)

    def made_dense(ev: Evaluation) -> Evaluation | None:
        return ev if n_out and ev.failure is None and len(ev.segments[-1].y) == n_out else None

    def converged() -> tuple[NewtonResult, Evaluation | None]:
        nonlocal n_jac
        evj = system.evaluate(X, jac=True)
        n_jac += 1
        if evj.failure is not None:
            return result(False, f"not converged (Broyden): the Jacobian at the solution: {evj.failure}"), None
        return result(True, _accepted("Broyden", norm, tol)), evj

    F: np.ndarray | None = None  # the plain residual at X, once known
    H: np.ndarray | None = None  # the inverse Jacobian (exact, or updated since)
    ratio = 1.0  # the last contraction of the residual
    while n_fun < max_iter:
        if H is None:  # an exact Jacobian at X
            ev = system.evaluate(X, jac=True)  # at LOOSE it took nearly as long (the variational columns)
            n_jac += 1
            if ev.failure is not None:
                return result(False, f"not converged (Broyden): {ev.failure}"), None
            try:
                H = np.linalg.inv(ev.J)  # numpy's inv, not scipy's multi-column solve: see newton_chord
            except np.linalg.LinAlgError:
                H = None
            if H is None or not np.all(np.isfinite(H)):
                return result(False, "not converged (Broyden): singular Jacobian"), None
            if F is None:
                norm = ev.max_residual
                if norm < 100 * tol.root_tol:  # near the integration noise: judge on a plain integration
                    first = plain(X, True)
                    if first.failure is not None:
                        return result(False, f"not converged (Broyden): {first.failure}"), None
                    F, norm = first.F, first.max_residual
                    dense = made_dense(first)
                    if norm < tol.root_tol:
                        return result(True, _accepted("Broyden", norm, tol)), ev
                else:
                    F = ev.F
        dX = -(H @ F)
        lam = 1.0
        while True:  # backtrack on the plain residual: a far predictor can overshoot with a full step
            Xn = X + lam * dX
            evn = plain(Xn, lam == 1.0)
            if evn.failure is None and evn.max_residual < norm:
                break
            if lam < 0.2 or n_fun >= max_iter:
                return result(False, "not converged (Broyden): no decrease of the residual"), None
            lam *= 0.5
        step, dF = Xn - X, evn.F - F
        ratio = evn.max_residual / norm
        X, F, norm = Xn, evn.F, evn.max_residual
        dense = made_dense(evn)
        if norm < tol.root_tol and (norm <= tol.root_tol / POLISH or ratio > 0.25):
            return converged()
        if ratio > 0.25:
            H = None  # Broyden's updates stopped contracting: a fresh Jacobian here
            continue
        H = broyden_update(H, step, dF)
        if norm < tol.root_tol:  # converged, but not to the noise: one more step (POLISH), kept if better
            Xn = X - H @ F
            evn = plain(Xn, True)
            if evn.failure is None and evn.max_residual < norm:
                X, norm = Xn, evn.max_residual
                dense = made_dense(evn)
            return converged()
    return result(False, f"not converged (Broyden): {n_fun} residual evaluations"), None
