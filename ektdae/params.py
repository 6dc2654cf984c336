"""Validated, frozen model parameters and their defaults (the paper's, section 5)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from ._generated import closures as _k

#: Default interface offset: on the collisional side of the bed surface nu = nu_c - eps_i (ERRATA 5).
#: NUMERICS.md: the offset is a modelling parameter; 1e-5 lies inside the window that works both for
#: the paper's defaults and for mu = 0.5, e_n = 0.7, k_n = 1.2e6 (3e-6 .. 3e-5).
DEFAULT_EPS_I = 1e-5

#: f0's bracket (2.11) at nu = 0 is 1 - 26 (1 - eps) 0.49 / (15 * 0.64); it is negative for eps below this.
MIN_EFFECTIVE_RESTITUTION = 1.0 - 15.0 * 0.64 / (26.0 * 0.49)


#: Allowed range of each parameter, as printed in error messages.
ALLOWED = {
    "e_n": "(0, 1]",
    "mu": "[0, inf)",
    "k_n": "(0, inf)",
    "theta": "(0, pi/2)",
    "nu_c": "(0.49, 0.64)",
    "eps_i": "(0, 0.01)",
}


@dataclass(frozen=True)
class Params:
    """Material and wall parameters of the EKT chute model (dimensionless, scaled by d, rho_s, g).

    e_n: normal coefficient of restitution, in (0, 1].
    mu: coefficient of sliding friction between spheres, >= 0.
    k_n: dimensionless contact stiffness k_n = E d / (rho_s g d^2) ... > 0.
    theta: wall bumpiness (radians), in (0, pi/2); sin theta = (d + l) / 2d.
    nu_c: critical volume fraction; default from mu (section 5, ERRATA 3), in (0.49, 0.64).
    eps_i: interface offset, nu = nu_c - eps_i on the collisional side of the bed surface.
    """

    e_n: float = 0.85
    mu: float = 0.15
    k_n: float = 3e6
    theta: float = math.pi / 5
    nu_c: float | None = field(default=None)
    eps_i: float = DEFAULT_EPS_I

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None and f.name == "nu_c":
                continue
            allowed = ALLOWED[f.name]
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{f.name} must be a real number in {allowed}, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"{f.name} = {value!r} must be finite, in the allowed range {allowed}")
            object.__setattr__(self, f.name, float(value))
        _check(0.0 < self.e_n <= 1.0, "e_n", self.e_n)
        _check(self.mu >= 0.0, "mu", self.mu)
        _check(self.k_n > 0.0, "k_n", self.k_n)
        _check(0.0 < self.theta < math.pi / 2, "theta", self.theta)
        if self.nu_c is None:
            nu_c = float(_k.critical_volume_fraction(self.mu))
            if not 0.49 < nu_c < 0.64:
                raise ValueError(
                    f"nu_c = {nu_c:.6g} from mu = {self.mu!r} (nu_c = 0.587 + 0.056 exp(-4.5 mu)) is outside the "
                    "allowed range (0.49, 0.64); pass nu_c explicitly or use mu > 0.0127"
                )
            object.__setattr__(self, "nu_c", nu_c)
        _check(0.49 < self.nu_c < 0.64, "nu_c", self.nu_c)
        _check(0.0 < self.eps_i < 0.01, "eps_i", self.eps_i)
        eps = self.eps
        if not eps < 1.0:
            raise ValueError(
                f"effective restitution eps = e_n - 1.5 mu exp(-3 mu) = {eps:.6g} (e_n={self.e_n}, mu={self.mu}) "
                "must be below 1: (2.11) divides by 1 - eps**2"
            )
        if not eps > MIN_EFFECTIVE_RESTITUTION:
            raise ValueError(
                f"effective restitution eps = {eps:.6g} (e_n={self.e_n}, mu={self.mu}) makes the base of f0 (2.11) "
                f"negative at small nu; allowed range is eps > {MIN_EFFECTIVE_RESTITUTION:.6f} (ERRATA 7)"
            )

    @property
    def eps(self) -> float:
        """Effective coefficient of restitution (2.10)."""
        return float(_k.effective_restitution(self.e_n, self.mu))

    @property
    def kernel_args(self) -> tuple[float, float, float, float]:
        """(e_n, eps, k_n, nu_c): the parameter arguments of every generated region kernel."""
        return (self.e_n, self.eps, self.k_n, float(self.nu_c))  # type: ignore[arg-type]

    def replace(self, **changes: Any) -> Params:
        """A copy with some fields changed (validated again). nu_c follows mu unless given."""
        if "mu" in changes and "nu_c" not in changes:
            changes["nu_c"] = None
        return replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        d = asdict(self)
        d["eps"] = self.eps
        return d


def _check(ok: bool, name: str, value: float) -> None:
    if not ok:
        raise ValueError(f"{name} = {value!r} is outside the allowed range {ALLOWED[name]}")
