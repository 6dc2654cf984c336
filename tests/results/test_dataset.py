"""The one schema and its helpers (issue 8): long names, profiles on y/R, parameters in attrs, input checks."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest
import xarray as xr

import ektdae
from ektdae.model import inputs
from ektdae.model.params import Params
from ektdae.results.dataset import (
    N_R,
    PROFILES,
    VARIABLES,
    annotate,
    common_r,
    param_attrs,
    params_of,
    profiles_on_r,
    write_netcdf,
)


@pytest.fixture(scope="module")
def solved() -> xr.Dataset:
    return ektdae.solve(5.0, p=2.0)


def test_profiles_on_the_common_grid_interpolate_the_solution(solved):
    r = common_r()
    assert r[0] == 0.0 and r[-1] == 1.0 and len(r) == N_R
    pr = profiles_on_r(solved)
    assert set(pr) == {*PROFILES, "region"}
    for k in PROFILES:
        np.testing.assert_array_equal(pr[k], np.interp(r, solved["r"].values, solved[k].values))
    assert (pr["region"] == "collisional").all()  # this solution has no bed
    # at its own points the interpolation is the solution
    own = profiles_on_r(solved, solved["r"].values)
    np.testing.assert_array_equal(own["nu"], solved["nu"].values)


def test_profiles_on_r_marks_the_bed():
    r = np.linspace(0.0, 1.0, 11)
    ds = xr.Dataset(
        {k: ("y", np.linspace(0.0, 1.0, 5)) for k in PROFILES} | {"h2": ((), 3.5), "has_bed": ((), np.int8(1))},
        coords={"r": ("y", np.linspace(0.0, 1.0, 5))},
        attrs={"R": 10.0},
    )
    region = profiles_on_r(ds, r)["region"]
    assert list(region) == ["bed"] * 4 + ["collisional"] * 7  # y/R <= 0.35


def test_parameters_are_stored_once_and_read_back(solved, tmp_path):
    pp = Params(e_n=0.7, mu=0.32, k_n=3e8)
    attrs = param_attrs(pp)
    # every field the model uses (the Johnson & Jackson wall's only with that wall), and the kernels' hash
    unused = {"specularity", "wall_restitution"}
    assert set(attrs) == {f"param_{f.name}" for f in fields(Params) if f.name not in unused} | {"model_hash"}
    assert params_of(xr.Dataset(attrs=attrs)) == pp
    jj = Params(model="johnson-jackson", specularity=0.3, wall_restitution=0.8)
    assert params_of(xr.Dataset(attrs=param_attrs(jj))) == jj
    back = ektdae.open_dataset(write_netcdf(solved, tmp_path / "s.nc"))
    assert params_of(back) == Params() == ektdae.params_of(back)
    with pytest.raises(ValueError, match="records no parameters"):
        params_of(xr.Dataset())


def test_annotate_derives_the_names_from_the_schema():
    ds = xr.Dataset(
        {"nu_profile": (("R", "r"), np.zeros((1, 2))), "Q_solution": ("R", [1.0]), "mystery": ("R", [0.0])},
        coords={"R": [5.0], "r": [0.0, 1.0]},
    )
    annotate(ds, swept=("R",))
    assert ds["nu_profile"].attrs == {"units": "1", "long_name": f"{VARIABLES['nu'][1]} on the common y/R grid"}
    assert ds["Q_solution"].attrs["units"] == VARIABLES["Q"][0]
    assert ds["Q_solution"].attrs["long_name"].startswith(VARIABLES["Q"][1] + " of the solution")
    assert ds["R"].attrs == {"units": "d", "long_name": "half width of the chute (swept)"}
    assert ds["mystery"].attrs == {}


def test_every_swept_name_is_in_the_schema():
    from ektdae.runs.sweep import GRID_KEYS

    assert set(GRID_KEYS) <= set(VARIABLES)


@pytest.mark.parametrize("value", [14, 14.0, np.int64(14), np.float32(14.0)])
def test_inputs_accept_any_real_number(value):
    assert inputs.check_R(value) == 14.0


@pytest.mark.parametrize(
    ("value", "match"),
    [(True, "real number"), ("14", "real number"), (None, "real number"), (-1.0, "positive"), (float("nan"), "finite")],
)
def test_inputs_refuse_what_is_not_a_half_width(value, match):
    with pytest.raises(ValueError, match=match):
        inputs.check_R(value)


def test_inputs_given_and_branch():
    assert inputs.check_given(None, 3) == ("p", 3.0)
    assert inputs.check_given(np.float64(150.0), None) == ("Q", 150.0)
    with pytest.raises(ValueError, match="exactly one"):
        inputs.check_given(1.0, 2.0)
    with pytest.raises(ValueError, match="exactly one"):
        inputs.check_given(None, None)
    assert inputs.check_branch("low") == "low"
    with pytest.raises(ValueError, match="'high' or 'low'"):
        inputs.check_branch("dense")
    assert inputs.check_solve_inputs(5, None, 2, "high") == (5.0, "p", 2.0, "high")
