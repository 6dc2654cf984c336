"""Governing equations of the two flow regions (paper section 3) in the variables ektdae integrates.

Both regions share one state vector of six components, ordered as

    collisional flow:  (x, s, u, z, lw, I)  with x = ln(nu_c - nu)
    erodible bed:      (nu, s, u, z, lw, I)

where s is the shear stress, u the mean velocity, z = q / T the energy flux divided by the granular
temperature, lw = ln w the logarithm of the fluctuation velocity and I the partial flow rate. The
logarithms and q/T keep the problem well conditioned (docs/model.md, "State variables and the two DAEs"):
w is exponentially small in the bed and p(nu, w) is nearly flat in nu next to the bed surface.

Each region is a semi-explicit index-1 DAE: five components obey y_i' = F_i(y) and one obeys the
algebraic equation of uniform pressure (3.8), p(nu, w) = P. In the collisional flow the algebraic
unknown is lw (p is steep in w and flat in nu); in the bed it is nu (there p is linear in nu and the
inversion for w would lose precision when w is small).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import closures as c

x, s, u, z, lw, I = sp.symbols("x s u z lw I", real=True)
nu_s = sp.Symbol("nu", positive=True)
lnP = sp.Symbol("lnP", real=True)  # log of the uniform pressure of the collisional flow
P_bed = sp.Symbol("P_bed", positive=True)  # uniform pressure of the bed
T = sp.Symbol("T", positive=True)
P = sp.Symbol("P", positive=True)  # a collisional pressure itself (the inversions take P, not ln P)

PARAMS = (c.e_n, c.eps, c.k_n, c.nu_c)


@dataclass(frozen=True)
class Region:
    """One region's DAE: states, the right-hand sides F, which component is algebraic, and extras."""

    name: str
    states: tuple[sp.Symbol, ...]
    rhs: tuple[sp.Expr, ...]  # F_i for differential rows, the algebraic residual g for that row
    algebraic_index: int
    pressure_symbol: sp.Symbol
    extras: dict[str, sp.Expr]  # derived quantities for diagnostics and consistent y'

    def jacobian(self) -> sp.Matrix:
        return sp.Matrix(self.rhs).jacobian(sp.Matrix(self.states))


def pressure_T(nu=c.nu, T=T):
    """(2.3) written in T, so that dp/dT is a plain derivative."""
    chi = 1 + sp.Rational(12, 5) * c.G(nu, c.nu_c) * sp.sqrt(T) / sp.sqrt(c.k_n)
    return c.f1(nu, c.e_n, c.nu_c) * T / chi


def dp_dT():
    """dp/dT at fixed nu, derived from (2.3); equals (3.12)."""
    return sp.diff(pressure_T(), T).subs(T, c.w**2)


def dp_dnu():
    """dp/dnu at fixed T, derived from (2.3); equals (3.13)."""
    return sp.diff(pressure_T(), c.nu).subs(T, c.w**2)


def collisional_rates(q):
    """nu', u', q', w' of the collisional flow, (3.11), (3.14)-(3.16), in terms of nu, w, s and q."""
    nu, w = c.nu, c.w
    chi = c.contact_factor(nu, w, c.nu_c, c.k_n)
    f2, f4, f5 = c.f2(nu, c.e_n, c.nu_c), c.f4(nu, c.e_n, c.nu_c), c.f5(nu, c.e_n, c.nu_c)
    pT, pn = dp_dT(), dp_dnu()
    denominator = pn * f4 * w - pT * f5 * w**3  # (3.11), vanishes on the singular line
    dnu = pT * chi * q / denominator  # (3.11)
    du = chi * s / (f2 * w)  # (3.14)
    L = c.correlation_length_in_regions(nu, w, du)  # (2.9): L_symbol, whose max the generated code applies
    dq = s * du - c.f3(nu, c.eps, c.nu_c) / L * w**3 / chi  # (3.15)
    dw = -q * chi / (2 * f4 * w**2) - f5 / (2 * f4) * w * dnu  # (3.16)
    return {
        "dnu": dnu,
        "du": du,
        "dq": dq,
        "dw": dw,
        "denominator": denominator,
        "singular_ratio": denominator / (pn * f4 * w),  # 1 - pT f5 w^2 / (pn f4): 0 on the line
        "L": L,
        "ell": c.correlation_ratio(nu, w, du, c.e_n, c.eps, c.nu_c),
        "chi": chi,
    }


