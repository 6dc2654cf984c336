"""A converged shooting solution as a labelled Record (a Dataset when returned): dense profiles, integral
quantities, diagnostics."""

from __future__ import annotations

import json
import math

import numpy as np
from scipy import integrate as spi

from ..engine.compiled import region_extras
from ..engine.integrate import BED, COLLISIONAL, SegmentResult
from ..engine.newton import NewtonResult
from ..engine.shooting import Evaluation
from ..engine.tolerances import Tolerances
from ..errors import SolveError
from ..model.params import Params
from ..model.state import State
from ..model.walls import wall_quantities
from ..results.dataset import KIND_SOLVE, annotate, base_attrs, clean_attrs, param_attrs
from ..results.record import Record

N_OUT = 201  # output points per segment (Simpson's rule for the means and balances)

#: profiles of a solve Dataset, on the coordinate y
PROFILE_NAMES = ("nu", "s", "u", "q", "w", "I", "gamma", "L", "singular_ratio")


def _segment_profile(sg: SegmentResult, params: Params) -> dict[str, np.ndarray]:
    """Physical profiles (nu, s, u, q, w, I, gamma, L, singular_ratio, du) along one segment.

    The region's scalar `extras` kernel gives nu, w, u', L and the singular ratio at each point; the
    dissipation (2.7) / (2.14) is one vectorised closure call per segment.
    """
    e_n, eps, k_n, nu_c = params.kernel_args
    kernels = params.kernels
    Y = np.ascontiguousarray(sg.Y, dtype=float)
    ex = region_extras(Y, sg.region, params)
    if sg.region == COLLISIONAL:
        nu, w, du, Lv, sr = (ex[n] for n in ("nu", "w", "du", "L", "singular_ratio"))
        gamma = np.asarray(kernels.closures.dissipation_collisional(nu, w, du, e_n, eps, nu_c, k_n), dtype=float)
    else:
        w, du = ex["w"], ex["du"]
        nu = Y[:, State.V].copy()
        gamma = np.asarray(kernels.closures.dissipation_bed(nu, w, e_n, eps, nu_c, k_n), dtype=float)
        Lv = np.full(len(nu), float(kernels.closures.chain_length(e_n, eps, nu_c)))
        sr = np.full(len(nu), math.nan)
    out = {
        "nu": nu,
        "s": Y[:, State.S].copy(),
        "u": Y[:, State.U].copy(),
        "q": Y[:, State.Z] * w * w,
        "w": w,
        "I": Y[:, State.I].copy(),
        "gamma": np.broadcast_to(gamma, nu.shape).astype(float),
        "L": Lv,
        "singular_ratio": sr,
        "du": du,
    }
    out["y"] = np.asarray(sg.y, dtype=float)
    return out


def _integral(profiles: list[dict], name: str, regions: list[str], which: str | None = None) -> float:
    """Simpson's rule segment by segment (no quadrature across the bed surface or a join)."""
    total = 0.0
    for prof, reg in zip(profiles, regions, strict=True):
        if which is None or reg == which:
            total += float(spi.simpson(prof[name], x=prof["y"]))
    return total


def build_record(
    nr: NewtonResult,
    params: Params,
    tol: Tolerances,
    branch: str,
    wall_time: float,
    *,
    dlnQ_dlnp: float = math.nan,
) -> Record:
    """Dense profiles of a converged shooting solution as a labelled Record (`Record.to_dataset`: as a Dataset).

    branch is what the solution was verified to be ("low", "high", or "n/a (p given)"); dlnQ_dlnp
    is d ln Q / d ln p at the solution (NaN where it was not computed).
    """
    ev = dense_evaluation(nr)
    profs = [_segment_profile(sg, params) for sg in ev.segments]
    regions = [sg.region for sg in ev.segments]
    for pr in profs:
        pr["shear_work"] = pr["s"] * pr["du"]
    scalars = _scalars(nr, ev, profs, regions, params)
    scalars["dlnQ_dlnp"] = float(dlnQ_dlnp)
    prof = _one_profile(profs, regions)
    R = nr.system.problem.R
    y = prof["y"]
    data = {k: ("y", prof[k]) for k in PROFILE_NAMES}
    data["T"] = ("y", prof["w"] ** 2)
    data["region"] = ("y", prof["region"].astype(str))
    for k, v in scalars.items():
        data[k] = ((), v)
    data["has_bed"] = ((), np.int8(nr.system.unknowns.has_bed))
    attrs = clean_attrs(_solve_attrs(nr, ev, params, tol, branch, wall_time))
    return annotate(Record(data, coords={"y": y, "r": ("y", y / R)}, attrs=attrs))


def dense_evaluation(nr: NewtonResult) -> Evaluation:
    """The evaluation at the solution with N_OUT points per segment: the one that judged convergence where
    the Newton driver made it with N_OUT points (the same integration), else a re-integration at X."""
    ev: Evaluation | None = nr.evaluation
    if ev is None or ev.failure is not None or len(ev.segments[-1].y) != N_OUT:
        ev = nr.system.evaluate(nr.X, jac=False, n_out=N_OUT)
    if ev.failure is not None:
        raise SolveError(f"re-integration of the converged solution failed: {ev.failure}", reason="no_convergence")
    return ev


