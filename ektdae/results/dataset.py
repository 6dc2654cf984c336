"""The xarray schema of ektdae results: names, units, long names, attrs; safe netCDF read and write.

The one schema: every variable name an ektdae result may hold is in VARIABLES, with its units and long
name; derived names (`nu_profile`, `Q_solution`, a swept coordinate) take theirs from it (`annotate`).
The parameters of a result are its `param_<field>` attributes, one per `Params` field (`param_attrs`,
`params_of`). Every file is written to a temporary file in its folder and renamed into place
(`write_netcdf`, `atomic_output`), so that an interrupted write never leaves a truncated file under
the final name (`ektdae.results.files`, whose writers this module re-exports); `open_dataset` checks the schema of
what it reads.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._version import __version__
from ..model.params import Params
from .files import (  # noqa: F401 - the writers, re-exported: `ektdae.results.dataset.write_netcdf` is where users find them
    atomic_output,
    check_writable,
    interrupts_deferred,
    output_path,
    write_netcdf,
    write_text,
)

if TYPE_CHECKING:
    import xarray as xr

    from .record import Record

KIND_SOLVE = "solve"
KIND_TRACE = "trace"
KIND_SWEEP = "sweep"
KIND_PLANE_SHEAR = "plane-shear"  # a solution of the plane-shear geometry (ektdae.plane_shear)
KIND_STABILITY = "stability"  # ektdae.stability (the kind's name is also ektdae.stability.api.KIND_STABILITY)
KIND_ABSOLUTE = "absolute-instability"  # ektdae.absolute_instability (ektdae.stability.absolute)
KIND_SPATIAL = "spatial-growth"  # ektdae.spatial_growth (ektdae.stability.absolute)
#: The dimensions of a trace's solver state per point (its shooting unknowns, tangent and residual scales, from
#: which ektdae.stability re-integrates each point): not cases of a comparison, an export or a sweep.
SOLVER_STATE_DIMS = ("unknown", "state")


def without_solver_state(ds: xr.Dataset) -> xr.Dataset:
    """The Dataset without the variables on SOLVER_STATE_DIMS (what comparisons, exports and sweeps read)."""
    names = [n for n, v in ds.variables.items() if set(v.dims) & set(SOLVER_STATE_DIMS)]
    return ds.drop_vars(names)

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
    "interface_offset": (
        "1",
        "nu_c - nu on the collisional side of the bed surface: eps_i, or the limit's at eps_i = 0 (NaN without bed)",
    ),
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
    "has_bed": ("1", "whether the solution has an erodible bed (1 yes, 0 no; -1 in a sweep: no solution)"),
    # traces (ektdae.trace)
    "Q_max": ("(g d)^(1/2) d", "maximum steady flow rate (the fold of Q(p))"),
    "p_fold": ("rho_s g d", "wall pressure at the fold"),
    "p_onset": ("rho_s g d", "wall pressure at the bed onset (NaN if none was met)"),
    "Q_onset": ("(g d)^(1/2) d", "flow rate at the bed onset (NaN if none was met)"),
    "branch": ("1", "solution branch: low (below the fold pressure), fold, high"),
    "dlnQ_dlnp": ("1", "slope d ln Q / d ln p along the family"),
    "is_fold": ("1", "1 at the fold point"),
    "is_onset": ("1", "1 at the bed-onset point"),
    "arclength": ("1", "arclength along the family in (ln p, ln Q), from the first point"),
    # the chute and the material (attrs param_<name>; coordinates when swept)
    "R": ("d", "half width of the chute"),
    "e_n": ("1", "normal coefficient of restitution"),
    "mu": ("1", "coefficient of sliding friction"),
    "k_n": ("1", "dimensionless contact stiffness"),
    "theta": ("rad", "wall bumpiness"),
    "nu_c": ("1", "critical volume fraction"),
    "eps_i": ("1", "interface offset at the bed surface"),
    "model": ("1", "closure variant (ekt: the paper's; kt, torquato, johnson-jackson and their compositions)"),
    "specularity": ("1", "specularity coefficient phi' of the Johnson & Jackson wall"),
    "wall_restitution": ("1", "particle-wall coefficient of restitution e_w of the Johnson & Jackson wall"),
    # sweeps (ektdae.sweep) and runs (ektdae.runs.runner)
    "failed": ("1", "1 if the point failed (no solution), 0 if it converged"),
    "failure_reason": ("1", "why the point failed: reason code and message ('' if it converged)"),
    "residual_max": ("1", "max scaled shooting residual of the converged solution"),
    "wall_time_s": ("s", "wall time of the solve or trace"),
    "n_points": ("1", "number of points of the trace (0 if it failed)"),
    "stop_reason": ("1", "why the trace stopped ('' if it failed)"),
    "corrections": ("1", "number of Newton corrections of the trace (-1 if it failed)"),
    "point": ("1", "index of the point along the family"),
    "shooting_unknowns": ("1", "the shooting unknowns X of the point (NaN-padded)"),
    "shooting_tangent": ("1", "the tangent dX/dlnp of the family at the point (NaN-padded)"),
    "state_scales": ("1", "the residual scales of the state components the point was solved with"),
    "unknown": ("1", "index of a shooting unknown"),
    "state": ("1", "index of a state component (x or nu, s, u, z, lw, I)"),
}

#: what a derived name adds to the long name of the variable it derives from
DERIVED = {
    "_profile": " on the common y/R grid",
    "_solution": " of the solution (the swept value, to the solver tolerance)",
}

#: the common grid of r = y/R on which traces and sweeps store the profiles of their solutions
N_R = 101
PROFILES = ("nu", "s", "u", "w", "q", "I")

SCALARS = (
    "p",
    "p_bed",
    "pressure_jump",
    "interface_offset",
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


#: the scalars of a solve that its summary (`ektdae info`) prints
SUMMARY_SCALARS = ("p", "p_bed", "pressure_jump", "Q", "h1", "h2", "nu_bar", "u_centre", "u_slip")

#: what open_dataset requires of each kind of result, (variables, attrs): what `info` and `plot` read
REQUIRED: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    KIND_SOLVE: (
        ("r", "region", *PROFILES, "has_bed", *SUMMARY_SCALARS),
        ("R",),
    ),
    KIND_TRACE: (("p", "Q", "has_bed", "Q_max", "p_fold", "p_onset", "Q_onset"), ("R",)),
    KIND_SWEEP: (("failed", "failure_reason"), ("sweep_kind", "swept_dims")),
    KIND_PLANE_SHEAR: (("nu", "u", "T", "q", "s", "p", "nu_mean_solution"), ("geometry", "H", "nu_mean", "wall")),
    KIND_STABILITY: (("growth_rate", "frequency", "phase_speed", "parity"), ("R", "base_kind")),
    KIND_ABSOLUTE: (("k0", "sigma0", "absolute_growth_rate", "regime"), ("R", "base_kind")),
    KIND_SPATIAL: (("omega", "k_spatial", "spatial_growth_rate", "downstream"), ("R", "base_kind")),
}


def annotate(ds: xr.Dataset, swept: tuple[str, ...] | list[str] = ()) -> xr.Dataset:
    """Attach units and long_name from VARIABLES to every known variable, derived name and swept coordinate.

    Attributes already present are kept; a swept coordinate's long name says so.
    """
    for name in list(ds.variables):
        entry = VARIABLES.get(name)
        suffix = ""
        if entry is None:
            for end, text in DERIVED.items():
                if name.endswith(end) and name[: -len(end)] in VARIABLES:
                    entry, suffix = VARIABLES[name[: -len(end)]], text
                    break
        if entry is None:
            continue
        units, long_name = entry
        if name in swept:
            suffix = " (swept)"
        ds[name].attrs.setdefault("units", units)
        ds[name].attrs.setdefault("long_name", long_name + suffix)
    return ds


def value_text(value: Any) -> str:
    """A coordinate value as text: a number with :g, a string (a model name) as it is."""
    if hasattr(value, "values"):
        value = value.values
    if isinstance(value, np.ndarray):
        value = value.item()
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str):
        return value
    if isinstance(value, int | np.integer):
        return str(int(value))
    return f"{float(value):g}"


def common_r() -> np.ndarray:
    """The common grid of r = y/R (N_R points from the centreline to the wall)."""
    return np.linspace(0.0, 1.0, N_R)


def profiles_on_r(ds: xr.Dataset | Record, r: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The PROFILES of a solve Dataset (or Record) interpolated onto r (default common_r()), and its region there."""
    r = common_r() if r is None else np.asarray(r, dtype=float)
    rr = ds["r"].values
    out = {k: np.interp(r, rr, ds[k].values) for k in PROFILES}
    if int(ds["has_bed"]):
        bed_r = float(ds["h2"]) / float(ds.attrs["R"])
        out["region"] = np.where(r <= bed_r, "bed", "collisional")
    else:
        out["region"] = np.full(len(r), "collisional")
    return out


