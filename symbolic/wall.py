"""Richman (1988) bumpy-wall conditions (paper section 4, eqs 4.1-4.4) on the collisional state.

Written for the magnitudes acting on the flow (ERRATA 6): s < 0 in the flow, so |s_b| = -s_b, and
the residuals are dimensionless:

    slip:    u_b / w_b - (pi/2)^(1/2) f |s_b| / p_b                       (4.1)
    energy:  (q_b - D + |s_b| u_b) / (p_b w_b)                            (4.3)
"""

from __future__ import annotations

import sympy as sp

from . import closures as c
from . import regions as r


def wall_group(theta=c.theta):
    """The geometric group 2(1 - cos theta) / sin^2 theta of (4.2) and (4.4)."""
    return 2 * (1 - sp.cos(theta)) / sp.sin(theta) ** 2


def slip_function(nu=c.nu, e_n=c.e_n, nu_c=c.nu_c, theta=c.theta):
    """(4.2) with ERRATA 1 (sin^2 phi read as sin^2 theta in the denominator group)."""
    Gb = c.G(nu, nu_c)
    Jb = c.J(nu, e_n, nu_c)
    B = sp.pi * (1 + 5 / (8 * Gb)) / (12 * sp.sqrt(2))
    Fb = (1 + e_n) / 2 + 1 / (4 * Gb)
    return 3 / (2 ** sp.Rational(5, 2) * Jb) * (2 ** sp.Rational(3, 2) * Jb - 5 * Fb * (1 + B) * sp.sin(theta) ** 2) / (
        wall_group(theta) - sp.cos(theta)
    ) + 5 * Fb / (sp.sqrt(2) * Jb)


def wall_dissipation(p, w=c.w, L=1, eps=c.eps, theta=c.theta):
    """(4.4): D = (2/pi)^(1/2) p_b w_b (1 - eps) [2(1 - cos theta)/sin^2 theta] / L_b."""
    return sp.sqrt(2 / sp.pi) * p * w / L * (1 - eps) * wall_group(theta)


def wall_residuals():
    """(slip, energy) residuals in the collisional state (x, s, u, z, lw) and the wall quantities.

    Richman's bumpy wall (4.1)-(4.4), or the active variant's wall (symbolic/variants.py).
    """
    replacement = c.variant_closure("wall")
    return richman_residuals() if replacement is None else replacement()


def richman_residuals():
    """(slip (4.1), energy (4.3)) residuals of Richman's bumpy wall and the wall quantities f, D, L_b, u'_b."""
    reg = r.collisional_region()
    ex = reg.extras
    nu, w, p = ex["nu"], ex["w"], ex["p"]
    abs_s = -r.s  # ERRATA 6: s_b < 0, the stress the wall exerts on the flow has magnitude -s_b
    du = ex["du"]
    L_b = ex["L"]  # ERRATA 7: (2.9) with the wall state
    f = slip_function(c.nu, c.e_n, c.nu_c, c.theta).subs({c.nu_c - c.nu: sp.exp(r.x)}).subs(c.nu, nu)
    D = wall_dissipation(p, w, L_b, c.eps, c.theta)
    q = r.z * w**2
    slip = r.u / w - sp.sqrt(sp.pi / 2) * f * abs_s / p  # (4.1)
    energy = (q - D + abs_s * r.u) / (p * w)  # (4.3)
    extras = {"f": f, "D": D, "L_b": L_b, "du": du}
    return (slip, energy), extras
