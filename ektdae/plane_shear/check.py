"""A plane-shear result verified from what it holds: its profiles against the balances and closures they must
satisfy, every stored quantity against what the profiles determine, and (optionally) the stored unknowns
re-integrated.

Independent of the shooting: the pressure p(nu, T) (2.3) from the closures at every point, the shear stress
s = eta(nu, T) u' (2.4) and the energy balance q' = s u' - gamma integrated from the profiles (Simpson's rule)
against the stored u and q, the solid content I = int nu dy, and the
wall conditions transcribed here from (4.1)-(4.4) (or Johnson & Jackson's) on the stored wall state, not through
the wall kernels the shooting uses. What the check shares with the solver: the generated vectorised closures
(p, eta, gamma, f, L, g0) and, with re-integration, the kernels and IDA.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from scipy import integrate as spi

from ..engine.integrate import integrate_segments
from ..engine.tolerances import Tolerances
from ..errors import SolveError
from ..model.params import Params
from ..model.state import State
from ..model.walls import wall_quantities
from ..results.dataset import params_of
from .problem import (
    BUMPY,
    GEOMETRY,
    JOIN,
    N_OUT,
    WALL_SPEED,
    Case,
    ImposedWall,
    as_plane_shear,
    seen_from_wall,
    segment_tasks,
)
from .result import SCALARS, SCHEMA, wall_state

#: Relative tolerance of the identities that hold to rounding and IDA's noise: the closures at the stored
#: states, the stored scalars against the profiles, the wall conditions (the shooting's root_tol is 5e-9).
IDENTITY_TOL = 1e-8
#: ... of the integrals of the profiles by Simpson's rule (their grid: 120 intervals per segment): u = int s / eta
#: against u, relative to the wall speed U/2; the energy balance, relative to the shear work s u(H/2); the solid
#: content, relative to H/2; the mean volume fraction. Measured at H = 18: 2e-9, 9e-7, 4e-8, 4e-8 (the kinks of
#: L = max(1, ell) (2.9) and, with Torquato's g0, of nu(y) at nu = 0.49 make Simpson's rule second order there).
QUADRATURE_TOL = 1e-4
#: ... of the stored profiles against their re-integration from the stored unknowns (the same integration).
REINTEGRATION_TOL = 1e-9

#: what each identity is measured against: the tolerance that applies to it (`tolerances`)
_LOOSE = {
    "shear_stress": QUADRATURE_TOL,
    "energy_balance": QUADRATURE_TOL,
    "solid_content": QUADRATURE_TOL,
    "mean_volume_fraction": QUADRATURE_TOL,
}


def _wall_of(ds: xr.Dataset) -> ImposedWall | str:
    return ImposedWall(ds.attrs["wall_u"], ds.attrs["wall_T"]) if ds.attrs["wall"] == "imposed" else BUMPY


def _rel(a, b) -> float:
    """The largest relative difference of a from b (NaN-safe: NaN counts as infinitely wrong)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.abs(a - b) / np.maximum(np.abs(b), 1e-300)
    return float(np.max(np.where(np.isfinite(d), d, np.inf))) if d.size else 0.0


def _closures(params: Params):
    cl = params.kernels.closures
    e_n, eps, k_n, nu_c = params.kernel_args
    return cl, e_n, eps, k_n, nu_c


