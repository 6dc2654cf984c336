"""Derived derivatives and the region/wall kernels against finite differences and the paper's equations.

* dp/dT, dp/dnu (derived symbolically, ERRATA 4) against central differences of p (2.3) and against the
  printed (3.12)-(3.13).
* ``collisional.jac``, ``bed.jac`` (6x6) and ``wall.jac`` (2x5) against central differences of their
  ``rhs`` / ``residuals``, on both branches of L = max(1, ell) (2.9) but never within 1e-3 of the switch.
* ``collisional.rhs`` against (3.9), (3.11), (3.14)-(3.17); ``bed.rhs`` against (3.9), (3.17), (3.19)-(3.22);
  ``wall.residuals`` against (4.1)-(4.4) with ERRATA 1, 6, 7. The paper side is the independent transcription
  in test_closures.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import test_closures as paper
from hypothesis import given, settings

from ektdae._generated import bed, collisional, wall
from ektdae._generated import closures as k

FD_RTOL = 1e-5  # central differences with a relative step of 1e-6
EQ_RTOL = 1e-10  # the kernels against the paper's equations (different arrangements of the same algebra)

# --- dp/dT and dp/dnu -----------------------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(P=paper.points())
def test_dp_dT_is_the_derivative_of_p(P):
    T = P.w**2
    h = 1e-6 * T

    def p(T_):
        return float(k.pressure_collisional(P.nu, math.sqrt(T_), P.e_n, P.nu_c, P.k_n))

    fd = (p(T + h) - p(T - h)) / (2 * h)
    assert float(k.dp_dT(P.nu, P.w, P.e_n, P.nu_c, P.k_n)) == pytest.approx(fd, rel=FD_RTOL)


@settings(max_examples=300, deadline=None)
@given(P=paper.points())
def test_dp_dnu_is_the_derivative_of_p(P):
    h = 1e-6 * min(P.nu, P.nu_c - P.nu)

    def p(nu_):
        return float(k.pressure_collisional(nu_, P.w, P.e_n, P.nu_c, P.k_n))

    fd = (p(P.nu + h) - p(P.nu - h)) / (2 * h)
    assert float(k.dp_dnu(P.nu, P.w, P.e_n, P.nu_c, P.k_n)) == pytest.approx(fd, rel=FD_RTOL)


@settings(max_examples=300, deadline=None)
@given(P=paper.points())
def test_derived_derivatives_equal_printed_3_12_and_3_13(P):
    """ERRATA 4: the symbolically derived forms agree with the paper's printed (3.12), (3.13)."""
    pT, _ = paper.paper_dp_dT(P.nu, P.w, P.e_n, P.nu_c, P.k_n)
    pn, scale = paper.paper_dp_dnu(P.nu, P.w, P.e_n, P.nu_c, P.k_n)
    assert abs(float(k.dp_dT(P.nu, P.w, P.e_n, P.nu_c, P.k_n)) - pT) <= 1e-12 * abs(pT)
    assert abs(float(k.dp_dnu(P.nu, P.w, P.e_n, P.nu_c, P.k_n)) - pn) <= 1e-12 * (abs(pn) + scale)


# --- physical states --------------------------------------------------------------------------------------

PARAM_SETS = {
    # the paper's defaults (section 5) and the mu = 0.5, e_n = 0.7 material of NUMERICS.md
    "defaults": dict(e_n=0.85, mu=0.15, k_n=3e6, theta=math.pi / 5),
    "rough": dict(e_n=0.7, mu=0.5, k_n=1.2e6, theta=math.pi / 4),
}


def kernel_params(name):
    d = PARAM_SETS[name]
    eps = paper.paper_eps(d["e_n"], d["mu"])
    nu_c = paper.paper_nu_c(d["mu"])
    return (d["e_n"], eps, d["k_n"], nu_c), d["theta"]


