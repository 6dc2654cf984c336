"""`ektdae.check`: verify a solve Dataset, fresh or read from disk, from what it holds.

Three kinds of evidence, each independent of the labels the Dataset carries:

1. the shooting equations re-evaluated at the stored unknowns (continuity, bed surface, wall, the
   parametrising condition), re-integrated from scratch, and the Dataset's own p and Q against them;
2. identities of the stored profiles: the wall conditions (4.1), (4.3) on the stored wall state,
   I(R) = Q, s(R) = -R nu_bar (the momentum balance (3.9) integrated), nu = nu_c on the bed side of
   the bed surface and p_coll = p on its collisional side (nu_c - eps_i, or the limit's: model/interface.py),
   which lies off the singular line (at SR_FLOOR for the limit);
3. finiteness and physical ranges (0 < nu < nu_c in the collisional flow, nu >= nu_c in the bed,
   w > 0, s <= 0, u decreasing to a non-negative slip velocity, 0 <= h2 < R);
4. the schema (names, units, long names, dims: `dataset.VARIABLES`), the model hash against the model
   named by `param_model`, and the labels (`branch`, `has_bed`, `given`) against each other;
5. every stored quantity that can be recomputed from the stored state and the parameters: T = w^2, the
   closures' gamma, L and singular ratio at every point (the generated `extras` kernels), and every
   derived scalar by its own quadrature of the stored profiles;
6. with re-integration, the stored slope d ln Q / d ln p against the Jacobian there, and the branch label
   against the solution's side of the fold on its family (`branches.side_of_fold`, a short walk).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy import integrate as spi

from ..engine.compiled import region_extras
from ..engine.integrate import BED, COLLISIONAL, bed_pressure_at_surface
from ..engine.layout import Condition, problem
from ..engine.shooting import Evaluation, ShootingSystem
from ..engine.tolerances import Tolerances
from ..errors import SolveError
from ..model.interface import SR_FLOOR, interface_singular_ratio, surface
from ..model.params import Params
from ..model.regions import SINGULAR_RATIO_MIN
from ..model.state import N_STATE, State
from ..model.walls import wall_quantities, wall_residuals
from ..results.dataset import VARIABLES, params_of, stored_solution
from .branches import side_of_fold
from .point import FamilyPoint

if TYPE_CHECKING:
    import xarray as xr

    from ..results.record import Record

#: Relative tolerance of identities that rest on quadrature of the stored profiles (Simpson's rule).
QUADRATURE_RTOL = 1e-6
#: Allowed |residual| of the wall conditions on the stored wall state (the shooting tolerance is 5e-9).
WALL_TOL = 1e-7

#: Relative tolerance of the closures recomputed at the stored states (the same kernels, same inputs).
KERNEL_RTOL = 1e-9
#: Relative tolerance of the stored slope against the one of a fresh Jacobian (integration noise ~1e-7).
SLOPE_RTOL = 1e-4

_NAN_ALLOWED = {"p_bed", "u_bar_bed", "interface_offset", "dlnQ_dlnp", "singular_ratio"}

#: what a solve Dataset holds: its profiles on y, its scalars (dims ()), its coordinates
SOLVE_PROFILES = ("nu", "s", "u", "q", "w", "T", "I", "region", "gamma", "L", "singular_ratio")
SOLVE_SCALARS = (
    "p", "p_bed", "pressure_jump", "Q", "h1", "h2", "nu_bar", "nu_bar_coll", "u_bar_coll", "u_bar", "w_bar_coll",
    "u_bar_bed", "u_slip", "u_centre", "nu_centre", "w_wall", "dissipation_bulk", "dissipation_wall",
    "bed_shear_work", "singular_min", "dlnQ_dlnp", "has_bed",
)  # fmt: skip
#: the attrs check reads (a missing one is named, not a KeyError)
REQUIRED_ATTRS = (
    "R", "branch", "given", "given_value", "has_bed", "segments", "ida_rtol", "ida_atol", "root_tol",
    "residual_max", "shooting_unknowns", "state_scales", "model_hash", "param_model",
)  # fmt: skip
#: the labels a solve may carry: given Q, the branch verified; given p, none; a trace point, none
TRACE_POINT = "n/a (trace point)"
BRANCH_LABELS = {
    "Q": ("low", "high", TRACE_POINT),  # a trace steps in ln Q where Q(p) is steep
    "p": ("n/a (p given)", TRACE_POINT),
    "onset": (TRACE_POINT,),
    "x0": (TRACE_POINT,),
}


def check(ds: xr.Dataset | Record, *, reintegrate: bool = True, verify_branch: bool | None = None) -> None:
    """Raise SolveError(reason="check_failed") naming every check a solve Dataset fails.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of `ektdae.solve` (or `ektdae.open_dataset` of one), or the `record.Record` it is made from.
    reintegrate : bool
        Also re-integrate the shooting equations at the stored unknowns (a few integrations).
    verify_branch : bool, optional
        Verify the branch label on the family (a short walk from the solution; default: with
        reintegrate). `ektdae.solve` has just established it and skips it.

    Raises
    ------
    SolveError
        With ``reason="check_failed"`` and every failed check in its message.

    Examples
    --------
    >>> import ektdae
    >>> ds = ektdae.solve(5.0, p=2.0)
    >>> ektdae.check(ds)  # passes silently
    >>> bad = ds.copy(deep=True)
    >>> bad["Q"] = bad["Q"] * 1.01
    >>> try:
    ...     ektdae.check(bad)
    ... except ektdae.SolveError as exc:
    ...     print(exc.reason, "I(R) != Q" in str(exc))
    check_failed True
    """
    failures: list[str] = []
    try:
        _check(ds, failures, reintegrate, reintegrate if verify_branch is None else verify_branch)
    except KeyError as exc:
        failures.append(f"malformed result: {exc.args[0]} is missing")
    except (ValueError, TypeError, IndexError) as exc:
        failures.append(f"malformed result: {type(exc).__name__}: {exc}")
    if failures:
        raise SolveError("the solution failed its verification: " + "; ".join(failures), reason="check_failed")


def _check(ds: xr.Dataset, failures: list[str], reintegrate: bool, verify_branch: bool) -> None:
    a = ds.attrs
    if a.get("ektdae_kind") != "solve":
        raise ValueError(f"not a solve result (ektdae_kind = {a.get('ektdae_kind')!r})")
    missing = [k for k in REQUIRED_ATTRS if k not in a]
    if missing:
        failures.append(f"malformed result: attributes missing: {', '.join(missing)}")
        return
    _check_schema(ds, failures)
    if failures:
        return  # the rest reads the variables the schema names
    prm = params_of(ds)
    _check_labels(ds, prm, failures)
    _check_ranges(ds, prm, failures)
    _check_identities(ds, prm, failures)
    _check_recomputed(ds, prm, failures)
    if reintegrate and not failures:
        _check_reintegrated(ds, prm, failures, verify_branch)


def _check_schema(ds: xr.Dataset, failures: list[str]) -> None:
    """Names, dims, units and long names against `dataset.VARIABLES`."""
    missing = [k for k in (*SOLVE_PROFILES, *SOLVE_SCALARS, "y", "r") if k not in ds.variables]
    if missing:
        failures.append(f"malformed result: variables missing: {', '.join(missing)}")
    for name in ds.variables:
        var = ds[name]
        want_dims = ("y",) if name in (*SOLVE_PROFILES, "y", "r") else () if name in SOLVE_SCALARS else None
        if want_dims is not None and tuple(var.dims) != want_dims:
            failures.append(f"{name} has dims {tuple(var.dims)}, the schema {want_dims}")
        if name not in VARIABLES:
            continue
        units, long_name = VARIABLES[name]
        for key, want in (("units", units), ("long_name", long_name)):
            got = var.attrs.get(key)
            if got != want:
                failures.append(f"{name} has {key} {got!r}, the schema {want!r}")


def _check_labels(ds: xr.Dataset, prm: Params, failures: list[str]) -> None:
    """The model hash, the branch label against what was given, has_bed against the bed."""
    a = ds.attrs
    if str(a["model_hash"]) != prm.kernels.model_hash:
        failures.append(f"model_hash {a['model_hash']!r} is not the hash of model {prm.model!r}")
    given = str(a["given"])
    if given not in BRANCH_LABELS:
        failures.append(f"given = {given!r}: not one of {', '.join(BRANCH_LABELS)}")
    elif str(a["branch"]) not in BRANCH_LABELS[given]:
        failures.append(
            f"branch = {a['branch']!r} for a solve given {given} (expected {' or '.join(BRANCH_LABELS[given])})"
        )
    has_bed = int(ds["has_bed"])
    bed_points = bool(np.any(ds["region"].values.astype(str) == BED))
    if has_bed not in (0, 1) or int(a["has_bed"]) != has_bed or bed_points != bool(has_bed):
        failures.append(
            f"has_bed inconsistent: variable {has_bed}, attribute {a['has_bed']}, bed points {int(bed_points)}"
        )
    slope = float(ds["dlnQ_dlnp"])
    if str(a["branch"]) == "low" and not slope > 0:
        failures.append(f"branch low with d ln Q / d ln p = {slope:.3g} (the low branch rises)")


def _check_ranges(ds: xr.Dataset, prm: Params, failures: list[str]) -> None:
    """3. Finiteness and the physical ranges."""
    a = ds.attrs
    R = float(a["R"])
    has_bed = bool(int(ds["has_bed"]))
    for name, var in ds.data_vars.items():
        if var.dtype.kind != "f" or name in _NAN_ALLOWED:
            continue
        if not np.all(np.isfinite(var.values)):
            failures.append(f"{name} is not finite")
    if has_bed and not math.isfinite(float(ds["p_bed"])):
        failures.append("p_bed is not finite although the solution has a bed")
    if has_bed != math.isfinite(float(ds["interface_offset"])):
        failures.append("interface_offset is finite exactly where the solution has a bed: it is not")
    y = ds["y"].values
    nu, w, s, u = (ds[k].values for k in ("nu", "w", "s", "u"))
    region = ds["region"].values.astype(str)
    coll = region == "collisional"
    if not (abs(y[0]) < 1e-12 and abs(y[-1] - R) < 1e-9 * R and np.all(np.diff(y) > 0)):
        failures.append("y does not run from the centreline to the wall R")
    if np.any(nu[coll] <= 0) or np.any(nu[coll] >= prm.nu_c):
        failures.append("nu outside (0, nu_c) in the collisional flow")
    if np.any(nu[~coll] < prm.nu_c * (1 - 1e-9)):
        failures.append("nu below nu_c in the bed")
    if np.any(w <= 0):
        failures.append("w <= 0")
    if np.any(s > 1e-12 * max(1.0, float(np.max(np.abs(s))))):
        failures.append("s > 0 (the shear stress must be negative in the flow, s(0) = 0)")
    if np.any(np.diff(u) > 1e-9 * max(1.0, float(np.max(np.abs(u))))):
        failures.append("u increases towards the wall")
    h2 = float(ds["h2"])
    if not (0.0 <= h2 < R) or (has_bed != (h2 > 0)):
        failures.append(f"bed width h2 = {h2:g} inconsistent with has_bed = {has_bed} and R = {R:g}")
    if float(ds["u_slip"]) < 0:
        failures.append("negative slip velocity")
    residual = float(a.get("residual_max", math.nan))
    if not residual < float(a["root_tol"]):
        failures.append(f"recorded shooting residual {residual:.3g} is not below root_tol {float(a['root_tol']):g}")


def _check_identities(ds: xr.Dataset, prm: Params, failures: list[str]) -> None:
    """2. Identities of the stored profiles: I(R) = Q, the momentum balance, the wall and the bed surface."""
    a = ds.attrs
    R = float(a["R"])
    has_bed = bool(int(ds["has_bed"]))
    y = ds["y"].values
    nu, w, s, u = (ds[k].values for k in ("nu", "w", "s", "u"))
    coll = ds["region"].values.astype(str) == COLLISIONAL
    h2 = float(ds["h2"])
    Q = float(ds["Q"])
    if not math.isclose(float(ds["I"].values[-1]), Q, rel_tol=1e-12):
        failures.append("I(R) != Q")
    nu_bar = float(ds["nu_bar"])
    if not math.isclose(-float(s[-1]), R * nu_bar, rel_tol=QUADRATURE_RTOL):
        failures.append(f"s(R) = {s[-1]:.10g} != -R nu_bar = {-R * nu_bar:.10g}")
    given = str(a.get("given", ""))
    target = float(a.get("given_value", math.nan))
    if given == "Q" and not math.isclose(Q, target, rel_tol=1e-7):
        failures.append(f"Q = {Q:.10g} but Q = {target:g} was asked for")
    if given == "p" and not math.isclose(float(ds["p"]), target, rel_tol=1e-9):
        failures.append(f"p = {float(ds['p']):.10g} but p = {target:g} was asked for")
    wall = np.zeros(N_STATE)
    wall[State.V] = math.log(prm.nu_c - nu[-1])
    wall[State.S], wall[State.U], wall[State.LW] = s[-1], u[-1], math.log(w[-1])
    wall[State.Z] = float(ds["q"].values[-1]) / w[-1] ** 2
    slip, energy = wall_residuals(wall, prm)
    if not (abs(slip) < WALL_TOL and abs(energy) < WALL_TOL):
        failures.append(f"wall conditions not met by the stored wall state (slip {slip:.3g}, energy {energy:.3g})")
    p = float(ds["p"])
    _cl = prm.kernels.closures
    p_wall = float(_cl.pressure_collisional(nu[-1], w[-1], prm.e_n, prm.nu_c, prm.k_n))
    if not math.isclose(p_wall, p, rel_tol=1e-8):
        failures.append(f"the collisional pressure at the wall {p_wall:.10g} != p = {p:.10g}")
    if has_bed:
        i_surface = int(np.nonzero(~coll)[0][-1])  # the last bed point: the bed side of the surface
        if not math.isclose(nu[i_surface], prm.nu_c, rel_tol=1e-7):
            failures.append(f"nu = {nu[i_surface]:.10g} on the bed side of the bed surface, not nu_c")
        w_i = w[i_surface]
        srf = surface(math.log(w_i), prm)  # its collisional side: nu_c - eps_i, or the limit's (eps_i = 0)
        p_coll = float(_cl.pressure_collisional(prm.nu_c - srf.offset, w_i, prm.e_n, prm.nu_c, prm.k_n))
        if not math.isclose(p_coll, p, rel_tol=1e-7):
            failures.append(f"p_coll(nu_c - {srf.offset:.6g}, w_i) = {p_coll:.10g} != p = {p:.10g} at the bed surface")
        ratio = interface_singular_ratio(math.log(w_i), prm)
        if not ratio > SINGULAR_RATIO_MIN:
            failures.append(f"the bed surface's collisional side is on or past the singular line (ratio {ratio:.3g})")
        elif prm.eps_i == 0 and not math.isclose(ratio, SR_FLOOR, rel_tol=1e-6):
            failures.append(f"the limit surface's singular ratio is {ratio:.6g}, not {SR_FLOOR:g}")
        if not math.isclose(abs(y[i_surface] - h2), 0.0, abs_tol=1e-9 * R):
            failures.append("the bed surface is not at y = h2")


def _check_reintegrated(ds: xr.Dataset, prm: Params, failures: list[str], verify_branch: bool) -> None:
    """1. The shooting equations re-integrated at the stored unknowns; 6. the slope and the branch."""
    st = stored_solution(ds)
    Q, p, given, target, X = st.Q, st.p, st.given, st.given_value, st.unknowns
    kind = given if given in ("Q", "p") else "p"
    value = target if math.isfinite(target) else (Q if kind == "Q" else p)
    prob = problem(st.R, st.has_bed, Condition(kind, value), st.segments)
    if len(X) != prob.n:
        failures.append(f"{len(X)} stored shooting unknowns, the layout needs {prob.n}")
        return
    tol = Tolerances(rtol=st.rtol, atol=st.atol, root_tol=st.root_tol)
    system = ShootingSystem(prob, prm, tol, st.scales)
    ev, found = reintegrated(system, X, Q, p)
    failures.extend(found)
    if ev.failure is not None:
        return
    if given == "Q" and not math.isclose(ev.Q, target, rel_tol=1e-7):
        return  # (named above) a Q that is not the one asked for has no label to verify
    _check_slope_and_branch(ds, prm, system, X, failures, verify_branch)


def reintegrated(
    system: ShootingSystem, X: np.ndarray, Q: float, p: float, n_out: int | None = None
) -> tuple[Evaluation, list[str]]:
    """The shooting equations re-integrated at the stored unknowns X, and what they say against the stored
    solution (nothing if it is one): the integration failed, the residual is not below root_tol, I(R) != Q
    (1e-8), the wall pressure != p (1e-9). n_out: output points per segment (the integration is the same)."""
    ev = system.evaluate(X, jac=False, n_out=n_out)
    if ev.failure is not None:
        return ev, [f"re-integration at the stored unknowns failed: {ev.failure}"]
    out = []
    root_tol = system.tol.root_tol
    if not ev.max_residual < root_tol:
        out.append(f"shooting residual {ev.max_residual:.3g} >= root_tol {root_tol:g} at the stored unknowns")
    if not math.isclose(ev.Q, Q, rel_tol=1e-8):
        out.append(f"re-integrated I(R) = {ev.Q:.10g} != Q = {Q:.10g}")
    if not math.isclose(math.exp(ev.lnP), p, rel_tol=1e-9):
        out.append(f"re-integrated wall pressure {math.exp(ev.lnP):.10g} != p = {p:.10g}")
    return ev, out


def _check_slope_and_branch(ds, prm: Params, system: ShootingSystem, X, failures: list[str], verify: bool) -> None:
    """6. The stored d ln Q / d ln p against a fresh Jacobian; the label against the side of the fold."""
    ev = system.evaluate(X, jac=True)
    if ev.failure is not None:
        failures.append(f"the Jacobian at the stored unknowns failed: {ev.failure}")
        return
    point = FamilyPoint.at(system.problem, X, system.scales, ev, plain_calls=system.plain_calls)
    if point.tangent is None:
        failures.append("the Jacobian at the stored unknowns is singular: no slope along the family")
        return
    slope = point.dlnQ_dlnp
    stored = float(ds["dlnQ_dlnp"])
    if not math.isclose(stored, slope, rel_tol=SLOPE_RTOL, abs_tol=1e-6):
        failures.append(f"stored d ln Q / d ln p = {stored:.6g}, the Jacobian gives {slope:.6g}")
    branch = str(ds.attrs["branch"])
    if not verify or branch not in ("low", "high"):
        return
    try:
        side = side_of_fold(point, prm).branch
    except SolveError as exc:
        failures.append(f"branch {branch!r} cannot be verified: {exc}")
        return
    if side != branch:
        failures.append(f"branch {branch!r}, but the solution lies on the {side} side of the fold of its family")


def _simpson(y: np.ndarray, f: np.ndarray) -> float:
    return float(spi.simpson(f, x=y))


def _region_rows(ds: xr.Dataset, prm: Params, region: str, idx: np.ndarray) -> np.ndarray:
    """The state rows (x or nu, s, u, z, lw, I) of the stored points idx of a region."""
    nu, w, s, u, q, Iv = (ds[k].values[idx] for k in ("nu", "w", "s", "u", "q", "I"))
    Y = np.zeros((len(idx), N_STATE))
    with np.errstate(invalid="ignore", divide="ignore"):  # out of range: named by _check_ranges
        Y[:, State.V] = np.log(prm.nu_c - nu) if region == COLLISIONAL else nu
        Y[:, State.LW] = np.log(w)
    Y[:, State.S], Y[:, State.U], Y[:, State.Z], Y[:, State.I] = s, u, q / w**2, Iv
    return Y


def _gap_floor(nu: np.ndarray, prm: Params) -> np.ndarray:
    """What the singular ratio can move by where it is recomputed from the stored nu: nu_c - nu is known to a few
    ulp of nu, so x = ln(nu_c - nu) to ~4 ulp / (nu_c - nu), and |d ratio / dx| is at most ~1 next to nu_c
    (1 - (2 + a)/A with a ~ 1/(nu_c - nu)); 1e-12 relative at nu_c - nu = 1e-4, 1e-9 at the limit surface."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.nan_to_num(4.0 * np.spacing(nu) / np.abs(prm.nu_c - nu), nan=0.0, posinf=0.0)


