"""A branch label is where the solution lies on its family (issue 16): near the fold, for random materials
and chutes, the solutions returned for both branches lie on the two sides of the fold that a trace of the
same family locates, and `ektdae.check` verifies their labels."""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import ektdae
from ektdae import Params
from ektdae.chute.branches import nearest_fold
from ektdae.chute.point import FamilyPoint
from ektdae.engine.layout import Condition, problem
from ektdae.results.dataset import stored_solution

N_EXAMPLES = int(os.environ.get("EKTDAE_LABEL_EXAMPLES", "2"))  # each costs a coarse trace and two solves

cases = st.fixed_dictionaries(
    {
        "e_n": st.floats(0.6, 0.9),
        "mu": st.floats(0.05, 0.5),
        "R": st.floats(10.0, 20.0),
        "fraction": st.floats(0.9, 0.9995),
    }
)


@pytest.mark.slow
@settings(
    max_examples=N_EXAMPLES,
    deadline=None,
    derandomize=True,
    phases=(Phase.explicit, Phase.generate),  # no shrinking: each example costs seconds
    suppress_health_check=[HealthCheck.too_slow],
)
@given(cases)
def test_both_labels_near_the_fold_match_the_family(c):
    prm = Params(e_n=c["e_n"], mu=c["mu"])
    R = c["R"]
    # the family, to just past its fold: where the fold lies in p (independent of the solver's labelling)
    tr = ektdae.trace(R, prm, step=0.12, Q_end_fraction=0.8)
    Q_max, p_fold = float(tr["Q_max"]), float(tr["p_fold"])
    Q = c["fraction"] * Q_max
    low = ektdae.solve(R, Q=Q, params=prm, branch="low")
    high = ektdae.solve(R, Q=Q, params=prm, branch="high")
    assert low.attrs["branch"] == "low" and high.attrs["branch"] == "high"
    # Q and p rise together up to the fold, and p rises through it: the low solution lies below p_fold, the
    # high one above it (at Q >= 0.9 Q_max the dense branch of these materials has not turned in p)
    assert float(low.p) < p_fold < float(high.p), (float(low.p), p_fold, float(high.p))
    assert float(low["dlnQ_dlnp"]) > 0 > float(high["dlnQ_dlnp"])
    for ds in (low, high):
        assert float(ds.Q) == pytest.approx(Q, rel=1e-7)
        ektdae.check(ds)  # re-verifies the stored label on the family
    # the bound that refuses a Q above Q_max before the scan never lies below the trace's Q_max
    fold = nearest_fold(_point(low), prm)
    assert fold.Q <= Q_max * (1 + 1e-6) and fold.Q_upper >= Q_max * (1 - 1e-6), (fold, Q_max)
    assert fold.p == pytest.approx(p_fold, rel=2e-3)


def _point(ds):
    """The solution of a Dataset as a point on its family (its unknowns, tangent and slope)."""
    g = stored_solution(ds)
    return FamilyPoint.stored(g, problem(g.R, g.has_bed, Condition("Q", g.Q), g.segments))


@pytest.mark.slow
def test_a_flow_rate_above_the_fold_is_refused_from_the_fold():
    """issue 16 item 7: refused by the fold located on the family (about 2-6 s), not by the scan (5-25 s)."""
    with pytest.raises(ektdae.SolveError, match=r"Q_max = [0-9.]+ \(the fold at p = ") as err:
        ektdae.solve(12.0, Q=1e4)
    assert err.value.reason == "above_max_flow_rate"


def test_the_issue16_fold_case_is_labelled_by_its_side():
    """R = 27.83 at 0.999 Q_max: the low solution was returned as "high" too (the scan's side of a fold that
    its single shots locate only roughly); the fold of this family lies at p = 26.24."""
    prm = Params(e_n=0.659, mu=0.064)
    high = ektdae.solve(27.83, Q=1645.212, params=prm, branch="high")
    assert high.attrs["branch"] == "high" and float(high.p) > 26.24 and float(high["dlnQ_dlnp"]) < 0
    low = ektdae.solve(27.83, Q=1645.212, params=prm, branch="low", guess=high)  # a warm start on the other side
    assert low.attrs["branch"] == "low" and float(low.p) < 26.24 and float(low["dlnQ_dlnp"]) > 0


def test_a_warm_start_without_a_label_does_not_cross_the_fold():
    """issue 16 item 2: a guess from a solve given p (no branch label) on the low side, asked for high."""
    g = ektdae.solve(12.0, p=6.0)
    assert float(g["dlnQ_dlnp"]) > 0
    ds = ektdae.solve(12.0, Q=float(g.Q), branch="high", guess=g)
    assert ds.attrs["branch"] == "high" and float(ds["dlnQ_dlnp"]) < 0 and float(ds.p) > 6.0 * 1.5


def test_a_stored_label_is_verified_on_the_family():
    """check re-walks the family from the stored solution: a low solution relabelled high is caught."""
    ds = ektdae.solve(12.0, Q=100.0, branch="low")
    ektdae.check(ds)
    bad = ds.copy(deep=True)
    bad.attrs["branch"] = "high"
    with pytest.raises(ektdae.SolveError, match="branch"):
        ektdae.check(bad)
