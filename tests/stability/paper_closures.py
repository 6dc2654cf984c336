"""The constitutive relations and wall conditions, typed from the paper for the independent linearisation.

Islam, Jenkins & Das (2022), J. Fluid Mech.: (2.3)-(2.16), table 1, (4.1)-(4.4), with the decisions of
docs/model.md ("Errata decisions") and the closure variants of docs/model.md ("Closure variants"). Written
from those texts in plain arithmetic, not from symbolic/ or ektdae/_generated/, so that they accept the
dual numbers of `dual.py` (and complex steps): every function is analytic on its branch; which branch of a
switching closure applies (g0 above or below its switch, L = 1 or L = ell) is an argument, chosen per piece
by the caller, because a piece of the base state ends where a closure switches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dual import derivative, real_value, sqrt, variable

SQRT_PI = math.sqrt(math.pi)
#: Freezing point and random close packing in (2.11), (2.16); the switch of (2.5)-(2.6).
FREEZING, RANDOM_CLOSE, VESCOVI_SWITCH = 0.49, 0.64, 0.4
#: A nesting level above every level the residual uses: the variable of dG/dnu.
_DG_LEVEL = 9


def absolute(x):
    """|x| on the side of the base state's sign (analytic there)."""
    return x * (2.0 * (real_value(x) >= 0) - 1.0)


