"""The xarray schema of ektdae results: names, units, long names, attrs; netCDF read and write."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ._version import __version__

KIND_SOLVE = "solve"
KIND_TRACE = "trace"
KIND_SWEEP = "sweep"

#: name -> (units, long_name). Units are those of the scaling by d, rho_s and g (docs/model.md).
VARIABLES: dict[str, tuple[str, str]] = {
    "y": ("d", "distance from the centreline"),
    "r": ("1", "scaled distance from the centreline y/R"),
    "nu": ("1", "solid volume fraction"),
    "s": ("rho_s g d", "shear stress sigma_xy"),
    "u": ("(g d)^(1/2)", "mean velocity along the chute"),
    "q": ("rho_s (g d)^(3/2)", "flux of fluctuation energy across the chute"),
    "w": ("(g d)^(1/2)", "fluctuation velocity T^(1/2)"),
    "T": ("g d", "granular temperature"),
    "I": ("(g d)^(1/2) d", "partial volume flow rate int_0^y nu u dy"),
    "region": ("1", "flow region (bed or collisional)"),
    "gamma": ("rho_s g^(3/2) d^(1/2)", "collisional rate of dissipation of fluctuation energy"),
    "L": ("d", "correlation length (2.9) or chain length (2.16) in the bed"),
    "singular_ratio": ("1", "relative denominator of (3.11); 0 on its singular line"),
    "p": ("rho_s g d", "wall pressure (uniform in the collisional flow)"),
    "p_bed": ("rho_s g d", "pressure in the erodible bed (NaN without a bed)"),
    "pressure_jump": ("1", "relative pressure jump across the bed surface (p_bed - p)/p_bed (0 without a bed)"),
    "Q": ("(g d)^(1/2) d", "total volume flow rate over the half width I(R)"),
    "h1": ("d", "width of the collisional flow"),
    "h2": ("d", "width of the erodible bed"),
    "nu_bar": ("1", "mean volume fraction over the half width"),
    "nu_bar_coll": ("1", "mean volume fraction of the collisional flow"),
    "u_bar_coll": ("(g d)^(1/2)", "mean velocity of the collisional flow"),
    "u_bar": ("(g d)^(1/2)", "mean velocity over the half width"),
    "w_bar_coll": ("(g d)^(1/2)", "mean fluctuation velocity of the collisional flow"),
    "u_bar_bed": ("(g d)^(1/2)", "mean velocity of the erodible bed (NaN without a bed)"),
    "u_slip": ("(g d)^(1/2)", "slip velocity at the wall u(R)"),
    "u_centre": ("(g d)^(1/2)", "velocity at the centreline u(0)"),
    "nu_centre": ("1", "volume fraction at the centreline"),
    "w_wall": ("(g d)^(1/2)", "fluctuation velocity at the wall"),
    "dissipation_bulk": ("rho_s g^(3/2) d^(3/2)", "collisional dissipation integrated over the half width"),
    "dissipation_wall": ("rho_s g^(3/2) d^(3/2)", "dissipation at the bumpy wall D (4.4)"),
    "bed_shear_work": ("rho_s g^(3/2) d^(3/2)", "shear working in the bed, neglected in (3.18)"),
    "singular_min": ("1", "closest approach to the singular line of (3.11): min of singular_ratio"),
    "has_bed": ("1", "whether the solution has an erodible bed"),
    # traces (ektdae.trace)
    "Q_max": ("(g d)^(1/2) d", "maximum steady flow rate (the fold of Q(p))"),
    "p_fold": ("rho_s g d", "wall pressure at the fold"),
    "p_onset": ("rho_s g d", "wall pressure at the bed onset (NaN if none was met)"),
    "Q_onset": ("(g d)^(1/2) d", "flow rate at the bed onset (NaN if none was met)"),
    "branch": ("1", "solution branch: low (below the fold pressure), fold, high"),
    "dlnQ_dlnp": ("1", "slope d ln Q / d ln p along the family"),
    "is_fold": ("1", "1 at the fold point"),
    "is_onset": ("1", "1 at the bed-onset point"),
}

SCALARS = (
    "p",
    "p_bed",
    "pressure_jump",
    "Q",
    "h1",
    "h2",
    "nu_bar",
    "nu_bar_coll",
    "u_bar_coll",
    "u_bar",
    "w_bar_coll",
    "u_bar_bed",
    "u_slip",
    "u_centre",
    "nu_centre",
    "w_wall",
    "dissipation_bulk",
    "dissipation_wall",
    "bed_shear_work",
    "singular_min",
)


def annotate(ds: xr.Dataset) -> xr.Dataset:
    """Attach units and long_name to every known variable and coordinate."""
    for name in list(ds.variables):
        if name in VARIABLES:
            units, long_name = VARIABLES[name]
            ds[name].attrs.setdefault("units", units)
            ds[name].attrs.setdefault("long_name", long_name)
    return ds


def clean_attrs(attrs: dict[str, Any]) -> dict[str, Any]:
    """netCDF-safe attrs: numbers, strings and 1-d numeric arrays; dicts as JSON; bools as ints."""
    out: dict[str, Any] = {}
    for k, v in attrs.items():
        if isinstance(v, bool | np.bool_):
            out[k] = int(v)
        elif isinstance(v, dict | list | tuple) and not (
            isinstance(v, list | tuple) and v and all(isinstance(x, int | float) for x in v)
        ):
            out[k] = json.dumps(v, default=float)
        elif v is None:
            out[k] = "none"
        elif isinstance(v, np.ndarray):
            out[k] = v.astype(float)
        else:
            out[k] = v
    return out


def base_attrs(kind: str) -> dict[str, Any]:
    return {
        "ektdae_kind": kind,
        "ektdae_version": __version__,
        "Conventions": "CF-1.10",
        "title": f"ektdae {kind}: extended kinetic theory of granular flow in a vertical chute",
        "source": "ektdae (IDA via scikit-sundae, multiple shooting with scipy.optimize.root)",
    }


def open_dataset(path: str | Path) -> xr.Dataset:
    """Open an ektdae result written with `ds.to_netcdf(path)`; loads it fully and closes the file."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such file: {path}")
    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except Exception as exc:
        raise ValueError(f"{path} is not a readable netCDF file ({exc})") from exc
    if "ektdae_kind" not in ds.attrs:
        raise ValueError(f"{path} is not an ektdae result (no 'ektdae_kind' attribute)")
    for name in list(ds.data_vars):
        if ds[name].dtype.kind in "OS":  # netCDF variable-length strings come back as objects
            attrs = dict(ds[name].attrs)
            ds[name] = ds[name].astype(str)
            ds[name].attrs = attrs
    return ds
