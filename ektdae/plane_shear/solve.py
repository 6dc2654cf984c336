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

import importlib
import math
import time
from dataclasses import dataclass, replace
from functools import cache

import numpy as np
import xarray as xr

from .. import _generated
from ..engine.integrate import COLLISIONAL, SegmentTask, consistent_start, integrate_segments
from ..engine.tolerances import Tolerances
from ..errors import SolveError
from ..model.inputs import positive, real
from ..model.params import Kernels, Params, kernels_of
from ..model.state import N_STATE, State
from ..model.walls import wall_jacobian, wall_quantities, wall_residuals
from ..results.dataset import KIND_PLANE_SHEAR, base_attrs, clean_attrs, param_attrs, params_of

GEOMETRY = "plane-shear"
BUMPY = "bumpy"
#: Shooting segments across the half gap (centre plane to wall).
DEFAULT_SEGMENTS = 3
#: Output points per segment of the returned profiles.
N_OUT = 121
#: Newton iterations allowed, and the smallest step fraction of its line search.
MAX_ITER = 60
MIN_STEP = 1e-4
#: The wall speed in the units of velocity U (the walls move at -U/2 and +U/2).
WALL_SPEED = 0.5
#: Newton starts from homogeneous shear whose velocity at a bumpy wall is one of these fractions of the wall
#: speed, in turn until one converges. Only where Newton starts: the solution does not depend on them.
GUESS_WALL_VELOCITY = (0.7, 0.5, 0.3, 0.9)

#: The components a join between two segments holds (s is uniform: it is one unknown for all segments).
_JOIN = (State.X, State.U, State.Z, State.I)


@dataclass(frozen=True)
class ImposedWall:
    """Wall values imposed on the flow: u, its mean velocity at the wall relative to the centre plane (in U,
    0 < u <= 1/2: at most the wall's own speed), and T, its granular temperature at the wall (in U^2)."""

    u: float
    T: float

    def __post_init__(self) -> None:
        u = real("wall.u", self.u)
        if not 0.0 < u <= WALL_SPEED:
            raise ValueError(f"wall.u = {self.u!r} must be in (0, 1/2]: the flow's speed at the wall, in U")
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "T", positive("wall.T", self.T, "the granular temperature at the wall, in U^2"))


class PlaneShearParams(Params):
    """Params whose collisional region is that of plane shear (symbolic/regions.py, no gravity): the same
    fields, closures and wall kernels; `kernels.collisional` is the model's plane_shear module."""

    @property
    def kernels(self) -> Kernels:
        return plane_shear_kernels(self.model)


@cache
def plane_shear_kernels(model: str) -> Kernels:
    """The model's kernels with its plane-shear collisional region (MODELS[model]['modules']['plane_shear'])."""
    name = _generated.MODELS[model]["modules"]["plane_shear"]
    module = importlib.import_module(f"{_generated.__name__}.{name}")
    return replace(kernels_of(model), collisional=module)


def as_plane_shear(params: Params) -> PlaneShearParams:
    """The same parameters, for the plane-shear geometry."""
    if isinstance(params, PlaneShearParams):
        return params
    fields_ = {k: getattr(params, k) for k in params.__dataclass_fields__}
    return PlaneShearParams(**fields_)


@dataclass(frozen=True)
class _Case:
    """One plane-shear problem: the half gap, the mean volume fraction, the wall, the segments."""

    half_gap: float
    nu_mean: float
    wall: ImposedWall | str
    params: PlaneShearParams
    bounds: np.ndarray  # segment ends, 0 .. H/2
    tol: Tolerances

    @property
    def m(self) -> int:
        return len(self.bounds) - 1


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
    case = _Case(H / 2.0, nu_mean, wall, sp, np.linspace(0.0, H / 2.0, m + 1), tol)
    t0 = time.perf_counter()
    try:
        X, residual, iterations, start = _solve_shooting(case)
    except (ArithmeticError, ValueError) as exc:
        raise SolveError(
            f"numeric failure in plane shear: {type(exc).__name__}: {exc}", reason="numeric_failure"
        ) from exc
    ds = _dataset(case, X, residual, iterations, time.perf_counter() - t0)
    ds.attrs["start"] = start
    check_plane_shear(ds)
    return ds


# --- the shooting system ------------------------------------------------------------------------------------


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


def _guess(case: _Case, fraction: float) -> np.ndarray:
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


