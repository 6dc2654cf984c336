"""Steady plane shear between two walls without gravity: a second geometry for the same closures.

Vescovi, Berzi, Richard & Brodu (2014), Physics of Fluids 26, 053305: grains sheared between two parallel
walls a gap H apart, moving at -U/2 and +U/2, with no gravity. Pressure and shear stress are uniform across
the gap; the solid content is fixed by the mean volume fraction nu_mean instead of a flow rate.

Units (docs/validation.md): lengths in particle diameters d, densities in rho_s and velocities in U, the
relative speed of the walls; so T is in U^2, stresses in rho_s U^2, and the contact stiffness is
k_n = k / (rho_s d U^2). The chute's units scale with gravity, which is absent here.

The flow is symmetric about the centre plane (nu, T even; u odd): the half gap is integrated from the centre
plane (u = 0, q = 0; nu, s and p unknown) to the wall y = H/2 with the generated plane-shear kernels
(symbolic/regions.py: s' = 0, I' = nu), IDA (`ektdae.engine.integrate`) and multiple shooting. At the wall either

* ``wall="bumpy"``: the model's wall conditions, Richman's bumpy wall (4.1)-(4.4) with the bump angle
  ``params.theta`` (or the Johnson & Jackson wall of that variant), on the state seen from the wall,
  which moves at U/2: the slip U/2 - u(H/2) and the stress the wall exerts; or
* ``wall=ImposedWall(u, T)``: given wall values of the mean velocity (relative to the centre plane) and
  of the granular temperature, as SedFoam imposes the DEM's; the bulk closures are then judged alone.
"""

from __future__ import annotations

import math
import time

import numpy as np
import xarray as xr

from ..engine.integrate import integrate_segments
from ..engine.tolerances import Tolerances
from ..engine.variational import SegmentRuns
from ..errors import SolveError
from ..model.inputs import positive, real
from ..model.params import Params
from ..model.state import State
from .check import check_plane_shear
from .problem import (
    BUMPY,
    DEFAULT_SEGMENTS,
    GUESS_WALL_VELOCITY,
    JOIN,
    MAX_ITER,
    MIN_STEP,
    WALL_SPEED,
    Case,
    ImposedWall,
    as_plane_shear,
    segment_tasks,
    segments,
    wall_conditions,
)
from .result import dataset_of


def _check_inputs(H, nu_mean, params, wall, segments, tol) -> tuple[float, float, int]:
    H = positive("H", H, "the gap between the walls, in particle diameters")
    if H < 2.0:
        raise ValueError(f"H = {H!r} must be at least 2 particle diameters")
    nu_mean = real("nu_mean", nu_mean)
    if not isinstance(params, Params):
        raise ValueError(f"params must be an ektdae.Params, got {type(params).__name__}")
    if not 0.0 < nu_mean < params.nu_c:
        raise ValueError(f"nu_mean = {nu_mean!r} must be in (0, nu_c = {params.nu_c:g})")
    if not (wall == BUMPY or isinstance(wall, ImposedWall)):
        raise ValueError(f"wall = {wall!r} must be 'bumpy' or an ektdae.plane_shear.ImposedWall(u=..., T=...)")
    ok = isinstance(segments, int) and not isinstance(segments, bool) and 1 <= segments <= 50
    if not ok:
        raise ValueError(f"segments = {segments!r} must be an integer from 1 to 50")
    if not isinstance(tol, Tolerances):
        raise ValueError(f"tol must be an ektdae.Tolerances, got {type(tol).__name__}")
    return H, nu_mean, segments


def solve_plane_shear(
    H: float,
    nu_mean: float,
    params: Params | None = None,
    wall: ImposedWall | str = BUMPY,
    *,
    segments: int = DEFAULT_SEGMENTS,
    tol: Tolerances | None = None,
) -> xr.Dataset:
    """Steady plane shear of gap H (in d) with mean volume fraction nu_mean between walls at -U/2 and +U/2.

    Also ``ektdae.solve(geometry="plane-shear", H=..., nu_mean=..., params=..., wall=...)``. The result is
    on the half gap y in [0, H/2] from the centre plane (`full_gap` mirrors it); it has passed
    `check_plane_shear`. Raises SolveError with a reason of ektdae.errors.REASONS, ValueError for bad input.

    >>> import ektdae
    >>> p = ektdae.Params(mu=0.0, nu_c=0.636, e_n=0.8, k_n=1e6, theta=0.5236)
    >>> ds = ektdae.solve(geometry="plane-shear", H=18.0, nu_mean=0.447, params=p)
    >>> round(float(ds.nu_mean_solution), 6), ds.attrs["wall"]
    (0.447, 'bumpy')
    """
    params = Params() if params is None else params
    tol = Tolerances() if tol is None else tol
    H, nu_mean, m = _check_inputs(H, nu_mean, params, wall, segments, tol)
    sp = as_plane_shear(params)
    case = Case(H / 2.0, nu_mean, wall, sp, np.linspace(0.0, H / 2.0, m + 1), tol)
    t0 = time.perf_counter()
    try:
        X, residual, iterations, start = _solve_shooting(case)
    except (ArithmeticError, ValueError) as exc:
        raise SolveError(
            f"numeric failure in plane shear: {type(exc).__name__}: {exc}", reason="numeric_failure"
        ) from exc
    ds = dataset_of(case, X, residual, iterations, time.perf_counter() - t0)
    ds.attrs["start"] = start
    check_plane_shear(ds, reintegrate=False)  # its profiles are the integration from X
    return ds


