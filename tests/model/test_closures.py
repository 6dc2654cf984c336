"""Every generated closure against an independent plain-numpy transcription of the paper.

The functions prefixed ``paper_`` below are typed from the paper (Islam, Jenkins & Das 2022, J. Fluid Mech.,
section 2, table 1 and eq. 4.2/4.4) with the decisions listed in docs/model.md ("Errata decisions"); they do
not use symbolic/. Other test modules import them (``import test_closures as paper``).

Tolerance: rtol = 1e-12. Where a closure is a difference of terms that can vanish (the brace of N, hence
f5, and dp/dnu of 3.13) the absolute part of the tolerance is 1e-12 times the sum of the magnitudes of the
terms; it is zero everywhere else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ektdae._generated import bed as bed_kernels
from ektdae._generated import closures as k
from ektdae.model.state import State

RTOL = 1e-12
SQPI = math.sqrt(math.pi)

# --- the paper, transcribed -----------------------------------------------------------------------------


def paper_eps(e_n, mu):
    """(2.10)."""
    return e_n - 1.5 * mu * np.exp(-3.0 * mu)


def paper_nu_c(mu):
    """Section 5, coefficient (0.636 - 0.58) as printed (ERRATA 3)."""
    return 0.587 + (0.636 - 0.58) * np.exp(-4.5 * mu)


def paper_g0_cs(nu):
    """(2.5)."""
    return (2.0 - nu) / (2.0 * (1.0 - nu) ** 3)


def paper_g0(nu, nu_c):
    """(2.5) for nu < 0.4, (2.6) for 0.4 <= nu < nu_c."""
    a = ((nu - 0.4) / (nu_c - 0.4)) ** 2
    dense = (1.0 - a) * paper_g0_cs(nu) + a * 2.0 / (nu_c - nu)
    return paper_g0_cs(nu) if nu < 0.4 else dense


def paper_G(nu, nu_c):
    return nu * paper_g0(nu, nu_c)


def paper_dG_dnu(nu, nu_c):
    """d(nu g0)/dnu, differentiated by hand."""
    cs = paper_g0_cs(nu)
    dcs = (5.0 - 2.0 * nu) / (2.0 * (1.0 - nu) ** 4)
    if nu < 0.4:
        dg = dcs
    else:
        a = ((nu - 0.4) / (nu_c - 0.4)) ** 2
        da = 2.0 * (nu - 0.4) / (nu_c - 0.4) ** 2
        dg = (1.0 - a) * dcs - da * cs + da * 2.0 / (nu_c - nu) + a * 2.0 / (nu_c - nu) ** 2
    return paper_g0(nu, nu_c) + nu * dg


def paper_chi(nu, w, nu_c, k_n):
    """The soft-sphere factor 1 + (12/5) G T^(1/2) / k_n^(1/2) of (2.3)-(2.8)."""
    return 1.0 + 12.0 / 5.0 * paper_G(nu, nu_c) * w / math.sqrt(k_n)


def paper_J(nu, e_n, nu_c):
    G = paper_G(nu, nu_c)
    num = (5.0 + 2.0 * (1.0 + e_n) * (3.0 * e_n - 1.0) * G) * (5.0 + 4.0 * (1.0 + e_n) * G)
    den = (24.0 - 6.0 * (1.0 - e_n) ** 2 - 5.0 * (1.0 - e_n**2)) * G**2
    return (1.0 + e_n) / 2.0 + math.pi / 32.0 * num / den


def paper_J_inf(e_n):
    den = 24.0 - 6.0 * (1.0 - e_n) ** 2 - 5.0 * (1.0 - e_n**2)
    return (1.0 + e_n) / 2.0 + math.pi / 4.0 * (1.0 + e_n) ** 2 * (3.0 * e_n - 1.0) / den


def paper_M(nu, e_n, nu_c):
    G = paper_G(nu, nu_c)
    num = (5.0 + 3.0 * G * (2.0 * e_n - 1.0) * (1.0 + e_n) ** 2) * (5.0 + 6.0 * G * (1.0 + e_n))
    return (1.0 + e_n) / 2.0 + 9.0 * math.pi / (144.0 * (1.0 + e_n) * G**2) * num / (16.0 - 7.0 * (1.0 - e_n))


def paper_M_inf(e_n):
    return (1.0 + e_n) / 2.0 + 9.0 * math.pi / (8.0 * (1.0 + e_n)) * (2.0 * e_n - 1.0) * (1.0 + e_n) ** 3 / (
        16.0 - 7.0 * (1.0 - e_n)
    )


def paper_N_and_scale(nu, e_n, nu_c):
    """N of table 1, and the magnitude scale of its two cancelling terms (for the tolerance)."""
    G = paper_G(nu, nu_c)
    dG = paper_dG_dnu(nu, nu_c)
    pre = (
        96.0 * nu * (1.0 - e_n) / (25.0 * G * (1.0 + e_n)) * (5.0 + 6.0 * G * (1.0 + e_n)) / (16.0 + 3.0 * (1.0 - e_n))
    )
    t1 = 20.0 * (5.0 + 3.0 * G * (2.0 * e_n - 1.0) * (1.0 + e_n) ** 2) / (48.0 - 21.0 * (1.0 - e_n)) * nu / G * dG
    t2 = (e_n + e_n**2) * (G + nu * dG)
    return pre * (t1 - t2), abs(pre) * (abs(t1) + abs(t2))


def paper_N(nu, e_n, nu_c):
    return paper_N_and_scale(nu, e_n, nu_c)[0]


def paper_f1(nu, e_n, nu_c):
    return nu * (1.0 + 2.0 * paper_G(nu, nu_c) * (1.0 + e_n))


def paper_f2(nu, e_n, nu_c):
    return 8.0 * paper_J(nu, e_n, nu_c) / (5.0 * SQPI) * nu * paper_G(nu, nu_c)


def paper_f3(nu, eps, nu_c):
    return 12.0 / SQPI * (1.0 - eps**2) * nu * paper_G(nu, nu_c)


def paper_f4(nu, e_n, nu_c):
    return 4.0 * paper_M(nu, e_n, nu_c) * nu * paper_G(nu, nu_c) / SQPI


def paper_f5(nu, e_n, nu_c):
    return 25.0 * SQPI * paper_N(nu, e_n, nu_c) / (128.0 * nu)


def paper_f5_scale(nu, e_n, nu_c):
    return 25.0 * SQPI * paper_N_and_scale(nu, e_n, nu_c)[1] / (128.0 * nu)


def paper_f0_base(nu, eps):
    """The bracket of (2.11)."""
    return 1.0 + 26.0 * (1.0 - eps) * (nu - 0.49) / (15.0 * (0.64 - nu))


def paper_f0(nu, e_n, eps, nu_c):
    """(2.11)."""
    return math.sqrt(2.0 * paper_J(nu, e_n, nu_c) / (15.0 * (1.0 - eps**2))) * paper_f0_base(nu, eps) ** 1.5


def paper_L(nu, w, du, e_n, eps, nu_c):
    """(2.9): L = max(1, f0 |u'| / T^(1/2))."""
    return max(1.0, paper_f0(nu, e_n, eps, nu_c) * abs(du) / w)


def paper_L_c(eps, nu_c):
    """(2.16) with the parentheses of ERRATA 2."""
    return 1.0 + 26.0 * (1.0 - eps) * (nu_c - 0.49) / (15.0 * (0.64 - nu_c))


def paper_p(nu, w, e_n, nu_c, k_n):
    """(2.3)."""
    return paper_f1(nu, e_n, nu_c) * w**2 / paper_chi(nu, w, nu_c, k_n)


def paper_s(nu, w, du, e_n, nu_c, k_n):
    """(2.4)."""
    return paper_f2(nu, e_n, nu_c) * w * du / paper_chi(nu, w, nu_c, k_n)


def paper_gamma(nu, w, du, e_n, eps, nu_c, k_n):
    """(2.7)."""
    L = paper_L(nu, w, du, e_n, eps, nu_c)
    return paper_f3(nu, eps, nu_c) / L * w**3 / paper_chi(nu, w, nu_c, k_n)


def paper_p_bed(nu, w, e_n, nu_c, k_n):
    """(2.12)."""
    return 5.0 / 6.0 * (1.0 + e_n) * nu * math.sqrt(k_n) * w + 0.0006 * (nu - nu_c) * k_n


def paper_s_bed(p, w, du, e_n):
    """(2.13)."""
    return 4.0 * paper_J_inf(e_n) / (5.0 * SQPI * (1.0 + e_n)) * du / w * p


def paper_gamma_bed(nu, w, eps, nu_c, k_n):
    """(2.14)."""
    return 5.0 * (1.0 - eps**2) * nu / (SQPI * paper_L_c(eps, nu_c)) * math.sqrt(k_n) * w**2


def paper_kappa_bed(nu, e_n, k_n):
    """(2.15): q = -kappa T'."""
    return 5.0 * paper_M_inf(e_n) * nu / (3.0 * SQPI) * math.sqrt(k_n)


def paper_wall_group(theta):
    """2(1 - cos theta)/sin^2 theta, in (4.2) (ERRATA 1) and (4.4)."""
    return 2.0 * (1.0 - math.cos(theta)) / math.sin(theta) ** 2


def paper_slip_f(nu, e_n, nu_c, theta):
    """(4.2) with sin^2 phi read as sin^2 theta (ERRATA 1)."""
    Gb = paper_G(nu, nu_c)
    Jb = paper_J(nu, e_n, nu_c)
    B = math.pi * (1.0 + 5.0 / (8.0 * Gb)) / (12.0 * math.sqrt(2.0))
    Fb = (1.0 + e_n) / 2.0 + 1.0 / (4.0 * Gb)
    frac = (2.0**1.5 * Jb - 5.0 * Fb * (1.0 + B) * math.sin(theta) ** 2) / (paper_wall_group(theta) - math.cos(theta))
    return 3.0 / (2.0**2.5 * Jb) * frac + 5.0 * Fb / (2.0**0.5 * Jb)


def paper_D(p, w, L_b, eps, theta):
    """(4.4)."""
    return math.sqrt(2.0 / math.pi) * p * w / L_b * (1.0 - eps) * paper_wall_group(theta)


def paper_dp_dT(nu, w, e_n, nu_c, k_n):
    """(3.12) as printed; returns (value, scale of its terms)."""
    f1 = paper_f1(nu, e_n, nu_c)
    G = paper_G(nu, nu_c)
    chi = paper_chi(nu, w, nu_c, k_n)
    t1 = f1 / chi
    t2 = 0.5 * f1 * 12.0 / 5.0 * G * w / math.sqrt(k_n) / chi**2
    return t1 - t2, abs(t1) + abs(t2)


def paper_dp_dnu(nu, w, e_n, nu_c, k_n):
    """(3.13) as printed, with df1/dnu = 1 + 2(1 + e_n)(G + nu dG/dnu); returns (value, scale of its terms)."""
    f1 = paper_f1(nu, e_n, nu_c)
    dG = paper_dG_dnu(nu, nu_c)
    df1 = 1.0 + 2.0 * (1.0 + e_n) * (paper_G(nu, nu_c) + nu * dG)  # f1 = nu + 2 (1 + e_n) nu G
    chi = paper_chi(nu, w, nu_c, k_n)
    t1 = df1 * w**2 / chi
    t2 = f1 * w**2 * 12.0 / 5.0 * dG * w / math.sqrt(k_n) / chi**2
    return t1 - t2, abs(t1) + abs(t2)


# --- random points -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Point:
    nu: float
    nu_c: float
    w: float
    e_n: float
    mu: float
    k_n: float
    theta: float
    du: float
    nu_b: float  # a bed volume fraction, nu_b > nu_c

    @property
    def eps(self) -> float:
        return paper_eps(self.e_n, self.mu)


def _uniform(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, exclude_min=True, exclude_max=True)


@st.composite
def points(draw):
    nu_c = draw(_uniform(0.55, 0.63))
    dense = draw(st.booleans())  # make both sides of nu = 0.4 equally likely
    nu = draw(_uniform(0.4, nu_c - 1e-4) if dense else _uniform(0.01, 0.4))
    log_du = draw(_uniform(-4.0, 2.0))
    sign = draw(st.sampled_from([-1.0, 1.0]))
    return Point(
        nu=nu,
        nu_c=nu_c,
        w=draw(_uniform(1e-4, 3.0)),
        e_n=draw(_uniform(0.5, 1.0)),
        mu=draw(_uniform(0.05, 1.0)),
        k_n=10.0 ** draw(_uniform(4.0, 12.0)),
        theta=draw(_uniform(0.2, 1.4)),
        du=sign * 10.0**log_du,
        nu_b=nu_c + draw(_uniform(0.0, 0.05)),
    )


SETTINGS = settings(max_examples=300, deadline=None)


def close(actual, expected, rtol=RTOL, atol=0.0):
    actual = float(actual)
    assert math.isfinite(actual)
    assert abs(actual - expected) <= atol + rtol * abs(expected), (actual, expected, (actual - expected) / expected)


# name -> (generated call, paper value, absolute-tolerance scale or None)
def paper_dense_flux_coefficient(e_n):
    """b_inf, the brace of N per G^2/C next to nu_c, expanded by hand: 3 (33 e^3 + 44 e^2 - 9 e - 20) / (27 + 21 e)."""
    return 3.0 * (33.0 * e_n**3 + 44.0 * e_n**2 - 9.0 * e_n - 20.0) / (27.0 + 21.0 * e_n)


def paper_singular_line_slope(e_n):
    """A(e_n) as SymPy's limit gives it (sympy.limit of the exact singular ratio of symbolic/regions.py with
    g0 = C / (nu_c - nu) and w = a k_n^(1/2) 5 / (12 G), as nu -> nu_c): a rational function, not the closed form
    of symbolic/closures.py."""
    pi, e = math.pi, e_n
    num = 54 * pi * e**3 - 315 * pi * e**2 + 84 * e**2 - 198 * pi * e - 424 * e - 684 + 171 * pi
    return 2.0 * num / (9.0 * pi * (33 * e**3 - 22 * e**2 - 31 * e + 20))


CASES = {
    "effective_restitution": (lambda P: k.effective_restitution(P.e_n, P.mu), lambda P: paper_eps(P.e_n, P.mu), None),
    "critical_volume_fraction": (lambda P: k.critical_volume_fraction(P.mu), lambda P: paper_nu_c(P.mu), None),
    "g0": (lambda P: k.g0(P.nu, P.nu_c), lambda P: paper_g0(P.nu, P.nu_c), None),
    "G": (lambda P: k.G(P.nu, P.nu_c), lambda P: paper_G(P.nu, P.nu_c), None),
    "dG_dnu": (lambda P: k.dG_dnu(P.nu, P.nu_c), lambda P: paper_dG_dnu(P.nu, P.nu_c), None),
    "contact_factor": (
        lambda P: k.contact_factor(P.nu, P.w, P.nu_c, P.k_n),
        lambda P: paper_chi(P.nu, P.w, P.nu_c, P.k_n),
        None,
    ),
    "f1": (lambda P: k.f1(P.nu, P.e_n, P.nu_c), lambda P: paper_f1(P.nu, P.e_n, P.nu_c), None),
    "f2": (lambda P: k.f2(P.nu, P.e_n, P.nu_c), lambda P: paper_f2(P.nu, P.e_n, P.nu_c), None),
    "f3": (lambda P: k.f3(P.nu, P.eps, P.nu_c), lambda P: paper_f3(P.nu, P.eps, P.nu_c), None),
    "f4": (lambda P: k.f4(P.nu, P.e_n, P.nu_c), lambda P: paper_f4(P.nu, P.e_n, P.nu_c), None),
    "f5": (
        lambda P: k.f5(P.nu, P.e_n, P.nu_c),
        lambda P: paper_f5(P.nu, P.e_n, P.nu_c),
        lambda P: paper_f5_scale(P.nu, P.e_n, P.nu_c),
    ),
    "J": (lambda P: k.J(P.nu, P.e_n, P.nu_c), lambda P: paper_J(P.nu, P.e_n, P.nu_c), None),
    "J_inf": (lambda P: k.J_inf(P.e_n), lambda P: paper_J_inf(P.e_n), None),
    "M": (lambda P: k.M(P.nu, P.e_n, P.nu_c), lambda P: paper_M(P.nu, P.e_n, P.nu_c), None),
    "M_inf": (lambda P: k.M_inf(P.e_n), lambda P: paper_M_inf(P.e_n), None),
    "dense_flux_coefficient": (
        lambda P: k.dense_flux_coefficient(P.e_n),
        lambda P: paper_dense_flux_coefficient(P.e_n),
        # b_inf has a root at e_n ~ 0.6297 (where the limit's floor ends): rounding of the sum of its terms
        lambda P: 3.0 * (33.0 * P.e_n**3 + 44.0 * P.e_n**2 + 9.0 * P.e_n + 20.0) / (27.0 + 21.0 * P.e_n),
    ),
    # 1/A: A has poles at e_n = 1 and at the root of b_inf, where two forms of it round differently; 1/A is smooth
    "singular_line_slope": (
        lambda P: 1.0 / k.singular_line_slope(P.e_n),
        lambda P: 1.0 / paper_singular_line_slope(P.e_n),
        lambda P: 1.0,
    ),
    "N": (
        lambda P: k.N(P.nu, P.e_n, P.nu_c),
        lambda P: paper_N(P.nu, P.e_n, P.nu_c),
        lambda P: paper_N_and_scale(P.nu, P.e_n, P.nu_c)[1],
    ),
    "f0_base": (lambda P: k.f0_base(P.nu, P.eps), lambda P: paper_f0_base(P.nu, P.eps), None),
    "f0": (lambda P: k.f0(P.nu, P.e_n, P.eps, P.nu_c), lambda P: paper_f0(P.nu, P.e_n, P.eps, P.nu_c), None),
    "correlation_length": (
        lambda P: k.correlation_length(P.nu, P.w, P.du, P.e_n, P.eps, P.nu_c),
        lambda P: paper_L(P.nu, P.w, P.du, P.e_n, P.eps, P.nu_c),
        None,
    ),
    "chain_length": (lambda P: k.chain_length(P.e_n, P.eps, P.nu_c), lambda P: paper_L_c(P.eps, P.nu_c), None),
    "pressure_collisional": (
        lambda P: k.pressure_collisional(P.nu, P.w, P.e_n, P.nu_c, P.k_n),
        lambda P: paper_p(P.nu, P.w, P.e_n, P.nu_c, P.k_n),
        None,
    ),
    "shear_stress_collisional": (
        lambda P: k.shear_stress_collisional(P.nu, P.w, P.du, P.e_n, P.nu_c, P.k_n),
        lambda P: paper_s(P.nu, P.w, P.du, P.e_n, P.nu_c, P.k_n),
        None,
    ),
    "dissipation_collisional": (
        lambda P: k.dissipation_collisional(P.nu, P.w, P.du, P.e_n, P.eps, P.nu_c, P.k_n),
        lambda P: paper_gamma(P.nu, P.w, P.du, P.e_n, P.eps, P.nu_c, P.k_n),
        None,
    ),
    "pressure_bed": (
        lambda P: k.pressure_bed(P.nu_b, P.w, P.e_n, P.nu_c, P.k_n),
        lambda P: paper_p_bed(P.nu_b, P.w, P.e_n, P.nu_c, P.k_n),
        None,
    ),
    "dissipation_bed": (
        lambda P: k.dissipation_bed(P.nu_b, P.w, P.e_n, P.eps, P.nu_c, P.k_n),
        lambda P: paper_gamma_bed(P.nu_b, P.w, P.eps, P.nu_c, P.k_n),
        None,
    ),
    "conductivity_bed": (
        lambda P: k.conductivity_bed(P.nu_b, P.e_n, P.k_n),
        lambda P: paper_kappa_bed(P.nu_b, P.e_n, P.k_n),
        None,
    ),
    "slip_function": (
        lambda P: k.slip_function(P.nu, P.e_n, P.nu_c, P.theta),
        lambda P: paper_slip_f(P.nu, P.e_n, P.nu_c, P.theta),
        None,
    ),
    "wall_group": (lambda P: k.wall_group(P.theta), lambda P: paper_wall_group(P.theta), None),
    "dp_dT": (
        lambda P: k.dp_dT(P.nu, P.w, P.e_n, P.nu_c, P.k_n),
        lambda P: paper_dp_dT(P.nu, P.w, P.e_n, P.nu_c, P.k_n)[0],
        None,  # (3.12) = f1 (1 + a/2) / chi^2 with a = chi - 1 > 0: never zero, no cancellation
    ),
    "dp_dnu": (
        lambda P: k.dp_dnu(P.nu, P.w, P.e_n, P.nu_c, P.k_n),
        lambda P: paper_dp_dnu(P.nu, P.w, P.e_n, P.nu_c, P.k_n)[0],
        lambda P: paper_dp_dnu(P.nu, P.w, P.e_n, P.nu_c, P.k_n)[1],
    ),
}


def test_every_generated_closure_is_checked():
    assert set(CASES) == set(k.__all__)


@pytest.mark.parametrize("name", sorted(CASES))
@SETTINGS
@given(P=points())
def test_closure_matches_paper(name, P):
    generated, reference, scale = CASES[name]
    atol = RTOL * scale(P) if scale is not None else 0.0
    close(generated(P), reference(P), atol=atol)


BED_STATES = [(0.85, 0.6, 0.02, -3.0), (0.7, 0.5929, 1e-4, -40.0), (0.95, 0.63, 0.3, -0.5)]  # (e_n, nu, w, s)


@pytest.mark.parametrize("e_n, nu, w, s", BED_STATES)
def test_bed_shear_rate_is_3_20_and_gives_back_2_13(e_n, nu, w, s):
    """The bed's shear rate as the package integrates it (the generated bed kernel's u') is (3.20), transcribed
    here from the paper, and the stress (2.13) at that rate and the bed pressure (2.12) is the s it started
    from. Before, the test inverted its own transcription of (3.20) and never called the package."""
    k_n, nu_c = 3e6, 0.59
    P_bed = paper_p_bed(nu, w, e_n, nu_c, k_n)
    state = (nu, s, 0.0, 0.0, math.log(w), 0.0)
    du = bed_kernels.rhs(*state, P_bed, e_n, paper_eps(e_n, 0.15), k_n, nu_c)[State.U]
    bracket = 5.0 / 6.0 * (1.0 + e_n) * nu * math.sqrt(k_n) * w + 0.0006 * (nu - nu_c) * k_n
    close(du, 5.0 * SQPI * (1.0 + e_n) / (4.0 * paper_J_inf(e_n)) * s * w / bracket)  # (3.20)
    close(paper_s_bed(P_bed, w, du, e_n), s)  # (2.13) at p = p_bed (2.12)


@pytest.mark.parametrize("nu", [0.39, 0.4, 0.41, 0.45, 0.55])
@pytest.mark.parametrize("ell", [0.25, 0.999, 1.001, 4.0])
def test_correlation_length_both_branches(nu, ell):
    """(2.9): pick u' so that f0 |u'| / w = ell; L = 1 below 1 and L = ell above (ERRATA 7)."""
    e_n, mu, nu_c, w = 0.85, 0.15, 0.6, 0.3
    eps = paper_eps(e_n, mu)
    du = -ell * w / paper_f0(nu, e_n, eps, nu_c)
    L = float(k.correlation_length(nu, w, du, e_n, eps, nu_c))
    assert L == pytest.approx(max(1.0, ell), rel=1e-12)
    close(L, paper_L(nu, w, du, e_n, eps, nu_c))


def test_closures_are_vectorised():
    nu = np.array([0.1, 0.3, 0.4, 0.5, 0.59])
    out = k.g0(nu, 0.6)
    assert out.shape == nu.shape
    np.testing.assert_allclose(out, [paper_g0(x, 0.6) for x in nu], rtol=RTOL)
    out = k.correlation_length(nu, 0.3, np.array([0.0, 0.1, -1.0, 3.0, 10.0]), 0.85, 0.8, 0.6)
    assert out.shape == nu.shape


@pytest.mark.parametrize(
    "nu, nu_c",
    [(x, c) for c in (0.56, 0.6, 0.629) for x in (0.05, 0.2, 0.3999, 0.4, 0.4001, 0.5, 0.55, 0.58, 0.5999) if x < c],
)
def test_dG_dnu_against_high_precision_finite_difference(nu, nu_c):
    """dG/dnu (in N) against a 40-digit central difference of the transcribed G (ERRATA 4)."""
    with mpmath.workdps(40):

        def G(x):
            cs = (2 - x) / (2 * (1 - x) ** 3)
            if x < mpmath.mpf("0.4"):
                return x * cs
            a = ((x - mpmath.mpf("0.4")) / (mpmath.mpf(nu_c) - mpmath.mpf("0.4"))) ** 2
            return x * ((1 - a) * cs + a * 2 / (mpmath.mpf(nu_c) - x))

        x0, h, switch = mpmath.mpf(nu), mpmath.mpf("1e-15"), mpmath.mpf("0.4")
        if abs(x0 - switch) < 2 * h:  # one-sided, on the side the kernel evaluates (G is C^1 at the switch)
            fd = (G(x0 + h) - G(x0)) / h if x0 >= switch else (G(x0) - G(x0 - h)) / h
        else:
            fd = (G(x0 + h) - G(x0 - h)) / (2 * h)
        close(k.dG_dnu(nu, nu_c), float(fd), rtol=1e-12)
