"""Closure variants (symbolic/variants.py): each against an independent transcription of its source, and limits.

* Every generated closure of every model against the plain-numpy transcription of test_closures.py, with the
  variant's pieces swapped in: Torquato's (1995) g0 (and its G' by hand), L = 1 for kinetic theory, and the
  Johnson & Jackson (1987) wall transcribed in the arrangement of MFiX (model/bc_theta.f, calc_grbdry.f).
  Tolerance 1e-12, as in test_closures.py.
* The variants' region and wall kernels against the same transcriptions and their Jacobians against finite
  differences (kt and johnson-jackson take code paths of the generator that ekt does not).
* Limits: torquato's g0 is ekt's below nu = 0.4 and both diverge like 1/(nu_c - nu); kt is ekt wherever
  f0 |u'| / w <= 1 (and differs where it is > 1); the Johnson & Jackson wall shear vanishes with phi'.
"""

from __future__ import annotations

import contextlib
import math
from unittest import mock

import numpy as np
import pytest
import test_closures as paper
import test_derivatives as deriv
from hypothesis import given

from ektdae import Params
from ektdae import _generated as generated
from ektdae.model.walls import slip_velocity, wall_quantities, wall_residuals

RTOL = paper.RTOL
MODELS = sorted(generated.MODELS)
RICHMAN_ONLY = {"slip_function", "wall_group"}
JJ_CLOSURES = {"jj_friction", "jj_wall_shear_stress", "jj_wall_dissipation"}
NU_F = 0.49

# --- the sources, transcribed ------------------------------------------------------------------------------


def torquato_g0(nu, nu_c):
    """Torquato (1995): Carnahan-Starling below the freezing point 0.49, g_CS(0.49)(nu_c - 0.49)/(nu_c - nu) above."""
    if nu < NU_F:
        return paper.paper_g0_cs(nu)
    return paper.paper_g0_cs(NU_F) * (nu_c - NU_F) / (nu_c - nu)


def torquato_dG_dnu(nu, nu_c):
    """d(nu g0)/dnu of Torquato's g0, by hand: g_CS + nu g_CS' below 0.49, A nu_c / (nu_c - nu)^2 above."""
    if nu < NU_F:
        return paper.paper_g0_cs(nu) + nu * (5.0 - 2.0 * nu) / (2.0 * (1.0 - nu) ** 4)
    A = paper.paper_g0_cs(NU_F) * (nu_c - NU_F)
    return A * nu_c / (nu_c - nu) ** 2


def kinetic_L(nu, w, du, e_n, eps, nu_c):
    """Classical kinetic theory: no correlation length, L = 1."""
    return 1.0


def mfix_jj_friction(nu, w, nu_c, phi):
    """MFiX calc_grbdry.f: F_2 = PHIP sqrt(3 Theta) pi ROs EPs g0 / (6 (1 - ep_star)), with 1 - ep_star = nu_c."""
    return phi * math.sqrt(3.0 * w**2) * math.pi * nu * paper.paper_g0(nu, nu_c) / (6.0 * nu_c)


def mfix_jj_dissipation(nu, w, nu_c, e_w):
    """MFiX bc_theta.f: Hw Theta, Hw = pi sqrt(3) / (4 (1 - ep_star)) (1 - e_w^2) ROs EPs g0 sqrt(Theta)."""
    Hw = math.pi * math.sqrt(3.0) / (4.0 * nu_c) * (1.0 - e_w * e_w) * nu * paper.paper_g0(nu, nu_c) * math.sqrt(w**2)
    return Hw * w**2


@contextlib.contextmanager
def transcription_of(model):
    """test_closures' transcription and generated module, with the model's pieces swapped in."""
    patches = {"k": Params(model=model).kernels.closures}
    if "torquato" in model:
        patches.update(paper_g0=torquato_g0, paper_dG_dnu=torquato_dG_dnu)
    if "kt" in model.split("+"):
        patches.update(paper_L=kinetic_L)
    with mock.patch.multiple(paper, **patches):
        yield


def parts(model):
    return set(model.split("+"))


# --- closures ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("model", MODELS)
def test_every_closure_of_every_model_is_checked(model):
    names = set(Params(model=model).kernels.closures.__all__)
    expected = set(paper.CASES) - RICHMAN_ONLY | JJ_CLOSURES if "johnson-jackson" in parts(model) else set(paper.CASES)
    assert names == expected