def _check_recomputed(ds: xr.Dataset, prm: Params, failures: list[str]) -> None:
    """5. What the stored state and the parameters determine: T, gamma, L, the singular ratio, the scalars."""
    y = ds["y"].values
    region = ds["region"].values.astype(str)
    nu, w, s, u, gamma, L = (ds[k].values for k in ("nu", "w", "s", "u", "gamma", "L"))
    if not np.allclose(ds["T"].values, w**2, rtol=1e-12, atol=0):
        failures.append("T != w^2")
    cl, (e_n, eps, k_n, nu_c) = prm.kernels.closures, prm.kernel_args
    du = np.zeros(len(y))
    gamma_expected, L_expected = np.zeros(len(y)), np.zeros(len(y))
    sr_expected = np.full(len(y), math.nan)
    for reg in (BED, COLLISIONAL):
        idx = np.nonzero(region == reg)[0]
        if not len(idx):
            continue
        ex = region_extras(_region_rows(ds, prm, reg, idx), reg, prm)
        du[idx] = ex["du"]
        if reg == COLLISIONAL:
            gamma_expected[idx] = cl.dissipation_collisional(nu[idx], w[idx], ex["du"], e_n, eps, nu_c, k_n)
            L_expected[idx], sr_expected[idx] = ex["L"], ex["singular_ratio"]
        else:
            gamma_expected[idx] = cl.dissipation_bed(nu[idx], w[idx], e_n, eps, nu_c, k_n)
            L_expected[idx] = float(cl.chain_length(e_n, eps, nu_c))
    for name, stored, want in (("gamma", gamma, gamma_expected), ("L", L, L_expected)):
        if not np.allclose(stored, want, rtol=KERNEL_RTOL, atol=0):
            failures.append(f"{name} differs from the closures at the stored states")
    sr = ds["singular_ratio"].values
    if not np.all((np.abs(sr - sr_expected) <= KERNEL_RTOL * np.abs(sr_expected) + _gap_floor(nu, prm)) | np.isnan(sr)):
        failures.append("singular_ratio differs from the closures at the stored states")
    for name, want in _derived_scalars(ds, prm, y, region, du, sr_expected, gamma_expected).items():
        got = float(ds[name])
        if not (
            math.isclose(got, want, rel_tol=QUADRATURE_RTOL, abs_tol=1e-12) or (math.isnan(got) and math.isnan(want))
        ):
            failures.append(f"{name} = {got:.10g}, the stored profiles give {want:.10g}")


