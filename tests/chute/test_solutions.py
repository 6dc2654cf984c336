"""Properties of converged chute solutions: boundary and interface conditions, balances, branches, numerics.

Every case is solved once (session fixtures in conftest.py) and shared by the tests below.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import ektdae
from ektdae import Params, SolveError, Tolerances
from ektdae._generated import closures as cl
from ektdae.model.walls import wall_residuals

CASES = ["high_14_150", "low_14_150", "bed_14_p20", "high_16_250"]
BED_CASES = ["high_14_150", "bed_14_p20", "high_16_250"]


#: the given flow rate of each case (None when the wall pressure is given)
TARGET_Q = {"high_14_150": 150.0, "low_14_150": 150.0, "bed_14_p20": None, "high_16_250": 250.0}


@pytest.fixture(params=CASES)
def case_name(request):
    return request.param


@pytest.fixture
def case(request, case_name):
    return request.getfixturevalue(case_name)


def wall_state(ds) -> np.ndarray:
    """The collisional state (x, s, u, z, lw, I) at y = R, rebuilt from the physical profiles."""
    prm = ektdae.params_of(ds)
    end = ds.isel(y=-1)
    nu, w = float(end["nu"]), float(end["w"])
    s, u, q, flow = (float(end[k]) for k in ("s", "u", "q", "I"))
    return np.array([math.log(prm.nu_c - nu), s, u, q / w**2, math.log(w), flow])


def rel(a, b) -> float:
    return abs(float(a) - float(b)) / abs(float(b))


# --- residuals, boundary and interface conditions ----------------------------------------------


def test_residual_recorded(case):
    assert case.attrs["residual_max"] < 1e-8


def test_wall_conditions_from_profile(case):
    slip, energy = wall_residuals(wall_state(case), ektdae.params_of(case))
    assert abs(slip) < 1e-8
    assert abs(energy) < 1e-8


def test_flow_rate_and_shear_stress_at_wall(case, case_name):
    R = case.attrs["R"]
    end = case.isel(y=-1)
    assert float(case["y"][-1]) == pytest.approx(R, rel=1e-14)
    assert rel(end["I"], case["Q"]) < 1e-8
    # s' = -nu with s(0) = 0: s(R) = -R nu_bar
    assert rel(end["s"], -R * float(case["nu_bar"])) < 1e-8
    if TARGET_Q[case_name] is None:
        assert case.attrs["given"] == "p"
        assert rel(case["p"], 20.0) < 1e-8
    else:
        assert case.attrs["given"] == "Q"
        assert rel(case["Q"], TARGET_Q[case_name]) < 1e-8


def test_energy_balance(case):
    # Integrating q' = s u' - gamma over the chute, with s u' = (s u)' - s' u = (s u)' + nu u, gives
    #   q(R) - q(0) = s(R) u(R) + Q - int gamma dy - int_bed s u' dy,
    # because the bed drops its shear working (3.18). With q(0) = 0 and the wall condition
    # q(R) = D - |s_b| u_b = D + s(R) u(R) this is Q = int gamma + D + bed shear working.
    # Simpson's rule on the output grid limits the agreement (hence 1e-6, not the solve's 1e-8).
    total = float(case["dissipation_bulk"] + case["dissipation_wall"] + case["bed_shear_work"])
    assert rel(total, case["Q"]) < 1e-6
    assert float(case["bed_shear_work"]) >= 0.0
    if not int(case["has_bed"]):
        assert float(case["bed_shear_work"]) == 0.0


def test_centreline_and_monotone_profiles(case):
    start = case.isel(y=0)
    assert float(case["y"][0]) == 0.0
    assert float(start["s"]) == 0.0
    assert float(start["q"]) == 0.0
    assert float(start["I"]) == 0.0
    s = case["s"].values
    u = case["u"].values
    assert np.all(s <= 0.0)
    # u decreases towards the wall (u' has the sign of s); joins are continuous to the solve's tolerance
    assert np.all(np.diff(u) <= 1e-9 * np.max(np.abs(u)))
    assert u[0] > u[-1] > 0.0
    assert float(case["u_centre"]) == pytest.approx(u[0], rel=1e-14)
    assert float(case["u_slip"]) == pytest.approx(u[-1], rel=1e-14)


def test_uniform_pressure(case):
    prm = ektdae.params_of(case)
    e_n, nu_c, k_n = prm.e_n, prm.nu_c, prm.k_n
    coll = case.where(case["region"] == "collisional", drop=True)
    pairs = zip(coll["nu"].values, coll["w"].values, strict=True)
    pc = np.array([cl.pressure_collisional(n, w, e_n, nu_c, k_n) for n, w in pairs])
    p = float(case["p"])
    assert np.max(np.abs(pc / p - 1.0)) < 1e-8
    if int(case["has_bed"]):
        bed = case.where(case["region"] == "bed", drop=True)
        assert bed.sizes["y"] > 10
        pairs = zip(bed["nu"].values, bed["w"].values, strict=True)
        pb = np.array([cl.pressure_bed(n, w, e_n, nu_c, k_n) for n, w in pairs])
        p_bed = float(case["p_bed"])
        assert np.max(np.abs(pb / p_bed - 1.0)) < 1e-8
        # the bed lies next to the centreline, denser than nu_c, and its surface is at h2
        assert np.all(bed["nu"].values >= nu_c * (1 - 1e-12))
        assert float(bed["y"].max()) == pytest.approx(float(case["h2"]), rel=1e-12)
        assert float(case["h1"] + case["h2"]) == pytest.approx(case.attrs["R"], rel=1e-14)
        assert np.all(coll["nu"].values < nu_c)
    else:
        assert math.isnan(float(case["p_bed"]))
        assert np.all(case["region"].values == "collisional")


# --- branches and trends -----------------------------------------------------------------------


def test_branches_at_Q150(high_14_150, low_14_150):
    assert float(high_14_150["p"]) > float(low_14_150["p"])
    assert int(high_14_150["has_bed"]) == 1 and float(high_14_150["h2"]) > 0.0
    assert int(low_14_150["has_bed"]) == 0 and float(low_14_150["h2"]) == 0.0
    assert float(high_14_150["nu_bar"]) > float(low_14_150["nu_bar"])
    assert float(high_14_150["u_bar_coll"]) < float(low_14_150["u_bar_coll"])


def test_bed_widens_with_chute_width(high_14_250, high_16_250):
    # figure 2: at Q = 250 the bed width h2 grows with R
    assert int(high_14_250["has_bed"]) == 1 and int(high_16_250["has_bed"]) == 1
    assert float(high_16_250["h2"]) > float(high_14_250["h2"]) > 0.0


# --- numerical convergence ---------------------------------------------------------------------


@pytest.mark.slow
def test_tighter_tolerances_change_little(bed_14_p20, solve):
    tight = solve(14, p=20, tol=Tolerances(rtol=1e-12, atol=1e-15, root_tol=5e-9))
    assert tight.attrs["ida_rtol"] == 1e-12
    assert tight.attrs["residual_max"] < 1e-8
    for k in ("p", "Q", "h1", "h2", "nu_bar"):
        assert rel(tight[k], bed_14_p20[k]) < 1e-6, k


@pytest.mark.slow
def test_doubled_segments_change_little(bed_14_p20, solve):
    fine = solve(14, p=20, segments=(6, 8))
    assert fine.attrs["segments"] == "[6, 8]"
    assert fine.attrs["residual_max"] < 1e-8
    for k in ("p", "Q", "h1", "h2", "nu_bar"):
        assert rel(fine[k], bed_14_p20[k]) < 1e-6, k


@pytest.mark.slow
def test_warm_start_equals_cold_start(high_14_150, solve):
    Q = 150 * 1.02
    warm = ektdae.solve(14, Q=Q, guess=high_14_150)
    cold = solve(14, Q=Q, branch="high")
    assert warm.attrs["residual_max"] < 1e-8
    assert rel(warm["Q"], Q) < 1e-8
    for k in ("p", "Q", "h1", "h2", "nu_bar", "u_slip", "dissipation_wall"):
        assert rel(warm[k], cold[k]) < 1e-7, k


# --- the Dataset ---------------------------------------------------------------------------------


def test_netcdf_round_trip(high_14_150, tmp_path):
    path = tmp_path / "sol.nc"
    high_14_150.to_netcdf(path)
    back = ektdae.open_dataset(path)
    assert back.identical(high_14_150)


def test_units_and_long_names(case):
    for name in [*case.data_vars, *case.coords]:
        attrs = case[name].attrs
        assert isinstance(attrs.get("units"), str) and attrs["units"], name
        assert isinstance(attrs.get("long_name"), str) and attrs["long_name"], name


def test_dataset_contents(case):
    for name in ("nu", "s", "u", "q", "w", "T", "I", "region", "gamma", "L", "singular_ratio"):
        assert case[name].dims == ("y",), name
    for name in ("p", "p_bed", "pressure_jump", "Q", "h1", "h2", "nu_bar", "singular_min", "has_bed"):
        assert case[name].dims == (), name
    np.testing.assert_allclose(case["T"].values, case["w"].values ** 2, rtol=1e-14)
    assert np.all(np.diff(case["y"].values) > 0)
    assert case.attrs["param_eps_i"] == ektdae.params_of(case).eps_i


# --- errors ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(R=0.0, Q=150.0),
        dict(R=-14.0, Q=150.0),
        dict(R=14.0, Q=150.0, p=20.0),
        dict(R=14.0),
        dict(R=14.0, Q=-150.0),
        dict(R=14.0, p=-1.0),
        dict(R=14.0, Q=150.0, branch="mid"),
    ],
)
def test_bad_inputs(kwargs):
    R = kwargs.pop("R")
    with pytest.raises(ValueError):
        ektdae.solve(R, **kwargs)


@pytest.mark.slow
def test_flow_rate_above_maximum():
    with pytest.raises(SolveError, match="maximum") as info:
        ektdae.solve(14, Q=5000.0)
    assert info.value.reason == "above_max_flow_rate"


# --- the interface offset eps_i (NUMERICS.md) -----------------------------------------------------

EPS_I = (1e-5, 3e-6, 1e-6)


@pytest.fixture(scope="module")
def eps_family(solve):
    return {e: solve(14, p=20, params=Params(eps_i=e)) for e in EPS_I}


@pytest.mark.slow
def test_eps_i_recorded(eps_family):
    for e, ds in eps_family.items():
        assert ds.attrs["param_eps_i"] == e
        assert ds.attrs["param_eps_i"] == e
        assert int(ds["has_bed"]) == 1
        p, p_bed, jump = float(ds["p"]), float(ds["p_bed"]), float(ds["pressure_jump"])
        assert p_bed > p > 0.0
        assert jump == pytest.approx((p_bed - p) / p_bed, rel=1e-12)
        assert 0.0 < float(ds["singular_min"]) <= 1.0
        # the collisional flow starts at nu_c - eps_i (the profile keeps the bed side, nu_c, at y = h2)
        prm = ektdae.params_of(ds)
        coll = ds.where(ds["region"] == "collisional", drop=True)
        assert float(coll["nu"].max()) < prm.nu_c - e


@pytest.mark.slow
def test_eps_i_dependence(eps_family):
    # NUMERICS.md: p_coll / p_bed ~ a / (1 + a), a = (12/5) G w_i / sqrt(k_n), G ~ 2 nu_c / eps_i: the jump
    # shrinks as eps_i shrinks, while the state approaches the singular line of (3.11).
    dss = [eps_family[e] for e in EPS_I]  # decreasing eps_i
    jumps = [float(d["pressure_jump"]) for d in dss]
    sing = [float(d["singular_min"]) for d in dss]
    print("eps_i, pressure_jump, singular_min, Q, h2, nu_bar:")
    for e, d in zip(EPS_I, dss, strict=True):
        print(e, float(d["pressure_jump"]), float(d["singular_min"]), float(d["Q"]), float(d["h2"]), float(d["nu_bar"]))
    assert jumps[0] > jumps[1] > jumps[2] > 0.0
    assert sing[0] > sing[1] > sing[2] > 0.0
    # the leading-order estimate of the jump from a at the interface
    for e, d in zip(EPS_I, dss, strict=True):
        prm = ektdae.params_of(d)
        nu_i = prm.nu_c - e
        w_i = float(d.where(d["region"] == "collisional", drop=True)["w"][0])
        a = 2.4 * float(cl.G(nu_i, prm.nu_c)) * w_i / math.sqrt(prm.k_n)
        assert float(d["p"]) / float(d["p_bed"]) == pytest.approx(a / (1 + a), rel=0.05)
    # integral quantities move little with eps_i
    assert rel(dss[2]["nu_bar"], dss[0]["nu_bar"]) < 1e-3


#: mu = 0.5, e_n = 0.7, k_n = 1.2e6 (section 5.1) at R = 20, p = 28 (dense branch, with a bed for eps_i = 3e-6):
#: with eps_i = 1e-6 the interface state nu = nu_c - eps_i, w = w_i(p) already lies beyond the singular line
#: of (3.11) (NUMERICS.md: "1e-6 hit the singular line on the dense branch").
SINGULAR_CASE = dict(R=20.0, p=28.0, params=Params(mu=0.5, e_n=0.7, k_n=1.2e6, eps_i=1e-6))


def test_singular_case_is_beyond_the_singular_line():
    from ektdae._generated import collisional as coll
    from ektdae.model.interface import interface_w

    prm, P = SINGULAR_CASE["params"], SINGULAR_CASE["p"]
    w_i = interface_w(P, prm)
    # singular_ratio depends only on (nu, w): the other state components are placeholders
    ex = dict(zip(coll.EXTRAS, coll.extras(math.log(prm.eps_i), -1.0, 0.0, -0.1, math.log(w_i), 0.0,
                                           math.log(P), *prm.kernel_args), strict=True))
    assert ex["singular_ratio"] < 0.0
    ok = dict(zip(coll.EXTRAS, coll.extras(math.log(3e-6), -1.0, 0.0, -0.1,
                                           math.log(interface_w(P, prm.replace(eps_i=3e-6))), 0.0, math.log(P),
                                           *prm.kernel_args), strict=True))
    assert ok["singular_ratio"] > 0.0


def test_singular_line_failure_is_reported():
    with pytest.raises(SolveError) as info:
        ektdae.solve(SINGULAR_CASE["R"], p=SINGULAR_CASE["p"], params=SINGULAR_CASE["params"])
    err = info.value
    assert "singular" in str(err).lower() or "singular" in str(err.reason).lower(), (str(err), err.reason)
