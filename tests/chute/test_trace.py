"""ektdae.trace: the family of one chute, its fold (Q_max) and bed onset, and the paper's trends."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ektdae
from ektdae.chute.families import trace

R = 12.0


@pytest.fixture(scope="module")
def tr12():
    return trace(R)


def test_trace_has_fold_and_onset(tr12):
    assert np.isfinite(float(tr12.Q_max)) and np.isfinite(float(tr12.p_fold))
    assert np.isfinite(float(tr12.p_onset)) and np.isfinite(float(tr12.Q_onset))
    # NUMERICS.md: for the defaults and R <= 16 the fold lies on the fully collisional part
    assert float(tr12.p_fold) < float(tr12.p_onset)
    assert int(tr12.is_fold.sum()) == 1 and int(tr12.is_onset.sum()) == 1
    for name in ("p", "Q", "h2", "nu_bar", "nu_profile", "branch", "has_bed"):
        assert name in tr12
    assert tr12["nu_profile"].dims == ("point", "r")


def test_fold_is_a_stationary_point_bracketed_by_both_branches(tr12):
    p = tr12["p"].values
    Q = tr12["Q"].values
    i = int(np.flatnonzero(tr12["is_fold"].values)[0])
    assert abs(float(tr12["dlnQ_dlnp"][i])) < 1e-6  # dQ/dp = 0 located, not the largest sample
    low = np.flatnonzero(tr12["branch"].values == "low")
    high = np.flatnonzero(tr12["branch"].values == "high")
    assert len(low) > 3 and len(high) > 3
    assert p[low].max() < p[i] < p[high].min()
    assert np.all(Q[low] <= Q[i]) and np.all(Q[high] <= Q[i])
    # converged solutions on both sides within 10 % of the fold pressure
    assert p[low].max() > 0.9 * p[i] and p[high].min() < 1.1 * p[i]
    # re-solving at the fold pressure reproduces Q_max
    ds = ektdae.solve(R, p=float(tr12.p_fold))
    assert float(ds.Q) == pytest.approx(float(tr12.Q_max), rel=1e-8)


def test_both_branches_meet_at_the_fold(tr12):
    Qm, pf = float(tr12.Q_max), float(tr12.p_fold)
    lo = ektdae.solve(R, Q=Qm * (1 - 1e-4), branch="low")
    hi = ektdae.solve(R, Q=Qm * (1 - 1e-4), branch="high")
    assert float(lo.p) < pf < float(hi.p)
    assert (float(hi.p) - float(lo.p)) / pf < 0.05
    with pytest.raises(ektdae.SolveError):
        ektdae.solve(R, Q=Qm * 1.01)


def test_high_branch_trends_of_figure_3(tr12):
    bed = tr12.isel(point=np.flatnonzero(tr12["has_bed"].values == 1)).sortby("Q")
    assert bed.sizes["point"] >= 4
    assert np.all(np.diff(bed["p"].values) < 0)
    assert np.all(np.diff(bed["nu_bar_coll"].values) < 0)
    assert np.all(np.diff(bed["h1"].values) > 0)
    assert np.all(np.diff(bed["u_bar_coll"].values) > 0)
    assert np.all(np.diff(bed["u_bar_bed"].values) > 0)
    assert np.all(bed["u_bar_bed"].values > bed["u_bar_coll"].values)


@pytest.mark.parametrize("which", ["low", "high_collisional", "high_bed"])
def test_trace_points_equal_independent_solves(tr12, which):
    br = tr12["branch"].values
    bed = tr12["has_bed"].values == 1
    if which == "low":
        idx = np.flatnonzero(br == "low")
    elif which == "high_collisional":
        idx = np.flatnonzero((br == "high") & ~bed)
    else:
        idx = np.flatnonzero(bed & (tr12["is_onset"].values == 0))
    i = int(idx[len(idx) // 2])
    Q = float(tr12["Q"][i])
    ds = ektdae.solve(R, Q=Q, branch="low" if which == "low" else "high")
    for name in ("p", "h2", "nu_bar", "u_slip"):
        a, b = float(tr12[name][i]), float(ds[name])
        assert abs(a - b) <= 1e-6 * max(abs(b), 1.0), (name, a, b)


def test_trace_round_trips_through_netcdf(tr12, tmp_path):
    path = tmp_path / "trace.nc"
    tr12.to_netcdf(path)
    back = ektdae.open_dataset(path)
    assert back.attrs["ektdae_kind"] == "trace"
    np.testing.assert_array_equal(back["p"].values, tr12["p"].values)
    assert list(back["branch"].values) == list(tr12["branch"].values)
    assert math.isclose(float(back.Q_max), float(tr12.Q_max))


def test_trace_is_ordered_along_the_family(tr12):
    """Points follow the continuation (issue 12): arclength grows, branches are contiguous, no jumps."""
    s = tr12["arclength"].values
    assert s[0] == 0.0 and np.all(np.diff(s) > 0)
    br = list(tr12["branch"].values)
    i = br.index("fold")
    assert set(br[:i]) == {"low"} and set(br[i + 1 :]) == {"high"}
    step = np.hypot(np.diff(np.log(tr12["p"].values)), np.diff(np.log(tr12["Q"].values)))
    assert step.max() < 0.6, step.max()
    np.testing.assert_allclose(np.cumsum(step), s[1:], rtol=1e-12)


def test_default_trace_has_at_least_100_points_on_both_branches(tr12):
    """Issue 9: trace(R) with defaults gives >= 100 points, on both sides of the fold."""
    assert tr12.sizes["point"] >= 100
    br = list(tr12["branch"].values)
    assert br.count("low") >= 20 and br.count("high") >= 20
    assert tr12.attrs["stop_reason"].startswith("dense end")


@pytest.mark.parametrize(
    "kw",
    [{"step": 0.0}, {"step": -0.1}, {"step": 2.0}, {"max_points": 0}, {"max_points": 2.5}, {"Q_end_fraction": 1.5}],
)
def test_trace_refuses_bad_continuation_settings(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        trace(5.0, **kw)
