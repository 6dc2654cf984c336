"""`ektdae.solve`: one steady, fully developed chute flow for a given flow rate Q or wall pressure p."""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict

import numpy as np
import xarray as xr
from scipy import integrate as spi
from scipy import optimize

from ._generated import closures as _cl
from .dataset import KIND_SOLVE, annotate, base_attrs, clean_attrs
from .integrate import BED, COLLISIONAL, SegmentResult
from .params import Params
from .shooting import (
    GUESS_TOL,
    Layout,
    NewtonResult,
    SingleShot,
    SolveError,
    Tolerances,
    hint_of,
    initial_unknowns,
    interface_pressures,
    newton,
    single_shoot_given_p,
    state_scales,
)
from .walls import wall_quantities

DEFAULT_M_BED = 3
DEFAULT_M_COLL = 4
N_OUT = 201  # output points per segment (Simpson's rule for the means and balances)


def _check_inputs(R, Q, p, branch) -> None:
    if not isinstance(R, int | float) or not math.isfinite(R) or R <= 0:
        raise ValueError(f"R = {R!r} must be a positive finite half width (in particle diameters)")
    if (Q is None) == (p is None):
        raise ValueError("give exactly one of Q (total flow rate) or p (wall pressure)")
    for name, v in (("Q", Q), ("p", p)):
        if v is not None and (not isinstance(v, int | float) or not math.isfinite(v) or v <= 0):
            raise ValueError(f"{name} = {v!r} must be a positive finite number")
    if branch not in ("high", "low"):
        raise ValueError(f"branch = {branch!r} must be 'high' or 'low'")


def solve(
    R: float,
    Q: float | None = None,
    p: float | None = None,
    params: Params | None = None,
    branch: str = "high",
    *,
    guess: xr.Dataset | None = None,
    segments: tuple[int, int] | None = None,
    tol: Tolerances | None = None,
) -> xr.Dataset:
    """Steady chute flow of half width R for a total flow rate Q or a wall pressure p.

    branch picks the dense high-pressure or the dilute low-pressure solution when Q is given (with p
    given the solution is unique). segments = (m_bed, m_coll) sets the shooting segments. guess is a
    previous result to warm-start from. Raises SolveError when no steady solution is found.
    """
    params = params or Params()
    _check_inputs(R, Q, p, branch)
    R = float(R)
    tol = tol or Tolerances()
    m_bed, m_coll = segments or (DEFAULT_M_BED, DEFAULT_M_COLL)
    if m_bed < 1 or m_coll < 1:
        raise ValueError(f"segments = {segments!r}: need at least one segment per region")
    t0 = time.perf_counter()
    given = "Q" if Q is not None else "p"
    target = float(Q if Q is not None else p)
    nr: NewtonResult | None = None
    if guess is not None:
        nr = _warm_start(guess, R, given, target, params, tol, m_bed, m_coll)
    if nr is None:
        if given == "p":
            shot = single_shoot_given_p(target, R, params, GUESS_TOL)
        else:
            shot = _single_shot_for_Q(target, R, params, GUESS_TOL, branch)
        layout = Layout(shot.has_bed, given, R, target, m_bed, m_coll)
        X0 = initial_unknowns(layout, shot, params, tol)
        nr = newton(layout, X0, params, tol, state_scales(shot))
    if not nr.success:
        raise SolveError(
            f"the shooting equations did not converge (best max residual {nr.residual:.3g}, "
            f"tolerance {tol.root_tol:g}; {nr.message.strip()})",
            reason="no_convergence",
            residual=nr.residual,
        )
    ds = build_dataset(nr, params, tol, branch, time.perf_counter() - t0)
    return ds


def _warm_start(guess, R, given, target, params, tol, m_bed, m_coll) -> NewtonResult | None:
    """Newton from a previous result's unknowns when its layout matches; None to start cold."""
    try:
        X = np.asarray(guess.attrs["shooting_unknowns"], dtype=float)
        has_bed = bool(int(guess["has_bed"])) if "has_bed" in guess else bool(guess.attrs["has_bed"])
        scales = np.asarray(guess.attrs["state_scales"], dtype=float)
        gm = (
            json.loads(guess.attrs["segments"]) if isinstance(guess.attrs["segments"], str) else guess.attrs["segments"]
        )
    except (KeyError, TypeError, ValueError):
        return None
    if float(guess.attrs.get("R", -1)) != R or tuple(gm) != (m_bed, m_coll):
        return None
    layout = Layout(has_bed, given, R, target, m_bed, m_coll)
    if len(X) != layout.n_unknowns:
        return None
    nr = newton(layout, X, params, tol, scales)
    return nr if nr.success else None