@pytest.mark.parametrize("model", MODELS)
@paper.SETTINGS
@given(P=paper.points())
def test_closures_match_their_sources(model, P):
    names = Params(model=model).kernels.closures.__all__
    with transcription_of(model):
        for name in sorted(set(paper.CASES) & set(names)):
            generated_value, reference, scale = paper.CASES[name]
            atol = RTOL * scale(P) if scale is not None else 0.0
            paper.close(generated_value(P), reference(P), atol=atol)


@pytest.mark.parametrize("model", [m for m in MODELS if "johnson-jackson" in parts(m)])
@paper.SETTINGS
@given(P=paper.points(), phi=paper._uniform(1e-6, 1.0), e_w=paper._uniform(0.0, 1.0))
def test_johnson_jackson_closures_match_mfix(model, P, phi, e_w):
    k = Params(model=model).kernels.closures
    u = abs(P.du)
    with transcription_of(model):
        F = mfix_jj_friction(P.nu, P.w, P.nu_c, phi)
        paper.close(k.jj_friction(P.nu, P.w, P.nu_c, phi), F)
        paper.close(k.jj_wall_shear_stress(P.nu, P.w, u, P.nu_c, phi), F * u)
        paper.close(k.jj_wall_dissipation(P.nu, P.w, P.nu_c, e_w), mfix_jj_dissipation(P.nu, P.w, P.nu_c, e_w))


# --- limits that tie the variants together ---------------------------------------------------------------

EKT = Params().kernels
TORQUATO = Params(model="torquato").kernels


@pytest.mark.parametrize("nu_c", [0.56, 0.6, 0.63])
def test_torquato_g0_equals_ekt_below_0_4(nu_c):
    nu = np.linspace(1e-3, 0.4 - 1e-9, 400)
    np.testing.assert_allclose(TORQUATO.closures.g0(nu, nu_c), EKT.closures.g0(nu, nu_c), rtol=1e-15, atol=0)
    np.testing.assert_allclose(TORQUATO.closures.G(nu, nu_c), EKT.closures.G(nu, nu_c), rtol=1e-15, atol=0)
    np.testing.assert_allclose(TORQUATO.closures.dG_dnu(nu, nu_c), EKT.closures.dG_dnu(nu, nu_c), rtol=1e-15)
    # above 0.4 they are different functions
    assert abs(float(TORQUATO.closures.g0(0.55, nu_c)) / float(EKT.closures.g0(0.55, nu_c)) - 1.0) > 1e-3


@pytest.mark.parametrize("nu_c", [0.56, 0.6, 0.63])
def test_both_g0_diverge_like_one_over_nu_c_minus_nu(nu_c):
    """(nu_c - nu) g0 tends to 2 for (2.6) and to g_CS(0.49)(nu_c - 0.49) for Torquato's.

    (2.6) approaches its limit like 2 a^2 = 2 - 4 gap / (nu_c - 0.4) + ..., Torquato's is exactly A / gap; both
    up to the rounding of nu_c - nu (a relative 1e-16 / gap).
    """
    limits = {"ekt": 2.0, "torquato": paper.paper_g0_cs(NU_F) * (nu_c - NU_F)}
    for model, limit in limits.items():
        g0 = Params(model=model).kernels.closures.g0
        for gap in (1e-3, 1e-5, 1e-7):
            scaled = gap * float(g0(nu_c - gap, nu_c))
            assert scaled == pytest.approx(limit, rel=5 * gap / (nu_c - 0.4) + 1e-15 / gap)


def kt_of(model):
    """The model with classical kinetic theory's L = 1 added."""
    return "kt" if model == "ekt" else "kt+" + model


@pytest.mark.parametrize("base", ["ekt", "torquato"])
@paper.SETTINGS
@given(P=paper.points())
def test_kt_equals_ekt_where_the_correlation_length_is_one(base, P):
    """kt sets L = 1; where (2.9) gives L = max(1, f0 |u'| / w) = 1 anyway, every closure agrees exactly."""
    a, b = Params(model=base).kernels.closures, Params(model=kt_of(base)).kernels.closures
    ell = float(a.f0(P.nu, P.e_n, P.eps, P.nu_c)) * abs(P.du) / P.w
    args = (P.nu, P.w, P.du, P.e_n, P.eps, P.nu_c, P.k_n)
    if ell <= 1.0:
        gamma_ekt = float(a.dissipation_collisional(*args))
        assert float(b.dissipation_collisional(*args)) == pytest.approx(gamma_ekt, rel=1e-15)
    else:  # and the two differ by the factor L = ell where it is not
        ratio = float(b.dissipation_collisional(*args)) / float(a.dissipation_collisional(*args))
        assert ratio == pytest.approx(ell, rel=1e-12)


