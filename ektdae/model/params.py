"""Validated, frozen model parameters and their defaults (the paper's, section 5), and the closure variant."""

from __future__ import annotations

import functools
import importlib
import math
import numbers
from dataclasses import asdict, dataclass, field, replace
from functools import cached_property
from types import ModuleType
from typing import Any

import numpy as np

from .. import _generated
from .._generated import closures as _k

#: Default interface offset: on the collisional side of the bed surface nu = nu_c - eps_i (ERRATA 5).
#: The offset is a modelling parameter (docs/model.md); 1e-5 lies inside the window that works both for
#: the paper's defaults and for mu = 0.5, e_n = 0.7, k_n = 1.2e6 (3e-6 .. 3e-5).
DEFAULT_EPS_I = 1e-5

#: eps_i = 0 (the limit of the offset family) needs the singular line of (3.11) next to nu_c: its slope A(e_n)
#: (symbolic/closures.py, singular_line_slope) is positive for e_n above this root of b_inf (docs/model.md).
LIMIT_MIN_RESTITUTION = 0.6297

#: f0's bracket (2.11) at nu = 0 is 1 - 26 (1 - eps) 0.49 / (15 * 0.64); it is negative for eps below this.
MIN_EFFECTIVE_RESTITUTION = 1.0 - 15.0 * 0.64 / (26.0 * 0.49)

#: The closure variant of the paper's model (docs/model.md, "Closure variants").
DEFAULT_MODEL = "ekt"
#: Johnson & Jackson wall (model "johnson-jackson"): defaults when the model uses them and they are not given.
#: They are this package's choice, not the paper's (docs/model.md).
DEFAULT_SPECULARITY = 0.5
DEFAULT_WALL_RESTITUTION = 0.9

#: Allowed range of each parameter, as printed in error messages. The bounds are finite where the model or its
#: kernels stop being usable: k_n outside [1e2, 1e16] makes the soft-sphere factor (2.1) meaningless or the bed
#: terms 0.0006 k_n (nu - nu_c) lose every digit; eps_i below 1e-10 leaves nu_c - eps_i with fewer than six
#: correct digits of nu_c - nu in double precision (and 1e-300 rounds nu_c - eps_i to nu_c, where g0 diverges);
#: theta below 0.01 loses 1 - cos(theta) in (4.2), (4.4) to cancellation; mu beyond 10 changes nothing
#: (exp(-3 mu) < 1e-13 in (2.10)).
ALLOWED = {
    "e_n": "(0, 1]",
    "mu": "[0, 10]",
    "k_n": "[1e2, 1e16]",
    "theta": "[0.01, pi/2)",
    "nu_c": "(0.49, 0.64)",
    "eps_i": "[1e-10, 0.01)",  # or 0: the limit of the offset family (docs/model.md)
    "specularity": "(0, 1]",
    "wall_restitution": "(0, 1]",
}

#: Named bounds an interval of ALLOWED may use.
_BOUND_NAMES = {"pi/2": math.pi / 2}


def _interval(text: str):
    """The membership test of an interval written "(a, b]": parentheses open, brackets closed."""
    low_text, high_text = (t.strip() for t in text[1:-1].split(","))
    low, high = (_BOUND_NAMES.get(t) or float(t) for t in (low_text, high_text))
    low_ok = (lambda v: v >= low) if text[0] == "[" else (lambda v: v > low)
    high_ok = (lambda v: v <= high) if text[-1] == "]" else (lambda v: v < high)
    return lambda v: low_ok(v) and high_ok(v)


#: The test of each range, read from ALLOWED (each range is written once, there)
_IN_RANGE = {name: _interval(text) for name, text in ALLOWED.items()}

#: Parameters that only some closure variants use (None when the model does not use them).
_VARIANT_ONLY = {"specularity": DEFAULT_SPECULARITY, "wall_restitution": DEFAULT_WALL_RESTITUTION}
#: The variant that uses each variant-only parameter, for error messages.
_USED_BY = {"specularity": "johnson-jackson", "wall_restitution": "johnson-jackson"}


@dataclass(frozen=True)
class Kernels:
    """The generated kernel modules of one model and its hash; models with the same closures share modules."""

    model: str
    collisional: ModuleType
    bed: ModuleType
    wall: ModuleType
    closures: ModuleType
    model_hash: str


