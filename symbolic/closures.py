"""Constitutive relations of extended kinetic theory (paper section 2, table 1).

Every quantity is dimensionless: lengths in particle diameters d, densities in rho_s, velocities in
sqrt(g d), stresses in rho_s g d. The granular temperature is T = w**2, w the fluctuation velocity.

Each function returns a SymPy expression of the symbols below. Equation numbers refer to the paper,
Islam, Jenkins & Das (2022), "Extended kinetic theory for granular flow in a vertical chute", J. Fluid
Mech. (open access); ERRATA n refers to the decisions listed in docs/model.md, "Errata decisions".
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from contextvars import ContextVar

import sympy as sp

R_ = sp.Rational

# State-like symbols.
nu = sp.Symbol("nu", positive=True)  # solid volume fraction
w = sp.Symbol("w", positive=True)  # fluctuation velocity, T = w**2
du = sp.Symbol("du", real=True)  # mean shear rate u' (only |u'| enters L)

# Material parameters.
e_n = sp.Symbol("e_n", positive=True)  # normal coefficient of restitution
mu = sp.Symbol("mu", nonnegative=True)  # coefficient of sliding friction
k_n = sp.Symbol("k_n", positive=True)  # dimensionless contact stiffness
nu_c = sp.Symbol("nu_c", positive=True)  # critical volume fraction
eps = sp.Symbol("eps", positive=True)  # effective restitution (2.10), passed as a number
theta = sp.Symbol("theta", positive=True)  # wall bumpiness

#: The closures a model variant puts in place of the paper's, by slot ("g0", "correlation_length", "wall"):
#: set only while symbolic/variants.py generates that variant's kernels; None means the paper's model.
_VARIANT_CLOSURES: ContextVar[Mapping[str, Callable] | None] = ContextVar("variant_closures", default=None)


def variant_closure(slot: str) -> Callable | None:
    """The closure the active model variant puts in `slot`, or None for the paper's (symbolic/variants.py)."""
    table = _VARIANT_CLOSURES.get()
    return None if table is None else table.get(slot)


FREEZING = R_(49, 100)  # 0.49, freezing point in (2.11), (2.16)
RANDOM_CLOSE = R_(16, 25)  # 0.64, random close packing in (2.11), (2.16)
G0_SWITCH = R_(2, 5)  # 0.4, switch between (2.5) and (2.6)
BED_STIFFNESS = R_(6, 10000)  # 0.0006, coefficient of the rate-independent pressure (2.12)


def effective_restitution(e_n=e_n, mu=mu):
    """(2.10): eps = e_n - (3/2) mu exp(-3 mu)."""
    return e_n - R_(3, 2) * mu * sp.exp(-3 * mu)


def critical_volume_fraction(mu=mu):
    """Section 5: nu_c = 0.587 + (0.636 - 0.58) exp(-4.5 mu) (coefficient as printed, ERRATA 3)."""
    return R_(587, 1000) + (R_(636, 1000) - R_(58, 100)) * sp.exp(-R_(9, 2) * mu)


def g0_carnahan_starling(nu=nu):
    """(2.5): g0 = (2 - nu) / (2 (1 - nu)**3)."""
    return (2 - nu) / (2 * (1 - nu) ** 3)


def g0(nu=nu, nu_c=nu_c):
    """The radial distribution function: the paper's (2.5)-(2.6), or the active variant's."""
    replacement = variant_closure("g0")
    return g0_vescovi(nu, nu_c) if replacement is None else replacement(nu, nu_c)


def g0_vescovi(nu=nu, nu_c=nu_c):
    """(2.5)-(2.6): radial distribution function of Vescovi et al. (2014), singular at nu_c."""
    a2 = ((nu - G0_SWITCH) / (nu_c - G0_SWITCH)) ** 2
    dense = (1 - a2) * g0_carnahan_starling(nu) + a2 * 2 / (nu_c - nu)
    return sp.Piecewise((g0_carnahan_starling(nu), nu < G0_SWITCH), (dense, True))


def G(nu=nu, nu_c=nu_c):
    """G = nu g0."""
    return nu * g0(nu, nu_c)


def dG_dnu(nu=nu, nu_c=nu_c):
    """dG/dnu, differentiated symbolically in the unexpanded form (ERRATA 4; docs/model.md)."""
    return sp.diff(G(nu, nu_c), nu)