#: Params fields that every result records; the others (variant-only) only where the model uses them.
_ALWAYS = ("e_n", "mu", "k_n", "theta", "nu_c", "eps_i", "model")


def param_attrs(params: Params) -> dict[str, float | str]:
    """The parameters of a result as attrs (the one stored form): param_<field> for every Params field the
    model uses (numbers as floats, the model name as a string), and the model's kernel hash."""
    out: dict[str, float | str] = {}
    for k, v in asdict(params).items():
        if v is not None:
            out[f"param_{k}"] = v if isinstance(v, str) else float(v)
    out["model_hash"] = params.kernels.model_hash
    return out


def params_of(ds: xr.Dataset) -> Params:
    """The Params that made a result, from its ``param_<field>`` attrs (or the ``params`` JSON of older files).

    Parameters
    ----------
    ds : xarray.Dataset
        A solve, trace or sweep result.

    Returns
    -------
    Params

    Examples
    --------
    >>> import ektdae
    >>> ds = ektdae.solve(5.0, p=2.0, params=ektdae.Params(e_n=0.9))
    >>> ektdae.params_of(ds).e_n
    0.9
    """
    a = ds.attrs
    if all(f"param_{k}" in a for k in _ALWAYS if k != "model"):
        kw: dict[str, Any] = {}
        for f in fields(Params):
            key = f"param_{f.name}"
            if key in a:
                v = a[key]
                kw[f.name] = str(v) if f.name == "model" else float(v)
        return Params(**kw)
    if "params" in a:
        return Params(**json.loads(a["params"]))
    missing = [f"param_{k}" for k in _ALWAYS if f"param_{k}" not in a]
    raise ValueError(f"the result records no parameters (missing attrs {', '.join(missing)})")


