"""The plane-shear check verifies a result from its profiles: the balances recomputed by the closures and
integrated from the stored nu, u, T, q; the wall conditions by their own transcription; every stored quantity
against what the profiles determine; the stored unknowns re-integrated. Each stored quantity, tampered, is
caught; so are solutions of a wrong material labelled as the right one (the mutants of the solver the check
must see), and the profile-scaling of issue 29 that passed every identity before."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ektdae
from ektdae import Params, SolveError
from ektdae.cli.app import main
from ektdae.model.state import N_STATE, State
from ektdae.model.walls import wall_residuals
from ektdae.plane_shear import ImposedWall, check_plane_shear, identity_errors, solve_plane_shear
from ektdae.plane_shear.check import IDENTITY_TOL, bulk_errors, tolerances, wall_errors
from ektdae.plane_shear.problem import as_plane_shear, seen_from_wall
from ektdae.plane_shear.result import SCHEMA
from ektdae.results.dataset import write_netcdf

FRICTIONLESS = dict(mu=0.0, nu_c=0.636, e_n=0.8, k_n=1e6, theta=math.pi / 6)
IMPOSED = ImposedWall(u=0.33, T=0.00435)


@pytest.fixture(scope="module")
def bumpy():
    return solve_plane_shear(18.0, 0.447, Params(**FRICTIONLESS))


@pytest.fixture(scope="module")
def imposed():
    return solve_plane_shear(18.0, 0.447, Params(**FRICTIONLESS), IMPOSED)


@pytest.fixture(scope="module")
def johnson_jackson():
    return solve_plane_shear(12.0, 0.4, Params(**FRICTIONLESS, model="johnson-jackson"))


def _failures(ds) -> str:
    with pytest.raises(SolveError) as err:
        check_plane_shear(ds)
    assert err.value.reason == "check_failed"
    return str(err.value)


@pytest.mark.parametrize("which", ["bumpy", "imposed", "johnson_jackson"])
def test_an_untouched_result_passes_every_check(which, request):
    ds = request.getfixturevalue(which)
    errors = identity_errors(ds)
    limits = tolerances(errors)
    assert all(errors[k] <= limits[k] for k in errors), {k: v for k, v in errors.items() if v > limits[k]}
    check_plane_shear(ds)  # with the re-integration from the stored unknowns
    ektdae.check(ds)  # the public check dispatches by the kind (it said "not a solve result" before)


def _tampered(ds, name: str):
    """ds with one stored variable (every point of a profile) or attribute changed by a relative 1e-3."""
    bad = ds.copy(deep=True)
    if name == "y":  # the coordinate (an index: replaced, not written in place)
        bad = bad.assign_coords(y=bad["y"].values * (1.0 + 1e-3))
    elif name == "residual_max":
        bad.attrs[name] = 1e-3  # a residual above root_tol: not a converged solution
    elif name in bad.variables:
        values = bad[name].values.astype(float)
        bad[name].values[...] = values * (1.0 + 1e-3) + (1e-3 if name in ("u", "q") else 0.0)  # u(0) = q(0) = 0
    elif isinstance(bad.attrs[name], str):
        bad.attrs[name] = bad.attrs[name] + "x"
    else:
        shift = 1e-3 if name == "unknowns" else 0.0  # the centre's u is not an unknown; ln p may be 0
        bad.attrs[name] = np.asarray(bad.attrs[name], dtype=float) * (1.0 + 1e-3) + shift
    return bad


@pytest.mark.parametrize("name", sorted(SCHEMA))
def test_every_stored_variable_tampered_is_caught(bumpy, name):
    """Before, only the uniformity of p_profile and s, the mean and the wall residuals were checked: a tampered
    nu_centre or slip (issue 28) or any profile but these passed."""
    _failures(_tampered(bumpy, name))


@pytest.mark.parametrize(
    "which, name",
    [("bumpy", a) for a in ("H", "nu_mean", "param_e_n", "param_theta", "unknowns", "model_hash", "wall_D")]
    + [("imposed", a) for a in ("wall_u", "wall_T", "wall", "residual_max")],
)
def test_tampered_attributes_are_caught(which, name, request):
    _failures(_tampered(request.getfixturevalue(which), name))


def test_the_tamperings_of_the_issue_are_caught(bumpy):
    """`nu_centre += 0.01` and `slip *= 1.1` passed check_plane_shear (issue 28, item 2)."""
    bad = bumpy.copy(deep=True)
    bad["nu_centre"] = bad["nu_centre"] + 0.01
    assert "nu_centre" in _failures(bad)
    bad = bumpy.copy(deep=True)
    bad["slip"] = bad["slip"] * 1.1
    assert "slip" in _failures(bad)


def test_scaled_interior_profiles_fail_the_balances(bumpy):
    """Issue 29, item 4: the interior nu scaled by 1.05, T by 0.5 and u by 0.7 left every identity unchanged
    (p_profile was read back, s uniform by construction). Now p(nu, T), s = eta u' and the energy balance,
    recomputed from the profiles, fail, each by far more than its tolerance."""
    bad = bumpy.copy(deep=True)
    inner = slice(1, -1)
    for name, factor in (("nu", 1.05), ("T", 0.5), ("u", 0.7)):
        bad[name].values[inner] *= factor
    params = as_plane_shear(ektdae.params_of(bad))
    errors = bulk_errors(bad, params)
    limits = tolerances(errors)
    for name in ("pressure", "shear_stress", "energy_balance"):
        assert errors[name] > 100 * limits[name], (name, errors[name])
    said = _failures(bad)
    assert "pressure" in said and "energy_balance" in said


@pytest.mark.parametrize(
    "change, caught",
    [
        (dict(e_n=0.79), ("pressure", "shear_stress", "energy_balance")),  # the bulk closures of another material
        (dict(theta=0.5), ("wall_condition_1", "wall_condition_2")),  # Richman's wall of other bumps
    ],
)
def test_a_solution_of_another_material_labelled_as_this_one_fails(change, caught):
    """Mutants of the solver: a solution made with one coefficient wrong (e_n in the bulk closures, theta in the
    wall), labelled with the right parameters, satisfies its own shooting equations; the check recomputes the
    balances and the wall from the labels and finds each one off."""
    wrong = solve_plane_shear(18.0, 0.447, Params(**{**FRICTIONLESS, **change}))
    for key, value in FRICTIONLESS.items():
        wrong.attrs[f"param_{key}"] = float(value)
    params = as_plane_shear(ektdae.params_of(wrong))
    errors = {**bulk_errors(wrong, params), **wall_errors(wrong, params)}
    for name in caught:
        assert errors[name] > 10 * tolerances(errors)[name], (name, errors[name])


@pytest.mark.parametrize("model", ["ekt", "johnson-jackson"])
def test_the_wall_transcription_is_the_wall_kernels_at_any_state(model):
    """The check's own transcription of the bumpy (4.1)-(4.4) and Johnson & Jackson walls equals the generated
    wall kernels, seen from the moving wall, at states that are no solution: the same conditions, written twice."""
    params = as_plane_shear(Params(**FRICTIONLESS, model=model))
    rng = np.random.default_rng(5)
    for _ in range(5):
        nu, T = rng.uniform(0.1, 0.6), rng.uniform(1e-4, 1e-2)
        u, s, q = rng.uniform(0.05, 0.45), rng.uniform(1e-4, 1e-2), rng.uniform(-1e-3, 1e-3)
        w = math.sqrt(T)
        P = float(params.kernels.closures.pressure_collisional(nu, w, params.e_n, params.nu_c, params.k_n))
        ds = xr_state(nu, u, T, q, s, P, model)
        Y = np.zeros(N_STATE)
        Y[State.X], Y[State.S], Y[State.U] = math.log(params.nu_c - nu), s, u
        Y[State.Z], Y[State.LW] = q / T, 0.5 * math.log(T)
        W, _ = seen_from_wall(Y)
        kernel = np.abs(wall_residuals(W, params))
        mine = wall_errors(ds, params)
        np.testing.assert_allclose([mine["wall_condition_1"], mine["wall_condition_2"]], kernel, rtol=1e-10)


def xr_state(nu, u, T, q, s, P, model):
    import xarray as xr

    one = {k: ("y", np.array([v])) for k, v in dict(nu=nu, u=u, T=T, q=q).items()}
    ds = xr.Dataset({**one, "p": P, "s_wall": s})
    ds.attrs.update(wall="bumpy", param_model=model)
    return ds


def test_the_check_command_verifies_plane_shear_files(bumpy, tmp_path, capsys):
    """`ektdae check ps.nc` refused plane-shear files ("verifies solve results"); now it verifies them and a
    tampered one exits 3 with one line naming what failed."""
    good = write_netcdf(bumpy, tmp_path / "ps.nc")
    assert main(["check", str(good)]) == 0
    assert "verified" in capsys.readouterr().out
    bad = bumpy.copy(deep=True)
    bad["slip"] = bad["slip"] * 1.1
    assert main(["check", str(write_netcdf(bad, tmp_path / "bad.nc"))]) == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "slip" in err
    with pytest.raises(ValueError, match="verify_branch"):
        ektdae.check(bumpy, verify_branch=True)


def test_identity_tolerance_is_the_one_of_the_exact_identities(bumpy):
    limits = tolerances(identity_errors(bumpy))
    assert limits["pressure"] == IDENTITY_TOL and limits["wall_condition_1"] == IDENTITY_TOL
