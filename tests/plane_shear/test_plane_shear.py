"""Plane shear without gravity (ektdae.plane_shear): the generated kernels, the identities of a solution, the
homogeneous-shear limit, the wall conditions recomputed from the vectorised closures, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate as spi
from scipy.optimize import brentq

import ektdae
from ektdae import Params, SolveError
from ektdae import _generated as generated
from ektdae.model.params import kernels_of
from ektdae.plane_shear import ImposedWall, check_plane_shear, full_gap, identity_errors, solve_plane_shear
from ektdae.plane_shear.check import tolerances
from ektdae.plane_shear.problem import N_OUT, plane_shear_kernels
from ektdae.results.dataset import write_netcdf

FRICTIONLESS = dict(mu=0.0, nu_c=0.636, k_n=1e6, theta=math.pi / 6)
_CACHE: dict = {}


def solved(e_n: float, wall, model: str = "ekt", H: float = 18.0, nu_mean: float = 0.447):
    key = (e_n, repr(wall), model, H, nu_mean)
    if key not in _CACHE:
        _CACHE[key] = solve_plane_shear(H, nu_mean, Params(e_n=e_n, model=model, **FRICTIONLESS), wall)
    return _CACHE[key]


IMPOSED = ImposedWall(u=0.33, T=0.00435)


@pytest.mark.parametrize("model", ["ekt", "kt", "torquato", "kt+torquato"])
def test_plane_shear_kernels_are_the_chute_s_without_gravity(model):
    """The generated plane-shear region equals the chute's collisional region except s' = 0 (no weight) and
    I' = nu (the partial solid content), at any state; its Jacobian likewise."""
    chute, shear = kernels_of(model).collisional, plane_shear_kernels(model).collisional
    assert shear.__name__.rsplit(".", 1)[-1] == generated.MODELS[model]["modules"]["plane_shear"]
    p = Params(e_n=0.8, model=model, **FRICTIONLESS)
    rng = np.random.default_rng(3)
    for _ in range(5):
        nu = rng.uniform(0.2, 0.6)
        Y = [math.log(p.nu_c - nu), rng.uniform(1e-4, 1e-2), rng.uniform(0, 0.4), rng.uniform(-1, 1), math.log(0.05), 0]
        args = (*Y, math.log(0.003), *p.kernel_args)
        a, b = np.array(chute.rhs(*args)), np.array(shear.rhs(*args))
        np.testing.assert_allclose(np.delete(b, [1, 5]), np.delete(a, [1, 5]), rtol=1e-13, atol=0)  # CSE may round
        assert a[1] == pytest.approx(-nu, rel=1e-12) and b[1] == 0.0
        assert b[5] == pytest.approx(nu, rel=1e-12)
        Ja, Jb = (np.array(k.jac(*args)).reshape(6, 6) for k in (chute, shear))
        np.testing.assert_allclose(np.delete(Jb, [1, 5], axis=0), np.delete(Ja, [1, 5], axis=0), rtol=1e-13, atol=0)
        assert not Jb[1].any()


@pytest.mark.parametrize("e_n, wall", [(0.8, IMPOSED), (0.8, "bumpy"), (0.7, "bumpy")])
def test_solution_satisfies_its_identities(e_n, wall):
    """Uniform p (2.3 at every point) and s, the mean volume fraction, the wall conditions, to 1e-8; the
    balances integrated from the profiles to their quadrature tolerance (tests/plane_shear/test_check.py)."""
    ds = solved(e_n, wall)
    errors = identity_errors(ds)
    limits = tolerances(errors)
    assert all(errors[k] <= limits[k] for k in errors), errors
    # the mean volume fraction also by quadrature of the nu profile, independent of the integrated I
    n = N_OUT - 1  # points per segment, the joins once
    assert ds.sizes["y"] == ds.attrs["segments"] * n + 1
    parts = [slice(k * n, (k + 1) * n + 1) for k in range(ds.attrs["segments"])]
    total = sum(spi.simpson(ds.nu.values[s_], x=ds.y.values[s_]) for s_ in parts)
    assert total / 9.0 == pytest.approx(0.447, abs=1e-8)
    assert float(ds.nu_mean_solution) == pytest.approx(0.447, abs=1e-10)
    if isinstance(wall, ImposedWall):
        assert float(ds.u_wall) == pytest.approx(wall.u, abs=1e-8)
        assert float(ds.T_wall) == pytest.approx(wall.T, rel=1e-8)


@pytest.mark.parametrize("e_n", [0.8, 0.7])
def test_bumpy_wall_conditions_from_the_vectorised_closures(e_n):
    """(4.1) and (4.3)-(4.4) recomputed with the numpy closures at the wall state, seen from the wall moving at
    U/2: slip v = 1/2 - u_b, |s| = s (the flow's stress on the wall), q_b = D - |s| v."""
    ds = solved(e_n, "bumpy")
    p = Params(e_n=e_n, **FRICTIONLESS)
    k = p.kernels.closures
    nu, w, s, P = float(ds.nu[-1]), float(ds.w[-1]), float(ds.s_wall), float(ds.p)
    v = 0.5 - float(ds.u[-1])
    assert v > 0 and s > 0
    f = float(k.slip_function(nu, e_n, p.nu_c, p.theta))
    assert v / w == pytest.approx(math.sqrt(math.pi / 2) * f * s / P, rel=1e-8)  # (4.1)
    L_b = float(k.correlation_length(nu, w, float(ds.du[-1]), e_n, p.eps, p.nu_c))
    D = math.sqrt(2 / math.pi) * P * w * (1 - p.eps) * float(k.wall_group(p.theta)) / L_b  # (4.4)
    assert float(ds.q[-1]) == pytest.approx(D - s * v, rel=1e-7, abs=1e-12)  # (4.3)