def contact_factor(nu=nu, w=w, nu_c=nu_c, k_n=k_n):
    """chi = 1 + (12/5) G T^(1/2) / k_n^(1/2), the soft-sphere factor of (2.1), (2.3)-(2.8)."""
    return 1 + R_(12, 5) * G(nu, nu_c) * w / sp.sqrt(k_n)


def J(nu=nu, e_n=e_n, nu_c=nu_c):
    """Table 1: J (shear viscosity)."""
    Gs = G(nu, nu_c)
    num = (5 + 2 * (1 + e_n) * (3 * e_n - 1) * Gs) * (5 + 4 * (1 + e_n) * Gs)
    den = (24 - 6 * (1 - e_n) ** 2 - 5 * (1 - e_n**2)) * Gs**2
    return (1 + e_n) / 2 + sp.pi / 32 * num / den


def J_inf(e_n=e_n):
    """Table 1: J_infinity, the limit of J as G -> infinity."""
    return (1 + e_n) / 2 + sp.pi / 4 * (1 + e_n) ** 2 * (3 * e_n - 1) / (
        24 - 6 * (1 - e_n) ** 2 - 5 * (1 - e_n**2)
    )


def M(nu=nu, e_n=e_n, nu_c=nu_c):
    """Table 1: M (conductivity)."""
    Gs = G(nu, nu_c)
    num = (5 + 3 * Gs * (2 * e_n - 1) * (1 + e_n) ** 2) * (5 + 6 * Gs * (1 + e_n))
    return (1 + e_n) / 2 + 9 * sp.pi / (144 * (1 + e_n) * Gs**2) * num / (16 - 7 * (1 - e_n))


def M_inf(e_n=e_n):
    """Table 1: M_infinity, the limit of M as G -> infinity."""
    return (1 + e_n) / 2 + 9 * sp.pi / (8 * (1 + e_n)) * (2 * e_n - 1) * (1 + e_n) ** 3 / (
        16 - 7 * (1 - e_n)
    )


def N(nu=nu, e_n=e_n, nu_c=nu_c):
    """Table 1: N (the coefficient of the volume-fraction gradient in the energy flux)."""
    Gs = G(nu, nu_c)
    dG = dG_dnu(nu, nu_c)
    brace = 20 * (5 + 3 * Gs * (2 * e_n - 1) * (1 + e_n) ** 2) / (48 - 21 * (1 - e_n)) * nu / Gs * dG - (
        e_n + e_n**2
    ) * (Gs + nu * dG)
    return 96 * nu * (1 - e_n) / (25 * Gs * (1 + e_n)) * (5 + 6 * Gs * (1 + e_n)) / (16 + 3 * (1 - e_n)) * brace


def f1(nu=nu, e_n=e_n, nu_c=nu_c):
    """Table 1: f1 = nu [1 + 2 G (1 + e_n)]."""
    return nu * (1 + 2 * G(nu, nu_c) * (1 + e_n))


def f2(nu=nu, e_n=e_n, nu_c=nu_c):
    """Table 1: f2 = 8 J nu G / (5 pi^(1/2))."""
    return 8 * J(nu, e_n, nu_c) / (5 * sp.sqrt(sp.pi)) * nu * G(nu, nu_c)


def f3(nu=nu, eps=eps, nu_c=nu_c):
    """Table 1: f3 = 12 (1 - eps**2) nu G / pi^(1/2), with the effective restitution eps."""
    return 12 / sp.sqrt(sp.pi) * (1 - eps**2) * nu * G(nu, nu_c)


def f4(nu=nu, e_n=e_n, nu_c=nu_c):
    """Table 1: f4 = 4 M nu G / pi^(1/2)."""
    return 4 * M(nu, e_n, nu_c) * nu * G(nu, nu_c) / sp.sqrt(sp.pi)


def f5(nu=nu, e_n=e_n, nu_c=nu_c):
    """Table 1: f5 = 25 pi^(1/2) N / (128 nu)."""
    return 25 * sp.sqrt(sp.pi) * N(nu, e_n, nu_c) / (128 * nu)


