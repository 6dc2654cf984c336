"""Steps along a family of solutions: a solve at a wall pressure with its tangent, a step from a converged
neighbour, and the walk from a solve at a wall pressure to a given flow rate (the cold solve given Q).

A cold solve given p costs one single shot and one or two Newton steps; a step from a converged
neighbour (`newton.newton_warm`, predicted along the neighbour's tangent dX/dlnp) a few evaluations. So a
cold solve given Q starts where the requested branch is expected (`start_pressure`) and walks along the
family to Q: in ln p where Q changes slowly with p (Newton on ln Q(ln p) with the exact slope), in ln Q
where it is steep (the dense branch), each step predicted along the tangent, the last one solved for Q.
The walk keeps to the branch asked for: the sign of d ln Q / d ln p (Q rises with p on the low branch,
before the fold, and falls on the high one); once it is on that branch it never leaves it. Where it
cannot finish it returns None and the caller falls back on the scan of Q(p) (`scan.single_shot_for_Q`),
which also says why (e.g. a Q above Q_max).
"""

from __future__ import annotations

import math

import numpy as np

from ..engine.layout import Condition, ShootingProblem, problem
from ..engine.newton import NewtonResult, newton, newton_warm
from ..engine.tolerances import GUESS_TOL, Tolerances
from ..errors import SolveError
from ..model.interface import onset_x0
from ..model.params import Params
from .guess import SingleShot, initial_unknowns, single_shoot_given_p, state_scales
from .point import FamilyPoint

#: Where the walk to a flow rate starts, as p / (R nu_c): mid-way up the dilute branch, and on the dense
#: branch with a bed. For the defaults and the section-5.1 material (R = 12 .. 20) the low branch runs up
#: to p / (R nu_c) ~ 1.6-1.8 (the fold) and the high branch with a bed over ~2.1-3.0, where the wall
#: stress ratio R nu_bar / p stays near 0.4 with nu_bar near nu_c; these only shorten the walk.
START_PRESSURE = {"low": 0.7, "high": 2.3}

#: The largest step of the walk: in ln p, or in ln Q where |d ln Q / d ln p| > STEEP. A step 30 % in p
#: (40 % in Q on the dense branch) from a converged neighbour converges in 2-3 Jacobians and 4-7 plain
#: evaluations (R = 14 and 20, defaults).
MAX_STEP_LNP = 0.3
MAX_STEP_LNQ = 0.4
STEEP = 2.0

#: The final step solves for Q (the Jacobian of I(R) = Q is singular at the fold): where Q is flat in p
#: it is taken only within FOLD_MARGIN of the distance |s| / (2 c) to the fold that a curvature
#: c = |d2 ln Q / d ln p2| <= 2 allows (c ~ 2 at the fold of the defaults); further off, Newton steps in ln p.
FOLD_MARGIN = 0.25
CURVATURE = 2.0

#: Steps and cold solves (given p) a walk may take before the scan takes over.
MAX_WALK_STEPS = 10
MAX_COLD_SOLVES = 2


def newton_from_shot(
    shot: SingleShot, R: float, condition: Condition, params: Params, tol: Tolerances, segments: tuple[int, int]
) -> NewtonResult:
    """Multiple shooting started from a single shot."""
    prob = problem(R, shot.has_bed, condition, segments)
    X0 = initial_unknowns(prob, shot, params, tol)
    return newton(prob, X0, params, tol, state_scales(shot))


def solve_given_p(P: float, R: float, params: Params, tol: Tolerances, segments: tuple[int, int]) -> FamilyPoint:
    """A cold solve at wall pressure P (single shooting, then multiple shooting) with its tangent.

    Raises SolveError where single shooting finds nothing or Newton does not converge.
    """
    shot = single_shoot_given_p(P, R, params, GUESS_TOL)
    nr = newton_from_shot(shot, R, Condition("p", P), params, tol, segments)
    if not nr.success:
        raise SolveError(f"no convergence at p = {P:.6g}: {nr.message}", reason="no_convergence", residual=nr.residual)
    ev = nr.system.evaluate(nr.X, jac=True)
    if ev.failure is not None:
        raise SolveError(f"the Jacobian at p = {P:.6g} failed: {ev.failure}", reason="no_convergence")
    nr.jacobian = ev
    return FamilyPoint.of(nr)


def past_onset(prob: ShootingProblem, X: np.ndarray, params: Params) -> bool:
    """A fully collisional solution with nu(0) above nu_c - eps_i: past the bed onset, where the model has a
    bed. Newton in the layout without a bed can converge there (the flow integrates until nu_c - nu <
    eps_i / 2); single shooting never starts there (its grid ends at x0 = ln eps_i) and picks the bed."""
    if prob.has_bed:
        return False
    lay = prob.unknowns
    return float(X[lay.index("x0")]) < onset_x0(float(X[lay.index("lnP")]), params)