def paper_collisional(nu, w, s, q, e_n, eps, k_n, nu_c):
    """nu', u', q', w', L, chi of the collisional flow from (3.11), (3.14)-(3.16), (2.9)."""
    chi = paper.paper_chi(nu, w, nu_c, k_n)
    f2 = paper.paper_f2(nu, e_n, nu_c)
    f3 = paper.paper_f3(nu, eps, nu_c)
    f4 = paper.paper_f4(nu, e_n, nu_c)
    f5 = paper.paper_f5(nu, e_n, nu_c)
    pT, _ = paper.paper_dp_dT(nu, w, e_n, nu_c, k_n)
    pn, _ = paper.paper_dp_dnu(nu, w, e_n, nu_c, k_n)
    den = pn * f4 * w - pT * f5 * w**3
    dnu = pT * chi * q / den  # (3.11)
    du = s / (f2 * w) * chi  # (3.14)
    ell = paper.paper_f0(nu, e_n, eps, nu_c) * abs(du) / w
    L = max(1.0, ell)  # (2.9)
    dq = s**2 / (f2 * w) * chi - f3 / L * w**3 / chi  # (3.15)
    dw = -q / (2 * f4 * w**2) * chi - f5 / (2 * f4) * w * dnu  # (3.16)
    return dict(dnu=dnu, du=du, dq=dq, dw=dw, L=L, ell=ell, chi=chi, den=den, ratio=den / (pn * f4 * w))


def collisional_states():
    """(name, state (x, s, u, z, lw, I), lnP, kernel params) on both branches of L, off the singular line."""
    out = []
    for pname in PARAM_SETS:
        params, _ = kernel_params(pname)
        e_n, eps, k_n, nu_c = params
        for nu in (0.15, 0.39, 0.42, 0.52, nu_c - 1e-3, nu_c - 1e-5):
            for w in (0.03, 0.4, 2.0):
                for s, z in ((-0.3, 0.2), (-6.0, -0.7)):
                    r = paper_collisional(nu, w, s, z * w**2, *params)
                    if abs(r["ell"] - 1.0) < 1e-3 or abs(r["ratio"]) < 1e-2:
                        continue
                    lnP = math.log(paper.paper_p(nu, w, e_n, nu_c, k_n)) + 0.01
                    y = (math.log(nu_c - nu), s, 4.0, z, math.log(w), 7.0)
                    out.append((f"{pname}-nu{nu:.6g}-w{w}-s{s}", y, lnP, params, r["ell"] > 1.0))
    return out


COLL_STATES = collisional_states()


def test_collisional_states_cover_both_branches_of_L():
    branches = {upper for *_, upper in COLL_STATES}
    assert branches == {True, False}
    assert len(COLL_STATES) > 30


def fd_jacobian(f, y, n_out, rel=1e-6, scales=None):
    """Central differences with step rel * scale_j (default scale max(|y_j|, 1))."""
    y = np.asarray(y, dtype=float)
    J = np.zeros((n_out, y.size))
    for j in range(y.size):
        h = rel * (max(abs(y[j]), 1.0) if scales is None or scales[j] is None else scales[j])
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        J[:, j] = (np.asarray(f(*yp)) - np.asarray(f(*ym))) / (2 * h)
    return J


def assert_jacobian_close(J, fd, rtol=FD_RTOL):
    """Each row to rtol relative to the largest entry of that row."""
    for i in range(J.shape[0]):
        scale = max(np.max(np.abs(J[i])), np.max(np.abs(fd[i])))
        assert np.all(np.abs(J[i] - fd[i]) <= rtol * scale + 1e-300), (i, J[i], fd[i])


@pytest.mark.parametrize("name, y, lnP, params, upper", COLL_STATES, ids=[c[0] for c in COLL_STATES])
def test_collisional_jacobian_matches_finite_differences(name, y, lnP, params, upper):
    J = np.asarray(collisional.jac(*y, lnP, *params), dtype=float).reshape(6, 6)
    fd = fd_jacobian(lambda *yy: collisional.rhs(*yy, lnP, *params), y, 6)
    assert_jacobian_close(J, fd)