@dataclass(frozen=True)
class StoredSolution:
    """What a solve Dataset records of its shooting solution: the attrs that warm starts and `check` read
    (written by `solution.build_record`), parsed in this one place."""

    R: float
    has_bed: bool
    segments: tuple[int, int]
    unknowns: np.ndarray
    scales: np.ndarray
    tangent: np.ndarray | None
    given: str
    given_value: float
    branch: str
    rtol: float
    atol: float
    root_tol: float
    p: float
    Q: float
    dlnQ_dlnp: float


def stored_solution(ds: xr.Dataset) -> StoredSolution:
    """The shooting solution a solve Dataset records; KeyError naming a missing attribute or variable,
    ValueError (TypeError) for one that does not parse."""
    a = ds.attrs
    segments = json.loads(a["segments"]) if isinstance(a["segments"], str) else list(a["segments"])
    return StoredSolution(
        R=float(a["R"]),
        has_bed=bool(int(a["has_bed"])),
        segments=(int(segments[0]), int(segments[1])),
        unknowns=np.asarray(a["shooting_unknowns"], dtype=float),
        scales=np.asarray(a["state_scales"], dtype=float),
        tangent=np.asarray(a["shooting_tangent"], dtype=float) if "shooting_tangent" in a else None,
        given=str(a["given"]),
        given_value=float(a["given_value"]),
        branch=str(a["branch"]),
        rtol=float(a["ida_rtol"]),
        atol=float(a["ida_atol"]),
        root_tol=float(a["root_tol"]),
        p=float(ds["p"]),
        Q=float(ds["Q"]),
        dlnQ_dlnp=float(ds["dlnQ_dlnp"]) if "dlnQ_dlnp" in ds else float("nan"),
    )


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
    """The attrs every result carries: its kind, the package version, CF conventions, title, source."""
    return {
        "ektdae_kind": kind,
        "ektdae_version": __version__,
        "Conventions": "CF-1.10",
        "title": f"ektdae {kind}: extended kinetic theory of granular flow in a vertical chute",
        "source": "ektdae (IDA via scikit-sundae, multiple shooting with scipy.optimize.root)",
        "references": "Islam, Jenkins & Das (2022), Extended kinetic theory for granular flow in a vertical chute, "
        "J. Fluid Mech.",
    }