@functools.cache
def kernels_of(model: str) -> Kernels:
    """The kernels of a canonical model name (see canonical_model): the modules the generated registry names for
    it, imported on first use."""
    entry = _generated.MODELS[model]
    mods = {kind: importlib.import_module(f"{_generated.__name__}.{name}") for kind, name in entry["modules"].items()}
    return Kernels(model, mods["collisional"], mods["bed"], mods["wall"], mods["closures"], entry["model_hash"])


def canonical_model(name: object) -> str:
    """'ekt', or the variant components joined by '+' in canonical order ('torquato+kt' -> 'kt+torquato')."""
    known = f"'{DEFAULT_MODEL}' or components of {', '.join(_generated.COMPONENTS)} joined by '+'"
    if not isinstance(name, str):
        raise ValueError(f"model must be a string, {known}; got {name!r}")
    parts = [part.strip().lower() for part in name.split("+")]
    if parts == [DEFAULT_MODEL]:
        return DEFAULT_MODEL
    unknown = [part for part in parts if part not in _generated.COMPONENTS]
    if unknown or len(set(parts)) != len(parts):
        raise ValueError(f"model = {name!r} is not a known model: use {known}, each at most once")
    canonical = "+".join(comp for comp in _generated.COMPONENTS if comp in parts)
    if canonical not in _generated.MODELS:
        available = ", ".join(_generated.MODELS)
        raise ValueError(f"model = {name!r} combines variants that replace the same closure; available: {available}")
    return canonical


