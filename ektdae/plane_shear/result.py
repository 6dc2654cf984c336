"""A converged plane-shear solution as a labelled Dataset (units d, rho_s, U; docs/validation.md), and the
profiles over the whole gap."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ..engine.integrate import integrate_segments
from ..errors import SolveError
from ..model.state import N_STATE, State
from ..model.walls import wall_quantities
from ..results.dataset import KIND_PLANE_SHEAR, base_attrs, clean_attrs, param_attrs
from .problem import BUMPY, GEOMETRY, N_OUT, WALL_SPEED, Case, ImposedWall, seen_from_wall, segment_tasks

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
#: the scalars (dims ()) of a result
SCALARS = ("p", "s_wall", "stress_ratio", "nu_mean_solution", "nu_centre", "u_wall", "T_wall", "slip")
#: name -> (units, long_name) of every variable a result holds
SCHEMA = {
    **VARIABLES,
    "p_profile": ("rho_s U^2", "pressure p(nu, T) (2.3) at each point"),
    "s_wall": VARIABLES["s"],
}


def wall_state(ds: xr.Dataset, params) -> np.ndarray:
    """The state (x, s, u, z, lw, I) at the wall from the stored profiles."""
    Y = np.zeros(N_STATE)
    Y[State.X] = math.log(params.nu_c - float(ds["nu"].values[-1]))
    Y[State.S], Y[State.U] = float(ds["s"].values[-1]), float(ds["u"].values[-1])
    T = float(ds["T"].values[-1])
    Y[State.Z], Y[State.LW], Y[State.I] = float(ds["q"].values[-1]) / T, 0.5 * math.log(T), float(ds["I"].values[-1])
    return Y


def dataset_of(case: Case, X: np.ndarray, residual: float, iterations: int, seconds: float) -> xr.Dataset:
    """The profiles of the converged X, re-integrated with dense output, and the scalars and attrs."""
    sp, tol = case.params, case.tol
    out = integrate_segments(segment_tasks(case, X), sp, tol=tol, n_out=N_OUT)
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
    for k in ds.variables:
        units, long_name = SCHEMA[k]
        ds[k].attrs.update(units=units, long_name=long_name)
    ds.attrs.update(clean_attrs(attrs_of(case, X, residual, iterations, seconds, wall)))
    return ds


def attrs_of(case: Case, X: np.ndarray, residual: float, iterations: int, seconds: float, wall: np.ndarray) -> dict:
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