@pytest.mark.parametrize("name, y, lnP, params, upper", COLL_STATES, ids=[c[0] for c in COLL_STATES])
def test_collisional_rhs_matches_paper(name, y, lnP, params, upper):
    x, s, u, z, lw, I = y
    e_n, eps, k_n, nu_c = params
    nu, w = nu_c - math.exp(x), math.exp(lw)
    T, q = w**2, z * w**2
    r = paper_collisional(nu, w, s, q, *params)
    F = collisional.rhs(*y, lnP, *params)
    assert collisional.ALGEBRAIC_INDEX == 4
    assert F[0] == pytest.approx(-r["dnu"] / (nu_c - nu), rel=EQ_RTOL)  # x = ln(nu_c - nu)
    assert F[1] == pytest.approx(-nu, rel=EQ_RTOL)  # (3.9)
    assert F[2] == pytest.approx(r["du"], rel=EQ_RTOL)  # (3.14)
    t1, t2 = r["dq"] / T, 2 * z * r["dw"] / w  # z = q/T: z' = q'/T - 2 z w'/w
    assert abs(F[3] - (t1 - t2)) <= EQ_RTOL * (abs(t1) + abs(t2))
    p = paper.paper_p(nu, w, e_n, nu_c, k_n)
    assert abs(F[4] - (math.log(p) - lnP)) <= EQ_RTOL * max(abs(math.log(p)), abs(lnP))  # (3.8), algebraic
    assert F[5] == pytest.approx(nu * u, rel=EQ_RTOL)  # (3.17)
    ex = dict(zip(collisional.EXTRAS, collisional.extras(*y, lnP, *params), strict=True))
    for key, ref in (
        ("nu", nu),
        ("w", w),
        ("p", p),
        ("dnu", r["dnu"]),
        ("du", r["du"]),
        ("dq", r["dq"]),
        ("dlw", r["dw"] / w),
        ("denominator", r["den"]),
        ("singular_ratio", r["ratio"]),
        ("L", r["L"]),
        ("chi", r["chi"]),
    ):
        assert ex[key] == pytest.approx(ref, rel=EQ_RTOL), key
    assert (ex["L"] > 1.0) == upper


# --- bed ---------------------------------------------------------------------------------------------------


def paper_bed(nu, w, s, q, e_n, eps, k_n, nu_c):
    """p, nu', u', q', w' of the bed from (2.12), (3.19)-(3.22)."""
    p = paper.paper_p_bed(nu, w, e_n, nu_c, k_n)
    J_inf, M_inf = paper.paper_J_inf(e_n), paper.paper_M_inf(e_n)
    sq = math.sqrt(math.pi)
    dnu = sq * (1 + e_n) * q / (4 * M_inf * w) / (5 / 6 * (1 + e_n) * math.sqrt(k_n) * w + 0.0006 * k_n)  # (3.19)
    du = 5 * sq * (1 + e_n) / (4 * J_inf) * s * w / p  # (3.20)
    dq = -5 * (1 - eps**2) * nu / (sq * paper.paper_L_c(eps, nu_c)) * math.sqrt(k_n) * w**2  # (3.21)
    dw = -3 * sq * q / (10 * nu * M_inf * math.sqrt(k_n) * w)  # (3.22)
    return dict(p=p, dnu=dnu, du=du, dq=dq, dw=dw)


def bed_states():
    out = []
    for pname in PARAM_SETS:
        params, _ = kernel_params(pname)
        e_n, eps, k_n, nu_c = params
        for delta in (1e-5, 1e-3, 2e-2):
            for w in (1e-4, 3e-3, 0.05):
                for s, z in ((-0.5, -300.0), (-4.0, 20.0)):
                    nu = nu_c + delta
                    P_bed = paper.paper_p_bed(nu, w, e_n, nu_c, k_n) * 1.002
                    out.append((f"{pname}-d{delta}-w{w}-s{s}", (nu, s, 3.0, z, math.log(w), 2.0), P_bed, params))
    return out


