"""The cases of a result file: what `ektdae compare` and `ektdae export` select and read.

A *case* is one steady solution taken from a result file: a solve file is one case, a trace holds one
case per point along the family and a sweep one case per member of its grid. A case is named by a
*spec*, the file name optionally followed by a selection::

    a.nc                  a solve (one case), or every member of a small trace or sweep
    trace.nc:point=3      the point of index 3 of a trace
    trace.nc:point=fold   the fold point of a trace (point=onset: the bed onset)
    sweep.nc:R=12         the member R = 12 of a sweep over R (values, not indices)
    sweep.nc:R=12,point=3 the point 3 of the trace R = 12 of a trace sweep

Profiles are compared on the common grid r = y/R in [0, 1], so chutes of different widths compare.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..model.params import Params, canonical_model
from ..results.dataset import KIND_PLANE_SHEAR, PROFILES, SCALARS, SOLVER_STATE_DIMS, open_dataset, value_text

#: parameters shown beside the scalars: R and the numeric Params fields (the model, a name, is in the
#: legend; a variant's own parameters only where a result records them)
PARAMETERS = ("R", *(f.name for f in fields(Params) if f.name != "model"))


_VARIANT_ONLY = tuple(name for name in PARAMETERS[1:] if getattr(Params(), name) is None and name != "nu_c")


#: a file without a selection expands into at most this many cases
MAX_CASES = 12


#: dimensions along which profiles run (never selected)
PROFILE_DIMS = ("y", "r")


#: named points of a trace: point=fold, point=onset
NAMED_POINTS = {"fold": "is_fold", "onset": "is_onset"}


@dataclass
class Case:
    """One steady solution from a result file: its parameters, scalars and profiles on y/R.

    Attributes
    ----------
    label : str
        The spec that names the case, e.g. ``"trace.nc:point=3"``.
    kind : str
        ``"solve"``, ``"trace"`` or ``"sweep"``: the kind of file it came from.
    params : dict of str to float
        R and the material and wall parameters (see `PARAMETERS`).
    scalars : dict of str to float
        p, Q, h1, h2, nu_bar, ... (NaN for a failed sweep member).
    r : numpy.ndarray
        The grid y/R of the profiles.
    profiles : dict of str to numpy.ndarray
        The `dataset.PROFILES` (nu, s, u, w, q, I) on `r`.
    model : str
        The closure variant (``"ekt"``: the paper's).
    coordinate : str
        What `r` is: ``"y/R"`` for the chute, ``"2y/H"`` (centre plane to wall) for plane shear.
    """

    label: str
    kind: str
    params: dict[str, float]
    scalars: dict[str, float]
    r: np.ndarray
    profiles: dict[str, np.ndarray] = field(default_factory=dict)
    model: str = "ekt"
    coordinate: str = "y/R"

    def profile_on(self, r: np.ndarray, name: str) -> np.ndarray:
        """The profile `name` interpolated linearly onto the grid `r` of y/R."""
        return np.interp(r, self.r, self.profiles[name])


def parse_spec(spec: str) -> tuple[Path, dict[str, str]]:
    """Split a case spec ``FILE[:name=value[,name=value...]]`` into the path and the selection.

    Parameters
    ----------
    spec : str
        A file name, optionally followed by ``:`` and comma-separated ``name=value`` pairs.

    Returns
    -------
    path : pathlib.Path
    selection : dict of str to str
        The values are kept as text (numbers, or ``fold``/``onset`` for ``point``).

    Examples
    --------
    >>> parse_spec("sweep.nc:R=12,point=3")
    (PosixPath('sweep.nc'), {'R': '12', 'point': '3'})
    >>> parse_spec("a.nc")
    (PosixPath('a.nc'), {})
    """
    head, sep, tail = spec.rpartition(":")
    if sep and head and "=" in tail:
        return Path(head), parse_selection(tail.split(","))
    return Path(spec), {}


def parse_selection(items: Iterable[str]) -> dict[str, str]:
    """Parse ``name=value`` items into a selection; raises ValueError on a malformed item.

    Examples
    --------
    >>> parse_selection(["R=12", "point=fold"])
    {'R': '12', 'point': 'fold'}
    """
    out: dict[str, str] = {}
    for item in items:
        name, eq, value = item.partition("=")
        if not eq or not name.strip() or not value.strip():
            raise ValueError(f"selection {item!r} is not of the form name=value (e.g. point=3 or R=12)")
        out[name.strip()] = value.strip()
    return out


#: the first bytes of a netCDF file: classic (CDF) or netCDF-4 (HDF5)
NETCDF_MAGIC = (b"CDF", b"\x89HDF")


def read_result(path: str | Path) -> xr.Dataset:
    """Open an ektdae result file; a missing file, a file that is not netCDF or a netCDF file that is not
    an ektdae result raises FileNotFoundError or ValueError with a one-line message.

    Examples
    --------
    >>> import tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "notes.nc")
    >>> with open(path, "w") as f:
    ...     _ = f.write("not a netCDF file")
    >>> read_result(path)
    Traceback (most recent call last):
    ...
    ValueError: ... is not a netCDF file
    """
    path = Path(path)
    if path.is_file():
        with path.open("rb") as f:
            magic = f.read(4)
        if not magic.startswith(NETCDF_MAGIC):
            raise ValueError(f"{path} is not a netCDF file")
    return open_dataset(path)


def kind_of(spec: str) -> str:
    """The kind of the result file a spec names (its ektdae_kind)."""
    path, _ = parse_spec(spec)
    return str(read_result(path).attrs["ektdae_kind"])


def select_members(ds: xr.Dataset, selection: Mapping[str, str], path: Path) -> xr.Dataset:
    """Apply a selection by coordinate value (point=fold/onset by name); raises ValueError."""
    named = {k: v for k, v in selection.items() if k == "point" and v in NAMED_POINTS}
    for name, text in selection.items():
        if name in named:
            continue
        if name not in member_dims(ds):
            dims = ", ".join(member_dims(ds)) or "none"
            raise ValueError(f"{path}: no dimension {name!r} to select (its dimensions: {dims})")
        values = ds[name].values
        if values.dtype.kind in "OSU":  # a string coordinate (model): by name, a model in its canonical form
            want = canonical_model(text.strip()) if name == "model" else text.strip()
            hit = np.flatnonzero(values.astype(str) == want)
        else:
            try:
                value = float(text)
            except ValueError:
                raise ValueError(f"{path}: {name}={text!r} is not a number") from None
            hit = np.flatnonzero(np.isclose(values.astype(float), value, rtol=1e-9, atol=1e-12))
        if hit.size == 0:
            shown = ", ".join(value_text(v) for v in values[:20]) + (", ..." if values.size > 20 else "")
            raise ValueError(f"{path}: {name}={text} is not in the file ({name}: {shown})")
        ds = ds.isel({name: int(hit[0])})
    for which in named.values():
        flag = ds[NAMED_POINTS[which]]
        if flag.dims != ("point",):
            raise ValueError(f"{path}: point={which} needs every other dimension selected first")
        hit = np.flatnonzero(flag.values == 1)
        if hit.size == 0:
            raise ValueError(f"{path}: the trace has no {which} point")
        ds = ds.isel(point=int(hit[0]))
    return ds


def member_dims(ds: xr.Dataset) -> list[str]:
    """The dimensions along which a result has members: not those of its profiles, nor a trace's solver state
    per point (`dataset.SOLVER_STATE_DIMS`: its shooting unknowns, tangent and scales, for ektdae.stability)."""
    return [str(d) for d in ds.dims if d not in PROFILE_DIMS and d not in SOLVER_STATE_DIMS]


def _value(ds: xr.Dataset, name: str) -> float:
    """A 0-d numeric value of a member; NaN if the member does not hold it."""
    for key in (f"{name}_solution", name):  # a swept Q or p is a coordinate; the solution's own value
        if key in ds.variables and ds[key].ndim == 0 and ds[key].dtype.kind in "fiub":
            return float(ds[key])
    return math.nan


def member_params(ds: xr.Dataset) -> dict[str, float]:
    """The parameters of a member: R (H, nu_mean for plane shear) and the material's."""
    if ds.attrs.get("ektdae_kind") == KIND_PLANE_SHEAR:  # no chute, no bed surface: H, nu_mean, no R, no eps_i
        names = [n for n in PARAMETERS if n not in ("R", "eps_i")]
        head = {"H": float(ds.attrs["H"]), "nu_mean": float(ds.attrs["nu_mean"])}
        return {**head, **{n: float(ds.attrs[f"param_{n}"]) for n in names if f"param_{n}" in ds.attrs}}
    out = {}
    for name in PARAMETERS:
        if name in _VARIANT_ONLY and name not in ds.coords and f"param_{name}" not in ds.attrs:
            continue  # a parameter of a variant this result's model does not use
        if name in ds.coords and ds[name].ndim == 0:
            out[name] = float(ds[name])
        else:
            out[name] = float(ds.attrs.get(name if name == "R" else f"param_{name}", math.nan))
    if "mu" in ds.coords and "nu_c" not in ds.coords:
        out["nu_c"] = math.nan  # the attrs hold nu_c of the base mu, not of this member (nu_c follows mu)
    return out


