"""The cold solve given Q walks along the family from a solve at a wall pressure (ektdae.chute.walk): it gives the
scan's answer on the branch asked for, refuses to land on the other branch, and hands over to the scan of
Q(p) whenever it cannot finish."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

import ektdae
import ektdae.chute.solve as chute
import ektdae.chute.walk as walk
from ektdae import Params, SolveError
from ektdae.chute.solution import N_OUT
from ektdae.engine.layout import Condition, problem
from ektdae.engine.newton import newton_exact, newton_warm
from ektdae.engine.shooting import ShootingSystem
from ektdae.engine.tolerances import Tolerances

KEYS = ("p", "Q", "nu_bar", "h2")


def rel(a, b) -> float:
    a, b = float(a), float(b)
    return abs(a - b) / max(abs(b), 1e-300)


def _scanned(monkeypatch, **kw):
    """solve(**kw) by the scan of Q(p) alone (the walk switched off)."""
    with monkeypatch.context() as m:
        m.setattr(chute, "reach_flow_rate", lambda *a, **k: None)
        return ektdae.solve(**kw)


@pytest.mark.parametrize("name, branch", [("high_14_150", "high"), ("low_14_150", "low")])
def test_a_cold_solve_given_q_walks_and_agrees_with_the_scan(name, branch, request, monkeypatch):
    walked = request.getfixturevalue(name)
    assert walked.attrs["start"] == chute.START_WALK
    scanned = _scanned(monkeypatch, R=14, Q=150.0, branch=branch)
    assert scanned.attrs["start"] == chute.START_SCAN
    assert walked.attrs["branch"] == scanned.attrs["branch"] == branch
    assert int(walked["has_bed"]) == int(scanned["has_bed"])
    for k in KEYS:
        assert rel(walked[k], scanned[k]) < 1e-8, k


def test_the_scan_takes_over_when_the_walk_fails(low_14_150, monkeypatch):
    def no_solve(*a, **k):
        raise SolveError("no steady solution found", reason="no_solution")

    monkeypatch.setattr(walk, "solve_given_p", no_solve)
    assert walk.reach_flow_rate(150.0, 14.0, Params(), Tolerances(), (3, 4), "low") is None
    ds = ektdae.solve(14, Q=150.0, branch="low")
    assert ds.attrs["start"] == chute.START_SCAN and ds.attrs["branch"] == "low"
    for k in KEYS:
        assert rel(ds[k], low_14_150[k]) < 1e-8, k


def test_a_numeric_failure_inside_the_walk_hands_over_to_the_scan(low_14_150, monkeypatch):
    def overflow(*a, **k):
        raise OverflowError("math range error")

    monkeypatch.setattr(walk, "step", overflow)
    ds = ektdae.solve(14, Q=150.0, branch="low")
    assert ds.attrs["start"] == chute.START_SCAN
    assert rel(ds["p"], low_14_150["p"]) < 1e-8


@pytest.mark.parametrize("branch", ["low", "high"])
def test_the_walk_refuses_a_solution_on_the_other_branch(branch, monkeypatch):
    """A final step that converges with the other branch's slope sign is no answer: the walk gives up."""
    real = walk.step
    seen = []

    def flipped(point, condition, *a, **k):
        out = real(point, condition, *a, **k)
        if out is not None and condition.kind == "Q" and condition.value == 150.0:
            seen.append(out.dlnQ_dlnp)
            return dataclasses.replace(out, dlnQ_dlnp=-out.dlnQ_dlnp)
        return out

    monkeypatch.setattr(walk, "step", flipped)
    assert walk.reach_flow_rate(150.0, 14.0, Params(), Tolerances(), (3, 4), branch) is None
    assert seen  # the final step was taken, and refused


def test_the_walk_gives_up_past_the_fold_and_the_scan_names_q_max(monkeypatch):
    """Above Q_max the low branch ends at the fold: the walk stops there and the scan that takes over
    refuses the flow rate, naming the maximum it found."""
    walked = []

    def spy(*args, **kw):
        walked.append(walk.reach_flow_rate(*args, **kw))
        return walked[-1]

    monkeypatch.setattr(chute, "reach_flow_rate", spy)
    with pytest.raises(SolveError, match="maximum") as info:
        ektdae.solve(14, Q=5000.0, branch="low")
    assert walked == [None]
    assert info.value.reason == "above_max_flow_rate"
    Q_max = float(re.search(r"Q_max [~=] ([0-9.eE+-]+)", str(info.value)).group(1))
    assert 150.0 < Q_max < 5000.0  # R = 14 reaches Q = 150 on both branches (the fixtures)


def test_a_collisional_solution_past_the_bed_onset_is_refused():
    """R = 20: the bed appears before the fold (p ~ 17.2). Newton without a bed converges past the onset,
    with nu(0) above nu_c - eps_i; the walk takes the solution with a bed there, as the scan does."""
    ds = ektdae.solve(20, Q=660.0, branch="low")
    assert ds.attrs["start"] == chute.START_WALK
    assert int(ds["has_bed"]) == 1 and float(ds["h2"]) > 0
    at_p = ektdae.solve(20, p=float(ds.p))
    assert int(at_p["has_bed"]) == 1
    assert rel(at_p["Q"], ds["Q"]) < 1e-7