def bulk_errors(ds: xr.Dataset, params: Params) -> dict[str, float]:
    """The balances of the bulk from the stored nu, u, T, q: uniform p (2.3); the shear stress s = eta(nu, T) u'
    (2.4), as u(y) = int_0^y s / eta dy against the stored u; the energy balance q' = s u' - gamma (2.7), as
    q(y) = int_0^y (s u' - gamma) dy against the stored q (relative to the shear work s u(H/2) over the half
    gap); the solid content I = int_0^y nu dy; the symmetry of
    the centre plane (u = q = 0). Simpson's rule, from the centre plane."""
    cl, e_n, eps, k_n, nu_c = _closures(params)
    y, nu, u, T, q = (ds[k].values.astype(float) for k in ("y", "nu", "u", "T", "q"))
    w = np.sqrt(T)
    P, S = float(ds["p"]), float(ds["s_wall"])
    with np.errstate(all="ignore"):
        p_of = cl.pressure_collisional(nu, w, e_n, nu_c, k_n)
        du = S / cl.shear_stress_collisional(nu, w, 1.0, e_n, nu_c, k_n)  # s = eta u', (2.4) linear in u'
        gamma = cl.dissipation_collisional(nu, w, du, e_n, eps, nu_c, k_n)
    u_of = spi.cumulative_simpson(du, x=y, initial=0.0)
    q_of = spi.cumulative_simpson(S * du - gamma, x=y, initial=0.0)
    solid = spi.cumulative_simpson(nu, x=y, initial=0.0)
    half = float(y[-1])
    return {
        "pressure": _rel(p_of, P),
        "shear_stress": float(np.max(np.abs(u_of - u))) / WALL_SPEED,
        "energy_balance": float(np.max(np.abs(q_of - q))) / max(S * float(u_of[-1]), 1e-300),
        "solid_content": float(np.max(np.abs(solid - ds["I"].values))) / half,
        "mean_volume_fraction": abs(float(solid[-1]) / half - float(ds.attrs["nu_mean"])),
        "centre_velocity": abs(float(u[0])),
        "centre_energy_flux": abs(float(q[0])),
    }


def wall_errors(ds: xr.Dataset, params: Params) -> dict[str, float]:
    """The two wall conditions on the stored wall state, transcribed here (not the wall kernels): the imposed
    values, or seen from the wall moving at U/2 (slip v = U/2 - u_b, stress S = s_b > 0 on the wall) Richman's
    (4.1) v = w sqrt(pi/2) f S / p and (4.3)-(4.4) q_b = D - S v, D = sqrt(2/pi) p w (1 - eps) g_theta / L_b, or
    Johnson & Jackson's S = F v, F = pi sqrt(3) / (6 nu_c) phi' nu g0 w, q_b = D - F v^2,
    D = pi sqrt(3) / (4 nu_c) (1 - e_w^2) nu g0 w^3. Residuals scaled like (4.1) and (4.3): by w and by p w."""
    nu, u, T, q = (float(ds[k].values[-1]) for k in ("nu", "u", "T", "q"))
    wall = _wall_of(ds)
    if isinstance(wall, ImposedWall):
        return {"wall_condition_1": abs(u - wall.u), "wall_condition_2": abs(T / wall.T - 1.0)}
    cl, e_n, eps, k_n, nu_c = _closures(params)
    w, P, S = math.sqrt(T), float(ds["p"]), float(ds["s_wall"])
    v = WALL_SPEED - u
    if "theta" in params.kernels.wall.PARAMS:  # Richman's bumpy wall
        f = float(cl.slip_function(nu, e_n, nu_c, params.theta))
        du = S * float(cl.contact_factor(nu, w, nu_c, k_n)) / (w * float(cl.f2(nu, e_n, nu_c)))  # (3.14)
        L_b = float(cl.correlation_length(nu, w, du, e_n, eps, nu_c))
        D = math.sqrt(2.0 / math.pi) * P * w * (1.0 - eps) * float(cl.wall_group(params.theta)) / L_b
        slip = v / w - math.sqrt(math.pi / 2.0) * f * S / P
        energy = (q - D + S * v) / (P * w)
    else:  # Johnson & Jackson's wall
        g0 = float(cl.g0(nu, nu_c))
        F = math.pi * math.sqrt(3.0) / (6.0 * nu_c) * params.specularity * nu * g0 * w
        D = math.pi * math.sqrt(3.0) / (4.0 * nu_c) * (1.0 - params.wall_restitution**2) * nu * g0 * w**3
        slip = v / w - S / (F * w)
        energy = (q - D + F * v * v) / (P * w)
    return {"wall_condition_1": abs(slip), "wall_condition_2": abs(energy)}