@dataclass(frozen=True)
class Closures:
    """One model's closures: the paper's (ekt) or a variant (kt, torquato, johnson-jackson, compositions)."""

    e_n: float
    mu: float
    k_n: float
    nu_c: float
    theta: float
    eps_i: float
    g0_name: str  # "vescovi" (2.5)-(2.6) or "torquato"
    kinetic: bool  # kt: L = 1 in (2.7) and (4.4)
    wall: str  # "richman" (4.1)-(4.4) or "johnson-jackson"
    specularity: float | None = None
    wall_restitution: float | None = None

    @classmethod
    def of(cls, params) -> Closures:
        """The closures of an ektdae.Params (its inputs only: the model name and the parameters)."""
        parts = set(params.model.split("+")) - {"ekt"}
        unknown = parts - {"kt", "torquato", "johnson-jackson"}
        if unknown:
            raise ValueError(f"model {params.model!r}: no transcription of {sorted(unknown)}")
        return cls(
            params.e_n, params.mu, params.k_n, params.nu_c, params.theta, params.eps_i,
            "torquato" if "torquato" in parts else "vescovi", "kt" in parts,
            "johnson-jackson" if "johnson-jackson" in parts else "richman",
            params.specularity, params.wall_restitution,
        )  # fmt: skip

    @property
    def eps(self) -> float:
        """(2.10): the effective restitution."""
        return self.e_n - 1.5 * self.mu * math.exp(-3.0 * self.mu)

    @property
    def switch(self) -> float:
        """The volume fraction where g0 changes formula."""
        return VESCOVI_SWITCH if self.g0_name == "vescovi" else FREEZING

    # --- table 1 and (2.5)-(2.6) ---------------------------------------------------------------------

    def g0(self, nu, dense: bool):
        """(2.5) below the switch; above it (2.6) (Vescovi et al.) or Torquato's g_CS(0.49)(nu_c - 0.49)/(nu_c - nu)."""
        cs = (2.0 - nu) / (2.0 * (1.0 - nu) ** 3)
        if not dense:
            return cs
        if self.g0_name == "torquato":
            f = FREEZING
            return (2.0 - f) / (2.0 * (1.0 - f) ** 3) * (self.nu_c - f) / (self.nu_c - nu)
        a2 = ((nu - VESCOVI_SWITCH) / (self.nu_c - VESCOVI_SWITCH)) ** 2
        return (1.0 - a2) * cs + a2 * 2.0 / (self.nu_c - nu)

    def G(self, nu, dense: bool):
        return nu * self.g0(nu, dense)

    def dG(self, nu, dense: bool):
        """dG/dnu, by differentiating G (a dual number in nu)."""
        return derivative(self.G(variable(nu, _DG_LEVEL), dense), _DG_LEVEL)

    def chi(self, nu, w, dense: bool):
        """1 + (12/5) G T^(1/2) / k_n^(1/2), the soft-contact factor of (2.3)-(2.8)."""
        return 1.0 + 2.4 * self.G(nu, dense) * w / math.sqrt(self.k_n)

    def J(self, nu, dense: bool):
        e, G = self.e_n, self.G(nu, dense)
        num = (5.0 + 2.0 * (1.0 + e) * (3.0 * e - 1.0) * G) * (5.0 + 4.0 * (1.0 + e) * G)
        return (1.0 + e) / 2.0 + math.pi / 32.0 * num / ((24.0 - 6.0 * (1.0 - e) ** 2 - 5.0 * (1.0 - e * e)) * G * G)

    @property
    def J_inf(self) -> float:
        e = self.e_n
        return (1.0 + e) / 2.0 + math.pi / 4.0 * (1.0 + e) ** 2 * (3.0 * e - 1.0) / (
            24.0 - 6.0 * (1.0 - e) ** 2 - 5.0 * (1.0 - e * e)
        )

    def M(self, nu, dense: bool):
        e, G = self.e_n, self.G(nu, dense)
        brackets = (5.0 + 3.0 * G * (2.0 * e - 1.0) * (1.0 + e) ** 2) * (5.0 + 6.0 * G * (1.0 + e))
        return (1.0 + e) / 2.0 + 9.0 * math.pi / (144.0 * (1.0 + e) * G * G) * brackets / (16.0 - 7.0 * (1.0 - e))

    @property
    def M_inf(self) -> float:
        e = self.e_n
        return (1.0 + e) / 2.0 + 9.0 * math.pi / (8.0 * (1.0 + e)) * (2.0 * e - 1.0) * (1.0 + e) ** 3 / (
            16.0 - 7.0 * (1.0 - e)
        )

    def N(self, nu, dense: bool):
        e, G, dG = self.e_n, self.G(nu, dense), self.dG(nu, dense)
        lead = 96.0 * nu * (1.0 - e) / (25.0 * G * (1.0 + e)) * (5.0 + 6.0 * G * (1.0 + e)) / (16.0 + 3.0 * (1.0 - e))
        brace = 20.0 * (5.0 + 3.0 * G * (2.0 * e - 1.0) * (1.0 + e) ** 2) / (48.0 - 21.0 * (1.0 - e)) * nu / G * dG
        return lead * (brace - (e + e * e) * (G + nu * dG))

    def f0(self, nu, dense: bool):
        """(2.11)."""
        eps = self.eps
        bracket = 1.0 + 26.0 * (1.0 - eps) * (nu - FREEZING) / (15.0 * (RANDOM_CLOSE - nu))
        return sqrt(2.0 * self.J(nu, dense) / (15.0 * (1.0 - eps * eps))) * bracket**1.5

    # --- the collisional flow: p (2.3), eta (2.4), kappa and lam (2.8), gamma (2.7) with L (2.9) -----

    def pressure(self, nu, T, dense: bool):
        w = sqrt(T)
        return nu * (1.0 + 2.0 * self.G(nu, dense) * (1.0 + self.e_n)) * T / self.chi(nu, w, dense)

    def viscosity(self, nu, T, dense: bool):
        """s = eta u' (2.4): eta = f2 T^(1/2) / chi, f2 = 8 J nu G / (5 pi^(1/2))."""
        w = sqrt(T)
        return 8.0 * self.J(nu, dense) * nu * self.G(nu, dense) / (5.0 * SQRT_PI) * w / self.chi(nu, w, dense)

    def conductivity(self, nu, T, dense: bool):
        """The coefficient of -T' in (2.8): f4 T^(1/2) / chi, f4 = 4 M nu G / pi^(1/2)."""
        w = sqrt(T)
        return 4.0 * self.M(nu, dense) * nu * self.G(nu, dense) / SQRT_PI * w / self.chi(nu, w, dense)

    def nu_gradient_coefficient(self, nu, T, dense: bool):
        """The coefficient of -nu' in (2.8): f5 T^(3/2) / chi, f5 = 25 pi^(1/2) N / (128 nu)."""
        w = sqrt(T)
        return 25.0 * SQRT_PI * self.N(nu, dense) / (128.0 * nu) * w * T / self.chi(nu, w, dense)

    def ell(self, nu, T, shear, dense: bool):
        """f0 |u'| / T^(1/2), the second argument of the max in (2.9), at a shear rate |u'| = shear."""
        return self.f0(nu, dense) * shear / sqrt(T)

    def dissipation(self, nu, T, shear, dense: bool, long: bool):
        """(2.7): f3 T^(3/2) / (L chi), f3 = 12 (1 - eps^2) nu G / pi^(1/2); L = ell where `long`, else 1."""
        w = sqrt(T)
        f3 = 12.0 / SQRT_PI * (1.0 - self.eps**2) * nu * self.G(nu, dense)
        gamma = f3 * w * T / self.chi(nu, w, dense)
        return gamma / self.ell(nu, T, shear, dense) if long and not self.kinetic else gamma

    # --- the erodible bed: (2.12)-(2.16) ---------------------------------------------------------------

    def bed_pressure(self, nu, T):
        return 5.0 / 6.0 * (1.0 + self.e_n) * nu * math.sqrt(self.k_n) * sqrt(T) + 0.0006 * self.k_n * (nu - self.nu_c)

    def bed_viscosity(self, nu, T):
        """s = eta u' of (2.13): eta = 4 J_inf p / (5 pi^(1/2) (1 + e_n) w)."""
        return 4.0 * self.J_inf / (5.0 * SQRT_PI * (1.0 + self.e_n)) * self.bed_pressure(nu, T) / sqrt(T)

    def bed_conductivity(self, nu, T):
        """(2.15) (T does not enter)."""
        return 5.0 * self.M_inf * nu / (3.0 * SQRT_PI) * math.sqrt(self.k_n)

    @property
    def chain_length(self) -> float:
        """(2.16) with the parentheses of ERRATA 2."""
        return 1.0 + 26.0 * (1.0 - self.eps) * (self.nu_c - FREEZING) / (15.0 * (RANDOM_CLOSE - self.nu_c))

    def bed_dissipation(self, nu, T):
        """(2.14)."""
        return 5.0 * (1.0 - self.eps**2) * nu / (SQRT_PI * self.chain_length) * math.sqrt(self.k_n) * T

    # --- the wall: (4.1)-(4.4) (ERRATA 1, 6, 7) or Johnson & Jackson ------------------------------------

    def wall_residuals(self, nu, T, u, s, q, dense: bool, long: bool):
        """(slip, energy) at the wall from its volume fraction, temperature, velocity, shear traction s (< 0)
        and normal energy flux q, normalised as docs/model.md states them (slip u/w - ..., energy / (p w)).
        dense: g0's branch at the wall; long: L_b = ell of (2.9) with the wall state and u' = |s| / eta (3.14),
        else L_b = 1."""
        w, p, abs_s = sqrt(T), self.pressure(nu, T, dense), absolute(s)
        if self.wall == "johnson-jackson":
            g0 = self.g0(nu, dense)
            friction = math.pi * math.sqrt(3.0) * self.specularity * nu * g0 * w / (6.0 * self.nu_c)
            D = math.pi * math.sqrt(3.0) * (1.0 - self.wall_restitution**2) * nu * g0 * w * T / (4.0 * self.nu_c)
            return u / w - abs_s / (friction * w), (q + friction * u * u - D) / (p * w)
        G = self.G(nu, dense)
        J, group = self.J(nu, dense), 2.0 * (1.0 - math.cos(self.theta)) / math.sin(self.theta) ** 2
        B = math.pi * (1.0 + 5.0 / (8.0 * G)) / (12.0 * math.sqrt(2.0))
        F = (1.0 + self.e_n) / 2.0 + 1.0 / (4.0 * G)
        f = 3.0 / (2.0**2.5 * J) * (2.0**1.5 * J - 5.0 * F * (1.0 + B) * math.sin(self.theta) ** 2) / (
            group - math.cos(self.theta)
        ) + 5.0 * F / (math.sqrt(2.0) * J)  # (4.2), ERRATA 1
        L_b = self.ell(nu, T, abs_s / self.viscosity(nu, T, dense), dense) if long and not self.kinetic else 1.0
        D = math.sqrt(2.0 / math.pi) * p * w / L_b * (1.0 - self.eps) * group  # (4.4)
        return u / w - math.sqrt(math.pi / 2.0) * f * abs_s / p, (q - D + abs_s * u) / (p * w)  # (4.1), (4.3)
