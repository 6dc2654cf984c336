"""The bed surface: its collisional side, the pressures on both sides, the singular line of (3.11) there.

On the bed side nu = nu_c; w, s, u, q and I are continuous across the surface (ERRATA 5 in docs/model.md).
On the collisional side the volume fraction is nu_c - eps_i, the interface offset. eps_i = 0 asks for the limit
of the offset family, which is not nu_c: the collisional relations meet the singular line of (3.11) first, at
an offset the state itself sets (docs/model.md, "The interface offset and its limit"); the limit surface is the
collisional state next to nu_c at singular ratio SR_FLOOR. The same holds at the centreline for the bed onset of
a fully collisional flow. Everything here reads the generated kernels `singular_ratio_of_state` and
`log_pressure_of_state` (symbolic/regions.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq

from .params import Params
from .regions import bed_pressure_at_surface, collisional_w

#: The limit surface (eps_i = 0): the collisional state next to nu_c whose singular ratio of (3.11) is this. On the
#: line itself (0) nu' is infinite and the outward integration cannot start; the limit's quantities move with it
#: at d/d(ratio) ~ 1e-2 (h2, measured: docs/model.md), so at 1e-3 they lie within ~1e-5 of the line's.
SR_FLOOR = 1e-3
#: The search for the limit offset: from nu_c - SEARCH_START down by factors SEARCH_FACTOR to SEARCH_END.
SEARCH_START = 1e-2
SEARCH_FACTOR = 3.0
SEARCH_END = 1e-14


@dataclass(frozen=True)
class Surface:
    """The collisional side of the bed surface for a fluctuation velocity w_i = exp(lw_i).

    x = ln(nu_c - nu) there and its derivative in lw_i (0 for a fixed offset); ln P = ln p_coll(x, w_i), the
    collisional pressure, and its total derivative in lw_i; P_bed = p_bed(nu_c, w_i) on the bed side.
    """

    x: float
    dx_dlw: float
    lnP: float
    dlnP_dlw: float
    P_bed: float

    @property
    def offset(self) -> float:
        """nu_c - nu on the collisional side: eps_i, or the limit's own offset."""
        return math.exp(self.x)


def singular_ratio(x: float, lw: float, params: Params) -> tuple[float, float, float]:
    """(sr, d sr/dx, d sr/dlw) at the collisional state (x, lw): the relative denominator of (3.11)."""
    return params.kernels.collisional.singular_ratio_of_state(x, lw, *params.kernel_args)


def log_pressure(x: float, lw: float, params: Params) -> tuple[float, float, float]:
    """(ln p, d ln p/dx, d ln p/dlw) of (2.3) at the collisional state (x, lw)."""
    return params.kernels.collisional.log_pressure_of_state(x, lw, *params.kernel_args)


def _floor_root(ratio_of_x, what: str) -> float:
    """The x next to nu_c where ratio_of_x(x) = SR_FLOOR: the first crossing below SR_FLOOR when x decreases from
    ln SEARCH_START (nu moving towards nu_c), found in steps of ln SEARCH_FACTOR and then by brentq."""
    hi = math.log(SEARCH_START)
    f_hi = ratio_of_x(hi) - SR_FLOOR
    if not f_hi > 0:
        raise ValueError(f"{what}: the singular ratio of (3.11) is {f_hi + SR_FLOOR:.3g} already at nu_c - nu = "
                         f"{SEARCH_START:g}; the limit eps_i = 0 is not defined there")  # fmt: skip
    step = math.log(SEARCH_FACTOR)
    while hi > math.log(SEARCH_END):
        lo = hi - step
        f_lo = ratio_of_x(lo) - SR_FLOOR
        if f_lo <= 0:
            return brentq(lambda x: ratio_of_x(x) - SR_FLOOR, lo, hi, xtol=1e-13, rtol=1e-15)
        hi = lo
    raise ValueError(
        f"{what}: the singular ratio of (3.11) stays above {SR_FLOOR:g} down to nu_c - nu = {SEARCH_END:g}; "
        "eps_i = 0 needs the singular line next to nu_c (docs/model.md): pass eps_i > 0"
    )