def step(
    point: FamilyPoint,
    condition: Condition,
    params: Params,
    tol: Tolerances,
    max_iter: int = 10,
    n_out: int | None = None,
    plain_calls: int | None = None,
) -> FamilyPoint | None:
    """The solution for condition next to point: predicted along its tangent, then `newton_warm` (n_out:
    output points of its converged evaluation, for the Dataset; plain_calls: the step budget of its first
    Jacobian, `newton_warm`'s, e.g. the point's own `FamilyPoint.plain_calls`).

    None where Newton does not converge, the prediction is not finite, or the solution lies past the bed
    onset in the layout without a bed (`past_onset`).
    """
    X = point.predict(point.dlnp_to(condition)) if point.can_predict else point.X
    if not np.all(np.isfinite(X)):
        return None
    prob = point.problem.with_condition(condition)
    nr = newton_warm(prob, X, params, tol, point.scales, max_iter=max_iter, n_out=n_out, plain_calls=plain_calls)
    if not nr.success or nr.jacobian is None or past_onset(nr.system.problem, nr.X, params):
        return None
    return FamilyPoint.of(nr)


def start_pressure(R: float, params: Params, branch: str) -> float:
    """The wall pressure where the walk to a flow rate on branch starts (START_PRESSURE)."""
    return START_PRESSURE[branch] * R * params.nu_c


def reach_flow_rate(
    Q: float,
    R: float,
    params: Params,
    tol: Tolerances,
    segments: tuple[int, int],
    branch: str,
    n_out: int | None = None,
) -> FamilyPoint | None:
    """The solution with I(R) = Q on branch ("low": d ln Q / d ln p > 0, "high": < 0), found by walking
    along the family from a cold solve at `start_pressure`; None where the walk does not get there.

    A solution the walk returns was solved for Q (its problem's condition) and has the slope sign of its
    branch, as has every point of the walk after the first one on that branch. n_out: output points of
    the evaluation that judged the last step converged (`newton.newton_warm`).
    """
    sign = 1.0 if branch == "low" else -1.0
    target = math.log(Q)
    colds = 0

    def cold(lnP: float) -> FamilyPoint | None:
        nonlocal colds
        if colds >= MAX_COLD_SOLVES or not math.isfinite(lnP):
            return None
        colds += 1
        try:
            return solve_given_p(math.exp(lnP), R, params, tol, segments)
        except SolveError:
            return None

    point = cold(math.log(start_pressure(R, params, branch)))
    on_branch = False
    for taken in range(MAX_WALK_STEPS):
        if point is None or not math.isfinite(point.dlnQ_dlnp) or point.dlnQ_dlnp == 0.0:
            return None
        s = point.dlnQ_dlnp
        if s * sign > 0:
            on_branch = True
        elif on_branch:
            # the walk passed the fold without reaching Q: above Q_max on this branch, or a family that
            # turns; the scan decides (and names Q_max)
            return None
        if not on_branch:
            # on the other side of the fold: the low branch lies at lower pressures, the high one at higher
            lnP = point.lnP + (-MAX_STEP_LNP if branch == "low" else MAX_STEP_LNP)
            condition = Condition("p", math.exp(lnP))
        else:
            dlnQ = target - point.lnQ
            dlnp = dlnQ / s
            needed = abs(dlnQ) / MAX_STEP_LNQ if abs(s) > STEEP else abs(dlnp) / MAX_STEP_LNP
            if needed > MAX_WALK_STEPS - taken:
                # too far for the steps left (e.g. a Q far down the dense branch, where p saturates):
                # do not spend them, the scan decides
                return None
            fold = FOLD_MARGIN * abs(s) / (2.0 * CURVATURE)
            # where a step fails, a cold solve at the pressure predicted for Q (no further than a step)
            lnP = point.lnP + math.copysign(min(abs(dlnp), MAX_STEP_LNP), dlnp)
            if abs(s) > STEEP:
                final = abs(dlnQ) <= MAX_STEP_LNQ
                lnQ = point.lnQ + math.copysign(min(abs(dlnQ), MAX_STEP_LNQ), dlnQ)
                condition = Condition("Q", Q if final else math.exp(lnQ))
            else:
                final = abs(dlnp) <= min(MAX_STEP_LNP, fold)
                condition = Condition("Q", Q) if final else Condition("p", math.exp(lnP))
        final_step = condition.kind == "Q" and condition.value == Q
        nxt = step(point, condition, params, tol, n_out=n_out if final_step else None)
        if nxt is None:
            # a step that does not converge: most often the bed appears or vanishes on the way (another
            # layout of the unknowns); a cold solve picks the layout
            nxt = cold(lnP)
        elif final_step:
            return nxt if nxt.dlnQ_dlnp * sign > 0 else None
        point = nxt
    return None
