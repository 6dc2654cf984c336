"""The bed surface: pressures on both sides, the interface fluctuation velocity, the singular line there.

On the bed side nu = nu_c, on the collisional side nu = nu_c - eps_i (ERRATA 5 in docs/model.md); w is
continuous across the surface, so w_i = exp(lw_i) fixes both pressures.
"""

from __future__ import annotations

import math

from .params import Params
from .regions import bed_pressure_at_surface, collisional_w
from .state import State


def interface_pressures(lw_i: float, params: Params) -> tuple[float, float, float]:
    """(ln P, d lnP / d lw_i, P_bed) at the bed surface for w_i = exp(lw_i)."""
    w = math.exp(lw_i)
    nu = params.nu_c - params.eps_i
    cl = params.kernels.closures
    p = float(cl.pressure_collisional(nu, w, params.e_n, params.nu_c, params.k_n))
    dpdT = float(cl.dp_dT(nu, w, params.e_n, params.nu_c, params.k_n))
    return math.log(p), dpdT * 2.0 * w * w / p, bed_pressure_at_surface(w, params)


def interface_w(P: float, params: Params) -> float:
    """w_i with p_coll(nu_c - eps_i, w_i) = P."""
    return collisional_w(params.nu_c - params.eps_i, P, params)


def interface_singular_ratio(lw_i: float, params: Params) -> float:
    """The relative denominator of (3.11) on the collisional side of the bed surface (0: singular)."""
    lnP, _, _ = interface_pressures(lw_i, params)
    state = [0.0] * len(State)
    state[State.V], state[State.LW] = math.log(params.eps_i), lw_i
    coll = params.kernels.collisional
    ex = dict(zip(coll.EXTRAS, coll.extras(*state, lnP, *params.kernel_args), strict=True))
    return float(ex["singular_ratio"])