def _single_shot_for_Q(Q: float, R: float, params: Params, tol: Tolerances, branch: str) -> SingleShot:
    """Single-shooting solution with I(R) = Q on the requested branch, found along Q(p)."""
    samples: list[SingleShot] = []
    P = 0.1 * R
    hint = None
    shot = None
    # walk down in p until Q(p) < target (the dilute end)
    for _ in range(30):
        shot = single_shoot_given_p(P, R, params, tol, hint=hint)
        if shot.Q < Q:
            break
        hint = hint_of(shot)
        P /= 2.0
    else:
        raise SolveError(f"no dilute solution with Q below {Q:g} found for R = {R:g}", reason="no_solution")
    samples.append(shot)
    hint = hint_of(shot)
    factor = 1.25
    fold_passed = False
    failures = 0
    reasons: list[SolveError] = []
    P_next = samples[-1].P
    while True:
        P_next = P_next * factor
        try:
            nxt = single_shoot_given_p(P_next, R, params, tol, hint=hint)
        except SolveError as exc:
            reasons.append(exc)
            failures += 1  # a gap in the scan; the family may continue at higher p
            if failures > 3:
                break
            continue
        failures = 0
        samples.append(nxt)
        hint = hint_of(nxt)
        if branch == "low" and nxt.Q >= Q:
            return _refine_Q(samples[-2], samples[-1], Q, R, params, tol)
        if nxt.Q < samples[-2].Q:
            fold_passed = True
        if fold_passed and branch == "high" and nxt.Q <= Q:
            if samples[-2].Q >= Q:
                return _refine_Q(samples[-2], samples[-1], Q, R, params, tol)
        if fold_passed and nxt.Q < 0.05 * Q:
            break
        if len(samples) > 80:
            break
    Qmax = max(s.Q for s in samples)
    i = int(np.argmax([s.Q for s in samples]))
    if fold_passed and 0 < i < len(samples) - 1:
        # Q lies near the fold, above every sample: locate the maximum of Q(p) between the
        # neighbours of the best sample, then bracket Q on the requested side of it
        top = _maximise_Q(samples[i - 1], samples[i], samples[i + 1], R, params, tol)
        Qmax = max(Qmax, top.Q)
        if Q <= top.Q:
            if branch == "low":
                below = [s for s in samples if s.P < top.P and s.Q < Q]
                if below:
                    return _refine_Q(below[-1], top, Q, R, params, tol)
            else:
                above = [s for s in samples if s.P > top.P and s.Q < Q]
                if above:
                    return _refine_Q(top, above[0], Q, R, params, tol)
    if Q > Qmax:
        raise SolveError(
            f"Q = {Q:g} is above the maximum steady flow rate Q_max ~ {Qmax:.4g} for R = {R:g} "
            f"(e_n = {params.e_n}, mu = {params.mu}, k_n = {params.k_n:g}): no steady solution exists",
            reason="above_max_flow_rate",
        )
    singular = [e for e in reasons if e.reason == "singular_line"]
    if singular:
        raise SolveError(
            f"no solution with Q = {Q:g} on the {branch} branch for R = {R:g}: {singular[0]}", reason="singular_line"
        )
    raise SolveError(f"no solution with Q = {Q:g} found on the {branch} branch for R = {R:g}", reason="no_solution")


def _maximise_Q(a: SingleShot, m: SingleShot, b: SingleShot, R, params, tol) -> SingleShot:
    """The single shot at the maximum of Q(p) between a and b (m the best sample between them)."""
    store: dict[float, SingleShot] = {}

    def negQ(lnP: float) -> float:
        s = single_shoot_given_p(math.exp(lnP), R, params, tol, hint=hint_of(m))
        store[lnP] = s
        return -s.Q

    res = optimize.minimize_scalar(
        negQ, bounds=(math.log(a.P), math.log(b.P)), method="bounded", options={"xatol": 1e-7}
    )
    best = store.get(res.x) or min(store.values(), key=lambda s: -s.Q)
    return best if best.Q >= m.Q else m