#: The geometries whose collisional region is generated: the paper's vertical chute, and steady plane shear
#: between two walls without gravity (Vescovi et al. 2014; docs/validation.md).
CHUTE = "chute"
PLANE_SHEAR = "plane-shear"


def momentum_and_integral(geometry: str):
    """The rows of s and I of the collisional flow in a geometry: (s', I').

    chute: s' = -nu (3.9), the weight of the grains in units of rho_s g d, and I' = nu u (3.17), the partial
    flow rate. plane shear: no gravity, so s' = 0 (the shear stress is uniform, like the pressure), and
    I' = nu, the partial solid content, whose value at the wall gives the mean volume fraction.
    """
    if geometry == CHUTE:
        return -c.nu, c.nu * u  # (3.9), (3.17)
    if geometry == PLANE_SHEAR:
        return sp.Integer(0), c.nu  # uniform shear stress; d/dy of the integral of nu
    raise ValueError(f"geometry {geometry!r} must be {CHUTE!r} or {PLANE_SHEAR!r}")


#: The collisional expressions in the state variables, by the expression in (nu, w): the closure variants and
#: both geometries share most of them, and the substitution is the costly part of building the region.
_IN_STATE: dict[sp.Expr, sp.Expr] = {}


def collisional_region(geometry: str = CHUTE) -> Region:
    """The collisional flow, 0 < nu < nu_c: (3.8), (3.9), (3.11), (3.14)-(3.17); in plane shear without gravity
    (momentum_and_integral) the same closures and the same state, with s' = 0 and I' = nu."""
    ds, dI = momentum_and_integral(geometry)
    nu_of_x = c.nu_c - sp.exp(x)
    w_of_lw = sp.exp(lw)
    q = z * c.w**2
    rates = collisional_rates(q)
    dz = rates["dq"] / c.w**2 - 2 * z * rates["dw"] / c.w  # z = q/T
    dx = -rates["dnu"] / (c.nu_c - c.nu)  # x = ln(nu_c - nu)
    pressure = c.pressure_collisional(c.nu, c.w, c.e_n, c.nu_c, c.k_n)
    local = (
        dx,
        ds,  # (3.9) in the chute
        rates["du"],  # (3.14)
        dz,  # (3.15) with (3.16)
        sp.log(pressure) - lnP,  # (3.8): p(nu, w) = P, algebraic in lw
        dI,  # (3.17) in the chute
    )
    # nu_c - nu must become exp(x) exactly (not nu_c - (nu_c - exp(x))), so substitute it first.
    sub = {c.nu_c - c.nu: sp.exp(x), c.nu - c.nu_c: -sp.exp(x)}
    to_state = {c.nu: nu_of_x, c.w: w_of_lw}

    def convert(e):
        e = sp.sympify(e)
        if e not in _IN_STATE:
            _IN_STATE[e] = e.subs(sub).subs(to_state)
        return _IN_STATE[e]

    extras = {k: convert(v) for k, v in rates.items()}
    extras["dlw"] = convert(rates["dw"] / c.w)
    extras["nu"] = nu_of_x
    extras["w"] = w_of_lw
    extras["p"] = convert(pressure)
    return Region(
        "collisional" if geometry == CHUTE else "plane-shear collisional",
        (x, s, u, z, lw, I),
        tuple(convert(e) for e in local),
        4,
        lnP,
        extras,
    )


def bed_shear_rate(p, w):
    """(3.20): u' of the bed, (2.13) s = shear_stress_bed(p, w, u') solved for u'.

    (2.13) is linear and homogeneous in u', s = k u' with k = ds/du', so u' = s / k; solving this way
    keeps the arrangement of (2.13) (sp.solve would expand J_inf and regroup it).
    """
    stress = c.shear_stress_bed(p, w, c.du, c.e_n)
    k = sp.diff(stress, c.du)
    assert sp.simplify(stress - k * c.du) == 0, "(2.13) must be linear and homogeneous in u'"
    return s / k


