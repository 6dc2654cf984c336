"""A result as one table (`ektdae export --csv`): a row per grid point of each member, or per member."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from ..results.dataset import SOLVER_STATE_DIMS
from ..results.files import write_text
from .members import PROFILE_DIMS, member_dims, member_params, members, parse_spec, read_result, select_members
from .spectra import TABLE_KINDS, table_paths, tables


def to_table(ds: xr.Dataset, scalars_only: bool = False) -> pd.DataFrame:
    """Flatten an ektdae result into one table, as `ektdae export --csv` writes it.

    Each row is one grid point of one member: the member's coordinates (``R``, ``point``, ... for traces
    and sweeps; none for a solve), ``y`` and ``r`` = y/R (a plane-shear solve: ``y``), the parameters (``R``,
    ``e_n``, ... where they are not coordinates; ``H``, ``nu_mean``, ... for plane shear), every profile
    (``nu``, ``u``, ...; a trace's or sweep's ``nu_profile`` is written as ``nu``), then every 0-d quantity
    of the member (p, Q, h1, ..., repeated on each of its rows). A solve gives its own grid of y, a trace or
    sweep the common grid of y/R of its profiles; the NaN padding of a trace sweep's shorter traces is left
    out. With `scalars_only`, one row per member and no profiles.

    Examples
    --------
    >>> import ektdae
    >>> ds = ektdae.solve(R=5, p=2)
    >>> t = to_table(ds)
    >>> len(t) == ds.sizes["y"], list(t.columns[:3])
    (True, ['y', 'r', 'R'])
    >>> to_table(ds, scalars_only=True)[["R", "p"]].round(9).to_dict("records")
    [{'R': 5.0, 'p': 2.0}]
    """
    mdims = member_dims(ds)
    pdim = next((d for d in PROFILE_DIMS if d in ds.dims), None)
    profile_vars = [str(k) for k in ds.data_vars if pdim is not None and pdim in ds[k].dims]
    solver_state = [str(k) for k in ds.data_vars if set(ds[k].dims) & set(SOLVER_STATE_DIMS)]  # not a column
    scalar_vars = [str(k) for k in ds.data_vars if k not in profile_vars and k not in solver_state]
    rows: list[pd.DataFrame] = []
    for at, member in members(ds):
        head = dict(at)
        for name, value in member_params(member).items():
            head.setdefault(name, value)
        values = {k: member[k].values.item() for k in scalar_vars}
        if scalars_only or pdim is None:
            rows.append(pd.DataFrame([{**head, **values}]))
            continue
        grid: dict[str, np.ndarray] = {}
        if pdim == "y":
            grid["y"] = member["y"].values
            if "r" in member:  # a chute's y/R (plane shear has its y only)
                grid["r"] = member["r"].values
        else:
            R = member["R"].values.item() if "R" in member.coords else float(member.attrs["R"])
            grid["y"] = member["r"].values * R
            grid["r"] = member["r"].values
        # a trace's or sweep's nu_profile on r is the column nu (a plane-shear p_profile keeps its name beside p)
        prof = {(k.removesuffix("_profile") if pdim == "r" else k): member[k].values for k in profile_vars}
        n = len(grid["y"])
        block = {**{k: [v] * n for k, v in head.items()}, **grid, **prof, **{k: [v] * n for k, v in values.items()}}
        rows.append(pd.DataFrame(block))
    table = pd.concat(rows, ignore_index=True)
    first = [*mdims, "y", "r"] if not scalars_only and pdim is not None else list(mdims)
    rest = [c for c in table.columns if c not in first]
    return table[[c for c in first if c in table.columns] + rest]


def export_csv(
    spec: str, out: str | Path | None = None, scalars_only: bool = False, table: str | None = None
) -> Path | None:
    """Write a result (or the members a spec selects) as CSV; returns the path written (None for out="-":
    standard output). A stability result is several tables (`spectra.tables`): each is written beside `out`
    (stab.csv -> stab.modes.csv, stab.eigenfunctions.csv, ...; the first path is returned), or only `table`.

    Parameters
    ----------
    spec : str
        ``FILE[:name=value,...]``: the file, optionally with a selection of members (as for `load_cases`).
    out : str or pathlib.Path, optional
        The CSV to write; default: the file's name with the suffix ``.csv`` (``.scalars.csv`` with
        `scalars_only`) beside it.
    scalars_only : bool
        One row per member, without the profiles. See `to_table` for the layout. For a stability result:
        the tables without the eigenfunctions.
    table : str, optional
        A stability result's table to write (modes, eigenfunctions, surface, check, convergence, points).

    Examples
    --------
    >>> import ektdae, tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "a.nc")
    >>> ektdae.solve(R=5, p=2).to_netcdf(path)
    >>> export_csv(path, scalars_only=True).name
    'a.scalars.csv'
    """
    written = export(spec, out, scalars_only, table)
    return written[0] if written else None


def export(
    spec: str, out: str | Path | None = None, scalars_only: bool = False, table: str | None = None
) -> list[Path]:
    """`export_csv`, returning every file written (none for standard output)."""
    path, own = parse_spec(spec)
    ds = select_members(read_result(path), own, path)
    if out is None:
        out = path.with_suffix(".scalars.csv" if scalars_only else ".csv")
    if ds.attrs["ektdae_kind"] in TABLE_KINDS:
        return _export_tables(ds, path, out, scalars_only, table)
    if table is not None:
        kinds = ", ".join(TABLE_KINDS)
        raise ValueError(f"table = {table!r}: {path} is one table (tables are those of {kinds} results)")
    return _write(to_table(ds, scalars_only=scalars_only).to_csv(index=False), out)


def _write(text: str, out: str | Path) -> list[Path]:
    if str(out) == "-":  # standard output, as for other command-line tools
        sys.stdout.write(text)
        sys.stdout.flush()
        return []
    return [write_text(out, text)]


def _export_tables(st: xr.Dataset, path: Path, out: str | Path, scalars_only: bool, table: str | None) -> list[Path]:
    """The tables of a stability (or absolute-instability, spatial-growth) result, each to its own file beside out
    (or the one named, to out)."""
    found = tables(st)
    if scalars_only:
        found = {k: v for k, v in found.items() if "y" not in v.columns}
    if table is not None:
        if table not in found:
            raise ValueError(f"table = {table!r} is not one of {path}'s: {', '.join(found)}")
        return _write(found[table].to_csv(index=False), out)
    if str(out) == "-":
        raise ValueError(f"{path} holds {len(found)} tables ({', '.join(found)}): choose one for standard output")
    return [write_text(p, found[name].to_csv(index=False)) for name, p in table_paths(Path(out), found).items()]
