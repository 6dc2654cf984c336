"""Newton drivers for the shooting equations: MINPACK's hybrid method, damped exact Newton, chord."""

from __future__ import annotations

import math
from dataclasses import dataclass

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


def _accepted(driver: str, residual: float, tol: Tolerances) -> str:
    return f"converged ({driver}): max scaled residual {residual:.3g} < root_tol {tol.root_tol:g}"


def newton(prob: ShootingProblem, X0: np.ndarray, params: Params, tol: Tolerances, scales: np.ndarray) -> NewtonResult:
    """Solve the shooting equations with scipy.optimize.root (MINPACK hybrj) and the exact Jacobian.

    The residual is evaluated without sensitivities (cheap); the Jacobian, from the variational
    equations, only when MINPACK asks for it. Plain Newton steps from the best point follow where
    hybrj stalls on its Broyden-updated Jacobian.
    """
    system = ShootingSystem(prob, params, tol, scales)
    count = {"n": 0, "nj": 0, "best": math.inf, "bestX": np.array(X0, dtype=float)}
    big = 1e3  # residual returned for a failed evaluation: MINPACK then shortens its step

    def fun(X: np.ndarray) -> np.ndarray:
        count["n"] += 1
        ev = system.evaluate(X, jac=False)
        if ev.failure is not None:
            return np.full(system.n, big)
        norm = ev.max_residual
        if norm < count["best"]:
            count["best"], count["bestX"] = norm, X.copy()
        return ev.F

    def jac(X: np.ndarray) -> np.ndarray:
        count["nj"] += 1
        ev = system.evaluate(X, jac=True)
        if ev.failure is not None:
            return np.eye(system.n)
        return ev.J

    # xtol far below the residual tolerance: convergence is judged by the residual, not by MINPACK
    sol = optimize.root(fun, X0, jac=jac, method="hybr", options={"xtol": 1e-14, "maxfev": 100})
    driver = "hybrj"
    X, res = count["bestX"], count["best"]
    if res >= tol.root_tol:
        driver = "hybrj + Newton"
        for _ in range(6):
            J = jac(X)
            try:
                X = X + np.linalg.solve(J, -fun(X))
            except np.linalg.LinAlgError:
                break
            if count["best"] < tol.root_tol:
                break
        X, res = count["bestX"], count["best"]
    ok = res < tol.root_tol
    msg = _accepted(driver, res, tol) if ok else f"not converged ({driver}): {str(sol.message).strip()}"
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
) -> tuple[NewtonResult, Evaluation | None]:
    """Quasi-Newton iterations from a given Jacobian (a neighbour's), then the exact Jacobian at the solution.

    Each iteration costs one residual evaluation without sensitivities. The neighbour's inverse Jacobian
    is corrected by Broyden's ("good") rank-one update after every step, so that the iteration speeds
    up from the linear rate of a plain chord (a factor ~20 per step along a family) instead of keeping
    it. Falls back to `newton_exact` when it does not contract.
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
        ev = system.evaluate(X, jac=False)
        n_fun += 1
        if ev.failure is not None:
            break
        norm = ev.max_residual
        if norm < tol.root_tol:
            evj = system.evaluate(X, jac=True)
            if evj.failure is None:
                return NewtonResult(X, norm, 1, n_fun + 1, _accepted("Broyden", norm, tol), True, system), evj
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
        if F_prev is not None:  # Broyden's good update of the inverse: H dF = dX afterwards
            dF = ev.F - F_prev
            HdF = H @ dF
            denom = float(dX @ HdF)
            if abs(denom) > 1e-300:
                H = H + np.outer(dX - HdF, dX @ H) / denom
        norm_prev, F_prev = norm, ev.F
        dX = -(H @ ev.F)
        X = X + dX
    return newton_exact(prob, X0, params, tol, scales)