def stored_errors(ds: xr.Dataset, params: Params) -> dict[str, float]:
    """Every other stored quantity against what the profiles and parameters determine."""
    cl, e_n, eps, k_n, nu_c = _closures(params)
    nu, u, T, s, I_ = (ds[k].values.astype(float) for k in ("nu", "u", "T", "s", "I"))
    w = np.sqrt(T)
    P, S = float(ds["p"]), float(ds["s_wall"])
    with np.errstate(all="ignore"):
        du = s * cl.contact_factor(nu, w, nu_c, k_n) / (w * cl.f2(nu, e_n, nu_c))  # (3.14) at the stored s
        L = np.asarray(cl.correlation_length(nu, w, du, e_n, eps, nu_c), dtype=float) * np.ones_like(nu)
        p_profile = cl.pressure_collisional(nu, w, e_n, nu_c, k_n)
    half = 0.5 * float(ds.attrs["H"])
    out = {
        "w": _rel(ds["w"].values, w),
        "du": _rel(ds["du"].values, du),
        "L": _rel(ds["L"].values, L),
        "p_profile": _rel(ds["p_profile"].values, p_profile),
        "s": _rel(s, S),
        "s_wall": _rel(S, s[-1]),
        "stress_ratio": _rel(ds["stress_ratio"], S / P),
        "nu_mean_solution": _rel(ds["nu_mean_solution"], I_[-1] / half),
        "nu_mean": abs(float(ds["nu_mean_solution"]) - float(ds.attrs["nu_mean"])),
        "nu_centre": _rel(ds["nu_centre"], nu[0]),
        "u_wall": _rel(ds["u_wall"], u[-1]),
        "T_wall": _rel(ds["T_wall"], T[-1]),
        "slip": _rel(ds["slip"], WALL_SPEED - u[-1]),
        "gap": abs(float(ds["y"].values[-1]) / half - 1.0),
    }
    X = np.asarray(ds.attrs["unknowns"], dtype=float)
    out["unknowns"] = max(
        abs(X[0] - math.log(nu_c - nu[0])), _rel(X[1], S), abs(X[2] - math.log(P)), *_join_errors(ds, X)
    )
    if ds.attrs["wall"] == BUMPY:
        W, _ = seen_from_wall(wall_state(ds, params))
        want = wall_quantities(W, params)
        out["wall_quantities"] = max((_rel(ds.attrs[f"wall_{k}"], v) for k, v in want.items()), default=0.0)
    return out


def _join_errors(ds: xr.Dataset, X: np.ndarray) -> list[float]:
    """The stored join unknowns (x, u, z, I) against the profiles at the joins (each segment N_OUT points)."""
    m = int(ds.attrs["segments"])
    out = []
    for k in range(m - 1):
        i = (k + 1) * (N_OUT - 1)
        nu, u, T, q, I_ = (float(ds[v].values[i]) for v in ("nu", "u", "T", "q", "I"))
        x = math.log(float(ds.attrs["param_nu_c"]) - nu)
        got = X[3 + 4 * k : 7 + 4 * k]
        out += [abs(got[0] - x), abs(got[1] - u), abs(got[2] - q / T), abs(got[3] - I_)]
    return out


def identity_errors(ds: xr.Dataset) -> dict[str, float]:
    """Every identity of a plane-shear result, from the Dataset alone: the bulk balances, the wall conditions
    and the stored quantities (each against its `tolerances` entry)."""
    params = as_plane_shear(params_of(ds))
    return {**bulk_errors(ds, params), **wall_errors(ds, params), **stored_errors(ds, params)}


#: the identities that are equations of the shooting, solved to root_tol: checked at twice it (at least tol)
SHOOTING = ("wall_condition_1", "wall_condition_2", "nu_mean", "unknowns", "join_continuity")


def tolerances(errors: dict[str, float], tol: float = IDENTITY_TOL, root_tol: float = 0.0) -> dict[str, float]:
    """The tolerance of each identity: tol for those that hold to rounding, max(tol, 2 root_tol) for the
    shooting's equations, the looser ones of the quadratures of the profiles."""
    return {k: _LOOSE.get(k, max(tol, 2.0 * root_tol) if k in SHOOTING else tol) for k in errors}


