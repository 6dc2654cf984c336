"""Every returned answer is verified (`ektdae.check`), labelled with what it is, or refused clearly."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ektdae
from ektdae import Params, SolveError
from ektdae.errors import REASONS


@pytest.mark.parametrize("name", ["high_14_150", "low_14_150", "bed_14_p20"])
def test_check_passes_on_solutions_and_after_netcdf(name, request, tmp_path):
    ds = request.getfixturevalue(name)
    ektdae.check(ds)
    path = tmp_path / "x.nc"
    ds.to_netcdf(path)
    ektdae.check(ektdae.open_dataset(path))


def _tampered(ds, fn):
    bad = ds.copy(deep=True)
    fn(bad)
    return bad


@pytest.mark.parametrize(
    "what, tamper",
    [
        ("wall conditions", lambda d: d["u"].values.__setitem__(-1, d["u"].values[-1] * 1.01)),
        ("I(R) != Q", lambda d: d["Q"].__setitem__((), float(d["Q"]) * 1.001)),
        ("s(R)", lambda d: d["nu_bar"].__setitem__((), float(d["nu_bar"]) * 1.001)),
        ("shooting residual", lambda d: d.attrs.update(shooting_unknowns=d.attrs["shooting_unknowns"] * 1.0001)),
        ("was asked for", lambda d: d.attrs.update(given_value=d.attrs["given_value"] * 1.01)),
        ("nu below nu_c in the bed", lambda d: d["nu"].values.__setitem__(0, 0.5)),
        ("w <= 0", lambda d: d["w"].values.__setitem__(3, -1.0)),
        ("not finite", lambda d: d["p"].__setitem__((), math.nan)),
        ("recorded shooting residual", lambda d: d.attrs.update(residual_max=1e-3)),
    ],
)
def test_check_fires(high_14_150, what, tamper):
    with pytest.raises(SolveError, match="verification") as info:
        ektdae.check(_tampered(high_14_150, tamper))
    assert info.value.reason == "check_failed"
    assert what in str(info.value)


def test_solve_runs_the_check_before_returning(monkeypatch):
    """A result that does not hold what was solved never leaves solve: the check fires inside it."""
    import ektdae.chute.solve as chute

    real = chute.build_record

    def corrupted(*a, **k):
        rec = real(*a, **k)
        rec["u"].values[-1] *= 1.01  # the stored wall state no longer meets (4.1)
        return rec

    monkeypatch.setattr(chute, "build_record", corrupted)
    with pytest.raises(SolveError, match="wall conditions") as info:
        ektdae.solve(5, p=2)
    assert info.value.reason == "check_failed"


def test_check_refuses_what_is_not_a_solve_result(high_14_150):
    bad = high_14_150.drop_vars("nu")
    with pytest.raises(SolveError, match="malformed"):
        ektdae.check(bad)


def test_branch_labels_are_what_was_found(high_14_150, low_14_150, bed_14_p20):
    assert high_14_150.attrs["branch"] == "high" and float(high_14_150["dlnQ_dlnp"]) < 0
    assert low_14_150.attrs["branch"] == "low" and float(low_14_150["dlnQ_dlnp"]) > 0
    assert bed_14_p20.attrs["branch"] == "n/a (p given)"
    assert high_14_150.attrs["root_message"].startswith("converged")


def test_warm_start_from_the_other_branch_lands_on_the_branch_asked_for(high_14_150, low_14_150):
    """Issue 12.1: a high-branch guess for branch="low" must not return the high solution."""
    ds = ektdae.solve(14, Q=150, branch="low", guess=high_14_150)
    assert ds.attrs["branch"] == "low"
    assert int(ds["has_bed"]) == 0
    assert float(ds.p) == pytest.approx(float(low_14_150.p), rel=1e-7)


def test_warm_start_is_predicted_along_the_tangent(bed_14_p20, monkeypatch):
    import ektdae.chute.solve as chute
    import ektdae.engine.integrate as integrate

    calls: list[int] = []
    blocks = integrate._integrate_blocks

    def counted(*args, **kwargs):
        out = blocks(*args, **kwargs)
        calls[-1] += sum(r.nfev for r in out)
        return out

    monkeypatch.setattr(integrate, "_integrate_blocks", counted)
    calls.append(0)
    warm = ektdae.solve(14, p=20.4, guess=bed_14_p20)
    calls.append(0)
    cold = ektdae.solve(14, p=20.4)
    assert warm.attrs["start"] == chute.START_WARM  # the warm path, not a cold fallback
    assert warm.attrs["root_message"].startswith("converged (Broyden)")
    # every IDA residual call, single shooting included: a cold start given p now spends most of its
    # work there (multiple shooting converges in one Newton step from the single shot)
    assert calls[0] < calls[1]
    for k in ("Q", "h2", "nu_bar"):
        assert float(warm[k]) == pytest.approx(float(cold[k]), rel=1e-7), k


def test_numpy_scalars_are_accepted():
    a = ektdae.solve(np.int64(5), p=np.float32(2.0))
    assert a.attrs["R"] == 5.0 and float(a.p) == pytest.approx(float(np.float32(2.0)), rel=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(R=True, p=1.0), "real number"),
        (dict(R=5.0, p=True), "real number"),
        (dict(R=5.0, Q=True), "real number"),
        (dict(R=5.0, p="2"), "real number"),
        (dict(R=5.0, p=2.0, params=dict(mu=0.5)), "ektdae.Params"),
        (dict(R=5.0, p=2.0, guess=42), "guess"),
        (dict(R=5.0, p=2.0, segments=3), "segments"),
        (dict(R=5.0, p=2.0, segments=(0, 4)), "segments"),
        (dict(R=5.0, p=2.0, tol=1e-8), "Tolerances"),
    ],
)
def test_bad_argument_types_are_refused_clearly(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ektdae.solve(**kwargs)


def test_numeric_failure_inside_a_solve_is_a_solve_error(monkeypatch):
    import ektdae.chute.solve as chute

    def overflow(*a, **k):
        raise OverflowError("math range error")

    monkeypatch.setattr(chute, "single_shoot_given_p", overflow)
    with pytest.raises(SolveError) as info:
        ektdae.solve(5, p=2)
    assert info.value.reason == "numeric_failure"


def test_every_reason_is_documented():
    with pytest.raises(ValueError, match="unknown SolveError reason"):
        SolveError("x", reason="something_else")
    assert all(isinstance(v, str) and v for v in REASONS.values())


@pytest.mark.slow
def test_failure_for_given_Q_speaks_of_Q():
    with pytest.raises(SolveError) as info:
        ektdae.solve(14, Q=1e-3)
    msg = str(info.value)
    assert msg.startswith("no steady solution with Q = 0.001")
    assert "eps_i" not in msg


@pytest.mark.slow
@pytest.mark.parametrize(
    "Q, params",
    [
        (600.0, dict(k_n=3e12)),  # figure 13
        (65.0, dict(mu=0.5, e_n=0.7, k_n=3e6)),  # p saturates on the dense branch: the scan must approach it
        (147.0, dict(mu=0.1105, e_n=0.7, k_n=3e6)),  # a sign change across a gap of failed integrations
    ],
)
def test_dense_cases_of_figure_14_are_solved(Q, params):
    """Issue 12.9: below Q_max both branches exist; a cold solve must find the dense one."""
    ds = ektdae.solve(20, Q=Q, params=Params(**params))
    assert ds.attrs["branch"] == "high" and int(ds["has_bed"]) == 1
    assert float(ds.Q) == pytest.approx(Q, rel=1e-8)


def test_the_solve_path_record_and_the_dataset_of_solve_agree():
    """`ektdae solve` prints the Record of `chute.solve_chute`; `ektdae.solve` returns a Dataset: the same
    variables, dtypes, units and values, and the same attributes apart from the solve's wall time."""
    from ektdae.chute.solve import solve_chute

    rec = solve_chute(5.0, None, 2.0)
    ds = ektdae.solve(5.0, p=2.0)
    assert list(ds.variables) == list(rec.variables)
    for name, var in rec.variables.items():
        assert ds[name].dims == var.dims and ds[name].dtype == var.dtype, name
        np.testing.assert_array_equal(ds[name].values, var.values)
        assert ds[name].attrs == var.attrs, name
    assert list(ds.attrs) == list(rec.attrs)
    for key, value in rec.attrs.items():
        if key != "wall_time_s":
            np.testing.assert_array_equal(ds.attrs[key], value, err_msg=key)