def _derived_scalars(ds, prm: Params, y, region, du, singular_ratio, gamma) -> dict[str, float]:
    """The derived scalars from the stored profiles, by Simpson's rule over each region's points (the
    collisional region from the bed surface, with its collisional side nu = nu_c - eps_i)."""
    R = float(ds.attrs["R"])
    nu, w, s, u = (ds[k].values for k in ("nu", "w", "s", "u"))
    coll = region == COLLISIONAL
    bed = ~coll
    has_bed = bool(np.any(bed))
    ic = np.nonzero(coll)[0]
    if has_bed:
        ic = np.concatenate([[ic[0] - 1], ic])  # the bed surface starts the collisional flow
    nu_c_side = nu[ic].copy()
    srf = surface(math.log(float(w[ic[0]])), prm) if has_bed else None  # the bed surface's collisional side
    if srf is not None:
        nu_c_side[0] = prm.nu_c - srf.offset
    h2 = float(y[ic[0]]) if has_bed else 0.0
    h1 = R - h2
    ib = np.nonzero(bed)[0]
    out = {
        "h1": h1,
        "h2": h2,
        "interface_offset": srf.offset if srf is not None else math.nan,
        "Q": float(ds["I"].values[-1]),
        "nu_bar": (_simpson(y[ib], nu[ib]) if has_bed else 0.0) / R + _simpson(y[ic], nu_c_side) / R,
        "nu_bar_coll": _simpson(y[ic], nu_c_side) / h1,
        "u_bar_coll": _simpson(y[ic], u[ic]) / h1,
        "u_bar": ((_simpson(y[ib], u[ib]) if has_bed else 0.0) + _simpson(y[ic], u[ic])) / R,
        "w_bar_coll": _simpson(y[ic], w[ic]) / h1,
        "u_bar_bed": _simpson(y[ib], u[ib]) / h2 if has_bed else math.nan,
        "u_slip": float(u[-1]),
        "u_centre": float(u[0]),
        "nu_centre": float(nu[0]),
        "w_wall": float(w[-1]),
        "bed_shear_work": _simpson(y[ib], s[ib] * du[ib]) if has_bed else 0.0,
        "singular_min": float(np.nanmin(singular_ratio[coll])),
        "dissipation_wall": float(wall_quantities(_wall_state(ds, prm), prm)["D"]),
    }
    g_coll = gamma[ic].copy()
    if has_bed:  # the collisional side of the bed surface: nu = nu_c - eps_i, the rest continuous
        row = _region_rows(ds, prm, COLLISIONAL, ic[:1])
        row[:, State.V] = srf.x
        ex = region_extras(row, COLLISIONAL, prm)
        cl, (e_n, eps, k_n, nu_c) = prm.kernels.closures, prm.kernel_args
        g_coll[0] = float(np.asarray(cl.dissipation_collisional(ex["nu"], ex["w"], ex["du"], e_n, eps, nu_c, k_n))[0])
        out["singular_min"] = min(out["singular_min"], float(ex["singular_ratio"][0]))
    out["dissipation_bulk"] = (_simpson(y[ib], gamma[ib]) if has_bed else 0.0) + _simpson(y[ic], g_coll)
    p = float(ds["p"])
    p_bed = float(ds["p_bed"])
    if has_bed:
        w_i = float(w[ib[-1]])
        out["p_bed"] = float(bed_pressure_at_surface(w_i, prm))
        out["pressure_jump"] = (p_bed - p) / p_bed
    else:
        out["p_bed"] = math.nan
        out["pressure_jump"] = 0.0
    return out


def _wall_state(ds: xr.Dataset, prm: Params) -> np.ndarray:
    nu, w, s, u, q = (float(ds[k].values[-1]) for k in ("nu", "w", "s", "u", "q"))
    wall = np.zeros(N_STATE)
    wall[State.V] = math.log(prm.nu_c - nu)
    wall[State.S], wall[State.U], wall[State.LW], wall[State.Z] = s, u, math.log(w), q / w**2
    return wall
