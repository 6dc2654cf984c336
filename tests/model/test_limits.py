"""Limits of the closures and values derived independently (ERRATA 2, 3, 5; Garzo & Dufty 1999 coefficients)."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from ektdae._generated import closures as k

DEFAULT = dict(e_n=0.85, mu=0.15, k_n=3e6)
NU_C = float(k.critical_volume_fraction(DEFAULT["mu"]))


# --- g0 at the switch nu = 0.4 ---------------------------------------------------------------------------


@pytest.mark.parametrize("nu_c", [0.55, 0.6, 0.63])
def test_g0_and_its_derivative_are_continuous_at_0_4(nu_c):
    cs = (2 - 0.4) / (2 * (1 - 0.4) ** 3)
    assert float(k.g0(0.4, nu_c)) == pytest.approx(cs, rel=1e-15)  # (2.6) reduces to (2.5) at 0.4
    for h in (1e-4, 1e-6, 1e-8):
        left, right = float(k.g0(0.4 - h, nu_c)), float(k.g0(0.4 + h, nu_c))
        assert abs(right - left) <= 10 * h * cs  # a jump would not shrink with h
        dl, dr = float(k.dG_dnu(0.4 - h, nu_c)), float(k.dG_dnu(0.4 + h, nu_c))
        assert abs(dr - dl) <= 100 * h * abs(dl)  # dG/dnu is continuous too (the weight a^2 has a' = 0 at 0.4)
    # the one-sided derivatives of G agree at the switch
    h = 1e-7
    G0 = float(k.G(0.4, nu_c))
    d_left = (G0 - float(k.G(0.4 - h, nu_c))) / h
    d_right = (float(k.G(0.4 + h, nu_c)) - G0) / h
    assert d_right == pytest.approx(d_left, rel=1e-5)


def test_g0_is_singular_at_nu_c():
    nu_c = 0.6
    vals = [float(k.g0(nu_c - d, nu_c)) for d in (1e-2, 1e-4, 1e-6)]
    assert vals[0] < vals[1] < vals[2]
    assert vals[2] * 1e-6 == pytest.approx(2.0, rel=1e-4)  # g0 ~ 2 / (nu_c - nu)


# --- nu -> nu_c: the collisional pressure tends to the first term of (2.12) (ERRATA 5) -----------------------


@pytest.mark.parametrize("w", [1e-3, 0.02, 0.5])
@pytest.mark.parametrize("e_n, k_n, nu_c", [(0.85, 3e6, NU_C), (0.7, 1.2e6, 0.5929), (0.95, 1e10, 0.62)])
def test_collisional_pressure_tends_to_bed_rate_term(w, e_n, k_n, nu_c):
    """p (2.3) / [(5/6)(1 + e_n) nu k_n^(1/2) w] = (1 + 1/(2 G (1 + e_n))) a / (1 + a), a = (12/5) G w / k_n^(1/2):
    the gap closes like nu_c - nu once a >> 1."""
    deltas = [1e-2, 1e-4, 1e-6, 1e-8, 1e-10]
    rel, a = [], []
    for d in deltas:
        nu = nu_c - d
        limit = 5 / 6 * (1 + e_n) * nu * math.sqrt(k_n) * w
        rel.append(abs(float(k.pressure_collisional(nu, w, e_n, nu_c, k_n)) / limit - 1))
        a.append(float(k.contact_factor(nu, w, nu_c, k_n)) - 1)
    assert all(b < a_ for a_, b in zip(rel, rel[1:], strict=False)), rel
    for i in range(1, len(deltas)):
        if a[i - 1] > 100:  # both points deep in the limit: linear convergence in nu_c - nu
            assert rel[i] / rel[i - 1] < 0.02, (rel, a)
    assert rel[-1] < 2 / a[-1]


@pytest.mark.parametrize("w", [1e-3, 0.02])
def test_pressure_jump_across_the_interface_vanishes_with_eps_i(w):
    """ERRATA 5: p_coll(nu_c - eps_i, w) / p_bed(nu_c, w) -> 1 as eps_i -> 0 (same w on both sides)."""
    e_n, k_n, nu_c = DEFAULT["e_n"], DEFAULT["k_n"], NU_C
    p_bed = float(k.pressure_bed(nu_c, w, e_n, nu_c, k_n))
    eps_i = (1e-3, 1e-5, 1e-7, 1e-9)
    jumps = [abs(float(k.pressure_collisional(nu_c - e, w, e_n, nu_c, k_n)) / p_bed - 1) for e in eps_i]
    assert all(b < a for a, b in zip(jumps, jumps[1:], strict=False)), jumps
    assert jumps[-1] < 1e-2


@pytest.mark.parametrize("nu", [0.2, 0.45, 0.58])
@pytest.mark.parametrize("w", [0.05, 1.0])
def test_soft_sphere_pressure_tends_to_rigid_value(nu, w):
    """As k_n -> infinity chi -> 1 and p (2.3) -> f1 T, the rigid-sphere pressure; the gap is O(k_n^-1/2)."""
    e_n, nu_c = 0.85, 0.6
    rigid = float(k.f1(nu, e_n, nu_c)) * w**2
    gaps = []
    for k_n in (1e4, 1e8, 1e12, 1e16):
        chi = float(k.contact_factor(nu, w, nu_c, k_n))
        assert chi > 1
        assert float(k.pressure_collisional(nu, w, e_n, nu_c, k_n)) * chi == pytest.approx(rigid, rel=1e-13)
        gaps.append(abs(float(k.pressure_collisional(nu, w, e_n, nu_c, k_n)) / rigid - 1))
    assert all(b < a for a, b in zip(gaps, gaps[1:], strict=False))
    G = float(k.G(nu, nu_c))
    a = 12 / 5 * G * w / 1e8  # at k_n = 1e16
    assert gaps[-1] == pytest.approx(a / (1 + a), rel=1e-6)
    assert gaps[-1] < 1e-5


def test_J_and_M_tend_to_their_infinite_G_limits():
    for e_n in (0.6, 0.85, 0.99):
        nu_c = 0.6
        vals = [(float(k.J(nu_c - d, e_n, nu_c)), float(k.M(nu_c - d, e_n, nu_c))) for d in (1e-3, 1e-6, 1e-9)]
        assert vals[-1][0] == pytest.approx(float(k.J_inf(e_n)), rel=1e-7)
        assert vals[-1][1] == pytest.approx(float(k.M_inf(e_n)), rel=1e-7)


# --- values derived here -------------------------------------------------------------------------------------


def _table_1_f2_f4(nu: float, e_n: float) -> tuple[float, float]:
    """f2 and f4 of the paper's table 1 at 30 digits (mpmath), with g0 (2.5) below nu = 0.4: G = nu g0,
    J and M as printed there (Garzo & Dufty's coefficients with the paper's extension)."""
    mpmath.mp.dps = 30
    nu, e = mpmath.mpf(nu), mpmath.mpf(e_n)
    G = nu * (2 - nu) / (2 * (1 - nu) ** 3)
    J = (1 + e) / 2 + mpmath.pi / 32 * (5 + 2 * (1 + e) * (3 * e - 1) * G) * (5 + 4 * (1 + e) * G) / (
        (24 - 6 * (1 - e) ** 2 - 5 * (1 - e**2)) * G**2
    )
    M = (1 + e) / 2 + 9 * mpmath.pi / (144 * (1 + e) * G**2) * (5 + 3 * G * (2 * e - 1) * (1 + e) ** 2) * (
        5 + 6 * G * (1 + e)
    ) / (16 - 7 * (1 - e))
    return float(8 * J / (5 * mpmath.sqrt(mpmath.pi)) * nu * G), float(4 * M * nu * G / mpmath.sqrt(mpmath.pi))


def test_garzo_dufty_values_at_nu_0_3():
    """f2 = 8 J nu G / (5 sqrt(pi)) and f4 = 4 M nu G / sqrt(pi) at nu = 0.3, e_n = 0.7: 0.304937 and 1.149407
    (the figures this test pinned as "published" without a source), derived here at 30 digits from table 1."""
    f2, f4 = _table_1_f2_f4(0.3, 0.7)
    assert (round(f2, 6), round(f4, 6)) == (0.304937, 1.149407)
    assert float(k.f2(0.3, 0.7, 0.6)) == pytest.approx(f2, rel=1e-13)
    assert float(k.f4(0.3, 0.7, 0.6)) == pytest.approx(f4, rel=1e-13)
    # below nu = 0.4, g0 is Carnahan-Starling and does not depend on nu_c
    assert float(k.f2(0.3, 0.7, 0.55)) == float(k.f2(0.3, 0.7, 0.63))


@pytest.mark.parametrize("mu, nu_c", [(0.5, 0.5929), (0.32, 0.6003), (0.1105, 0.6211)])
def test_critical_volume_fraction_as_quoted(mu, nu_c):
    """ERRATA 3: the coefficient (0.636 - 0.58) as printed reproduces the paper's values."""
    assert float(k.critical_volume_fraction(mu)) == pytest.approx(nu_c, abs=1e-4)


def test_chain_length_at_mu_0_5():
    """ERRATA 2: L_c = 1 + 26 (1 - eps)(nu_c - 0.49) / (15 (0.64 - nu_c)) = 2.77 at mu = 0.5, e_n = 0.7."""
    mu, e_n = 0.5, 0.7
    eps = float(k.effective_restitution(e_n, mu))
    nu_c = float(k.critical_volume_fraction(mu))
    assert round(float(k.chain_length(e_n, eps, nu_c)), 2) == 2.77
    # the same bracket as f0 (2.11) evaluated at nu_c
    assert float(k.chain_length(e_n, eps, nu_c)) == pytest.approx(float(k.f0_base(nu_c, eps)), rel=1e-15)


def test_wall_group_at_pi_over_5():
    """ERRATA 1: 2(1 - cos theta) / sin^2 theta = 1.1056 at theta = pi/5 (= 2 / (1 + cos theta))."""
    assert float(k.wall_group(math.pi / 5)) == pytest.approx(1.1056, abs=1e-4)
    th = np.linspace(0.1, 1.5, 15)
    np.testing.assert_allclose(k.wall_group(th), 2 / (1 + np.cos(th)), rtol=1e-12)