# --- reading --------------------------------------------------------------------------------------


def open_dataset(path: str | Path) -> xr.Dataset:
    """Open an ektdae result (any netCDF file written by ektdae); loads it fully and closes the file.

    Parameters
    ----------
    path : str or path-like
        The netCDF file.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        Not a readable ektdae result, or lacking what its kind requires (``REQUIRED``).

    Examples
    --------
    >>> import ektdae, tempfile, pathlib
    >>> ds = ektdae.solve(5.0, p=2.0)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "x.nc"
    >>> ds.to_netcdf(path)
    >>> ektdae.open_dataset(path).attrs["ektdae_kind"]
    'solve'
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such file: {path}")
    try:
        ds = _read(path)
    except Exception as exc:
        raise ValueError(f"{path} is not a readable netCDF file ({exc})") from exc
    if "ektdae_kind" not in ds.attrs:
        raise ValueError(f"{path} is not an ektdae result (no 'ektdae_kind' attribute)")
    validate(ds, str(path))
    for name in list(ds.data_vars):
        if ds[name].dtype.kind in "OS":  # netCDF variable-length strings come back as objects
            attrs = dict(ds[name].attrs)
            ds[name] = ds[name].astype(str)
            ds[name].attrs = attrs
    return ds


def _read(path: Path) -> xr.Dataset:
    """The file loaded; complex variables (a stability result at complex k) back as complex, where xarray and
    netCDF4 are recent enough to read them (auto_complex: xarray >= 2024.10, netCDF4 >= 1.7)."""
    import xarray as xr

    try:
        opened = xr.open_dataset(path, engine="netcdf4", auto_complex=True)
    except TypeError:  # an older xarray or netCDF4: no complex variables, the rest as before
        opened = xr.open_dataset(path)
    with opened as ds:
        return ds.load()


def validate(ds: xr.Dataset, where: str = "the Dataset") -> None:
    """Raise ValueError naming what an ektdae result lacks of the variables and attrs its kind requires."""
    kind = ds.attrs.get("ektdae_kind")
    if kind not in REQUIRED:
        raise ValueError(f"{where}: unknown ektdae_kind {kind!r} (known: {', '.join(REQUIRED)})")
    names, attrs = REQUIRED[kind]
    missing = [n for n in names if n not in ds.variables]
    missing_attrs = [a for a in attrs if a not in ds.attrs]
    if missing or missing_attrs:
        what = []
        if missing:
            what.append(f"variables {', '.join(missing)}")
        if missing_attrs:
            what.append(f"attributes {', '.join(missing_attrs)}")
        raise ValueError(f"{where} is an ektdae {kind} result without its {' and '.join(what)}")