def floor_x(lw: float, params: Params) -> tuple[float, float]:
    """(x, dx/dlw) of the limit surface at w = exp(lw): the root of sr(x, lw) = SR_FLOOR next to nu_c."""
    x = _floor_root(lambda x_: singular_ratio(x_, lw, params)[0], f"the limit surface at w = {math.exp(lw):.4g}")
    _, sr_x, sr_lw = singular_ratio(x, lw, params)
    return x, -sr_lw / sr_x


def surface(lw_i: float, params: Params) -> Surface:
    """The collisional side of the bed surface at w_i = exp(lw_i): at nu_c - eps_i, or the limit's (eps_i = 0)."""
    if params.eps_i > 0:
        x, dx = math.log(params.eps_i), 0.0
    else:
        x, dx = floor_x(lw_i, params)
    lnP, lp_x, lp_lw = log_pressure(x, lw_i, params)
    return Surface(x, dx, lnP, lp_lw + lp_x * dx, bed_pressure_at_surface(math.exp(lw_i), params))


def interface_pressures(lw_i: float, params: Params) -> tuple[float, float, float]:
    """(ln P, d lnP / d lw_i, P_bed) at the bed surface for w_i = exp(lw_i)."""
    s = surface(lw_i, params)
    return s.lnP, s.dlnP_dlw, s.P_bed


def interface_w(P: float, params: Params) -> float:
    """w_i with p_coll = P on the collisional side of the bed surface."""
    if params.eps_i > 0:
        return collisional_w(params.nu_c - params.eps_i, P, params)
    lnP = math.log(P)
    w = collisional_w(params.nu_c - SEARCH_END, P, params)  # nu_c: below the limit surface's w, its start
    lw = math.log(w)
    for _ in range(60):  # Newton on ln p(x(lw), lw) = ln P; ln p is close to linear in lw there
        s = surface(lw, params)
        step = (s.lnP - lnP) / s.dlnP_dlw
        lw -= step
        if abs(step) < 1e-14:
            return math.exp(lw)
    raise ValueError(f"no limit surface with collisional pressure {P:.6g} (Newton on w_i did not converge)")


def interface_singular_ratio(lw_i: float, params: Params) -> float:
    """The relative denominator of (3.11) on the collisional side of the bed surface (0: singular)."""
    return singular_ratio(surface(lw_i, params).x, lw_i, params)[0]


# --- the bed onset of a fully collisional flow -------------------------------------------------------------


def _centre_lw(x0: float, lnP: float, params: Params) -> float:
    return math.log(collisional_w(params.nu_c - math.exp(x0), math.exp(lnP), params))


def onset_residual(x0: float, lnP: float, params: Params) -> tuple[float, float, float]:
    """(r, dr/dx0, dr/dlnP): zero where a fully collisional flow with the centreline state (x0, ln P) is at its bed
    onset: x0 = ln eps_i, or for the limit (eps_i = 0) the centreline state at singular ratio SR_FLOOR."""
    if params.eps_i > 0:
        return x0 - math.log(params.eps_i), 1.0, 0.0
    lw0 = _centre_lw(x0, lnP, params)
    sr, sr_x, sr_lw = singular_ratio(x0, lw0, params)
    _, lp_x, lp_lw = log_pressure(x0, lw0, params)  # lw0(x0, lnP) keeps ln p = ln P
    return sr - SR_FLOOR, sr_x - sr_lw * lp_x / lp_lw, sr_lw / lp_lw


def onset_x0(lnP: float, params: Params) -> float:
    """x0 = ln(nu_c - nu(0)) of the bed onset at the wall pressure exp(lnP) (ln eps_i for a fixed offset)."""
    if params.eps_i > 0:
        return math.log(params.eps_i)
    return _floor_root(
        lambda x0: singular_ratio(x0, _centre_lw(x0, lnP, params), params)[0],
        f"the bed onset at p = {math.exp(lnP):.6g}",
    )
