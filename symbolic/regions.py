"""Governing equations of the two flow regions (paper section 3) in the variables ektdae integrates.

Both regions share one state vector of six components, ordered as

    collisional flow:  (x, s, u, z, lw, I)  with x = ln(nu_c - nu)
    erodible bed:      (nu, s, u, z, lw, I)

where s is the shear stress, u the mean velocity, z = q / T the energy flux divided by the granular
temperature, lw = ln w the logarithm of the fluctuation velocity and I the partial flow rate. The
logarithms and q/T keep the problem well conditioned (shared/spec/NUMERICS.md): w is exponentially
small in the bed and p(nu, w) is nearly flat in nu next to the bed surface.

Each region is a semi-explicit index-1 DAE: five components obey y_i' = F_i(y) and one obeys the
algebraic equation of uniform pressure (3.8), p(nu, w) = P. In the collisional flow the algebraic
unknown is lw (p is steep in w and flat in nu); in the bed it is nu (there p is linear in nu and the
inversion for w would lose precision when w is small).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import closures as c

STATE_NAMES = ("v", "s", "u", "z", "lw", "I")  # v is x (collisional) or nu (bed)

x, s, u, z, lw, I = sp.symbols("x s u z lw I", real=True)
nu_s = sp.Symbol("nu", positive=True)
lnP = sp.Symbol("lnP", real=True)  # log of the uniform pressure of the collisional flow
P_bed = sp.Symbol("P_bed", positive=True)  # uniform pressure of the bed
T = sp.Symbol("T", positive=True)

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
    L = c.L_symbol  # (2.9), L = max(1, ell); the max is applied by the generated code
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


def collisional_region() -> Region:
    """The collisional flow, 0 < nu < nu_c: (3.8), (3.9), (3.11), (3.14)-(3.17)."""
    nu_of_x = c.nu_c - sp.exp(x)
    w_of_lw = sp.exp(lw)
    q = z * c.w**2
    rates = collisional_rates(q)
    dz = rates["dq"] / c.w**2 - 2 * z * rates["dw"] / c.w  # z = q/T
    dx = -rates["dnu"] / (c.nu_c - c.nu)  # x = ln(nu_c - nu)
    pressure = c.pressure_collisional(c.nu, c.w, c.e_n, c.nu_c, c.k_n)
    local = (
        dx,
        -c.nu,  # (3.9)
        rates["du"],  # (3.14)
        dz,  # (3.15) with (3.16)
        sp.log(pressure) - lnP,  # (3.8): p(nu, w) = P, algebraic in lw
        c.nu * u,  # (3.17)
    )
    # nu_c - nu must become exp(x) exactly (not nu_c - (nu_c - exp(x))), so substitute it first.
    sub = {c.nu_c - c.nu: sp.exp(x), c.nu - c.nu_c: -sp.exp(x)}
    to_state = {c.nu: nu_of_x, c.w: w_of_lw}

    def convert(e):
        return sp.sympify(e).subs(sub).subs(to_state)

    extras = {k: convert(v) for k, v in rates.items()}
    extras["dlw"] = convert(rates["dw"] / c.w)
    extras["nu"] = nu_of_x
    extras["w"] = w_of_lw
    extras["p"] = convert(pressure)
    return Region(
        "collisional",
        (x, s, u, z, lw, I),
        tuple(convert(e) for e in local),
        4,
        lnP,
        extras,
    )


def bed_region() -> Region:
    """The erodible bed, nu > nu_c: (3.8), (3.9), (3.17), (3.19)-(3.22)."""
    nu, w = nu_s, sp.exp(lw)
    p = c.pressure_bed(nu, w, c.e_n, c.nu_c, c.k_n)  # (2.12)
    kappa = c.conductivity_bed(nu, c.e_n, c.k_n)  # (2.15)
    gamma_over_T = c.dissipation_bed(nu, 1, c.e_n, c.eps, c.nu_c, c.k_n)  # (2.14) / T
    dlw = -z / (2 * kappa)  # (3.22) divided by w: w'/w = -q / (2 kappa T)
    du = 5 * sp.sqrt(sp.pi) * (1 + c.e_n) * s * w / (4 * c.J_inf(c.e_n) * p)  # (3.20)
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
