"""One steady chute solution, verified: the path of `ektdae.solve` below its Dataset (`solver`).

The path reads top-down: check the inputs; start Newton from a previous result (warm) or from single
shooting (cold, `guess`); solve the multiple-shooting equations (`newton`); verify the branch and build
the Record (`solution`); verify the Record (`check`). xarray is not imported on this path (a warm start's
guess is a Dataset, so xarray is there already): `ektdae solve` on the command line prints a solution
without it, and `solver.solve` makes the Dataset.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np

from ..engine.layout import Condition, ShootingProblem, problem
from ..engine.newton import NewtonResult, newton_warm
from ..engine.tolerances import GUESS_TOL, Tolerances
from ..errors import REASONS, SolveError
from ..model.inputs import BRANCHES, check_segments, check_solve_inputs
from ..model.params import Params
from ..results.dataset import stored_solution
from ..results.record import Record
from .branches import nearest_fold, side_of_fold
from .check import check
from .guess import single_shoot_given_p
from .point import FamilyPoint
from .scan import single_shot_for_Q
from .solution import N_OUT, build_record
from .walk import newton_from_shot, past_onset, reach_flow_rate, solve_given_p, start_pressure, step

if TYPE_CHECKING:
    import xarray as xr

P_GIVEN = "n/a (p given)"


def _check_inputs(params, guess, tol) -> None:
    if not isinstance(params, Params):
        raise ValueError(f"params must be an ektdae.Params, got {type(params).__name__} (use ektdae.Params(**...))")
    if guess is not None:
        import xarray as xr  # imported already where guess is a Dataset

        if not isinstance(guess, xr.Dataset):
            raise ValueError(f"guess must be an ektdae solve Dataset (a previous result), got {type(guess).__name__}")
    if not isinstance(tol, Tolerances):
        raise ValueError(f"tol must be an ektdae.Tolerances, got {type(tol).__name__}")


def solve_chute(
    R: float | None,
    Q: float | None,
    p: float | None,
    params: Params | None = None,
    branch: str = "high",
    *,
    guess: xr.Dataset | None = None,
    segments: tuple[int, int] | int | None = None,
    tol: Tolerances | None = None,
) -> Record:
    """`ektdae.solve` for the chute (the same arguments, errors and checks), as the verified Record."""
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


#: Below this offset a cold solve first solves the limit (eps_i = 0) of the same flow: the offset family ends at
#: the limit's own offset, 3e-7 to 1.2e-6 on the paper's flows (docs/model.md), and a solve asked below it would
#: search for a solution that does not exist (minutes); above it, the limit is the warm start.
NEAR_THE_FLOOR = 3e-6


def _below_the_floor(R, condition, params, branch, segments, tol):
    """For a cold solve at a small offset: the limit of the same flow as its warm start (a Record), after a
    SolveError(reason="singular_line") naming the smallest offset where eps_i lies below the limit's own."""
    limit = solve_chute(R, condition.value if condition.kind == "Q" else None,
                        condition.value if condition.kind == "p" else None, params.replace(eps_i=0.0), branch,
                        segments=segments, tol=tol)  # fmt: skip
    floor = float(limit["interface_offset"].values) if bool(int(limit["has_bed"].values)) else 0.0
    if params.eps_i < floor:
        raise SolveError(
            f"eps_i = {params.eps_i:g} is below the smallest interface offset this flow admits, {floor:.3g}: there "
            "the bed surface's collisional side reaches the singular line of (3.11) (docs/model.md); use eps_i above "
            f"{floor:.3g}, or eps_i = 0 for the limit",
            reason="singular_line",
        )
    return limit


def _solve(R, condition, params, branch, guess, segments, tol, t0) -> Record:
    asked = branch if condition.kind == "Q" else P_GIVEN
    found = None
    if guess is None and 0.0 < params.eps_i < NEAR_THE_FLOOR:
        guess = _below_the_floor(R, condition, params, branch, segments, tol).to_dataset()
    if guess is not None:
        found = _warm_start(guess, R, condition, params, tol, segments, asked)
    if found is None:
        found = _cold_start(R, condition, params, tol, segments, branch)
    point, label, start = found
    rec = build_record(point.nr, params, tol, label, time.perf_counter() - t0, dlnQ_dlnp=point.dlnQ_dlnp)
    if point.tangent is not None:
        rec.attrs["shooting_tangent"] = np.asarray(point.tangent, dtype=float)
    rec.attrs["start"] = start
    # build_record has just re-integrated the solution at X (its residual_max); the rest of the checks
    # read the Record, as they read the Dataset made from it. `ektdae check FILE` re-integrates from scratch.
    check(rec, reintegrate=False)
    return rec


def _point(nr: NewtonResult) -> FamilyPoint:
    """A converged solution with its tangent dX/dlnp (from the driver's Jacobian at nr.X, else evaluated here)."""
    if nr.jacobian is None:
        ev = nr.system.evaluate(nr.X, jac=True)
        if ev.failure is not None:
            raise SolveError(f"the Jacobian at the solution failed: {ev.failure}", reason="no_convergence")
        nr.jacobian = ev
    return FamilyPoint.of(nr)