def _case(member: xr.Dataset, label: str) -> Case:
    kind = str(member.attrs["ektdae_kind"])
    if kind == KIND_PLANE_SHEAR:
        return _plane_shear_case(member, label)
    scalars = {name: _value(member, name) for name in (*SCALARS, "has_bed")}
    if "y" in member.dims:
        r = member["r"].values.astype(float)
        profiles = {k: member[k].values.astype(float) for k in PROFILES if k in member}
    elif "r" in member.dims:
        r = member["r"].values.astype(float)
        profiles = {k: member[f"{k}_profile"].values.astype(float) for k in PROFILES if f"{k}_profile" in member}
    else:
        r, profiles = np.zeros(0), {}
    model = str(member["model"].values) if "model" in member.coords else str(member.attrs.get("param_model", "ekt"))
    params = member_params(member)
    return Case(label=label, kind=kind, params=params, scalars=scalars, r=r, profiles=profiles, model=model)


def _plane_shear_case(ds: xr.Dataset, label: str) -> Case:
    """A plane-shear solve as a case: its profiles on 2y/H (centre plane to wall), its scalars."""
    from ..plane_shear.result import SCALARS as PLANE_SHEAR_SCALARS

    r = ds["y"].values.astype(float) / (0.5 * float(ds.attrs["H"]))
    profiles = {k: ds[k].values.astype(float) for k in PROFILES if k in ds}
    scalars = {k: float(ds[k]) for k in PLANE_SHEAR_SCALARS if k in ds}
    model = str(ds.attrs.get("param_model", "ekt"))
    return Case(label, KIND_PLANE_SHEAR, member_params(ds), scalars, r, profiles, model, coordinate="2y/H")


