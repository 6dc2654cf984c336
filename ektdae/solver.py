"""`ektdae.solve`: one steady, fully developed chute flow for a given flow rate Q or wall pressure p.

The path reads top-down: check the inputs; start Newton from a previous result (warm) or from single
shooting (cold, `guess`); solve the multiple-shooting equations (`newton`); verify the branch and build
the Dataset (`solution`); verify the Dataset (`check`).
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import xarray as xr

from .check import check
from .errors import REASONS, SolveError
from .guess import single_shoot_given_p
from .inputs import BRANCHES, check_segments, check_solve_inputs
from .integrate import load_callbacks
from .newton import NewtonResult, newton_warm
from .params import Params
from .scan import single_shot_for_Q
from .shooting import Condition, ShootingProblem, pressure_tangent, problem
from .solution import N_OUT, build_dataset
from .tolerances import GUESS_TOL, Tolerances
from .walk import newton_from_shot, past_onset, reach_flow_rate

P_GIVEN = "n/a (p given)"

# numba's start and the default model's compiled callbacks belong to the import of the solver, not to the
# first solve: a process that imports it solves (`import ektdae` and `ektdae --help` do not import it)
load_callbacks(Params())


def _check_inputs(params, guess, tol) -> None:
    if not isinstance(params, Params):
        raise ValueError(f"params must be an ektdae.Params, got {type(params).__name__} (use ektdae.Params(**...))")
    if guess is not None and not isinstance(guess, xr.Dataset):
        raise ValueError(f"guess must be an ektdae solve Dataset (a previous result), got {type(guess).__name__}")
    if not isinstance(tol, Tolerances):
        raise ValueError(f"tol must be an ektdae.Tolerances, got {type(tol).__name__}")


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
    """Steady, fully developed chute flow of half width R for a flow rate Q or a wall pressure p.

    Parameters
    ----------
    R : float
        Half width of the chute (centreline to wall), in particle diameters.
    Q, p : float, optional
        Exactly one: the total volume flow rate over the half width, or the wall pressure.
    params : Params, optional
        Material, wall, interface offset and closure variant (default: the paper's, ``Params()``).
    branch : {"high", "low"}
        For a given Q, the dense high-pressure or the dilute low-pressure solution (with p given the
        solution is unique). The returned ``attrs["branch"]`` is the branch the solution was verified to
        be on.
    guess : xarray.Dataset, optional
        A previous result to warm-start from (predicted along its tangent); used only if it converges on
        the branch asked for, else the solve starts cold.
    segments : (int, int), optional
        Shooting segments (m_bed, m_coll); default (3, 4).
    tol : Tolerances, optional
        Integration and convergence tolerances.

    Returns
    -------
    xarray.Dataset
        Profiles on ``y`` (nu, s, u, q, w, T, I, region, ...), the scalars (p, Q, h1, h2, nu_bar, ...),
        units and long names, parameters and diagnostics in attrs. It has passed `ektdae.check`.

    Raises
    ------
    SolveError
        No verified steady solution (``reason`` is one of ``ektdae.errors.REASONS``).
    ValueError
        Bad input, naming the argument and what was expected.

    Examples
    --------
    >>> import ektdae
    >>> ds = ektdae.solve(5.0, p=2.0)
    >>> round(float(ds.p), 9), int(ds.has_bed), ds.attrs["branch"]
    (2.0, 0, 'n/a (p given)')
    >>> ds2 = ektdae.solve(5.0, Q=float(ds.Q), branch="low", guess=ds)
    >>> abs(float(ds2.p) / 2.0 - 1) < 1e-7
    True
    """
    params = Params() if params is None else params
    tol = Tolerances() if tol is None else tol
    R, given, value, branch = check_solve_inputs(R, Q, p, branch)
    condition = Condition(given, value)
    _check_inputs(params, guess, tol)
    m = check_segments(segments)  # (m_bed, m_coll)
    t0 = time.perf_counter()
    try:
        return _solve(R, condition, params, branch, guess, m, tol, t0)
    except (ArithmeticError, ValueError) as exc:  # inputs are valid: this is the model failing numerically
        raise SolveError(
            f"numeric failure for R = {R:g}, {condition.kind} = {condition.value:g}: {type(exc).__name__}: {exc}",
            reason="numeric_failure",
        ) from exc


def _solve(R, condition, params, branch, guess, segments, tol, t0) -> xr.Dataset:
    asked = branch if condition.kind == "Q" else P_GIVEN
    found = None
    if guess is not None:
        found = _warm_start(guess, R, condition, params, tol, segments, asked)
    if found is None:
        found = _cold_start(R, condition, params, tol, segments, branch)
    nr, tangent, slope, label, start = found
    ds = build_dataset(nr, params, tol, label, time.perf_counter() - t0, slope=slope)
    if tangent is not None:
        ds.attrs["shooting_tangent"] = np.asarray(tangent, dtype=float)
    ds.attrs["start"] = start
    # build_dataset has just re-integrated the solution at X (its residual_max); the rest of the checks
    # read the Dataset. `ektdae check FILE` re-integrates from scratch.
    check(ds, reintegrate=False)
    return ds


def _slope(nr: NewtonResult, ev=None):
    """The tangent dX/dlnp at a converged solution and d ln Q / d ln p there (None, NaN where the
    Jacobian, given or evaluated here, cannot be had)."""
    if ev is None:
        ev = nr.system.evaluate(nr.X, jac=True)
    if ev.failure is not None:
        return None, math.nan
    try:
        return pressure_tangent(ev)
    except np.linalg.LinAlgError:
        return None, math.nan


def _branch_of(slope: float, found: str | None) -> str:
    """The branch label a solution has earned: where it was found (the scan's side of the fold, or the
    walk's branch), confirmed by the local slope."""
    if found == "low" and not slope > 0:
        # before the fold Q rises with p: a non-positive slope is not on the dilute branch
        raise SolveError(
            f"the solution found has d ln Q / d ln p = {slope:.3g} <= 0: it is not on the low branch",
            reason="wrong_branch",
        )
    return found


#: attrs["start"]: where Newton started
START_WARM = "warm: the guess, predicted along its tangent"
START_COLD_P = "cold: single shooting at the wall pressure"
START_WALK = "cold: a walk along the family from a solve at a wall pressure"
START_SCAN = "cold: the scan of Q(p) by single shooting"


def _cold_start(R, condition: Condition, params, tol, segments, branch):
    """Single shooting (given p); given Q, the walk along the family from a solve given p, else the scan of
    Q(p); then multiple shooting."""
    if condition.kind == "p":
        shot = single_shoot_given_p(condition.value, R, params, GUESS_TOL)
        nr = newton_from_shot(shot, R, condition, params, tol, segments)
        scanned, start = None, START_COLD_P
    else:
        try:
            walked = reach_flow_rate(condition.value, R, params, tol, segments, branch, n_out=N_OUT)
        except (SolveError, ArithmeticError, ValueError, np.linalg.LinAlgError):
            walked = None  # the walk is a shortcut: whatever stops it, the scan below decides
        if walked is not None and walked.nr is not None:
            # the walk returns only a solution for this Q with the slope sign of the branch asked for
            return walked.nr, walked.tangent, walked.dlnQ_dlnp, _branch_of(walked.dlnQ_dlnp, branch), START_WALK
        nr, scanned = _scan_start(R, condition, params, tol, segments, branch)
        start = START_SCAN
    if not nr.success:
        raise SolveError(
            f"the shooting equations did not converge for R = {R:g}, {condition.kind} = {condition.value:g} "
            f"(best max residual {nr.residual:.3g}, tolerance {tol.root_tol:g}; {nr.message})",
            reason="no_convergence",
            residual=nr.residual,
        )
    tangent, slope = _slope(nr)
    label = P_GIVEN if condition.kind == "p" else _branch_of(slope, scanned)
    if condition.kind == "Q" and label != branch:
        raise SolveError(
            f"no solution with Q = {condition.value:g} on the {branch} branch for R = {R:g}: the scan of Q(p) "
            f"found one on the {label} branch only",
            reason="wrong_branch",
        )
    return nr, tangent, slope, label, start


def _scan_start(R, condition: Condition, params, tol, segments, branch) -> tuple[NewtonResult, str]:
    """Multiple shooting from the scan of Q(p); the branch the scan found it on."""
    try:
        start = single_shot_for_Q(condition.value, R, params, GUESS_TOL, branch)
    except SolveError as exc:
        if exc.reason == "above_max_flow_rate":
            raise
        why = {"singular_line": "the bed surface reached the singular line of (3.11) on the way"}
        raise SolveError(
            f"no steady solution with Q = {condition.value:g} found on the {branch} branch for R = {R:g} "
            f"({why.get(exc.reason, REASONS.get(exc.reason, exc.reason))})",
            reason=exc.reason,
            residual=exc.residual,
        ) from exc
    nr = newton_from_shot(start.interpolated(), R, condition, params, tol, segments)
    lo, hi = start.p_range
    if not (nr.success and lo / 1.05 < math.exp(nr.system.wall_pressure(nr.X)[0]) < hi * 1.05):
        # from the interpolated pressure Newton failed or left the bracket (perhaps for the other
        # branch): start again from the pressure where Q(p) = Q, found by single shooting
        nr = newton_from_shot(start.refined(), R, condition, params, tol, segments)
    return nr, start.branch


def _warm_start(guess: xr.Dataset, R, condition: Condition, params, tol, segments, asked: str):
    """Newton from a previous result, predicted along its tangent; None (start cold) unless it converges
    on the branch asked for."""
    a = guess.attrs
    try:
        X = np.asarray(a["shooting_unknowns"], dtype=float)
        scales = np.asarray(a["state_scales"], dtype=float)
        has_bed = bool(int(a["has_bed"]))
        gm = json.loads(a["segments"]) if isinstance(a["segments"], str) else list(a["segments"])
        g_branch = str(a.get("branch", ""))
        g_slope = float(guess["dlnQ_dlnp"]) if "dlnQ_dlnp" in guess else math.nan
        g_lnP, g_lnQ = math.log(float(guess["p"])), math.log(float(guess["Q"]))
        tangent = np.asarray(a["shooting_tangent"], dtype=float) if "shooting_tangent" in a else None
    except (KeyError, TypeError, ValueError):
        return None
    if float(a.get("R", -1)) != R or tuple(gm) != tuple(segments):
        return None
    if asked in BRANCHES and g_branch in BRANCHES and g_branch != asked:
        return None  # a result on the other branch: never a start for this one
    prob: ShootingProblem = problem(R, has_bed, condition, segments)
    if len(X) != prob.n or (tangent is not None and len(tangent) != prob.n):
        return None
    if tangent is not None and math.isfinite(g_slope):
        if condition.kind == "p":
            d = math.log(condition.value) - g_lnP
        else:
            d = (math.log(condition.value) - g_lnQ) / g_slope if g_slope != 0 else 0.0
        if abs(d) < 0.5:  # predict along the family only for a neighbour
            X = X + d * tangent
    nr, ev = newton_warm(prob, X, params, tol, scales, n_out=N_OUT)
    if not nr.success or ev is None or past_onset(prob, nr.X, params):
        return None  # past the onset a cold start finds the solution with a bed
    tangent, slope = _slope(nr, ev)
    if condition.kind == "p":
        return nr, tangent, slope, P_GIVEN, START_WARM
    # the same branch as the guess: the slope keeps its sign between neighbours; the low branch rises
    same_side = math.isfinite(g_slope) and math.isfinite(slope) and (g_slope > 0) == (slope > 0)
    if asked == "low" and not slope > 0:
        return None
    if not same_side and not (g_branch == P_GIVEN and (slope > 0) == (asked == "low")):
        return None
    return nr, tangent, slope, asked, START_WARM