def bed_region() -> Region:
    """The erodible bed, nu > nu_c: (3.8), (3.9), (3.17), (3.19)-(3.22)."""
    nu, w = nu_s, sp.exp(lw)
    p = c.pressure_bed(nu, w, c.e_n, c.nu_c, c.k_n)  # (2.12)
    kappa = c.conductivity_bed(nu, c.e_n, c.k_n)  # (2.15)
    gamma_over_T = c.dissipation_bed(nu, 1, c.e_n, c.eps, c.nu_c, c.k_n)  # (2.14) / T
    dlw = -z / (2 * kappa)  # (3.22) divided by w: w'/w = -q / (2 kappa T)
    du = bed_shear_rate(p, w)  # (3.20), from (2.13)
    dz = -gamma_over_T - 2 * z * dlw  # (3.21) for z = q/T
    # (3.19): nu' from differentiating (2.12) at uniform pressure, for a consistent y'.
    a = sp.Rational(5, 6) * (1 + c.e_n) * sp.sqrt(c.k_n)
    dnu = sp.sqrt(sp.pi) * (1 + c.e_n) * z * w / (4 * c.M_inf(c.e_n)) / (a * w + c.BED_STIFFNESS * c.k_n)
    local = (
        p / P_bed - 1,  # (3.8): p(nu, w) = P_bed, algebraic in nu
        -nu,  # (3.9)
        du,  # (3.20)
        dz,  # (3.21)
        dlw,  # (3.22)
        nu * u,  # (3.17)
    )
    extras = {"dnu": dnu, "du": du, "p": p, "nu": nu, "w": w, "dlw": dlw}
    return Region("bed", (nu_s, s, u, z, lw, I), local, 0, P_bed, extras)


# --- Inversions of the pressure closures, for consistent states ------------------------------------


def collisional_w_of_pressure():
    """w with p_coll(nu, w) = P (2.3): the positive root of the quadratic f1 w^2 = P chi(w).

    chi = 1 + c w with c = (12/5) G / k_n^(1/2), so f1 w^2 - P c w - P = 0. Its roots have the product
    -P / f1 < 0: exactly one is positive, and it is the one with +sqrt (a sum of positive terms, free of
    cancellation). g0 stands as a symbol while solving and is put back afterwards.
    """
    g, W = sp.Symbol("g0", positive=True), sp.Symbol("W", positive=True)
    pressure = c.pressure_collisional(c.nu, W, c.e_n, c.nu_c, c.k_n).subs(c.g0(c.nu, c.nu_c), g)
    assert not pressure.has(sp.Piecewise), "g0 must enter (2.3) only through G = nu g0"
    if pressure not in _POSITIVE_ROOTS:  # the same for every g0 (a symbol here): solved once
        roots = sp.solve(sp.Eq(pressure, P), W)
        sample = {g: 3, c.nu: sp.Rational(1, 2), c.e_n: sp.Rational(4, 5), c.k_n: 10**6, P: 7}
        positive = [r_ for r_ in roots if r_.subs(sample).evalf() > 0]
        assert len(roots) == 2 and len(positive) == 1, roots
        _POSITIVE_ROOTS[pressure] = positive[0]
    return _POSITIVE_ROOTS[pressure].subs(g, c.g0(c.nu, c.nu_c))


#: The inversions' solutions by the closure they invert (collisional_w_of_pressure, bed_nu_of_pressure).
_POSITIVE_ROOTS: dict[sp.Expr, sp.Expr] = {}


def bed_nu_of_pressure():
    """nu with p_bed(nu, w) = P_bed (2.12): linear in nu."""
    pressure = c.pressure_bed(nu_s, c.w, c.e_n, c.nu_c, c.k_n)
    if pressure not in _POSITIVE_ROOTS:
        (_POSITIVE_ROOTS[pressure],) = sp.solve(sp.Eq(pressure, P_bed), nu_s)
    return _POSITIVE_ROOTS[pressure]


def bed_surface_pressure():
    """p_bed(nu_c, w) (2.12): the bed pressure at its surface, where the rate-independent part vanishes."""
    return c.pressure_bed(c.nu_c, c.w, c.e_n, c.nu_c, c.k_n)