def _refine_Q(a: SingleShot, b: SingleShot, Q: float, R: float, params: Params, tol: Tolerances) -> SingleShot:
    """Bisect ln p between two single shots that bracket Q (brentq on Q(p) - Q)."""
    store = {}

    def f(lnP):
        near = a if abs(lnP - math.log(a.P)) < abs(lnP - math.log(b.P)) else b
        s = single_shoot_given_p(math.exp(lnP), R, params, tol, hint=hint_of(near))
        store[lnP] = s
        return s.Q - Q

    # a rough p is enough: the Q-given multiple shooting finds the exact one
    try:
        lnP = optimize.brentq(f, math.log(a.P), math.log(b.P), xtol=1e-4, rtol=1e-6)
    except ValueError as exc:  # a NaN from a failed shot inside the bracket
        raise SolveError(f"could not bracket Q = {Q:g} between p = {a.P:.6g} and {b.P:.6g} ({exc})") from exc
    return store.get(lnP) or single_shoot_given_p(math.exp(lnP), R, params, tol)


# --- profiles and the Dataset -------------------------------------------------------------------


def _segment_profile(sg: SegmentResult, params: Params) -> dict[str, np.ndarray]:
    """Physical profiles (nu, s, u, q, w, I, gamma, L, singular_ratio, du) along one segment."""
    from ._generated import bed as _bed
    from ._generated import collisional as _coll

    e_n, eps, k_n, nu_c = params.kernel_args
    rows = []
    for Y in sg.Y:
        if sg.region == COLLISIONAL:
            # the pressure argument enters only the algebraic residual, not these physical values
            ex = dict(zip(_coll.EXTRAS, _coll.extras(*Y.tolist(), 0.0, *params.kernel_args), strict=True))
            nu, w = ex["nu"], ex["w"]
            gamma = float(_cl.dissipation_collisional(nu, w, ex["du"], e_n, eps, nu_c, k_n))
            Lv, sr = ex["L"], ex["singular_ratio"]
        else:
            ex = dict(zip(_bed.EXTRAS, _bed.extras(*Y.tolist(), 1.0, *params.kernel_args), strict=True))
            nu, w = Y[0], ex["w"]
            gamma = float(_cl.dissipation_bed(nu, w, e_n, eps, nu_c, k_n))
            Lv, sr = float(_cl.chain_length(e_n, eps, nu_c)), math.nan
        rows.append((nu, Y[1], Y[2], Y[3] * w * w, w, Y[5], gamma, Lv, sr, ex["du"]))
    arr = np.asarray(rows, dtype=float)
    names = ("nu", "s", "u", "q", "w", "I", "gamma", "L", "singular_ratio", "du")
    out = {k: arr[:, i] for i, k in enumerate(names)}
    out["y"] = np.asarray(sg.y, dtype=float)
    return out


def _integral(profiles: list[dict], name: str, regions: list[str], which: str | None = None) -> float:
    """Simpson's rule segment by segment (no quadrature across the bed surface or a join)."""
    total = 0.0
    for prof, reg in zip(profiles, regions, strict=True):
        if which is None or reg == which:
            total += float(spi.simpson(prof[name], x=prof["y"]))
    return total