@pytest.mark.parametrize("name, y, lnP, params, upper", deriv.COLL_STATES, ids=[c[0] for c in deriv.COLL_STATES])
def test_kt_region_kernels_equal_ekt_where_L_is_one(name, y, lnP, params, upper):
    ekt, kt = EKT.collisional, Params(model="kt").kernels.collisional
    args = (*y, lnP, *params)
    F_ekt, F_kt = np.array(ekt.rhs(*args)), np.array(kt.rhs(*args))
    if not upper:
        np.testing.assert_allclose(F_kt, F_ekt, rtol=1e-14, atol=0)
        np.testing.assert_allclose(np.array(kt.jac(*args)), np.array(ekt.jac(*args)), rtol=1e-12, atol=1e-300)
    ex_ekt = dict(zip(ekt.EXTRAS, ekt.extras(*args), strict=True))
    ex_kt = dict(zip(kt.EXTRAS, kt.extras(*args), strict=True))
    assert ex_kt["L"] == 1.0
    if upper:  # z' = (s u' - gamma)/T - 2 z w'/w: kt's dissipation gamma is L times ekt's where L > 1
        e_n, eps, k_n, nu_c = params
        T = ex_ekt["w"] ** 2
        state = (ex_ekt["nu"], ex_ekt["w"], ex_ekt["du"])
        gamma_ekt = float(EKT.closures.dissipation_collisional(*state, e_n, eps, nu_c, k_n))
        expected = -gamma_ekt * (ex_ekt["L"] - 1.0) / T
        assert abs((F_kt[3] - F_ekt[3]) - expected) <= 1e-9 * abs(expected) + 1e-14 * abs(F_ekt[3])


@pytest.mark.parametrize("name, y, params, theta, upper", deriv.WALL_STATES, ids=[c[0] for c in deriv.WALL_STATES])
def test_kt_wall_equals_ekt_where_L_b_is_one(name, y, params, theta, upper):
    ekt, kt = EKT.wall, Params(model="kt").kernels.wall
    r_ekt, r_kt = np.array(ekt.residuals(*y, *params, theta)), np.array(kt.residuals(*y, *params, theta))
    if not upper:
        np.testing.assert_allclose(r_kt, r_ekt, rtol=1e-13, atol=1e-15)
    else:
        assert r_kt[1] != pytest.approx(r_ekt[1], rel=1e-6)  # D (4.4) divides by L_b


@pytest.mark.parametrize("model", [m for m in MODELS if "johnson-jackson" in parts(m)])
def test_johnson_jackson_wall_shear_vanishes_with_specularity(model):
    k = Params(model=model).kernels.closures
    nu, w, u, nu_c = 0.45, 0.7, 3.0, 0.6
    tau = [float(k.jj_wall_shear_stress(nu, w, u, nu_c, phi)) for phi in (1e-2, 1e-6, 1e-10)]
    assert tau[0] > 0.0
    assert tau[1] == pytest.approx(tau[0] * 1e-4, rel=1e-12) and tau[2] == pytest.approx(tau[0] * 1e-8, rel=1e-12)
    assert float(k.jj_wall_shear_stress(nu, w, u, nu_c, 0.0)) == 0.0


# --- region and wall kernels of the variants --------------------------------------------------------------


SOME_COLL_STATES = deriv.COLL_STATES[::3]