def f0_base(nu=nu, eps=eps):
    """The bracket of (2.11) that is raised to the power 3/2 (ERRATA 7: must stay positive)."""
    return 1 + 26 * (1 - eps) * (nu - FREEZING) / (15 * (RANDOM_CLOSE - nu))


def f0(nu=nu, e_n=e_n, eps=eps, nu_c=nu_c):
    """(2.11): f0 = [2 J / (15 (1 - eps**2))]^(1/2) [1 + 26 (1 - eps)(nu - 0.49)/(15 (0.64 - nu))]^(3/2)."""
    return sp.sqrt(2 * J(nu, e_n, nu_c) / (15 * (1 - eps**2))) * f0_base(nu, eps) ** R_(3, 2)


class abs_real(sp.Function):
    """|x| for a real argument, with d|x|/dx = sign(x) (SymPy's Abs would bring in re/im)."""

    nargs = 1

    def fdiff(self, argindex=1):
        return sp.sign(self.args[0])


#: Stands for the correlation length L in the region equations. The generator evaluates the max of
#: (2.9) with a Python `if` outside the common-subexpression block, so that nothing of the branch
#: L = f0 |u'| / w (which divides by |u'|) is evaluated where L = 1 (e.g. at the centreline, u' = 0).
L_symbol = sp.Symbol("L", positive=True)


def correlation_ratio(nu=nu, w=w, du=du, e_n=e_n, eps=eps, nu_c=nu_c):
    """f0 |u'| / T^(1/2), the second argument of the max in (2.9)."""
    return f0(nu, e_n, eps, nu_c) * abs_real(du) / w


def correlation_length(nu=nu, w=w, du=du, e_n=e_n, eps=eps, nu_c=nu_c):
    """(2.9): L = max(1, f0 |u'| / T^(1/2)), written as a Piecewise so it differentiates cleanly.

    A variant may replace it (classical kinetic theory: L = 1); see also `correlation_length_in_regions`.
    """
    replacement = variant_closure("correlation_length")
    if replacement is not None:
        return replacement(nu, w, du, e_n, eps, nu_c)
    ell = f0(nu, e_n, eps, nu_c) * abs_real(du) / w
    return sp.Piecewise((1, ell <= 1), (ell, True))


def correlation_length_in_regions(nu=nu, w=w, du=du, e_n=e_n, eps=eps, nu_c=nu_c):
    """L as the region equations take it: the symbol L_symbol for (2.9), whose max the generated code
    applies, or the active variant's closed form (e.g. 1)."""
    replacement = variant_closure("correlation_length")
    return L_symbol if replacement is None else replacement(nu, w, du, e_n, eps, nu_c)


def chain_length(e_n=e_n, eps=eps, nu_c=nu_c):
    """(2.16) with the parentheses of ERRATA 2: L_c = 1 + 26 (1 - eps)(nu_c - 0.49)/(15 (0.64 - nu_c))."""
    return f0_base(nu_c, eps)


# --- Collisional flow (2.3), (2.4), (2.7), (2.8) -------------------------------------------------


def pressure_collisional(nu=nu, w=w, e_n=e_n, nu_c=nu_c, k_n=k_n):
    """(2.3): p = f1 T / chi."""
    return f1(nu, e_n, nu_c) * w**2 / contact_factor(nu, w, nu_c, k_n)


def shear_stress_collisional(nu=nu, w=w, du=du, e_n=e_n, nu_c=nu_c, k_n=k_n):
    """(2.4): s = f2 T^(1/2) u' / chi."""
    return f2(nu, e_n, nu_c) * w * du / contact_factor(nu, w, nu_c, k_n)


def dissipation_collisional(nu=nu, w=w, du=du, e_n=e_n, eps=eps, nu_c=nu_c, k_n=k_n):
    """(2.7): gamma = f3 T^(3/2) / (L chi)."""
    L = correlation_length(nu, w, du, e_n, eps, nu_c)
    return f3(nu, eps, nu_c) * w**3 / (L * contact_factor(nu, w, nu_c, k_n))