BED_STATES = bed_states()


@pytest.mark.parametrize("name, y, P_bed, params", BED_STATES, ids=[c[0] for c in BED_STATES])
def test_bed_jacobian_matches_finite_differences(name, y, P_bed, params):
    e_n, eps, k_n, nu_c = params
    # nu: step on the scale over which p_bed changes, p / (dp/dnu) (close to nu - nu_c when w is small)
    p_nu = 5 / 6 * (1 + e_n) * math.sqrt(k_n) * math.exp(y[4]) + 0.0006 * k_n
    scale_nu = paper.paper_p_bed(y[0], math.exp(y[4]), e_n, nu_c, k_n) / p_nu
    J = np.asarray(bed.jac(*y, P_bed, *params), dtype=float).reshape(6, 6)
    fd = fd_jacobian(lambda *yy: bed.rhs(*yy, P_bed, *params), y, 6, scales=[scale_nu, None, None, None, None, None])
    assert_jacobian_close(J, fd)


@pytest.mark.parametrize("name, y, P_bed, params", BED_STATES, ids=[c[0] for c in BED_STATES])
def test_bed_rhs_matches_paper(name, y, P_bed, params):
    nu, s, u, z, lw, I = y
    e_n, eps, k_n, nu_c = params
    w = math.exp(lw)
    T, q = w**2, z * w**2
    r = paper_bed(nu, w, s, q, *params)
    F = bed.rhs(*y, P_bed, *params)
    assert bed.ALGEBRAIC_INDEX == 0
    assert F[0] == pytest.approx(r["p"] / P_bed - 1.0, rel=1e-9)  # (3.8) in nu: p_bed(nu, w) = P_bed
    assert F[1] == pytest.approx(-nu, rel=EQ_RTOL)  # (3.9)
    assert F[2] == pytest.approx(r["du"], rel=EQ_RTOL)  # (3.20)
    t1, t2 = r["dq"] / T, 2 * z * r["dw"] / w
    assert abs(F[3] - (t1 - t2)) <= EQ_RTOL * (abs(t1) + abs(t2))  # (3.21), (3.22) for z = q/T
    assert F[4] == pytest.approx(r["dw"] / w, rel=EQ_RTOL)  # (3.22) for lw = ln w
    assert F[5] == pytest.approx(nu * u, rel=EQ_RTOL)  # (3.17)
    ex = dict(zip(bed.EXTRAS, bed.extras(*y, P_bed, *params), strict=True))
    for key, ref in (("nu", nu), ("w", w), ("p", r["p"]), ("dnu", r["dnu"]), ("dlw", r["dw"] / w), ("du", r["du"])):
        assert ex[key] == pytest.approx(ref, rel=EQ_RTOL), key


def test_bed_3_19_keeps_the_pressure_uniform():
    """(3.19) is d/dy of p_bed(nu, w) = const with w' from (3.22): p_nu nu' + p_w w' = 0."""
    for _, y, P_bed, params in BED_STATES:
        nu, s, u, z, lw, I = y
        e_n, eps, k_n, nu_c = params
        w = math.exp(lw)
        ex = dict(zip(bed.EXTRAS, bed.extras(*y, P_bed, *params), strict=True))
        p_nu = 5 / 6 * (1 + e_n) * math.sqrt(k_n) * w + 0.0006 * k_n
        p_w = 5 / 6 * (1 + e_n) * nu * math.sqrt(k_n)
        dw = ex["dlw"] * w
        assert abs(p_nu * ex["dnu"] + p_w * dw) <= 1e-12 * (abs(p_nu * ex["dnu"]) + abs(p_w * dw))


# --- wall --------------------------------------------------------------------------------------------------