def _solve_shooting(case: _Case) -> tuple[np.ndarray, float, int, str]:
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


def _tasks(case: _Case, X: np.ndarray) -> list[SegmentTask]:
    x0, s0, lnP = X[:3]
    starts = [np.array([x0, s0, 0.0, 0.0, 0.0])]  # the centre plane: u = 0 (odd), q = 0 (T even), I = 0
    for k in range(case.m - 1):
        x, u, z, I_ = X[3 + 4 * k : 7 + 4 * k]
        starts.append(np.array([x, s0, u, z, I_]))
    return [
        SegmentTask(COLLISIONAL, consistent_start(COLLISIONAL, d, lnP, case.params), a, b, lnP)
        for d, a, b in zip(starts, case.bounds[:-1], case.bounds[1:], strict=True)
    ]


def seen_from_wall(Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The wall state as the chute's wall kernels take it, and d(it)/dY's diagonal.

    The chute's wall is at rest with the flow beside it moving along -s (ERRATA 6: s < 0). Seen from the
    wall at y = H/2, which moves at U/2, the flow's velocity is u - U/2 < 0, so the slip is U/2 - u, and
    the wall exerts the stress -s: (x, -s, U/2 - u, z, lw) is the chute's wall state for the same conditions.
    """
    W = np.array(Y, dtype=float)
    W[State.S] = -Y[State.S]
    W[State.U] = WALL_SPEED - Y[State.U]
    sign = np.ones(N_STATE)
    sign[[State.S, State.U]] = -1.0
    return W, sign


def wall_conditions(case_wall, Y: np.ndarray, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """The two wall residuals at the wall state Y and their gradient (2, 6) in Y."""
    if isinstance(case_wall, ImposedWall):
        F = np.array([Y[State.U] - case_wall.u, Y[State.LW] - 0.5 * math.log(case_wall.T)])
        J = np.zeros((2, N_STATE))
        J[0, State.U] = J[1, State.LW] = 1.0
        return F, J
    W, sign = seen_from_wall(Y)
    return np.array(wall_residuals(W, params)), wall_jacobian(W, params) * sign


def _evaluate(case: _Case, X: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """F(X) (continuity at the joins, the wall conditions, the mean volume fraction) and its Jacobian.

    SolveError(guess_failed) if a segment stops (an event, a failure) before its end.
    """
    tol = case.tol
    out = integrate_segments(
        _tasks(case, X), case.params, sensitivities=jacobian, tol=tol
    )
    bad = [r for r in out if not r.success or r.stopped_by_event]
    if bad:
        raise SolveError(f"a plane-shear segment did not reach its end: {bad[0].reason}", reason="guess_failed")
    n = X.size
    F = np.empty(n)
    J = np.zeros((n, n)) if jacobian else None
    for k, r in enumerate(out):
        rows = slice(4 * k, 4 * k + 4) if k < case.m - 1 else slice(n - 3, n)
        E = r.end
        if k < case.m - 1:
            F[rows] = E[list(_JOIN)] - X[3 + 4 * k : 7 + 4 * k]
        else:
            Fw, Jw = wall_conditions(case.wall, E, case.params)
            F[rows] = [*Fw, E[State.I] / case.half_gap - case.nu_mean]
        if not jacobian:
            continue
        S = r.sens  # d E / d(x, s, u, z, I at the start, ln P): the differential components, then the pressure
        dE = np.vstack([S[list(_JOIN)]]) if k < case.m - 1 else np.vstack([Jw @ S, S[State.I] / case.half_gap])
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


def _newton(case: _Case, X: np.ndarray) -> tuple[np.ndarray, float, int]:
    """Newton's method with the exact Jacobian and a backtracking line search on max |F|.

    Returns (X, max |F|, iterations); SolveError(no_convergence) when it does not get below root_tol.
    """
    F, J = _evaluate(case, X)
    norm = float(np.max(np.abs(F)))
    for it in range(MAX_ITER):
        if norm < case.tol.root_tol:
            return X, norm, it
        step = np.linalg.solve(J, -F)
        lam = 1.0
        while True:
            trial = X + lam * step
            try:
                Ft, Jt = _evaluate(case, trial)
                nt = float(np.max(np.abs(Ft)))
            except (SolveError, ArithmeticError, ValueError):  # a trial step out of the physical states
                nt = math.inf
            if nt < (1.0 - 1e-4 * lam) * norm or (lam < 1.0 and nt < norm):
                X, F, J, norm = trial, Ft, Jt, nt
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


# --- the Dataset ---------------------------------------------------------------------------------------------

#: name -> (units, long_name) of a plane-shear result (units: d, rho_s, U; docs/validation.md).
VARIABLES = {
    "y": ("d", "distance from the centre plane"),
    "nu": ("1", "solid volume fraction"),
    "u": ("U", "mean velocity relative to the centre plane (the walls move at -U/2 and +U/2)"),
    "T": ("U^2", "granular temperature"),
    "w": ("U", "fluctuation velocity T^(1/2)"),
    "q": ("rho_s U^3", "flux of fluctuation energy towards the wall"),
    "du": ("U/d", "shear rate du/dy"),
    "L": ("d", "correlation length (2.9)"),
    "I": ("d", "partial solid content int_0^y nu dy"),
    "p": ("rho_s U^2", "pressure (uniform)"),
    "s": ("rho_s U^2", "shear stress (uniform)"),
    "stress_ratio": ("1", "s / p, the effective friction of the flow"),
    "nu_mean_solution": ("1", "mean volume fraction over the gap, I(H/2) / (H/2)"),
    "nu_centre": ("1", "volume fraction at the centre plane"),
    "u_wall": ("U", "mean velocity of the flow at the wall, relative to the centre plane"),
    "T_wall": ("U^2", "granular temperature at the wall"),
    "slip": ("U", "slip velocity at the wall U/2 - u(H/2)"),
}


def _dataset(case: _Case, X: np.ndarray, residual: float, iterations: int, seconds: float) -> xr.Dataset:
    """The profiles of the converged X, re-integrated with dense output, and the scalars and attrs."""
    sp, tol = case.params, case.tol
    out = integrate_segments(_tasks(case, X), sp, tol=tol, n_out=N_OUT)
    if not all(r.success and not r.stopped_by_event for r in out):
        raise SolveError("the converged plane-shear solution did not re-integrate", reason="check_failed")
    keep = [slice(None) if k == 0 else slice(1, None) for k in range(len(out))]  # joins once
    y = np.concatenate([r.y[s_] for r, s_ in zip(out, keep, strict=True)])
    Y = np.vstack([r.Y[s_] for r, s_ in zip(out, keep, strict=True)])
    e_n, eps, k_n, nu_c = sp.kernel_args
    clos = sp.kernels.closures
    nu = nu_c - np.exp(Y[:, State.X])
    w = np.exp(Y[:, State.LW])
    s = Y[:, State.S]
    du = s * clos.contact_factor(nu, w, nu_c, k_n) / (w * clos.f2(nu, e_n, nu_c))  # (3.14)
    wall = Y[-1]
    prof = {
        "nu": nu,
        "u": Y[:, State.U],
        "T": w**2,
        "w": w,
        "q": Y[:, State.Z] * w**2,
        "du": du,
        "L": np.asarray(clos.correlation_length(nu, w, du, e_n, eps, nu_c), dtype=float) * np.ones_like(nu),
        "I": Y[:, State.I],
        "s": s,
    }
    P = math.exp(X[2])
    data = {k: ("y", v) for k, v in prof.items()}
    data["p_profile"] = ("y", np.asarray(clos.pressure_collisional(nu, w, e_n, nu_c, k_n), dtype=float))
    scalars = {
        "p": P,
        "s_wall": float(wall[State.S]),
        "stress_ratio": float(wall[State.S]) / P,
        "nu_mean_solution": float(wall[State.I]) / case.half_gap,
        "nu_centre": float(nu[0]),
        "u_wall": float(wall[State.U]),
        "T_wall": float(w[-1] ** 2),
        "slip": WALL_SPEED - float(wall[State.U]),
    }
    ds = xr.Dataset({**data, **{k: ((), v) for k, v in scalars.items()}}, coords={"y": y})
    names = {**VARIABLES, "p_profile": ("rho_s U^2", "pressure p(nu, T) (2.3) at each point"),
             "s_wall": VARIABLES["s"]}  # fmt: skip
    for k in ds.variables:
        units, long_name = names[k]
        ds[k].attrs.update(units=units, long_name=long_name)
    ds.attrs.update(clean_attrs(_attrs(case, X, residual, iterations, seconds, wall)))
    return ds


def _attrs(case: _Case, X: np.ndarray, residual: float, iterations: int, seconds: float, wall: np.ndarray) -> dict:
    """The attrs of a result: the case, the units, the parameters, the unknowns and the diagnostics."""
    sp, tol = case.params, case.tol
    wall_kind = BUMPY if case.wall == BUMPY else "imposed"
    attrs = {
        **base_attrs(KIND_PLANE_SHEAR),
        "title": "ektdae plane shear: extended kinetic theory of plane shear between two walls, no gravity",
        "geometry": GEOMETRY,
        "H": 2.0 * case.half_gap,
        "nu_mean": case.nu_mean,
        "wall": wall_kind,
        "units": "lengths d, densities rho_s, velocities U (relative speed of the walls); k_n = k / (rho_s d U^2)",
        **param_attrs(sp),
        "unknowns": [float(v) for v in X],
        "residual_max": residual,
        "newton_iterations": iterations,
        "segments": case.m,
        "ida_rtol": tol.rtol,
        "ida_atol": tol.atol,
        "root_tol": tol.root_tol,
        "wall_time_s": seconds,
    }
    if isinstance(case.wall, ImposedWall):
        attrs.update(wall_u=case.wall.u, wall_T=case.wall.T)
    else:
        W, _ = seen_from_wall(wall)
        attrs.update({f"wall_{k}": float(v) for k, v in wall_quantities(W, sp).items()})
    return attrs


# --- verification --------------------------------------------------------------------------------------------

#: Relative tolerance of the identities checked on a result (uniform p and s, the mean, the wall conditions).
IDENTITY_TOL = 1e-8


def _wall_of(ds: xr.Dataset) -> ImposedWall | str:
    return ImposedWall(ds.attrs["wall_u"], ds.attrs["wall_T"]) if ds.attrs["wall"] == "imposed" else BUMPY


def identity_errors(ds: xr.Dataset) -> dict[str, float]:
    """The identities of a plane-shear result, from the Dataset alone: the spread of p(nu, T) (2.3) and of s
    relative to their values, the error of the mean volume fraction, and the wall residuals."""
    a = ds.attrs
    params = as_plane_shear(params_of(ds))
    p = float(ds.p)
    Y = np.zeros(N_STATE)
    Y[State.X] = math.log(params.nu_c - float(ds.nu[-1]))
    Y[State.S], Y[State.U] = float(ds.s[-1]), float(ds.u[-1])
    Y[State.Z] = float(ds.q[-1] / ds.T[-1])
    Y[State.LW] = 0.5 * math.log(float(ds.T[-1]))
    Fw, _ = wall_conditions(_wall_of(ds), Y, params)
    return {
        "pressure_spread": float(np.max(np.abs(ds.p_profile.values / p - 1.0))),
        "shear_stress_spread": float(np.max(np.abs(ds.s.values / float(ds.s_wall) - 1.0))),
        "mean_volume_fraction": abs(float(ds.nu_mean_solution) - float(a["nu_mean"])),
        "wall_condition_1": abs(float(Fw[0])),
        "wall_condition_2": abs(float(Fw[1])),
        "centre_velocity": abs(float(ds.u[0])),
        "centre_energy_flux": abs(float(ds.q[0])),
    }


def check_plane_shear(ds: xr.Dataset, tol: float = IDENTITY_TOL) -> None:
    """Raise SolveError(check_failed) naming every identity of the result that is off by more than tol."""
    errors = identity_errors(ds)
    failed = {k: v for k, v in errors.items() if not v <= tol}
    if failed:
        said = ", ".join(f"{k} = {v:.3g}" for k, v in failed.items())
        raise SolveError(f"plane-shear result fails its identities (tolerance {tol:g}): {said}", reason="check_failed")


def full_gap(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """The profiles over the whole gap, mirrored about the centre plane: y/H in [0, 1] from the lower wall
    (moving at -U/2), nu, u/U measured in the frame of the lower wall (0 .. 1), and T/U^2."""
    H = float(ds.attrs["H"])
    y = ds.y.values
    eta = np.concatenate([0.5 - y[::-1] / H, 0.5 + y[1:] / H])
    u = ds.u.values
    return {
        "y_over_H": eta,
        "nu": np.concatenate([ds.nu.values[::-1], ds.nu.values[1:]]),
        "u_over_U": np.concatenate([WALL_SPEED - u[::-1], WALL_SPEED + u[1:]]),
        "T": np.concatenate([ds.T.values[::-1], ds.T.values[1:]]),
    }