def _labelled(point: FamilyPoint, condition: Condition, params, tol, asked: str) -> tuple[FamilyPoint, str]:
    """(point, label) for a converged solution: the label its side of the fold on the family earned
    (`branches.side_of_fold`), or P_GIVEN. Where the asked-for high solution lies just past the fold from the
    low one found, it is reached from the walk's first point past the fold (and is the point returned).

    Raises SolveError(reason="wrong_branch") where the solution is not on the branch asked for.
    """
    if condition.kind == "p":
        return point, P_GIVEN
    side = side_of_fold(point, params)
    if side.branch != asked and asked == "high" and side.crossed is not None:
        # the walk crossed the fold with p increasing: the high solution for Q is near its first point past it
        high = step(side.crossed, condition, params, tol, n_out=N_OUT)
        if high is not None and high.dlnQ_dlnp < 0:
            return high, "high"
    if side.branch != asked:
        raise SolveError(
            f"the solution found for Q = {condition.value:g} (p = {math.exp(point.lnP):.6g}, d ln Q / d ln p = "
            f"{point.dlnQ_dlnp:.3g}) lies on the {side.branch} branch of its family, not the {asked} one asked for",
            reason="wrong_branch",
        )
    return point, side.branch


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
        start = START_COLD_P
    else:
        try:
            walked = reach_flow_rate(condition.value, R, params, tol, segments, branch, n_out=N_OUT)
        except (SolveError, ArithmeticError, ValueError, np.linalg.LinAlgError):
            walked = None  # the walk is a shortcut: whatever stops it, the scan below decides
        if walked is not None and walked.nr is not None:
            try:
                return (*_labelled(walked, condition, params, tol, branch), START_WALK)
            except SolveError as exc:
                if exc.reason != "wrong_branch":
                    raise
        else:
            _refuse_above_the_fold(R, condition.value, params, tol, segments)
        nr, _ = _scan_start(R, condition, params, tol, segments, branch)
        start = START_SCAN
    if not nr.success:
        raise SolveError(
            f"the shooting equations did not converge for R = {R:g}, {condition.kind} = {condition.value:g} "
            f"(best max residual {nr.residual:.3g}, tolerance {tol.root_tol:g}; {nr.message})",
            reason="no_convergence",
            residual=nr.residual,
        )
    return (*_labelled(_point(nr), condition, params, tol, branch), start)


#: A flow rate is refused as above Q_max only this far above the bound on the fold's Q (integration noise
#: of the walk at WALK_TOL is ~1e-7 relative).
ABOVE_MAX_RTOL = 1e-5


def _refuse_above_the_fold(R, Q, params, tol, segments) -> None:
    """Before the scan (5-25 s to refuse a Q above Q_max): the fold located from a solve on the low side
    (`branches.nearest_fold`, ~1-2 s), and SolveError("above_max_flow_rate") where Q is above its bound
    on Q_max. Whatever stops that walk leaves the decision to the scan."""
    try:
        fold = nearest_fold(solve_given_p(start_pressure(R, params, "low"), R, params, tol, segments), params)
    except (SolveError, ArithmeticError, ValueError, np.linalg.LinAlgError):
        return
    if Q > fold.Q_upper * (1 + ABOVE_MAX_RTOL):
        raise SolveError(
            f"Q = {Q:g} is above the maximum steady flow rate Q_max = {fold.Q:.6g} (the fold at p = {fold.p:.6g}) "
            f"for R = {R:g} (e_n = {params.e_n}, mu = {params.mu}, k_n = {params.k_n:g}): no steady solution exists",
            reason="above_max_flow_rate",
        )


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


#: A guess is predicted along its tangent only where the solution asked for lies within this distance in
#: ln p (to first order): a neighbour on the family. Further off, Newton starts from the guess itself.
WARM_NEIGHBOUR = 0.5


def _warm_start(guess: xr.Dataset, R, condition: Condition, params, tol, segments, asked: str):
    """Newton from a previous result, predicted along its tangent; None (start cold) unless it converges
    on the branch asked for."""
    try:
        g = stored_solution(guess)
    except (KeyError, TypeError, ValueError):
        return None
    if g.R != R or g.segments != tuple(segments):
        return None
    if asked in BRANCHES and g.branch in BRANCHES and g.branch != asked:
        return None  # a result on the other branch: never a start for this one
    prob: ShootingProblem = problem(R, g.has_bed, condition, segments)
    if len(g.unknowns) != prob.n or (g.tangent is not None and len(g.tangent) != prob.n):
        return None
    stored = FamilyPoint.stored(g, prob)
    X = stored.X
    if stored.can_predict:
        d = stored.dlnp_to(condition)
        if abs(d) < WARM_NEIGHBOUR:  # predict along the family only for a neighbour
            X = stored.predict(d)
    nr = newton_warm(prob, X, params, tol, stored.scales, n_out=N_OUT)
    if not nr.success or nr.jacobian is None or past_onset(prob, nr.X, params):
        return None  # past the onset a cold start finds the solution with a bed
    try:
        # whatever the guess's label, the solution's own side of the fold decides
        return (*_labelled(_point(nr), condition, params, tol, asked), START_WARM)
    except SolveError as exc:
        if exc.reason == "wrong_branch":
            return None  # on the other branch: never a start for this one
        raise
