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

import functools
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


#: The collisional flow's state variables in terms of (nu, w): x = ln(nu_c - nu), lw = ln w.
NU_OF_X = c.nu_c - sp.exp(x)
W_OF_LW = sp.exp(lw)
#: nu_c - nu must become exp(x) exactly (not nu_c - (nu_c - exp(x))), so it is substituted before nu itself.
_NU_GAP_OF_X = {c.nu_c - c.nu: sp.exp(x), c.nu - c.nu_c: -sp.exp(x)}
_COLLISIONAL_STATE = {c.nu: NU_OF_X, c.w: W_OF_LW}


# One conversion per expression in (nu, w), shared by both geometries and every variant (most rows recur).
@functools.cache
def _in_collisional_state(e: sp.Expr) -> sp.Expr:
    return e.subs(_NU_GAP_OF_X).subs(_COLLISIONAL_STATE)


def in_collisional_state(e) -> sp.Expr:
    """An expression in (nu, w) written in the collisional state (x, lw); the substitution is costly: once each."""
    return _in_collisional_state(sp.sympify(e))


def collisional_region(geometry: str = CHUTE) -> Region:
    """The collisional flow, 0 < nu < nu_c: (3.8), (3.9), (3.11), (3.14)-(3.17); in plane shear without gravity
    (momentum_and_integral) the same closures and the same state, with s' = 0 and I' = nu."""
    ds, dI = momentum_and_integral(geometry)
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
    extras = {k: in_collisional_state(v) for k, v in rates.items()}
    extras["dlw"] = in_collisional_state(rates["dw"] / c.w)
    extras["nu"] = NU_OF_X
    extras["w"] = W_OF_LW
    extras["p"] = in_collisional_state(pressure)
    return Region(
        "collisional" if geometry == CHUTE else "plane-shear collisional",
        (x, s, u, z, lw, I),
        tuple(in_collisional_state(e) for e in local),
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


_G0 = sp.Symbol("g0", positive=True)  # g0 as a symbol while (2.3) is solved for w
_W = sp.Symbol("W", positive=True)  # the unknown w of that solve


# One root per collisional pressure closure with g0 a symbol: the same for every g0 variant, so solved once.
@functools.cache
def _positive_w_root(pressure: sp.Expr) -> sp.Expr:
    roots = sp.solve(sp.Eq(pressure, P), _W)
    sample = {_G0: 3, c.nu: sp.Rational(1, 2), c.e_n: sp.Rational(4, 5), c.k_n: 10**6, P: 7}
    positive = [r_ for r_ in roots if r_.subs(sample).evalf() > 0]
    assert len(roots) == 2 and len(positive) == 1, roots
    return positive[0]


def collisional_w_of_pressure():
    """w with p_coll(nu, w) = P (2.3): the positive root of the quadratic f1 w^2 = P chi(w).

    chi = 1 + c w with c = (12/5) G / k_n^(1/2), so f1 w^2 - P c w - P = 0. Its roots have the product
    -P / f1 < 0: exactly one is positive, and it is the one with +sqrt (a sum of positive terms, free of
    cancellation). g0 stands as a symbol while solving and is put back afterwards.
    """
    pressure = c.pressure_collisional(c.nu, _W, c.e_n, c.nu_c, c.k_n).subs(c.g0(c.nu, c.nu_c), _G0)
    assert not pressure.has(sp.Piecewise), "g0 must enter (2.3) only through G = nu g0"
    return _positive_w_root(pressure).subs(_G0, c.g0(c.nu, c.nu_c))


# One root per bed pressure closure: every variant has the same (2.12), so it is solved once, not per model.
@functools.cache
def _bed_nu_root(pressure: sp.Expr) -> sp.Expr:
    (root,) = sp.solve(sp.Eq(pressure, P_bed), nu_s)
    return root


def bed_nu_of_pressure():
    """nu with p_bed(nu, w) = P_bed (2.12): linear in nu."""
    return _bed_nu_root(c.pressure_bed(nu_s, c.w, c.e_n, c.nu_c, c.k_n))


# --- The bed surface's collisional side and the singular line of (3.11) ---------------------------------


def singular_ratio_of_state():
    """(sr, d sr/dx, d sr/dlw): the relative denominator of (3.11), 1 - pT f5 w^2 / (pn f4), in the collisional
    state (x, lw). It depends on (nu, w) alone (not on q or L): it vanishes on the singular line, where nu' of
    (3.11) is infinite. Its zero near nu_c fixes the smallest offset of the bed surface (docs/model.md, "The
    interface offset and its limit")."""
    sr = in_collisional_state(collisional_rates(sp.Symbol("q"))["singular_ratio"])
    return (sr, sp.diff(sr, x), sp.diff(sr, lw))


def log_pressure_of_state():
    """(ln p, d ln p/dx, d ln p/dlw) of (2.3) in the collisional state (x, lw)."""
    lp = in_collisional_state(sp.log(c.pressure_collisional(c.nu, c.w, c.e_n, c.nu_c, c.k_n)))
    return (lp, sp.diff(lp, x), sp.diff(lp, lw))


def bed_surface_pressure():
    """p_bed(nu_c, w) (2.12): the bed pressure at its surface, where the rate-independent part vanishes."""
    return c.pressure_bed(c.nu_c, c.w, c.e_n, c.nu_c, c.k_n)