def case_label(path: Path, at: Mapping[str, Any]) -> str:
    if not at:
        return path.name
    return path.name + ":" + ",".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in at.items())


def members(ds: xr.Dataset) -> Iterable[tuple[dict[str, Any], xr.Dataset]]:
    """Every member of a result: (its coordinates along the non-profile dimensions, its 0-d Dataset).

    A solve is one member with no coordinates; a trace has one member per point, a sweep one per grid
    point (and per trace point for a trace sweep).

    Examples
    --------
    >>> import ektdae
    >>> tr = ektdae.trace(R=5, max_points=3)
    >>> [at for at, _ in members(tr)]
    [{'point': 0}, {'point': 1}, {'point': 2}]
    """
    dims = member_dims(ds)
    for idx in itertools.product(*(range(ds.sizes[d]) for d in dims)):
        member = ds.isel(dict(zip(dims, idx, strict=True)))
        at: dict[str, Any] = {}
        for d, i in zip(dims, idx, strict=True):
            v = member[d].values.item() if d in member.coords else i
            at[d] = int(v) if d == "point" else (float(v) if isinstance(v, float | np.floating) else v)
        if "point" in at and "n_points" in member and at["point"] >= int(member["n_points"]):
            continue  # the NaN padding of a trace sweep's shorter traces
        yield at, member


def load_cases(spec: str, select: Mapping[str, str] | None = None, max_cases: int = MAX_CASES) -> list[Case]:
    """The cases a spec names: one, or every member of the file left unselected (at most `max_cases`).

    Parameters
    ----------
    spec : str
        ``FILE[:name=value,...]`` (see the module docstring).
    select : mapping, optional
        A selection applied first to every file (the spec's own selection overrides it); names that are
        not dimensions of this file are ignored, so ``--select point=2`` also accepts solve files.
    max_cases : int
        Largest number of cases one file may expand into.

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    ValueError
        Not an ektdae result, a bad selection, or too many members left unselected.

    Examples
    --------
    >>> import ektdae, tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "tr.nc")
    >>> ektdae.trace(R=5, max_points=3).to_netcdf(path)
    >>> [c.label for c in load_cases(path + ":point=1")]
    ['tr.nc:point=1']
    >>> len(load_cases(path))
    3
    """
    path, own = parse_spec(spec)
    ds = read_result(path)
    selection = {k: v for k, v in (select or {}).items() if k in ds.dims and k not in SOLVER_STATE_DIMS}
    selection.update(own)
    ds = select_members(ds, selection, path)
    n = math.prod(ds.sizes[d] for d in member_dims(ds))
    if n > max_cases:
        dims = ", ".join(f"{d} ({ds.sizes[d]})" for d in member_dims(ds))
        first = member_dims(ds)[0]
        raise ValueError(
            f"{path} holds {n} cases along {dims}: choose some, e.g. {path}:{first}={ds[first].values.flat[0]}"
        )
    return [_case(member, case_label(path, {**selection, **at})) for at, member in members(ds)]
