"""The two regions of the chute as DAEs (their structure, named failure events, consistent starts).

A region is a semi-explicit index-1 DAE built from the generated kernels (see symbolic/regions.py):

    collisional flow  state (x, s, u, z, lw, I), x = ln(nu_c - nu), lw algebraic: ln p(nu, w) = ln P
    erodible bed      state (nu, s, u, z, lw, I), nu algebraic: p_bed(nu, w) = P_bed

The consistent start of an integration (the algebraic component from the pressure equation, y' from the
closed-form rates, and the start of the variational columns) is computed here; `compiled` turns the
kernels into IDA's callbacks and `integrate` runs IDA.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from .._generated import bed as _bed
from .._generated import collisional as _coll
from .params import Params
from .state import N_STATE, State

COLLISIONAL = "collisional"
BED = "bed"

#: Loss-of-physical-state thresholds for the collisional flow.
LW_MIN = math.log(1e-12)  # w -> 0
NU_MIN = 1e-6  # nu -> 0
SINGULAR_RATIO_MIN = 1e-6  # relative denominator of (3.11) -> 0


@dataclass(frozen=True)
class RegionSpec:
    """The structure of a region's DAE, the same in every closure variant (its kernels: `region_kernels`)."""

    name: str
    algebraic: int
    differential: tuple[int, ...]
    event_names: tuple[str, ...]


def region_kernels(region: str, params: Params) -> ModuleType:
    """The generated kernel module of a region for the closure variant of params (Params.kernels).

    Models with the same closures in the slots the region depends on share one module (the bed: every model),
    so `compile_region` compiles it once for all of them and numba caches it once.
    """
    return getattr(params.kernels, region)


REGIONS = {
    COLLISIONAL: RegionSpec(
        COLLISIONAL,
        _coll.ALGEBRAIC_INDEX,
        tuple(i for i in range(N_STATE) if i != _coll.ALGEBRAIC_INDEX),
        ("w_vanishes", "nu_vanishes", "nu_reaches_nu_c", "singular_line"),
    ),
    BED: RegionSpec(
        BED,
        _bed.ALGEBRAIC_INDEX,
        tuple(i for i in range(N_STATE) if i != _bed.ALGEBRAIC_INDEX),
        ("bed_surface",),
    ),
}


# --- consistent initial states ------------------------------------------------------------------


def collisional_w(nu: float, P: float, params: Params) -> float:
    """w with p_collisional(nu, w) = P (2.3), in closed form (generated: symbolic/regions.py)."""
    return params.kernels.collisional.w_of_pressure(nu, P, *params.kernel_args)


def collisional_w_from_x(x: float, P: float, params: Params) -> float:
    """As collisional_w, with nu = nu_c - exp(x) (nu is formed in floating point, then G(nu) as usual)."""
    nu = params.nu_c - math.exp(x)
    return collisional_w(nu, P, params)


def bed_nu(w: float, P_bed: float, params: Params) -> float:
    """nu with p_bed(nu, w) = P_bed (2.12): linear in nu (generated: symbolic/regions.py)."""
    return params.kernels.bed.nu_of_pressure(w, P_bed, *params.kernel_args)


def bed_pressure_at_surface(w_i: float, params: Params) -> float:
    """P_bed = p_bed(nu_c, w_i) (2.12) (generated: symbolic/regions.py)."""
    return params.kernels.bed.surface_pressure(w_i, *params.kernel_args)


def consistent_start(region: str, diff_state: np.ndarray, pressure: float, params: Params) -> np.ndarray:
    """Full 6-state from the five differential components, solving the algebraic pressure equation.

    diff_state is ordered as REGIONS[region].differential; pressure is ln P (collisional) or P_bed.
    """
    spec = REGIONS[region]
    Y = np.empty(N_STATE)
    Y[list(spec.differential)] = diff_state
    if region == COLLISIONAL:
        Y[State.LW] = math.log(collisional_w_from_x(float(Y[State.X]), math.exp(pressure), params))
    else:
        Y[State.NU] = bed_nu(math.exp(float(Y[State.LW])), pressure, params)
    return Y


def derivative(region: str, Y: np.ndarray, pressure: float, params: Params) -> np.ndarray:
    """Consistent y' (the algebraic component from its closed-form rate)."""
    k = region_kernels(region, params)
    args = (*Y.tolist(), pressure, *params.kernel_args)
    F = np.array(k.rhs(*args), dtype=float)
    ex = dict(zip(k.EXTRAS, k.extras(*args), strict=True))
    if region == COLLISIONAL:
        F[State.LW] = ex["dlw"]
    else:
        F[State.NU] = ex["dnu"]
    return F


def start_with_sensitivities(
    region: str, Y0: np.ndarray, pressure: float, params: Params, sensitivities: bool, pressure_column: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The consistent IDA start (y, y') of one segment: the state, then its sensitivity columns."""
    spec = REGIONS[region]
    Yp0 = derivative(region, Y0, pressure, params)
    if not sensitivities:
        return Y0, Yp0
    args = (*Y0.tolist(), pressure, *params.kernel_args)
    kernels = region_kernels(region, params)
    A = np.asarray(kernels.jac(*args)).reshape(N_STATE, N_STATE)
    bp = np.asarray(kernels.jac_p(*args))
    eye = np.eye(N_STATE)
    cols = [eye[i] for i in spec.differential]
    forcing = [np.zeros(N_STATE) for _ in cols]
    if pressure_column:
        cols.append(np.zeros(N_STATE))
        forcing.append(bp)
    ia = spec.algebraic
    S0, Sp0 = [], []
    for col, fb in zip(cols, forcing, strict=True):
        col = col.copy()
        # the algebraic component follows from 0 = g_y S + g_p
        col[ia] = -(A[ia] @ col - A[ia, ia] * col[ia] + fb[ia]) / A[ia, ia]
        sp_ = A @ col + fb
        sp_[ia] = 0.0
        S0.append(col)
        Sp0.append(sp_)
    return np.concatenate([Y0, *S0]), np.concatenate([Yp0, *Sp0])
