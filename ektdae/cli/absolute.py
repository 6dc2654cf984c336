"""`ektdae absolute FILE`: absolute or convective instability of a solve or trace result, from the command line.

The conventions of `ektdae.cli`: bad input or files are one line on stderr with exit code 2; no pinch point
found (for a family: at no point) is exit 3; the output is checked to be writable before any work and written
atomically. A family runs as jobs of the runner (`--jobs`, `--scheduler`), its finished jobs kept in a store
(`--store`, default OUTPUT.parts with -o) that `--resume` reuses.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only: the parsers import no xarray
    import xarray as xr


def add_parser(sub) -> None:
    """The `absolute` subcommand on the subparsers of `ektdae.cli`."""
    s = sub.add_parser(
        "absolute",
        help="absolute or convective instability of a solve or trace result (the pinch point, the packet's edges)",
        description="The saddle point k0 of sigma(k) that pinches, sigma0 = sigma(k0), the class (stable, "
        "convective, absolute) and the speeds of the wavepacket's edges, of a steady solution or of every point "
        "of a family (continued from point to point). Prints a summary and writes the Dataset with -o.",
    )
    s.add_argument("file", help="a result of 'ektdae solve' or 'ektdae trace'")
    s.add_argument("--k", help="real wavenumbers of the temporal scan, increasing (default: 0 and 36 from 1e-4 to 3)")
    s.add_argument("--n", type=int, help="Chebyshev degree per piece (default: the library's)")
    s.add_argument("--parity", choices=("both", "symmetric", "antisymmetric"), default="both")
    s.add_argument("--no-check", action="store_true", help="skip the eigenvalue at k0 at 1.5 n")
    s.add_argument("--jobs", type=int, default=1, help="local worker processes over a family's jobs (default 1)")
    s.add_argument("--scheduler", help="address of a dask.distributed scheduler (tcp://...) instead of local processes")
    s.add_argument("--points-per-job", type=int, help="consecutive points of a family per job (default 12)")
    s.add_argument("--store", help="folder of a family's finished jobs (default OUTPUT.parts with -o)")
    s.add_argument("--resume", action="store_true", help="reuse the finished jobs in the store")
    s.add_argument("-o", "--output", help="write the Dataset to this netCDF file")
    s.set_defaults(func=run)


def _z(v) -> str:
    z = complex(v)
    return "-" if not math.isfinite(z.real) else f"{z.real:.5g}{z.imag:+.5g}i"


def _f(v, fmt: str = ".5g") -> str:
    x = float(v)
    return "-" if not math.isfinite(x) else format(x, fmt)


def one_summary(a: xr.Dataset) -> str:
    """The summary of one solution's result."""
    at = a.attrs
    holds = "holds" if int(a["contour_holds"]) else "DOES NOT HOLD"
    lines = [
        f"absolute instability at R = {at.get('R')}, Q = {float(at.get('Q', math.nan)):.6g}, "
        f"p = {float(at.get('p', math.nan)):.6g} ({at.get('branch', '?')} branch, "
        f"{'bed' if float(at.get('h2', 0.0)) > 0 else 'no bed'}), n = {at.get('n')}",
        f"  regime: {str(a['regime'].values) or 'not found (no saddle pinches)'}",
        f"  largest temporal growth rate {_f(a['max_growth_rate'])} at k = {_f(a['k_max_growth'])}",
        f"  pinch point k0 = {_z(a['k0'])}, sigma0 = {_z(a['sigma0'])} ({a['mode_parity'].values}, "
        f"{a['mode_origin'].values})",
        f"  contour check: {holds} (largest Re sigma {_f(a['contour_growth_rate'], '.8g')})",
        f"  packet edges x/t: {_f(a['edge_speed_trailing'])} to {_f(a['edge_speed_leading'])}"
        + ("" if int(a["edges_complete"]) else " (not every maximum's edges found)"),
    ]
    if "converged" in a:
        lines.append(f"  sigma0 at 1.5 n: {_z(a['sigma0_fine'])} (difference {_f(a['resolution_difference'], '.2g')})")
    return "\n".join(lines)


def family_summary(a: xr.Dataset) -> str:
    """One line per point of a family's result."""
    lines = [
        f"absolute instability of a family at R = {a.attrs.get('R')}: {a.sizes['point']} points",
        f"{'point':>5} {'p':>8} {'Q':>8} {'branch':>6} {'bed':>3} {'regime':>10} {'Re sigma0':>10} {'k0':>20} "
        f"{'edges x/t':>19} {'contour':>7} {'found':>9}",
    ]
    for i in range(a.sizes["point"]):
        x = a.isel(point=i)
        edges = f"{_f(x['edge_speed_trailing'], '.4g')} {_f(x['edge_speed_leading'], '.4g')}"
        lines.append(
            f"{i:5d} {float(x['p']):8.4g} {float(x['Q']):8.4g} {str(x['branch'].values):>6} "
            f"{'yes' if int(x['has_bed']) else 'no':>3} {str(x['regime'].values) or 'none':>10} "
            f"{_f(x['absolute_growth_rate'], '.4g'):>10} {_z(x['k0']):>20} {edges:>19} "
            f"{'holds' if int(x['contour_holds']) else 'NO':>7} {'continued' if int(x['continued']) else 'searched':>9}"
        )
    return "\n".join(lines)


def summary(a: xr.Dataset) -> str:
    """What `ektdae absolute` (and `ektdae info` of its file) prints."""
    return family_summary(a) if "point" in a.dims else one_summary(a)


def _wavenumbers(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--k {text!r} is not a comma-separated list of numbers") from None
    return vals


def run(a: argparse.Namespace) -> int:
    from ..results.dataset import KIND_SOLVE, KIND_TRACE, check_writable, open_dataset, write_netcdf
    from ..runs.stability_runs import ABSOLUTE_POINTS_PER_JOB, absolute_instability

    ks = _wavenumbers(a.k)
    if a.jobs < 1:
        raise ValueError(f"--jobs {a.jobs} must be at least 1")
    out = check_writable(a.output) if a.output else None
    ds = open_dataset(a.file)
    kind = ds.attrs["ektdae_kind"]
    if kind not in (KIND_SOLVE, KIND_TRACE):
        raise ValueError(f"{a.file} is a {kind} result: ektdae absolute takes a solve or trace result")
    store = a.store or (f"{out}.parts" if out is not None and kind == KIND_TRACE else None)
    if a.resume and store is None:
        raise ValueError("--resume reuses a store: give -o (the store is OUTPUT.parts) or --store")
    per_job = a.points_per_job if a.points_per_job is not None else ABSOLUTE_POINTS_PER_JOB
    res = absolute_instability(ds, a.n, a.parity, k=ks, check=not a.no_check, jobs=a.jobs, scheduler=a.scheduler,
                               store=store, resume=a.resume, progress=not a.quiet, points_per_job=per_job)  # fmt: skip
    print(summary(res))
    if a.output:
        write_netcdf(res, a.output)
        print(f"wrote {a.output}" + (f" (finished jobs in {store})" if kind == KIND_TRACE and a.store is None else ""))
    if not (res["regime"].values != "").any():
        print("ektdae: no solution: no saddle point pinches" + (" at any point" if "point" in res.dims else ""),
              file=sys.stderr)  # fmt: skip
        return 3
    return 0