def _uniform_shear(nu: float, rate: float, params: Params) -> tuple[float, float, float]:
    """(w, s, ln p) of homogeneous shear at volume fraction nu and shear rate u' = rate, where the shear work
    balances the collisional dissipation: s u' = gamma, with (2.4), (2.7), (2.9), so q = 0 everywhere.

    f2 w u'^2 = f3 w^3 / L gives w = u' (f2 / f3)^(1/2) where L = 1, and w = u' (f0 f2 / f3)^(1/3) where
    L = f0 u' / w > 1 (chi cancels on both sides).
    """
    k = params.kernels.closures
    e_n, eps, k_n, nu_c = params.kernel_args
    f2, f3 = float(k.f2(nu, e_n, nu_c)), float(k.f3(nu, eps, nu_c))
    w = rate * math.sqrt(f2 / f3)
    if float(k.correlation_length(nu, w, rate, e_n, eps, nu_c)) > 1.0:
        w = rate * (float(k.f0(nu, e_n, eps, nu_c)) * f2 / f3) ** (1.0 / 3.0)
    s = float(k.shear_stress_collisional(nu, w, rate, e_n, nu_c, k_n))
    return w, s, math.log(float(k.pressure_collisional(nu, w, e_n, nu_c, k_n)))


def _guess(case: Case, fraction: float) -> np.ndarray:
    """Where Newton starts: homogeneous shear at nu_mean, on every segment, whose velocity at the wall is the
    imposed one, or for the bumpy wall `fraction` of the wall speed."""
    sp = case.params
    u_wall = case.wall.u if isinstance(case.wall, ImposedWall) else fraction * WALL_SPEED
    rate = u_wall / case.half_gap
    _, s, lnP = _uniform_shear(case.nu_mean, rate, sp)
    x = math.log(sp.nu_c - case.nu_mean)
    X = [x, s, lnP]
    for y in case.bounds[1:-1]:
        X += [x, rate * y, 0.0, case.nu_mean * y]
    return np.array(X)


def _solve_shooting(case: Case) -> tuple[np.ndarray, float, int, str]:
    """(X, max |F|, Newton iterations, where it started): Newton from the homogeneous shears of
    GUESS_WALL_VELOCITY in turn (for an imposed wall velocity, the first is that of the wall)."""
    failures = []
    fractions = GUESS_WALL_VELOCITY[:1] if isinstance(case.wall, ImposedWall) else GUESS_WALL_VELOCITY
    for fraction in fractions:
        try:
            X, norm, its = _newton(case, _guess(case, fraction))
        except SolveError as exc:
            failures.append(exc)
            continue
        u = case.wall.u if isinstance(case.wall, ImposedWall) else fraction * WALL_SPEED
        return X, norm, its, f"homogeneous shear with u(H/2) = {u:g} U"
    worst = failures[-1]
    raise SolveError(f"no start converged ({len(failures)} tried); last: {worst}", reason="no_convergence",
                     residual=worst.residual)  # fmt: skip


class Shooting(SegmentRuns):
    """The plane-shear shooting equations of one case: F(X) (continuity at the joins, the wall conditions, the
    mean volume fraction) and its exact Jacobian, with the chute's treatment of a stalled variational
    integration (`engine.variational`: Torquato's g0 at nu = 0.49)."""

    def __init__(self, case: Case):
        super().__init__(case.params, case.tol)
        self.case = case

    def evaluate(self, X: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """F(X) and, with jacobian, dF/dX. SolveError(guess_failed) if a segment stops before its end."""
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


def _newton(case: Case, X: np.ndarray) -> tuple[np.ndarray, float, int]:
    """Newton's method with the exact Jacobian and a backtracking line search on max |F| (its trials without
    the Jacobian, which is evaluated at the step taken).

    Returns (X, max |F|, iterations); SolveError(no_convergence) when it does not get below root_tol.
    """
    system = Shooting(case)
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
            except (SolveError, ArithmeticError, ValueError):  # a trial step out of the physical states
                nt = math.inf
            if nt < (1.0 - 1e-4 * lam) * norm or (lam < 1.0 and nt < norm):
                X, F, norm = trial, Ft, nt
                if norm >= case.tol.root_tol:
                    _, J = system.evaluate(X)
                break
            lam /= 2.0
            if lam < MIN_STEP:
                raise SolveError(
                    f"plane-shear Newton stalled at max |F| = {norm:.3g} after {it} iterations",
                    reason="no_convergence",
                    residual=norm,
                )
    raise SolveError(
        f"plane-shear Newton did not converge: max |F| = {norm:.3g}", reason="no_convergence", residual=norm
    )