@pytest.mark.parametrize("model", ["torquato", "kt", "kt+torquato"])
@pytest.mark.parametrize("name, y, lnP, params, upper", SOME_COLL_STATES, ids=[c[0] for c in SOME_COLL_STATES])
def test_variant_collisional_kernels(model, name, y, lnP, params, upper):
    """rhs against (3.9)-(3.17) with the variant's closures transcribed, and Jacobian against differences."""
    kern = Params(model=model).kernels.collisional
    x, s, u, z, lw, _ = y
    e_n, eps, k_n, nu_c = params
    nu, w = nu_c - math.exp(x), math.exp(lw)
    with transcription_of(model):
        ref = deriv.paper_collisional(nu, w, s, z * w**2, *params)
        if "kt" in parts(model):  # (3.15) with L = 1; paper_collisional takes the max of (2.9)
            f3, chi = paper.paper_f3(nu, eps, nu_c), ref["chi"]
            ref["dq"] = s * ref["du"] - f3 * w**3 / chi
    if abs(ref["ratio"]) < 1e-2 or abs(ref["ell"] - 1.0) < 1e-3:
        pytest.skip("next to the singular line or the switch of L for this variant's g0")
    F = kern.rhs(*y, lnP, *params)
    assert F[0] == pytest.approx(-ref["dnu"] / (nu_c - nu), rel=deriv.EQ_RTOL)  # (3.11) in x
    assert F[2] == pytest.approx(ref["du"], rel=deriv.EQ_RTOL)  # (3.14)
    t1, t2 = ref["dq"] / w**2, 2 * z * ref["dw"] / w
    assert abs(F[3] - (t1 - t2)) <= deriv.EQ_RTOL * (abs(t1) + abs(t2))  # (3.15)-(3.16) in z
    J = np.asarray(kern.jac(*y, lnP, *params), dtype=float).reshape(6, 6)
    deriv.assert_jacobian_close(J, deriv.fd_jacobian(lambda *yy: kern.rhs(*yy, lnP, *params), y, 6))


def jj_reference(y, params, phi, e_w):
    """The Johnson & Jackson residuals from the MFiX transcription and the paper's p (2.3), u' (3.14)."""
    x, s, u, z, lw = y
    e_n, eps, k_n, nu_c = params
    nu, w = nu_c - math.exp(x), math.exp(lw)
    F = mfix_jj_friction(nu, w, nu_c, phi)
    D = mfix_jj_dissipation(nu, w, nu_c, e_w)
    p = paper.paper_p(nu, w, e_n, nu_c, k_n)
    slip = u / w - (-s) / (F * w)  # |s_b| = F u_b
    energy = (z * w**2 + F * u**2 - D) / (p * w)  # -q_b = F u_b^2 - D
    return slip, energy, (z * w**2, F * u**2, D), p, F, D


@pytest.mark.parametrize("model", [m for m in MODELS if "johnson-jackson" in parts(m)])
@pytest.mark.parametrize("name, y, params, theta, upper", deriv.WALL_STATES, ids=[c[0] for c in deriv.WALL_STATES])
def test_johnson_jackson_wall_kernels(model, name, y, params, theta, upper):
    prm = Params(model=model)
    kern = prm.kernels.wall
    phi, e_w = 0.3, 0.85
    with transcription_of(model):
        slip_ref, energy_ref, terms, p, F, D = jj_reference(y, params, phi, e_w)
    slip, energy = kern.residuals(*y, *params, phi, e_w)
    u, w = y[2], math.exp(y[4])
    assert abs(slip - slip_ref) <= deriv.EQ_RTOL * (abs(u / w) + abs(slip_ref - u / w))
    assert abs(energy - energy_ref) <= deriv.EQ_RTOL * sum(abs(t) for t in terms) / (p * w)
    ex = dict(zip(kern.EXTRAS, kern.extras(*y, *params, phi, e_w), strict=True))
    assert ex["friction"] == pytest.approx(F, rel=deriv.EQ_RTOL) and ex["D"] == pytest.approx(D, rel=deriv.EQ_RTOL)
    J = np.asarray(kern.jac(*y, *params, phi, e_w), dtype=float).reshape(2, 5)
    deriv.assert_jacobian_close(J, deriv.fd_jacobian(lambda *yy: kern.residuals(*yy, *params, phi, e_w), y, 2))


@pytest.mark.parametrize("model", ["kt", "kt+torquato"])
@pytest.mark.parametrize("name, y, params, theta, upper", deriv.WALL_STATES, ids=[c[0] for c in deriv.WALL_STATES])
def test_kt_wall_jacobian(model, name, y, params, theta, upper):
    kern = Params(model=model).kernels.wall
    J = np.asarray(kern.jac(*y, *params, theta), dtype=float).reshape(2, 5)
    deriv.assert_jacobian_close(J, deriv.fd_jacobian(lambda *yy: kern.residuals(*yy, *params, theta), y, 2))