def _shown(value: object) -> str:
    """repr(value), shortened for huge integers such as 10**400."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:12]}...({len(text)} characters)"


def _real(name: str, value: object) -> float:
    """value as a finite float, for any real number type (int, float, numpy scalars, Fraction); not bool."""
    allowed = ALLOWED[name]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number (int, float, numpy scalar) in {allowed}, got {_shown(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise ValueError(f"{name} = {_shown(value)} is not finite as a float; the allowed range is {allowed}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} = {value!r} must be finite, in the allowed range {allowed}")
    return x


@dataclass(frozen=True)
class Params:
    """Material and wall parameters of the EKT chute model (dimensionless, scaled by d, rho_s, g).

    e_n: normal coefficient of restitution, in (0, 1].
    mu: coefficient of sliding friction between spheres, in [0, 10].
    k_n: dimensionless contact stiffness k_n = E d / (rho_s g d^2) ..., in [1e2, 1e16].
    theta: wall bumpiness (radians), in [0.01, pi/2); sin theta = (d + l) / 2d (Richman's wall).
    nu_c: critical volume fraction; default from mu (section 5, ERRATA 3), in (0.49, 0.64).
    eps_i: interface offset (nu = nu_c - eps_i on the bed surface's collisional side), in [1e-10, 0.01); 0: the limit.
    model: closure variant, "ekt" (the paper's) or e.g. "kt", "torquato", "johnson-jackson", "kt+torquato".
    specularity: phi' of the Johnson & Jackson wall, in (0, 1]; only for models with "johnson-jackson".
    wall_restitution: e_w of the Johnson & Jackson wall, in (0, 1]; only for models with "johnson-jackson".

    Examples
    --------
    >>> import ektdae
    >>> p = ektdae.Params(mu=0.5, e_n=0.7, k_n=1.2e6)
    >>> round(p.nu_c, 4), p.model
    (0.5929, 'ekt')
    >>> ektdae.Params(model="kt+torquato").model
    'kt+torquato'
    >>> try:
    ...     ektdae.Params(e_n=1.5)
    ... except ValueError as exc:
    ...     print("e_n" in str(exc))
    True
    """

    e_n: float = 0.85
    mu: float = 0.15
    k_n: float = 3e6
    theta: float = math.pi / 5
    nu_c: float | None = field(default=None)
    eps_i: float = DEFAULT_EPS_I
    model: str = DEFAULT_MODEL
    specularity: float | None = None
    wall_restitution: float | None = None

    def __post_init__(self) -> None:
        model = canonical_model(self.model)
        object.__setattr__(self, "model", model)
        wall_params = _generated.MODELS[model]["wall_params"]
        for name, default in _VARIANT_ONLY.items():
            value = getattr(self, name)
            if name not in wall_params:
                if value is not None:
                    raise ValueError(
                        f"{name} = {value!r} is a parameter of the {_USED_BY[name]} wall; model {model!r} does not "
                        f"use it (pass model='{_USED_BY[name]}', or leave {name} out)"
                    )
            elif value is None:
                object.__setattr__(self, name, default)
        for name in ("e_n", "mu", "k_n", "theta", "nu_c", "eps_i", *_VARIANT_ONLY):
            value = getattr(self, name)
            if value is None and (name == "nu_c" or name in _VARIANT_ONLY):  # from mu; not used by the model
                continue
            x = _real(name, value)
            limit = name == "eps_i" and x == 0.0
            _check(limit or _IN_RANGE[name](x), name, value)
            object.__setattr__(self, name, x)
        if self.eps_i == 0.0:
            slope = float(_k.singular_line_slope(self.e_n))
            if not slope > 0:
                raise ValueError(
                    "eps_i = 0 (the limit of the interface offset) needs the singular line of (3.11) next to nu_c, "
                    f"which exists for e_n above {LIMIT_MIN_RESTITUTION} (e_n = {self.e_n:g}: its slope A = "
                    f"{slope:.3g} is not positive; docs/model.md); pass eps_i > 0"
                )
        if self.nu_c is None:
            nu_c = float(_k.critical_volume_fraction(self.mu))
            if not _IN_RANGE["nu_c"](nu_c):
                raise ValueError(
                    f"nu_c = {nu_c:.6g} from mu = {self.mu!r} (nu_c = 0.587 + 0.056 exp(-4.5 mu)) is outside the "
                    "allowed range (0.49, 0.64); pass nu_c explicitly or use mu > 0.0127"
                )
            object.__setattr__(self, "nu_c", nu_c)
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

    @cached_property  # evaluated once: the inner loops read it at every callback set-up
    def eps(self) -> float:
        """Effective coefficient of restitution (2.10)."""
        return float(_k.effective_restitution(self.e_n, self.mu))

    @property
    def kernels(self) -> Kernels:
        """The generated kernels of this model: .collisional, .bed, .wall, .closures and .model_hash."""
        return kernels_of(self.model)

    @cached_property
    def kernel_args(self) -> tuple[float, float, float, float]:
        """(e_n, eps, k_n, nu_c): the parameter arguments of every generated region kernel, for every model."""
        return (self.e_n, self.eps, self.k_n, float(self.nu_c))  # type: ignore[arg-type]

    @property
    def wall_args(self) -> tuple[float, ...]:
        """The trailing arguments of the wall kernels: kernel_args, then (theta,) for Richman's wall or
        (specularity, wall_restitution) for the Johnson & Jackson wall."""
        return (*self.kernel_args, *(float(getattr(self, n)) for n in self.kernels.wall.PARAMS))

    def replace(self, **changes: Any) -> Params:
        """A copy with some fields changed (validated again). nu_c follows mu unless given; the wall parameters
        of a variant follow the model unless given."""
        return replace(self, **with_followers(changes))

    def as_dict(self) -> dict[str, float | str]:
        """The parameters (without those the model does not use), eps and the model hash, e.g. for attrs."""
        d = {k: v for k, v in asdict(self).items() if v is not None}
        d["eps"] = self.eps
        d["model_hash"] = self.kernels.model_hash
        return d


def with_followers(changes: dict[str, Any]) -> dict[str, Any]:
    """Field changes with the fields that follow them reset to None (derived again): nu_c follows mu unless
    given, the wall parameters of a variant follow the model unless given (Params.replace, sweeps)."""
    out = dict(changes)
    if "mu" in out and "nu_c" not in out:
        out["nu_c"] = None
    if "model" in out:
        for name in _VARIANT_ONLY:
            out.setdefault(name, None)
    return out


#: What a range admits besides its interval.
_ALSO = {"eps_i": " or 0 (the limit of the offset family)"}


def _check(ok: bool, name: str, value: object) -> None:
    if not ok:
        raise ValueError(f"{name} = {_shown(value)} is outside the allowed range {ALLOWED[name]}{_ALSO.get(name, '')}")