def reintegration_errors(ds: xr.Dataset, params: Params) -> dict[str, float]:
    """The stored profiles against their integration from the stored unknowns, and the continuity of that
    integration at the joins (the shooting's own equations)."""
    a = ds.attrs
    m = int(a["segments"])
    tol = Tolerances(rtol=float(a["ida_rtol"]), atol=float(a["ida_atol"]), root_tol=float(a["root_tol"]))
    half = 0.5 * float(a["H"])
    case = Case(half, float(a["nu_mean"]), _wall_of(ds), params, np.linspace(0.0, half, m + 1), tol)
    out = integrate_segments(segment_tasks(case, np.asarray(a["unknowns"], dtype=float)), params, tol=tol, n_out=N_OUT)
    if not all(r.success and not r.stopped_by_event for r in out):
        return {"reintegration": math.inf}
    joins = [float(np.max(np.abs(out[k].end[list(JOIN)] - out[k + 1].Y[0][list(JOIN)]))) for k in range(m - 1)]
    Y = np.vstack([r.Y if k == 0 else r.Y[1:] for k, r in enumerate(out)])
    if Y.shape[0] != ds.sizes["y"]:
        return {"reintegration": math.inf}
    nu = params.nu_c - np.exp(Y[:, State.X])
    stored = {"nu": nu, "u": Y[:, State.U], "T": np.exp(2.0 * Y[:, State.LW]), "I": Y[:, State.I]}
    scale = {"u": WALL_SPEED, "I": half}
    errs = [float(np.max(np.abs(ds[k].values - v))) / scale.get(k, 1.0) for k, v in stored.items()]
    errs.append(_rel(ds["q"].values[1:], (Y[:, State.Z] * np.exp(2.0 * Y[:, State.LW]))[1:]))
    return {"reintegration": max(errs), "join_continuity": max(joins, default=0.0)}


def _labels(ds: xr.Dataset, params: Params) -> list[str]:
    """The schema, the labels and the ranges: what the identities read must be there and in range."""
    a = ds.attrs
    bad = []
    if a.get("geometry") != GEOMETRY:
        bad.append(f"geometry = {a.get('geometry')!r}, not {GEOMETRY!r}")
    if a.get("wall") not in (BUMPY, "imposed"):
        bad.append(f"wall = {a.get('wall')!r}: not 'bumpy' or 'imposed'")
    if str(a.get("model_hash")) != params.kernels.model_hash:
        bad.append(f"model_hash {a.get('model_hash')!r} is not the hash of model {params.model!r}")
    for name, (units, long_name) in SCHEMA.items():
        if name not in ds.variables:
            bad.append(f"{name} is missing")
            continue
        want = ("y",) if name not in SCALARS else ()
        if tuple(ds[name].dims) != want:
            bad.append(f"{name} has dims {tuple(ds[name].dims)}, the schema {want}")
        for key, value in (("units", units), ("long_name", long_name)):
            if ds[name].attrs.get(key) != value:
                bad.append(f"{name} has {key} {ds[name].attrs.get(key)!r}, the schema {value!r}")
    if bad:
        return bad
    y, nu, T, u = (ds[k].values for k in ("y", "nu", "T", "u"))
    if ds.sizes["y"] != int(a["segments"]) * (N_OUT - 1) + 1 or y[0] != 0.0 or not np.all(np.diff(y) > 0):
        bad.append("y is not the grid of the segments from the centre plane")
    if not (np.all(nu > 0) and np.all(nu < params.nu_c) and np.all(T > 0) and np.all(np.diff(u) > 0)):
        bad.append("nu outside (0, nu_c), T <= 0 or u not increasing towards the wall")
    if not float(a["residual_max"]) < float(a["root_tol"]):
        bad.append(f"recorded residual {float(a['residual_max']):.3g} is not below root_tol {float(a['root_tol']):g}")
    return bad


def check_plane_shear(ds: xr.Dataset, tol: float = IDENTITY_TOL, *, reintegrate: bool = True) -> None:
    """Raise SolveError(check_failed) naming every check a plane-shear result fails (its identities to tol, the
    derivatives and quadratures of the profiles to theirs; with reintegrate, the stored profiles against their
    integration from the stored unknowns). `solve_plane_shear` has just made the profiles by that integration
    and skips it."""
    try:
        params = as_plane_shear(params_of(ds))
        failed = _labels(ds, params)
        if not failed:
            errors = identity_errors(ds)
            if reintegrate:
                errors.update(reintegration_errors(ds, params))
            limits = {**tolerances(errors, tol, float(ds.attrs["root_tol"])), "reintegration": REINTEGRATION_TOL}
            failed = [f"{k} = {v:.3g}" for k, v in errors.items() if not v <= limits[k]]
    except KeyError as exc:
        failed = [f"malformed result: {exc.args[0]} is missing"]
    except (ValueError, TypeError, IndexError) as exc:
        failed = [f"malformed result: {type(exc).__name__}: {exc}"]
    if failed:
        said = ", ".join(failed)
        raise SolveError(f"plane-shear result fails its verification (tol {tol:g}): {said}", reason="check_failed")
