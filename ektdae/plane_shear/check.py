"""The identities of a plane-shear result, recomputed from the Dataset alone, and the check that refuses a
result that fails them."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ..errors import SolveError
from ..model.state import N_STATE, State
from ..results.dataset import params_of
from .problem import BUMPY, ImposedWall, as_plane_shear, wall_conditions

#: Relative tolerance of the identities checked on a result (uniform p and s, the mean, the wall conditions).
IDENTITY_TOL = 1e-8


def _wall_of(ds: xr.Dataset) -> ImposedWall | str:
    return ImposedWall(ds.attrs["wall_u"], ds.attrs["wall_T"]) if ds.attrs["wall"] == "imposed" else BUMPY


def identity_errors(ds: xr.Dataset) -> dict[str, float]:
    """The identities of a plane-shear result, from the Dataset alone: the spread of p(nu, T) (2.3) and of s
    relative to their values, the error of the mean volume fraction, and the wall residuals."""
    a = ds.attrs
    params = as_plane_shear(params_of(ds))
    p = float(ds.p)
    Y = np.zeros(N_STATE)
    Y[State.X] = math.log(params.nu_c - float(ds.nu[-1]))
    Y[State.S], Y[State.U] = float(ds.s[-1]), float(ds.u[-1])
    Y[State.Z] = float(ds.q[-1] / ds.T[-1])
    Y[State.LW] = 0.5 * math.log(float(ds.T[-1]))
    Fw, _ = wall_conditions(_wall_of(ds), Y, params)
    return {
        "pressure_spread": float(np.max(np.abs(ds.p_profile.values / p - 1.0))),
        "shear_stress_spread": float(np.max(np.abs(ds.s.values / float(ds.s_wall) - 1.0))),
        "mean_volume_fraction": abs(float(ds.nu_mean_solution) - float(a["nu_mean"])),
        "wall_condition_1": abs(float(Fw[0])),
        "wall_condition_2": abs(float(Fw[1])),
        "centre_velocity": abs(float(ds.u[0])),
        "centre_energy_flux": abs(float(ds.q[0])),
    }


def check_plane_shear(ds: xr.Dataset, tol: float = IDENTITY_TOL) -> None:
    """Raise SolveError(check_failed) naming every identity of the result that is off by more than tol."""
    errors = identity_errors(ds)
    failed = {k: v for k, v in errors.items() if not v <= tol}
    if failed:
        said = ", ".join(f"{k} = {v:.3g}" for k, v in failed.items())
        raise SolveError(f"plane-shear result fails its identities (tolerance {tol:g}): {said}", reason="check_failed")