def _homogeneous_w(nu: float, rate: float, p: Params) -> float:
    """w of homogeneous shear at (nu, u'): the root of shear work minus collisional dissipation (2.4), (2.7)."""
    k = p.kernels.closures
    e_n, eps, k_n, nu_c = p.kernel_args

    def balance(w):
        return float(k.shear_stress_collisional(nu, w, rate, e_n, nu_c, k_n)) * rate - float(
            k.dissipation_collisional(nu, w, rate, e_n, eps, nu_c, k_n)
        )

    return brentq(balance, 1e-6 * rate, 1e3 * rate, xtol=1e-15, rtol=1e-14)


@pytest.mark.parametrize("model", ["ekt", "kt"])
def test_nearly_elastic_spheres_and_walls_that_supply_no_energy_give_homogeneous_shear(model):
    """e_n = 0.99 with the wall values of homogeneous shear (q = 0 at the wall): uniform nu and T, a linear
    velocity, no energy flux. The homogeneous state comes from the closures alone (a root of s u' = gamma)."""
    p = Params(e_n=0.99, model=model, **FRICTIONLESS)
    H, nu_mean, u_wall = 12.0, 0.45, 0.3
    rate = u_wall / (H / 2)
    w = _homogeneous_w(nu_mean, rate, p)
    ds = solve_plane_shear(H, nu_mean, p, ImposedWall(u_wall, w * w))
    assert np.max(np.abs(ds.nu.values - nu_mean)) < 1e-8
    assert np.max(np.abs(ds.T.values / w**2 - 1)) < 1e-8
    assert np.max(np.abs(ds.u.values - rate * ds.y.values)) < 1e-8
    assert np.max(np.abs(ds.q.values)) < 1e-8 * float(ds.s_wall) * u_wall


def test_the_check_fires_on_a_broken_result():
    ds = solved(0.8, IMPOSED).copy(deep=True)
    check_plane_shear(ds)
    ds["nu_mean_solution"] = ds.nu_mean_solution + 1e-6
    with pytest.raises(SolveError, match="nu_mean_solution") as err:
        check_plane_shear(ds)
    assert err.value.reason == "check_failed"
    ds = solved(0.8, "bumpy").copy(deep=True)
    ds["u"] = ds.u + 1e-6  # the wall's slip (4.1) no longer holds
    with pytest.raises(SolveError, match="wall_condition_1"):
        check_plane_shear(ds)


def test_solve_dispatches_on_geometry_and_mirrors_the_gap(tmp_path):
    p = Params(e_n=0.8, **FRICTIONLESS)
    ds = ektdae.solve(geometry="plane-shear", H=18.0, nu_mean=0.447, params=p, wall=IMPOSED)
    ref = solved(0.8, IMPOSED)
    np.testing.assert_allclose(ds.nu.values, ref.nu.values, rtol=0, atol=1e-12)
    assert ds.attrs["geometry"] == "plane-shear" and ds.attrs["wall"] == "imposed"
    assert all("units" in ds[v].attrs and "long_name" in ds[v].attrs for v in ds.variables)
    path = write_netcdf(ds, tmp_path / "shear.nc")
    back = ektdae.open_dataset(path)  # the schema of its kind (dataset.REQUIRED)
    check_plane_shear(back)
    assert back.attrs["ektdae_kind"] == "plane-shear" and float(back.p) == float(ds.p)
    g = full_gap(ds)
    assert g["y_over_H"][0] == 0.0 and g["y_over_H"][-1] == 1.0 and np.all(np.diff(g["y_over_H"]) > 0)
    np.testing.assert_allclose(g["u_over_U"] + g["u_over_U"][::-1], 1.0, atol=1e-14)
    np.testing.assert_allclose(g["nu"], g["nu"][::-1], atol=0)


@pytest.mark.parametrize(
    "kwargs, named",
    [
        (dict(H=-1.0, nu_mean=0.4), "H"),
        (dict(H=18.0, nu_mean=0.7), "nu_mean"),
        (dict(H=18.0, nu_mean=0.4, wall="smooth"), "wall"),
        (dict(H=18.0, nu_mean=0.4, R=5.0), "R"),
        (dict(H=18.0), "nu_mean"),
    ],
)
def test_bad_input_is_a_value_error_naming_the_argument(kwargs, named):
    with pytest.raises(ValueError, match=named):
        ektdae.solve(geometry="plane-shear", params=Params(**FRICTIONLESS), **kwargs)


def test_imposed_wall_values_are_checked():
    with pytest.raises(ValueError, match="wall.u"):
        ImposedWall(u=0.7, T=0.01)
    with pytest.raises(ValueError, match="wall.T"):
        ImposedWall(u=0.3, T=-1.0)
    with pytest.raises(ValueError, match="geometry"):
        ektdae.solve(5.0, p=2.0, geometry="annulus")
    with pytest.raises(ValueError, match="nu_mean: not arguments of the chute"):
        ektdae.solve(5.0, p=2.0, nu_mean=0.4)