def test_past_onset_reads_the_centreline_volume_fraction():
    prm = Params()
    prob = problem(20.0, False, Condition("p", 17.0), (3, 4))
    X = np.zeros(prob.n)
    X[prob.unknowns.index("x0")] = math.log(prm.eps_i) + 0.1
    assert not walk.past_onset(prob, X, prm)
    X[prob.unknowns.index("x0")] = math.log(prm.eps_i) - 0.1
    assert walk.past_onset(prob, X, prm)
    assert not walk.past_onset(problem(20.0, True, Condition("p", 17.0), (3, 4)), X, prm)


@pytest.fixture(scope="module")
def neighbour():
    """The predictor of solve(R=20, p=10.5) from solve(R=20, p=10) and its tangent."""
    a = ektdae.solve(20, p=10.0)
    X = np.asarray(a.attrs["shooting_unknowns"]) + math.log(1.05) * np.asarray(a.attrs["shooting_tangent"])
    return problem(20.0, False, Condition("p", 10.5), (3, 4)), X, np.asarray(a.attrs["state_scales"])


def test_newton_warm_needs_two_jacobians_for_a_neighbour(neighbour):
    prob, X, scales = neighbour
    prm, tol = Params(), Tolerances()
    nr = newton_warm(prob, X, prm, tol, scales, n_out=N_OUT)
    ref = newton_exact(prob, X, prm, tol, scales, fallback=False)
    ev = nr.jacobian
    assert nr.success and ref.success and ev is not None
    assert nr.jacobian_evaluations == 2 < ref.jacobian_evaluations
    assert nr.residual < tol.root_tol
    np.testing.assert_allclose(ev.J, nr.system.evaluate(nr.X, jac=True).J)  # the Jacobian at the solution
    Q = nr.system.evaluate(nr.X, jac=False).Q
    assert rel(Q, ref.system.evaluate(ref.X, jac=False).Q) < 1e-8


def test_newton_warm_hands_over_the_evaluation_that_judged_convergence(neighbour):
    """The Dataset's profiles reuse it: the same integration as a re-integration with dense output."""
    prob, X, scales = neighbour
    nr = newton_warm(prob, X, Params(), Tolerances(), scales, n_out=N_OUT)
    assert nr.evaluation is not None and len(nr.evaluation.segments[0].y) == N_OUT
    again = ShootingSystem(prob, Params(), Tolerances(), scales).evaluate(nr.X, jac=False, n_out=N_OUT)
    np.testing.assert_array_equal(nr.evaluation.F, again.F)
    for a, b in zip(nr.evaluation.segments, again.segments, strict=True):
        np.testing.assert_array_equal(a.Y, b.Y)
    assert nr.evaluation.max_residual == nr.residual


def test_newton_stops_at_the_first_converged_evaluation():
    """MINPACK's own tests never pass at the integration noise: the driver stops where root_tol is met."""
    ds = ektdae.solve(20, p=10.0)
    assert ds.attrs["start"] == chute.START_COLD_P
    assert ds.attrs["residual_newton"] < Tolerances().root_tol
    assert ds.attrs["jacobian_evaluations"] <= 2 and ds.attrs["residual_evaluations"] <= 4


def test_the_first_jacobian_of_a_step_has_the_neighbours_step_budget(neighbour, monkeypatch):
    """newton_warm's first evaluation carries the variational equations, before any plain run of its system:
    given the neighbour's plain-call count its step budget is 3x that (at least 2000), else MAX_SENS_STEPS.
    Where neither budget is reached the result is the same, bit for bit. The point carries its count, and
    the label walk's step passes it on (`branches._next`)."""
    import ektdae.chute.branches as branches
    import ektdae.engine.shooting as shooting
    from ektdae.chute.point import FamilyPoint
    from ektdae.engine.integrate import MAX_SENS_STEPS

    prob, X, scales = neighbour
    budgets: list[int] = []
    real = shooting.integrate_segments

    def recording(tasks, params, *, sensitivities, sens_max_steps, **kw):
        if sensitivities:
            budgets.append(sens_max_steps)
        return real(tasks, params, sensitivities=sensitivities, sens_max_steps=sens_max_steps, **kw)

    monkeypatch.setattr(shooting, "integrate_segments", recording)
    full = newton_warm(prob, X, Params(), Tolerances(), scales)
    assert budgets[0] == MAX_SENS_STEPS
    budgets.clear()
    carried = newton_warm(prob, X, Params(), Tolerances(), scales, plain_calls=1000)
    assert budgets[0] == 3000
    assert full.success and carried.success
    np.testing.assert_array_equal(full.X, carried.X)
    point = FamilyPoint.of(carried)
    assert point.plain_calls == carried.system.plain_calls and point.plain_calls > 0

    passed = []
    monkeypatch.setattr(branches, "step", lambda *a, plain_calls=None, **k: passed.append(plain_calls))
    branches._next(point, "Q", 0.01, Params(), branches.WALK_TOL)
    assert passed == [point.plain_calls]