# --- ektdae.model.walls picks the model's wall --------------------------------------------------------------------


@pytest.mark.parametrize("model", MODELS)
def test_walls_use_the_models_kernels_and_slip_velocity_zeroes_its_slip(model):
    prm = Params(model=model, e_n=0.7, mu=0.5, k_n=1.2e6)
    nu, w, s, z = 0.45, 0.8, -3.0, 0.2
    Y = np.array([math.log(prm.nu_c - nu), s, 0.0, z, math.log(w), 5.0])
    Y[2] = slip_velocity(Y, prm)
    assert Y[2] > 0.0
    slip, energy = wall_residuals(Y, prm)
    assert abs(slip) < 1e-12
    assert (slip, energy) == prm.kernels.wall.residuals(*Y[:5], *prm.wall_args)
    assert set(wall_quantities(Y, prm)) == set(prm.kernels.wall.EXTRAS) >= {"D", "du"}
    if "johnson-jackson" in parts(model):  # the slip condition is |s_b| = F u_b
        assert wall_quantities(Y, prm)["friction"] * Y[2] == pytest.approx(-s, rel=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_every_model_has_the_same_region_layout(model):
    """The integrator indexes states and extras by position (e.g. singular_ratio for an event): the same in all."""
    k = Params(model=model).kernels
    for region in ("collisional", "bed"):
        mine, ekt = getattr(k, region), getattr(EKT, region)
        assert (mine.STATES, mine.ALGEBRAIC_INDEX, mine.EXTRAS) == (ekt.STATES, ekt.ALGEBRAIC_INDEX, ekt.EXTRAS)
        for name in ("rhs", "jac", "jac_p", "extras"):
            assert callable(getattr(mine, name))
    assert callable(k.collisional.w_of_pressure) and callable(k.bed.nu_of_pressure)
    assert {"D", "du"} <= set(k.wall.EXTRAS)


@pytest.mark.parametrize("model", MODELS)
def test_the_bed_is_the_papers_in_every_model(model):
    """No variant touches (2.12)-(2.16): every model's bed kernels are ekt's module, generated from no slot."""
    assert Params(model=model).kernels.bed is EKT.bed
    assert EKT.bed.CLOSURES == {} and EKT.bed.USED_BY == tuple(generated.MODELS)


@pytest.mark.parametrize("model", [m for m in MODELS if "johnson-jackson" not in parts(m)])
def test_johnson_jackson_changes_only_the_wall(model):
    """The Johnson & Jackson wall leaves the region equations alone: with it the model keeps its collisional
    and bed kernels (one module each) and gets another wall and another closures table."""
    mine = Params(model=model).kernels
    jj = Params(model=f"{model}+johnson-jackson" if model != "ekt" else "johnson-jackson").kernels
    assert jj.collisional is mine.collisional and jj.bed is mine.bed
    assert "wall" not in mine.collisional.CLOSURES
    assert jj.wall is not mine.wall and jj.closures is not mine.closures
    assert (mine.wall.CLOSURES["wall"], jj.wall.CLOSURES["wall"]) == ("ekt", "johnson-jackson")


def test_the_generated_state_names_are_those_of_state_State():
    """The generated STATES of every region module and the package's State enum are one layout: each name
    is the State member at its index (x and nu both at V), six of them, the algebraic one where REGIONS
    says."""
    import importlib

    from ektdae import _generated
    from ektdae.model.regions import REGIONS
    from ektdae.model.state import N_STATE, State

    names = {(kind, entry["modules"][kind]) for entry in _generated.MODELS.values() for kind in REGIONS}
    assert len(names) == 5  # 4 collisional modules and the bed's (docs/architecture.md)
    for kind, name in sorted(names):
        mod = importlib.import_module(f"ektdae._generated.{name}")
        assert len(mod.STATES) == N_STATE
        assert [State[s.upper()] for s in mod.STATES] == list(range(N_STATE)), name
        assert mod.ALGEBRAIC_INDEX == REGIONS[kind].algebraic
        assert mod.STATES[mod.ALGEBRAIC_INDEX] == ("lw" if kind == "collisional" else "nu")