def build_dataset(nr: NewtonResult, params: Params, tol: Tolerances, branch: str, wall_time: float) -> xr.Dataset:
    """Dense profiles of a converged shooting solution as a labelled Dataset."""
    sh = nr.shooter
    L = sh.L
    ev = sh.evaluate(nr.X, jac=False, n_out=N_OUT)
    if ev.failure is not None:
        raise SolveError(f"re-integration of the converged solution failed: {ev.failure}", reason="no_convergence")
    final_residual = float(np.max(np.abs(ev.F)))
    profs = [_segment_profile(sg, params) for sg in ev.segments]
    regions = [sg.region for sg in ev.segments]
    for pr in profs:
        pr["shear_work"] = pr["s"] * pr["du"]
    R = L.R
    if L.has_bed:
        h2 = float(nr.X[2])
        lnP, _, P_bed = interface_pressures(nr.X[3], params)
        P = math.exp(lnP)
    else:
        h2 = 0.0
        P = math.exp(nr.X[2])
        P_bed = math.nan
    h1 = R - h2
    wall = ev.segments[-1].end
    wq = wall_quantities(wall, params)
    coll_profs = [pr for pr, rg in zip(profs, regions, strict=True) if rg == COLLISIONAL]
    scalars = {
        "p": P,
        "p_bed": P_bed,
        "pressure_jump": (P_bed - P) / P_bed if L.has_bed else 0.0,
        "Q": float(profs[-1]["I"][-1]),
        "h1": h1,
        "h2": h2,
        "nu_bar": _integral(profs, "nu", regions) / R,
        "nu_bar_coll": _integral(profs, "nu", regions, COLLISIONAL) / h1,
        "u_bar_coll": _integral(profs, "u", regions, COLLISIONAL) / h1,
        "u_bar": _integral(profs, "u", regions) / R,
        "w_bar_coll": _integral(profs, "w", regions, COLLISIONAL) / h1,
        "u_bar_bed": _integral(profs, "u", regions, BED) / h2 if L.has_bed else math.nan,
        "u_slip": float(profs[-1]["u"][-1]),
        "u_centre": float(profs[0]["u"][0]),
        "nu_centre": float(profs[0]["nu"][0]),
        "w_wall": float(profs[-1]["w"][-1]),
        "dissipation_bulk": _integral(profs, "gamma", regions),
        "dissipation_wall": float(wq["D"]),
        "bed_shear_work": _integral(profs, "shear_work", regions, BED) if L.has_bed else 0.0,
        "singular_min": float(min(np.min(pr["singular_ratio"]) for pr in coll_profs)),
    }
    # one profile on unique y: at a join keep the end of the earlier segment (at the bed surface,
    # the bed side nu = nu_c; the collisional side starts eps_i lower)
    names = ("nu", "s", "u", "q", "w", "I", "gamma", "L", "singular_ratio")
    cols = {k: [] for k in (*names, "y", "region")}
    for i, (pr, rg) in enumerate(zip(profs, regions, strict=True)):
        sl = slice(0 if i == 0 else 1, None)
        for k in (*names, "y"):
            cols[k].append(pr[k][sl])
        cols["region"].append(np.full(len(pr["y"][sl]), rg))
    prof = {k: np.concatenate(v) for k, v in cols.items()}
    y = prof["y"]
    data = {k: ("y", prof[k]) for k in names}
    data["T"] = ("y", prof["w"] ** 2)
    data["region"] = ("y", prof["region"].astype(str))
    for k, v in scalars.items():
        data[k] = ((), v)
    data["has_bed"] = ((), np.int8(L.has_bed))
    ds = xr.Dataset(data, coords={"y": y, "r": ("y", y / R)})
    attrs = base_attrs(KIND_SOLVE)
    attrs.update({f"param_{k}": v for k, v in params.as_dict().items()})
    attrs.update(
        {
            "R": R,
            "branch": branch if L.given == "Q" else "n/a (p given)",
            "given": L.given,
            "has_bed": int(L.has_bed),
            "eps_i": params.eps_i,
            "segments": json.dumps([L.m_bed, L.m_coll]),
            "ida_rtol": tol.rtol,
            "ida_atol": tol.atol,
            "root_tol": tol.root_tol,
            "residual_max": final_residual,
            "residual_newton": nr.residual,
            "jacobian_evaluations": nr.iterations,
            "residual_evaluations": nr.evaluations,
            "integrations": sh.n_integrations,
            "ida_residual_calls": sh.nfev,
            "root_message": nr.message.strip(),
            "termination": json.dumps([f"{s.region}: {s.reason}" for s in ev.segments]),
            "wall_time_s": wall_time,
            "shooting_unknowns": np.asarray(nr.X, dtype=float),
            "state_scales": np.asarray(sh.scales, dtype=float),
        }
    )
    ds.attrs = clean_attrs(attrs)
    ds.attrs["params"] = json.dumps(asdict(params))
    return annotate(ds)


def params_of(ds: xr.Dataset) -> Params:
    """The Params that made a Dataset."""
    return Params(**json.loads(ds.attrs["params"]))
