"""The absolute instability of a family (`ektdae.absolute_instability` of a trace): the continued points equal the
one-solution call, and the runner's jobs (local, resumed) give the family computed in one process."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import ektdae
from ektdae.paper.regime import K_REGIME
from ektdae.runs import stability_runs
from ektdae.stability import absolute
from ektdae.stability.absolute_family import absolute_along, pad_saddles
from ektdae.stability.steady import steady_points

#: Two points of the dense branch of R = 6 (no bed), both absolutely unstable and certified: the second continued
#: from the first (its pinch point and both packet edges), at the regime map's scan.
K = list(K_REGIME)


@pytest.fixture(scope="module")
def dense_pair():
    tr = ektdae.trace(6.0, p_start=8.4, step=0.1, max_points=2)
    return tr, absolute_along(tr, k=K)


def test_a_continued_point_equals_the_one_solution_call(dense_pair):
    tr, fam = dense_pair
    x = fam.isel(point=1)
    assert int(x["continued"]) == 1 and int(x["edges_continued"]) == 1 and int(x["contour_holds"]) == 1
    of, _ = absolute._analysed(steady_points(tr)[1], absolute.DEFAULT_N, ("symmetric", "antisymmetric"),
                               np.array(K), False, None)  # fmt: skip
    assert str(x["regime"].values) == of.regime == "absolute"
    assert abs(complex(x["k0"]) - of.relevant.saddle.k) <= 1e-8 * abs(of.relevant.saddle.k)
    assert abs(complex(x["sigma0"]) - of.relevant.saddle.sigma) <= 1e-9 * abs(of.relevant.saddle.sigma)
    assert float(x["max_growth_rate"]) == of.scan.growth_max
    for name, v in (("edge_speed_trailing", of.edges.trailing), ("edge_speed_leading", of.edges.leading)):
        assert float(x[name]) == pytest.approx(v, rel=1e-7), name


def test_the_family_dataset_names_its_points(dense_pair):
    tr, fam = dense_pair
    assert fam.attrs["ektdae_kind"] == "absolute-instability" and fam.attrs["base_kind"] == "trace"
    np.testing.assert_array_equal(fam["p"].values, tr["p"].values)
    np.testing.assert_array_equal(fam["branch"].values.astype(str), tr["branch"].values.astype(str))
    assert list(fam["has_bed"].values) == [0, 0]
    np.testing.assert_array_equal(fam["Q_max"].values, tr["Q_max"].values)  # (NaN: no fold in two points)
    assert fam["saddle_k0"].dims == ("point", "saddle") and int(fam["n_saddles"].max()) == fam.sizes["saddle"]
    padded = pad_saddles(fam, fam.sizes["saddle"] + 2)
    assert np.isnan(padded["saddle_k0"].values[:, -1]).all() and (padded["saddle_parity"].values[:, -1] == "").all()
    assert (padded["saddle_pinches"].values[:, -1] == -1).all() and padded["saddle_pinches"].dtype == np.int8


# --- the runner ----------------------------------------------------------------------------------------

#: A short dilute family at R = 5 with a short symmetric scan: cheap points (for the runner, not the physics).
SHORT = {"parity": "symmetric", "k": [0.0, 1e-3, 0.01, 0.03, 0.05, 0.1, 0.3], "check": False}


@pytest.fixture(scope="module")
def short_trace():
    return ektdae.trace(5.0, p_start=0.5, max_points=3)


@pytest.fixture(scope="module")
def local(short_trace):
    return absolute_along(short_trace, **SHORT)


def test_the_runner_path_equals_the_one_process_path_and_resumes(short_trace, local, tmp_path, monkeypatch):
    store = tmp_path / "parts"
    got = ektdae.absolute_instability(short_trace, **SHORT, store=store, points_per_job=3)
    timed = ["wall_time_s", "phases_s"]
    same = [ds.drop_vars(timed).drop_attrs(deep=False) for ds in (got, local)]
    xr.testing.assert_identical(*same)
    assert {k: v for k, v in got.attrs.items() if k != "wall_time_s"} == {
        **{k: v for k, v in local.attrs.items() if k != "wall_time_s"}, "jobs": 1, "points_per_job": 3,
        "scheduler": "local processes"}  # fmt: skip
    monkeypatch.setattr(stability_runs, "absolute_job", _never)  # resumed: nothing is computed again
    again = ektdae.absolute_instability(short_trace, **SHORT, store=store, resume=True, points_per_job=3)
    xr.testing.assert_identical(again, got.assign_attrs(wall_time_s=again.attrs["wall_time_s"]))


def _never(**kwargs):
    raise AssertionError("a stored job was computed again")


def test_jobs_of_a_family_are_joined_in_order(short_trace, local):
    """Jobs of one point each: every point searched in full, joined along point with the saddles padded."""
    got = ektdae.absolute_instability(short_trace, **SHORT, points_per_job=1)
    assert got.attrs["jobs"] == 3 and list(got["point"].values) == [0, 1, 2]
    assert list(got["continued"].values) == [0, 0, 0]
    assert all(str(v) == "the first point" for v in got["search_note"].values)
    assert got.sizes["saddle"] == int(got["n_saddles"].max())
    xr.testing.assert_identical(got.isel(point=0).drop_vars(["wall_time_s", "phases_s"]).drop_attrs(deep=False),
                                pad_saddles(local, got.sizes["saddle"]).isel(point=0)
                                .drop_vars(["wall_time_s", "phases_s"]).drop_attrs(deep=False))  # fmt: skip
    np.testing.assert_array_equal(got["p"].values, short_trace["p"].values)


def test_the_stability_of_a_family_on_two_workers_equals_one_process(short_trace):
    from ektdae.stability.api import stability

    kw = {"k": [0.0, 0.01, 0.1], "modes": 4, "functions": 1, "check": False}
    local = stability(short_trace, **kw)
    got = ektdae.stability(short_trace, **kw, jobs=2, points_per_job=2)
    xr.testing.assert_identical(got.drop_attrs(), local.drop_attrs())
    assert got.attrs["degrees"] == local.attrs["degrees"] and got.attrs["pieces"] == local.attrs["pieces"]


def test_the_stability_of_a_family_resumes_from_its_store(short_trace, tmp_path, monkeypatch):
    kw = {"k": [0.0, 0.01], "modes": 3, "functions": 0, "check": False}
    store = tmp_path / "spectra"
    first = ektdae.stability(short_trace, **kw, store=store, points_per_job=2)
    assert len(list(store.glob("*.nc"))) == 2
    victim = sorted(store.glob("*points2-2.nc"))[0]
    victim.unlink()  # one job lost: only it is computed again
    calls = []
    real = stability_runs.stability_job
    monkeypatch.setattr(stability_runs, "stability_job", lambda **kw_: calls.append(kw_["trace"].sizes) or real(**kw_))
    again = ektdae.stability(short_trace, **kw, store=store, resume=True, points_per_job=2)
    assert len(calls) == 1 and victim.exists()
    xr.testing.assert_identical(again.drop_attrs(), first.drop_attrs())


def test_bad_options_of_a_family_are_value_errors(short_trace):
    with pytest.raises(ValueError, match="resume=True needs a store"):
        ektdae.absolute_instability(short_trace, **SHORT, resume=True)
    with pytest.raises(ValueError, match="jobs = 0"):
        ektdae.stability(short_trace, jobs=0)
    with pytest.raises(ValueError, match="points_per_job"):
        ektdae.stability(short_trace, points_per_job=0)
    with pytest.raises(ValueError, match="log is called in this process"):
        ektdae.absolute_instability(short_trace, **SHORT, jobs=2, log=print)
    with pytest.raises(ValueError, match="k = "):
        ektdae.absolute_instability(short_trace, parity="symmetric", k=[0.0, float("nan"), 1.0])
    with pytest.raises(ValueError, match="not a steady solution or a family"):
        ektdae.absolute_instability(xr.Dataset(attrs={"ektdae_kind": "stability"}))