def wall_states():
    out = []
    for pname in PARAM_SETS:
        params, theta = kernel_params(pname)
        e_n, eps, k_n, nu_c = params
        for nu in (0.1, 0.3, 0.45, 0.55):
            for w in (0.2, 1.5):
                for s, u, z in ((-0.8, 2.0, 0.4), (-9.0, 6.0, -1.2)):
                    r = paper_collisional(nu, w, s, z * w**2, *params)
                    if abs(r["ell"] - 1.0) < 1e-3:
                        continue
                    y = (math.log(nu_c - nu), s, u, z, math.log(w))
                    out.append((f"{pname}-nu{nu}-w{w}-s{s}", y, params, theta, r["ell"] > 1.0))
    return out


WALL_STATES = wall_states()


def test_wall_states_cover_both_branches_of_L_b():
    assert {upper for *_, upper in WALL_STATES} == {True, False}


@pytest.mark.parametrize("name, y, params, theta, upper", WALL_STATES, ids=[c[0] for c in WALL_STATES])
def test_wall_jacobian_matches_finite_differences(name, y, params, theta, upper):
    J = np.asarray(wall.jac(*y, *params, theta), dtype=float).reshape(2, 5)
    fd = fd_jacobian(lambda *yy: wall.residuals(*yy, *params, theta), y, 2)
    assert_jacobian_close(J, fd)


@pytest.mark.parametrize("name, y, params, theta, upper", WALL_STATES, ids=[c[0] for c in WALL_STATES])
def test_wall_residuals_match_4_1_to_4_4(name, y, params, theta, upper):
    x, s, u, z, lw = y
    e_n, eps, k_n, nu_c = params
    nu, w = nu_c - math.exp(x), math.exp(lw)
    p = paper.paper_p(nu, w, e_n, nu_c, k_n)
    f = paper.paper_slip_f(nu, e_n, nu_c, theta)  # (4.2), ERRATA 1
    abs_s = -s  # ERRATA 6: s < 0 in the flow
    du = s / (paper.paper_f2(nu, e_n, nu_c) * w) * paper.paper_chi(nu, w, nu_c, k_n)  # (3.14) at the wall
    L_b = paper.paper_L(nu, w, du, e_n, eps, nu_c)  # ERRATA 7: (2.9) with the wall state
    D = paper.paper_D(p, w, L_b, eps, theta)  # (4.4)
    q = z * w**2
    slip_ref = u / w - math.sqrt(math.pi / 2) * f * abs_s / p  # (4.1) for the magnitudes
    energy_terms = (q, D, abs_s * u)
    energy_ref = (q - D + abs_s * u) / (p * w)  # (4.3): q_b = D - |s_b| u_b
    slip, energy = wall.residuals(*y, *params, theta)
    assert abs(slip - slip_ref) <= EQ_RTOL * (abs(u / w) + abs(slip_ref - u / w))
    assert abs(energy - energy_ref) <= EQ_RTOL * sum(abs(t) for t in energy_terms) / (p * w)
    ex = dict(zip(wall.EXTRAS, wall.extras(*y, *params, theta), strict=True))
    assert ex["f"] == pytest.approx(f, rel=EQ_RTOL)
    assert ex["D"] == pytest.approx(D, rel=EQ_RTOL)
    assert ex["L_b"] == pytest.approx(L_b, rel=EQ_RTOL)
    assert ex["du"] == pytest.approx(du, rel=EQ_RTOL)
    assert (L_b > 1.0) == upper


def test_wall_slip_is_positive_when_satisfied():
    """ERRATA 6: with s_b < 0 the slip velocity that zeroes (4.1) is u_b = w sqrt(pi/2) f |s_b| / p_b > 0."""
    params, theta = kernel_params("defaults")
    e_n, eps, k_n, nu_c = params
    nu, w, s = 0.4, 0.8, -3.0
    p = paper.paper_p(nu, w, e_n, nu_c, k_n)
    u_b = w * math.sqrt(math.pi / 2) * paper.paper_slip_f(nu, e_n, nu_c, theta) * (-s) / p
    assert u_b > 0
    slip, _ = wall.residuals(math.log(nu_c - nu), s, u_b, 0.1, math.log(w), *params, theta)
    assert abs(slip) < 1e-12
