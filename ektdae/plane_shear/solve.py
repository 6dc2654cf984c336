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

Wide gaps take one segment per SEGMENT_LENGTH of the half gap and are reached by continuation in the gap
(WIDE_GAP); everything a solve tries shares one budget of IDA calls (`newton.Work`).
"""

from __future__ import annotations

import math
import time

import numpy as np
import xarray as xr

from ..engine.tolerances import Tolerances
from ..errors import SolveError
from ..model.inputs import positive, real
from ..model.params import Params
from .check import check_plane_shear
from .newton import BudgetExhausted, Work, newton
from .problem import (
    BUMPY,
    GUESS_WALL_VELOCITY,
    WALL_SPEED,
    Case,
    ImposedWall,
    as_plane_shear,
    default_segments,
)
from .result import dataset_of

#: Gaps wider than this are reached by continuation in the gap: a solve at half the gap (in turn, down to at most
#: this), whose profiles at the same y/H start Newton on the wider gap. Cold starts from homogeneous shear
#: converge less often as the gap widens (measured: H = 200 converged from the fourth, after ~100 s; by
#: continuation from H = 100, in 13 iterations).
WIDE_GAP = 40.0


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
    ok = segments is None or isinstance(segments, int) and not isinstance(segments, bool) and 1 <= segments <= 100
    if not ok:
        raise ValueError(f"segments = {segments!r} must be an integer from 1 to 100 (or None: by the gap)")
    if not isinstance(tol, Tolerances):
        raise ValueError(f"tol must be an ektdae.Tolerances, got {type(tol).__name__}")
    return H, nu_mean, default_segments(H) if segments is None else segments


def solve_plane_shear(
    H: float,
    nu_mean: float,
    params: Params | None = None,
    wall: ImposedWall | str = BUMPY,
    *,
    segments: int | None = None,
    tol: Tolerances | None = None,
) -> xr.Dataset:
    """Steady plane shear of gap H (in d) with mean volume fraction nu_mean between walls at -U/2 and +U/2.

    Also ``ektdae.solve(geometry="plane-shear", H=..., nu_mean=..., params=..., wall=...)``. The result is
    on the half gap y in [0, H/2] from the centre plane (`full_gap` mirrors it); it has passed
    `check_plane_shear`. segments: shooting segments over the half gap (default: one per SEGMENT_LENGTH, at
    least three). Raises SolveError with a reason of ektdae.errors.REASONS (within a bounded amount of work,
    `newton.MAX_RESIDUAL_CALLS`), ValueError for bad input.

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
    work = Work()
    try:
        X, residual, iterations, start = _solve_gap(case, work)
    except (ArithmeticError, ValueError) as exc:
        raise SolveError(
            f"numeric failure in plane shear: {type(exc).__name__}: {exc}", reason="numeric_failure"
        ) from exc
    ds = dataset_of(case, X, residual, iterations, time.perf_counter() - t0)
    ds.attrs.update(start=start, ida_residual_calls=work.calls)
    check_plane_shear(ds, reintegrate=False)  # its profiles are the integration from X
    return ds


def _solve_gap(case: Case, work: Work) -> tuple[np.ndarray, float, int, str]:
    """(X, max |F|, Newton iterations, where it started) of a case: from homogeneous shear, or for a gap wider
    than WIDE_GAP from the solution at half the gap (and from homogeneous shear if that fails)."""
    H = 2.0 * case.half_gap
    if H <= WIDE_GAP:
        return _solve_shooting(case, work)
    half = 0.5 * H
    narrow = Case(0.5 * half, case.nu_mean, case.wall, case.params,
                  np.linspace(0.0, 0.5 * half, default_segments(half) + 1), case.tol)  # fmt: skip
    try:
        Xn, _, _, _ = _solve_gap(narrow, work)
        X, norm, its = newton(case, _widened(narrow, Xn, case), work)
        return X, norm, its, f"the solution at H = {half:g} (continuation in the gap, the profiles at the same y/H)"
    except BudgetExhausted:
        raise
    except SolveError:
        return _solve_shooting(case, work)


def _widened(narrow: Case, X: np.ndarray, wide: Case) -> np.ndarray:
    """Unknowns on the wide gap from the narrow gap's solution X: its profiles at the same y/H (the solid
    content scaled with the gap), its centre state, shear stress and pressure."""
    ds = dataset_of(narrow, X, 0.0, 0, 0.0)
    ratio = wide.half_gap / narrow.half_gap
    y = ds["y"].values * ratio
    out = [*X[:3]]
    for yb in wide.bounds[1:-1]:
        nu, u, T, q, I_ = (float(np.interp(yb, y, ds[k].values)) for k in ("nu", "u", "T", "q", "I"))
        out += [math.log(wide.params.nu_c - nu), u, q / T, I_ * ratio]
    return np.array(out)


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


def _solve_shooting(case: Case, work: Work) -> tuple[np.ndarray, float, int, str]:
    """(X, max |F|, Newton iterations, where it started): Newton from the homogeneous shears of
    GUESS_WALL_VELOCITY in turn (for an imposed wall velocity, the first is that of the wall)."""
    failures = []
    fractions = GUESS_WALL_VELOCITY[:1] if isinstance(case.wall, ImposedWall) else GUESS_WALL_VELOCITY
    for fraction in fractions:
        try:
            X, norm, its = newton(case, _guess(case, fraction), work)
        except BudgetExhausted:
            raise
        except SolveError as exc:
            failures.append(exc)
            continue
        u = case.wall.u if isinstance(case.wall, ImposedWall) else fraction * WALL_SPEED
        return X, norm, its, f"homogeneous shear with u(H/2) = {u:g} U"
    worst = failures[-1]
    raise SolveError(f"no start converged ({len(failures)} tried); last: {worst}", reason="no_convergence",
                     residual=worst.residual)  # fmt: skip


