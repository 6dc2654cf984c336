"""`ektdae stability FILE --k ...`: the linear stability of a solve or trace result, from the command line.

The conventions of `ektdae.cli`: bad input or files are one line on stderr with exit code 2 (the ValueError
and OSError that `cli.app.main` turns into that); the output is checked to be writable before any work and
written atomically (`dataset.write_netcdf`).
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # annotations only: `ektdae --help` and the other subcommands' parsers import no xarray
    import xarray as xr

    from ..stability.verdict import NEUTRAL, verdict

__all__ = ["NEUTRAL", "add_parser", "run", "summary", "verdict"]


def __getattr__(name: str):
    """NEUTRAL and verdict are stability.verdict's (whose package imports xarray): loaded on first use."""
    if name in ("NEUTRAL", "verdict"):
        from ..stability import verdict as verdicts

        return getattr(verdicts, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


DEFAULT_K = "0,1e-3,0.01,0.1,1"
#: The library's default degree and range (`stability.api.DEFAULT_N`, `N_RANGE`; a test holds them equal: the
#: parser is built without importing the library)
DEFAULT_N = 32
N_RANGE = "8 to 96"


def add_parser(sub) -> None:
    """The `stability` subcommand on the subparsers of `ektdae.cli`."""
    s = sub.add_parser(
        "stability",
        help="linear stability of a solve or trace result: the least stable mode per wavenumber",
        description="Normal modes exp(i k x + sigma t) of the linearised equations about a steady solution "
        "(or every point of a family), both parities about the centreline. Prints the least stable mode per "
        "wavenumber (per point for a family) and writes the spectra with -o.",
    )
    s.add_argument("file", help="a result of 'ektdae solve' or 'ektdae trace'")
    s.add_argument("--k", default=DEFAULT_K, help=f"wavenumbers per particle diameter, >= 0 (default {DEFAULT_K})")
    s.add_argument("--n", type=int, help=f"Chebyshev degree per piece, {N_RANGE} (default {DEFAULT_N})")
    s.add_argument("--parity", choices=("both", "symmetric", "antisymmetric"), default="both")
    s.add_argument("--jobs", type=int, default=1, help="worker processes over the points of a family (default 1)")
    s.add_argument("--scheduler", help="a family: address of a dask.distributed scheduler instead of local processes")
    s.add_argument("--store", help="a family: folder of the finished jobs (default OUTPUT.parts with -o)")
    s.add_argument("--resume", action="store_true", help="a family: reuse the finished jobs in the store")
    s.add_argument("--no-check", action="store_true", help="skip the second resolution (no convergence estimate)")
    s.add_argument("-o", "--output", help="write the stability Dataset to this netCDF file")
    s.set_defaults(func=run)


def wavenumbers(text: str) -> list[float]:
    """--k as a list of numbers (ValueError naming the flag otherwise; the range is checked by stability)."""
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--k {text!r} is not a comma-separated list of numbers") from None
    if not vals:
        raise ValueError(f"--k {text!r} holds no numbers")
    return vals


def verdicts(st: xr.Dataset) -> np.ndarray:
    """The verdict per k (per point and k for a family): the file's, or from its growth rates and convergence
    estimate where it predates them (`stability.verdict.verdict_at_k`)."""
    from ..stability.verdict import verdict_at_k

    if "verdict" in st:
        return st["verdict"].values.astype(str)
    g = st["growth_rate"].values
    diff = st["resolution_difference"].values if "resolution_difference" in st else None
    sig = g + 1j * st["frequency"].values if "frequency" in st else g
    out = np.empty(g.shape[:-1], dtype=object)
    for idx in np.ndindex(out.shape):
        checked = diff[idx] if diff is not None else None
        out[idx] = verdict_at_k(g[idx], checked, None if checked is None else sig[idx][: len(checked)])
    return out.astype(str)


def _difference(st: xr.Dataset, ik: int) -> str:
    if "resolution_difference" not in st:
        return "-"
    return f"{float(np.atleast_1d(st['resolution_difference'].values[ik])[0]):.2g}"  # the least stable mode's


def leading_table(st: xr.Dataset) -> str:
    """The least stable mode per k of a stability Dataset of one steady solution, the difference of its
    eigenvalue between n and 1.5 n, and the verdict (unresolved where n and 1.5 n disagree)."""
    words = verdicts(st)
    limit = "limit_error" in st  # a bed at the offset's limit: the extrapolation's estimate (stability/limit.py)
    lines = [f"{'k':>9} {'growth rate':>13} {'phase speed':>12} {'parity':>13} {'n vs 1.5 n':>10}"
             + (f" {'limit est.':>10}" if limit else "") + "  verdict"]  # fmt: skip
    for ik, k in enumerate(st["k"].values):
        g = float(st["growth_rate"].values[ik, 0])
        c = float(st["phase_speed"].values[ik, 0])
        par = str(st["parity"].values[ik, 0])
        speed = "-" if not np.isfinite(c) else f"{c:.6g}"
        est = f" {float(st['limit_error'].values[ik, 0]):10.2g}" if limit else ""
        lines.append(f"{k:9.3g} {g:13.6g} {speed:>12} {par:>13} {_difference(st, ik):>10}{est}  {words[ik]}")
    return "\n".join(lines)


def family_table(st: xr.Dataset) -> str:
    """Per point of a family: the largest growth rate over k, where it is, and the verdict over its k
    (`stability.verdict.overall`: unresolved where no resolved k grows and one k is unresolved)."""
    from ..stability.verdict import overall

    words = verdicts(st)
    lines = [f"{'point':>5} {'p':>9} {'Q':>9} {'branch':>6} {'bed':>3} {'max growth':>12} {'at k':>8}  verdict"]
    g = st["growth_rate"].values[:, :, 0]  # (point, k): the least stable mode
    for i in range(st.sizes["point"]):
        j = int(np.nanargmax(g[i])) if np.any(np.isfinite(g[i])) else 0
        bed = "yes" if float(st["h2"].values[i]) > 0 else "no"
        lines.append(
            f"{i:5d} {float(st['p'].values[i]):9.4g} {float(st['Q'].values[i]):9.4g} {str(st['branch'].values[i]):>6} "
            f"{bed:>3} {g[i, j]:12.4g} {float(st['k'].values[j]):8.3g}  {overall(list(words[i]))}"
        )
    return "\n".join(lines)


def summary(st: xr.Dataset) -> str:
    """The table `ektdae stability` prints: one steady solution or a family."""
    a = st.attrs
    if "point" in st.dims:
        head = f"stability of a family at R = {a.get('R')}: {st.sizes['point']} points, {st.sizes['k']} wavenumbers"
        if "converged" in st:
            bad = int(np.sum(st["converged"].values == 0))
            head += f", n = {a.get('n')}: {bad} of {st['converged'].size} (point, k) unresolved between n and 1.5 n"
        return head + "\n" + family_table(st)
    head = (
        f"stability at R = {a.get('R')}, Q = {float(a.get('Q', np.nan)):.6g}, p = {float(a.get('p', np.nan)):.6g} "
        f"({a.get('branch', '?')} branch, {'bed' if float(a.get('h2', 0.0)) > 0 else 'no bed'}), n = {a.get('n')}"
    )
    if "converged" in st:
        bad = [f"{k:g}" for k, ok in zip(st["k"].values, st["converged"].values, strict=True) if not ok]
        head += f", converged: {'NO at k = ' + ', '.join(bad) if bad else 'yes'} (max |sigma(n) - sigma(1.5 n)| "
        head += f"{float(a.get('resolution_difference_max', np.nan)):.2g})"
    else:
        head += ", no convergence estimate (--no-check)"
    if "limit_spectrum" in a:
        from ..stability.limit import LIMIT_RTOL

        head += (f"\nat the offset's limit: extrapolated from the offsets {a.get('limit_offsets')} (docs/stability.md; "
                 f"a verdict needs its modes' estimate within {LIMIT_RTOL:g})")  # fmt: skip
    return head + "\n" + leading_table(st)


def run(a: argparse.Namespace) -> int:
    from ..results.dataset import KIND_SOLVE, KIND_TRACE, check_writable, open_dataset, write_netcdf
    from ..runs.stability_runs import stability

    ks = wavenumbers(a.k)
    if a.jobs is not None and a.jobs < 1:
        raise ValueError(f"--jobs {a.jobs} must be at least 1")
    if a.output:
        check_writable(a.output)
    ds = open_dataset(a.file)
    kind = ds.attrs["ektdae_kind"]
    if kind not in (KIND_SOLVE, KIND_TRACE):
        raise ValueError(f"{a.file} is a {kind} result: ektdae stability takes a solve or trace result")
    store = a.store or (f"{a.output}.parts" if a.output and kind == KIND_TRACE else None)
    if a.resume and store is None:
        raise ValueError("--resume reuses a store: give -o (the store is OUTPUT.parts) or --store")
    st = stability(ds, k=ks, n=a.n, parity=a.parity, jobs=a.jobs, check=not a.no_check, scheduler=a.scheduler,
                   store=store, resume=a.resume, progress=not a.quiet)  # fmt: skip
    print(summary(st))
    if a.output:
        write_netcdf(st, a.output)
        print(f"wrote {a.output}")
    return 0
