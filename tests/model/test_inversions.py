"""The generated inversions of the pressure closures (2.3), (2.12) and the bed shear rate (3.20) from (2.13).

* ``collisional.w_of_pressure``, ``bed.nu_of_pressure``, ``bed.surface_pressure`` against the closed forms
  that ektdae.engine.integrate typed by hand before they were generated, and round trips through the paper's
  pressures (test_closures.py) to 1e-12;
* ``bed.rhs``'s u' (now obtained by solving (2.13) symbolically) against (3.20) as printed, to rounding.
"""

from __future__ import annotations

import math

import pytest
import test_closures as paper
from hypothesis import given, settings
from hypothesis import strategies as st

from ektdae._generated import bed, collisional

RTOL = 1e-12
SETTINGS = settings(max_examples=300, deadline=None)


def hand_w(nu, P, e_n, nu_c, k_n):
    """The former hand-written ektdae.engine.integrate.collisional_w: f1 w^2 = P (1 + c w), c = (12/5) G / sqrt(k_n)."""
    f1 = paper.paper_f1(nu, e_n, nu_c)
    c = 2.4 * paper.paper_G(nu, nu_c) / math.sqrt(k_n)
    pc = P * c
    return (pc + math.sqrt(pc * pc + 4.0 * f1 * P)) / (2.0 * f1)


def hand_nu(w, P_bed, e_n, nu_c, k_n):
    """The former hand-written ektdae.engine.integrate.bed_nu (2.12)."""
    a = 5.0 / 6.0 * (1.0 + e_n) * math.sqrt(k_n)
    b = 0.0006 * k_n
    return (P_bed + b * nu_c) / (a * w + b)


@st.composite
def collisional_points(draw):
    P = draw(paper.points())
    log_p = draw(paper._uniform(-3.0, 3.0))
    return P, 10.0**log_p


@SETTINGS
@given(case=collisional_points())
def test_w_of_pressure_equals_the_hand_written_root(case):
    P, p = case
    args = (P.e_n, P.eps, P.k_n, P.nu_c)
    paper.close(collisional.w_of_pressure(P.nu, p, *args), hand_w(P.nu, p, P.e_n, P.nu_c, P.k_n))


@SETTINGS
@given(case=collisional_points())
def test_w_of_pressure_round_trips_through_2_3(case):
    P, p = case
    w = collisional.w_of_pressure(P.nu, p, P.e_n, P.eps, P.k_n, P.nu_c)
    assert w > 0.0
    paper.close(paper.paper_p(P.nu, w, P.e_n, P.nu_c, P.k_n), p)


def test_w_of_pressure_next_to_nu_c():
    """At the interface offsets the solver uses (nu_c - nu down to 1e-7) the root is still exact."""
    e_n, mu, k_n = 0.85, 0.15, 3e6
    eps, nu_c = paper.paper_eps(e_n, mu), paper.paper_nu_c(mu)
    for gap in (1e-3, 1e-5, 1e-7):
        nu = nu_c - gap
        for p in (0.5, 20.0, 400.0):
            w = collisional.w_of_pressure(nu, p, e_n, eps, k_n, nu_c)
            paper.close(paper.paper_p(nu, w, e_n, nu_c, k_n), p)
            paper.close(w, hand_w(nu, p, e_n, nu_c, k_n))


@SETTINGS
@given(P=paper.points(), log_p=paper._uniform(-2.0, 4.0))
def test_nu_of_pressure_equals_the_hand_written_root_and_round_trips(P, log_p):
    p_bed = 10.0**log_p
    args = (P.e_n, P.eps, P.k_n, P.nu_c)
    nu = bed.nu_of_pressure(P.w, p_bed, *args)
    paper.close(nu, hand_nu(P.w, p_bed, P.e_n, P.nu_c, P.k_n))
    # p_bed = a nu w + b (nu - nu_c) cancels when b nu_c >> p_bed: compare to the magnitudes of its terms
    rate = 5 / 6 * (1 + P.e_n) * nu * math.sqrt(P.k_n) * P.w
    b = 0.0006 * P.k_n
    paper.close(paper.paper_p_bed(nu, P.w, P.e_n, P.nu_c, P.k_n), p_bed, atol=RTOL * (rate + b * (nu + P.nu_c)))


@SETTINGS
@given(P=paper.points())
def test_surface_pressure_is_p_bed_at_nu_c(P):
    got = bed.surface_pressure(P.w, P.e_n, P.eps, P.k_n, P.nu_c)
    paper.close(got, 5.0 / 6.0 * (1.0 + P.e_n) * P.nu_c * math.sqrt(P.k_n) * P.w)  # former hand-written form
    paper.close(got, paper.paper_p_bed(P.nu_c, P.w, P.e_n, P.nu_c, P.k_n))


@SETTINGS
@given(P=paper.points(), s=st.floats(-50.0, -1e-3), P_scale=paper._uniform(0.5, 2.0))
def test_bed_shear_rate_is_3_20_to_rounding(P, s, P_scale):
    """u' of bed.rhs, obtained by solving (2.13) for u', is (3.20) as printed, to a few ulps."""
    nu, w = P.nu_b, P.w
    p = paper.paper_p_bed(nu, w, P.e_n, P.nu_c, P.k_n)
    if not p > 0.0:
        return
    F = bed.rhs(nu, s, 1.0, 0.3, math.log(w), 2.0, p * P_scale, P.e_n, P.eps, P.k_n, P.nu_c)
    ref = 5 * math.sqrt(math.pi) * (1 + P.e_n) * s * w / (4 * paper.paper_J_inf(P.e_n) * p)  # (3.20)
    assert F[2] == pytest.approx(ref, rel=1e-14)
    paper.close(paper.paper_s_bed(p, w, F[2], P.e_n), s)  # and it solves (2.13)