def _scalars(nr: NewtonResult, ev: Evaluation, profs: list[dict], regions: list[str], params: Params) -> dict:
    """The 0-d quantities of a solution: pressures, widths, means over the regions, wall values, integrals."""
    system, lay = nr.system, nr.system.unknowns
    R = system.problem.R
    lnP, _, P_bed = system.wall_pressure(nr.X)
    P = math.exp(lnP)
    h2 = float(nr.X[lay.index("h2")]) if lay.has_bed else 0.0
    h1 = R - h2
    wq = wall_quantities(ev.segments[-1].end, params)
    coll_profs = [pr for pr, rg in zip(profs, regions, strict=True) if rg == COLLISIONAL]
    return {
        "p": P,
        "p_bed": P_bed,
        "pressure_jump": (P_bed - P) / P_bed if lay.has_bed else 0.0,
        "interface_offset": system.surface(nr.X).offset if lay.has_bed else math.nan,
        "Q": float(profs[-1]["I"][-1]),
        "h1": h1,
        "h2": h2,
        "nu_bar": _integral(profs, "nu", regions) / R,
        "nu_bar_coll": _integral(profs, "nu", regions, COLLISIONAL) / h1,
        "u_bar_coll": _integral(profs, "u", regions, COLLISIONAL) / h1,
        "u_bar": _integral(profs, "u", regions) / R,
        "w_bar_coll": _integral(profs, "w", regions, COLLISIONAL) / h1,
        "u_bar_bed": _integral(profs, "u", regions, BED) / h2 if lay.has_bed else math.nan,
        "u_slip": float(profs[-1]["u"][-1]),
        "u_centre": float(profs[0]["u"][0]),
        "nu_centre": float(profs[0]["nu"][0]),
        "w_wall": float(profs[-1]["w"][-1]),
        "dissipation_bulk": _integral(profs, "gamma", regions),
        "dissipation_wall": float(wq["D"]),
        "bed_shear_work": _integral(profs, "shear_work", regions, BED) if lay.has_bed else 0.0,
        "singular_min": float(min(np.min(pr["singular_ratio"]) for pr in coll_profs)),
    }


def _one_profile(profs: list[dict], regions: list[str]) -> dict[str, np.ndarray]:
    """One profile on unique y: at a join keep the end of the earlier segment (at the bed surface, the bed
    side nu = nu_c; the collisional side starts eps_i lower)."""
    cols: dict[str, list] = {k: [] for k in (*PROFILE_NAMES, "y", "region")}
    for i, (pr, rg) in enumerate(zip(profs, regions, strict=True)):
        sl = slice(0 if i == 0 else 1, None)
        for k in (*PROFILE_NAMES, "y"):
            cols[k].append(pr[k][sl])
        cols["region"].append(np.full(len(pr["y"][sl]), rg))
    return {k: np.concatenate(v) for k, v in cols.items()}


def _solve_attrs(nr: NewtonResult, ev: Evaluation, params: Params, tol: Tolerances, branch: str, wall_time: float):
    """What a solve records: parameters, the problem, tolerances, diagnostics and the shooting solution
    (read back by `dataset.stored_solution`)."""
    system = nr.system
    prob, lay = system.problem, system.unknowns
    attrs = base_attrs(KIND_SOLVE)
    attrs.update(param_attrs(params))
    attrs.update(
        {
            "R": prob.R,
            "branch": branch,
            "given": prob.condition.kind,
            "given_value": prob.condition.value,
            "has_bed": int(lay.has_bed),
            "segments": json.dumps([lay.m_bed, lay.m_coll]),
            "ida_rtol": tol.rtol,
            "ida_atol": tol.atol,
            "root_tol": tol.root_tol,
            "residual_max": ev.max_residual,
            "residual_newton": nr.residual,
            "jacobian_evaluations": nr.jacobian_evaluations,
            "residual_evaluations": nr.residual_evaluations,
            "integrations": system.n_integrations,
            "ida_residual_calls": system.nfev,
            "root_message": nr.message,
            "termination": json.dumps([f"{s.region}: {s.reason}" for s in ev.segments]),
            "wall_time_s": wall_time,
            "shooting_unknowns": np.asarray(nr.X, dtype=float),
            "state_scales": np.asarray(system.scales, dtype=float),
        }
    )
    return attrs


def dense_profile(ev: Evaluation, params: Params, R: float) -> tuple[dict[str, np.ndarray], float]:
    """The profile on y that `build_record` stores (PROFILE_NAMES, T, region, y), from an evaluation with N_OUT
    points per segment, and nu_bar by the same quadrature: what a re-integration at stored unknowns gives."""
    profs = [_segment_profile(sg, params) for sg in ev.segments]
    regions = [sg.region for sg in ev.segments]
    prof = _one_profile(profs, regions)
    prof["T"] = prof["w"] ** 2
    return prof, _integral(profs, "nu", regions) / R