def energy_flux_collisional(nu=nu, w=w, dT=None, dnu=None, e_n=e_n, nu_c=nu_c, k_n=k_n):
    """(2.8): q = -f4 T^(1/2) T' / chi - f5 T^(3/2) nu' / chi."""
    dT = sp.Symbol("dT", real=True) if dT is None else dT
    dnu = sp.Symbol("dnu", real=True) if dnu is None else dnu
    chi = contact_factor(nu, w, nu_c, k_n)
    return -f4(nu, e_n, nu_c) * w * dT / chi - f5(nu, e_n, nu_c) * w**3 * dnu / chi


# --- Erodible bed (2.12)-(2.15) ------------------------------------------------------------------


def pressure_bed(nu=nu, w=w, e_n=e_n, nu_c=nu_c, k_n=k_n):
    """(2.12): p = (5/6)(1 + e_n) nu k_n^(1/2) w + 0.0006 (nu - nu_c) k_n."""
    # BED_STIFFNESS * (nu - nu_c) would be distributed by SymPy into 0.0006 nu - 0.0006 nu_c, which loses
    # digits when nu is close to nu_c (as it is in the bed); multiplying by k_n first keeps (nu - nu_c) intact.
    return R_(5, 6) * (1 + e_n) * nu * sp.sqrt(k_n) * w + BED_STIFFNESS * k_n * (nu - nu_c)


def shear_stress_bed(p, w=w, du=du, e_n=e_n):
    """(2.13): s = 4 J_inf u' p / (5 pi^(1/2) (1 + e_n) w)."""
    return 4 * J_inf(e_n) / (5 * sp.sqrt(sp.pi) * (1 + e_n)) * du / w * p


def dissipation_bed(nu=nu, w=w, e_n=e_n, eps=eps, nu_c=nu_c, k_n=k_n):
    """(2.14): gamma = 5 (1 - eps**2) nu k_n^(1/2) T / (pi^(1/2) L_c)."""
    return 5 * (1 - eps**2) * nu / (sp.sqrt(sp.pi) * chain_length(e_n, eps, nu_c)) * sp.sqrt(k_n) * w**2


def conductivity_bed(nu=nu, e_n=e_n, k_n=k_n):
    """(2.15): q = -kappa T' with kappa = 5 M_inf nu k_n^(1/2) / (3 pi^(1/2))."""
    return 5 * M_inf(e_n) * nu / (3 * sp.sqrt(sp.pi)) * sp.sqrt(k_n)


# --- The singular line of (3.11) next to nu_c --------------------------------------------------------------


def dense_flux_coefficient(e_n=e_n):
    """b_inf: the brace of N (table 1) divided by G^2/C as G -> infinity, for g0 ~ C / (nu_c - nu) near nu_c
    (dG/dnu ~ G^2 / (C nu)): 60 (2 e_n - 1)(1 + e_n)^2 / (48 - 21 (1 - e_n)) - e_n (1 + e_n). N ~ G^2 grows one power
    of G faster than M: the f5 (volume-fraction gradient) flux of (2.8) dominates next to nu_c where b_inf > 0."""
    return 60 * (2 * e_n - 1) * (1 + e_n) ** 2 / (48 - 21 * (1 - e_n)) - e_n * (1 + e_n)


def singular_line_slope(e_n=e_n):
    """A(e_n) in the singular ratio next to nu_c, 1 - pT f5 w^2 / (pn f4) -> 1 - (2 + a) / A as G -> infinity at
    fixed a = (12/5) G w / k_n^(1/2) (the contact-duration group of (2.1)):

        A = 16 M_inf (19 - 3 e_n) / (9 pi (1 - e_n) b_inf).

    From (2.3), (3.12), (3.13) and table 1 with G large: pT = f1 (2 + a) / (2 (1 + a)^2),
    pn = f1 w^2 G' / (G (1 + a)^2), f4 = 4 M_inf nu G / pi^(1/2), f5 = (25 pi^(1/2) / (128 nu)) N; the residue C
    of g0 cancels, so A is the same for every g0 with a simple pole at nu_c (the paper's and Torquato's). The
    singular line lies at a* = A - 2 (56.7 - 2 at e_n = 0.85, 77.0 - 2 at 0.7) where A > 0, i.e. for e_n above the
    root 0.6297 of b_inf (docs/model.md)."""
    return 16 * M_inf(e_n) * (19 - 3 * e_n) / (9 * sp.pi * (1 - e_n) * dense_flux_coefficient(e_n))
