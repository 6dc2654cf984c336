"""`ektdae.check`: verify a solve Dataset, fresh or read from disk, from what it holds.

Three kinds of evidence, each independent of the labels the Dataset carries:

1. the shooting equations re-evaluated at the stored unknowns (continuity, bed surface, wall, the
   parametrising condition), re-integrated from scratch, and the Dataset's own p and Q against them;
2. identities of the stored profiles: the wall conditions (4.1), (4.3) on the stored wall state,
   I(R) = Q, s(R) = -R nu_bar (the momentum balance (3.9) integrated), nu = nu_c on the bed side of
   the bed surface and p_coll(nu_c - eps_i, w_i) = p on its collisional side;
3. finiteness and physical ranges (0 < nu < nu_c in the collisional flow, nu >= nu_c in the bed,
   w > 0, s <= 0, u decreasing to a non-negative slip velocity, 0 <= h2 < R).
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr

from .dataset import params_of
from .errors import SolveError
from .shooting import Condition, ShootingSystem, problem
from .state import N_STATE, State
from .tolerances import Tolerances
from .walls import wall_residuals

#: Relative tolerance of identities that rest on quadrature of the stored profiles (Simpson's rule).
QUADRATURE_RTOL = 1e-6
#: Allowed |residual| of the wall conditions on the stored wall state (the shooting tolerance is 5e-9).
WALL_TOL = 1e-7

_NAN_ALLOWED = {"p_bed", "u_bar_bed", "dlnQ_dlnp", "singular_ratio"}


def check(ds: xr.Dataset, *, reintegrate: bool = True) -> None:
    """Raise SolveError(reason="check_failed") naming every check a solve Dataset fails.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of `ektdae.solve` (or `ektdae.open_dataset` of one).
    reintegrate : bool
        Also re-integrate the shooting equations at the stored unknowns (a few integrations).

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
        _check(ds, failures, reintegrate)
    except (KeyError, ValueError, TypeError, IndexError) as exc:
        failures.append(f"malformed result: {type(exc).__name__}: {exc}")
    if failures:
        raise SolveError("the solution failed its verification: " + "; ".join(failures), reason="check_failed")


def _check(ds: xr.Dataset, failures: list[str], reintegrate: bool) -> None:
    a = ds.attrs
    if a.get("ektdae_kind") != "solve":
        raise ValueError(f"not a solve result (ektdae_kind = {a.get('ektdae_kind')!r})")
    prm = params_of(ds)
    R = float(a["R"])
    has_bed = bool(int(ds["has_bed"]))
    # 3. finiteness and ranges
    for name, var in ds.data_vars.items():
        if var.dtype.kind != "f" or name in _NAN_ALLOWED:
            continue
        if not np.all(np.isfinite(var.values)):
            failures.append(f"{name} is not finite")
    if has_bed and not math.isfinite(float(ds["p_bed"])):
        failures.append("p_bed is not finite although the solution has a bed")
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
    # 2. identities of the stored profiles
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
        p_coll = float(_cl.pressure_collisional(prm.nu_c - prm.eps_i, w_i, prm.e_n, prm.nu_c, prm.k_n))
        if not math.isclose(p_coll, p, rel_tol=1e-7):
            failures.append(f"p_coll(nu_c - eps_i, w_i) = {p_coll:.10g} != p = {p:.10g} at the bed surface")
        if not math.isclose(abs(y[i_surface] - h2), 0.0, abs_tol=1e-9 * R):
            failures.append("the bed surface is not at y = h2")
    # 1. the shooting equations at the stored unknowns
    if reintegrate:
        X = np.asarray(a["shooting_unknowns"], dtype=float)
        segments = json.loads(a["segments"]) if isinstance(a["segments"], str) else list(a["segments"])
        kind = given if given in ("Q", "p") else "p"
        value = target if math.isfinite(target) else (Q if kind == "Q" else p)
        prob = problem(R, has_bed, Condition(kind, value), (int(segments[0]), int(segments[1])))
        if len(X) != prob.n:
            failures.append(f"{len(X)} stored shooting unknowns, the layout needs {prob.n}")
            return
        tol = Tolerances(rtol=float(a["ida_rtol"]), atol=float(a["ida_atol"]), root_tol=float(a["root_tol"]))
        system = ShootingSystem(prob, prm, tol, np.asarray(a["state_scales"], dtype=float))
        ev = system.evaluate(X, jac=False)
        if ev.failure is not None:
            failures.append(f"re-integration at the stored unknowns failed: {ev.failure}")
            return
        if not ev.max_residual < tol.root_tol:
            failures.append(
                f"shooting residual {ev.max_residual:.3g} >= root_tol {tol.root_tol:g} at the stored unknowns"
            )
        if not math.isclose(ev.Q, Q, rel_tol=1e-8):
            failures.append(f"re-integrated I(R) = {ev.Q:.10g} != Q = {Q:.10g}")
        if not math.isclose(math.exp(ev.lnP), p, rel_tol=1e-9):
            failures.append(f"re-integrated wall pressure {math.exp(ev.lnP):.10g} != p = {p:.10g}")
