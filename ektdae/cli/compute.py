"""The subcommands that compute: `solve`, `trace`, `sweep`, `figures` (the paper) and `validate` (DEM data)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from .common import (
    PARAM_HELP,
    branch_of,
    default_text,
    floats,
    params_args,
    params_of_args,
    report,
    trace_options,
    use_agg,
    writable,
    write,
)
from .summaries import plane_shear_summary, solve_summary, trace_summary

#: the options of each geometry of `ektdae solve` (an option of the other one is refused, naming it)
GEOMETRY_OPTIONS = {"chute": ("R", "Q", "p", "branch"), "plane-shear": ("H", "nu_mean", "wall")}


def _cmd_solve(a) -> int:
    wrong = [f"--{k.replace('_', '-')}" for g, ks in GEOMETRY_OPTIONS.items() if g != a.geometry for k in ks
             if getattr(a, k) is not None]  # fmt: skip
    if wrong:
        raise ValueError(f"{', '.join(wrong)}: not options of --geometry {a.geometry}")
    if a.geometry == "plane-shear":
        return _solve_plane_shear(a)
    from ..chute.solve import solve_chute  # the verified Record: xarray is imported only to write a file

    if a.R is None:
        raise ValueError("--R is required (the half width of the chute; --geometry plane-shear takes --H)")
    if (a.Q is None) == (a.p is None):
        raise ValueError("give exactly one of --Q or --p")
    params = params_of_args(a)
    writable(a.output)
    rec = solve_chute(a.R, a.Q, a.p, params, branch_of(a, a.p is not None))
    report(solve_summary(rec))
    if a.output:
        write(rec.to_dataset(), a.output)
    return 0


def wall_of(text: str | None):
    """--wall: 'bumpy' (default) or 'imposed:U,T', the imposed wall velocity (in U) and temperature (in U^2)."""
    from ..plane_shear import BUMPY, ImposedWall

    if text is None or text.strip() == BUMPY:
        return BUMPY
    kind, _, values = text.partition(":")
    if kind.strip() == "imposed":
        try:
            u, T = (float(v) for v in values.split(","))
        except ValueError:
            raise ValueError(f"--wall {text!r}: imposed takes two numbers, e.g. imposed:0.33,0.004") from None
        return ImposedWall(u, T)  # ValueError naming wall.u or wall.T
    raise ValueError(f"--wall {text!r} must be 'bumpy' or 'imposed:U,T'")


def _solve_plane_shear(a) -> int:
    from ..plane_shear import solve_plane_shear

    if a.H is None or a.nu_mean is None:
        raise ValueError("--geometry plane-shear needs --H (the gap, in particle diameters) and --nu-mean")
    params = params_of_args(a)
    wall = wall_of(a.wall)
    writable(a.output)
    ds = solve_plane_shear(a.H, a.nu_mean, params, wall)
    report(plane_shear_summary(ds))
    write(ds, a.output)
    return 0


def add_solve(sub) -> None:
    s = sub.add_parser(
        "solve",
        help="one steady solution: a chute for a flow rate Q or wall pressure p, or plane shear",
        description="--geometry chute (default): --R and one of --Q, --p. --geometry plane-shear: walls a gap "
        "--H apart moving at -U/2 and +U/2 without gravity, mean volume fraction --nu-mean, Richman's bumpy wall "
        "or --wall imposed:U,T (docs/validation.md; units d, rho_s, U).",
    )
    s.add_argument("--geometry", choices=tuple(GEOMETRY_OPTIONS), default="chute", help="default chute")
    s.add_argument("--R", type=float, help="chute: half width of the chute, in particle diameters")
    s.add_argument("--Q", type=float, help="chute: total volume flow rate over the half width")
    s.add_argument("--p", type=float, help="chute: wall pressure (instead of --Q)")
    s.add_argument("--branch", choices=("high", "low"), help="chute: solution branch for given Q (default high)")
    s.add_argument("--H", type=float, help="plane shear: the gap between the walls, in particle diameters")
    s.add_argument("--nu-mean", type=float, help="plane shear: the mean volume fraction over the gap")
    s.add_argument("--wall", help="plane shear: bumpy (default) or imposed:U,T (wall velocity in U, T in U^2)")
    s.add_argument("-o", "--output", help="write the Dataset to this netCDF file")
    params_args(s)
    s.set_defaults(func=_cmd_solve)


def _cmd_trace(a) -> int:
    from ..chute.families import trace

    kw = trace_options(a)
    params = params_of_args(a)
    writable(a.output)
    # a progress bar when stderr is a terminal (ektdae.progress.bar), diagnostics with -v
    ds = trace(a.R, params, progress=not a.quiet, **kw)
    report(trace_summary(ds))
    write(ds, a.output)
    return 0


def add_trace(sub) -> None:
    t = sub.add_parser("trace", help="follow the whole family of solutions of one chute (fold, bed onset)")
    t.add_argument("--R", type=float, required=True, help="half width of the chute, in particle diameters")
    t.add_argument("--p-start", type=float, help="wall pressure of the first (dilute) point (default 0.1 R)")
    t.add_argument("--max-points", type=int, help="largest number of points along the family (default 400)")
    t.add_argument("--step", type=float, help="largest continuation step in ln p or ln Q (default 0.045)")
    t.add_argument("-o", "--output", help="write the Dataset to this netCDF file")
    params_args(t)
    t.set_defaults(func=_cmd_trace)


#: sweep flags that take comma lists -> grid keys
def _sweep_lists() -> tuple[str, ...]:
    """The sweep's options that take comma lists: R, Q, p and the numeric Params fields."""
    from dataclasses import fields

    from ..model.params import Params

    return ("R", "Q", "p", *(f.name for f in fields(Params) if f.name != "model"))


def _cmd_sweep(a) -> int:
    from ..model.params import Params
    from ..results.files import write_netcdf
    from ..runs.store import lock
    from ..runs.sweep import sweep, sweep_summary

    grid: dict[str, list[float]] = {}
    fixed: dict[str, float] = {}
    if a.model is not None:
        models = [m.strip() for m in a.model.split(",") if m.strip()]
        if len(models) > 1:
            grid["model"] = models  # type: ignore[assignment]
        elif models:
            fixed["model"] = models[0]  # type: ignore[assignment]
    for key in _sweep_lists():
        attr = key
        text = getattr(a, attr)
        if text is None:
            continue
        vals = floats(attr, text)
        if len(vals) > 1 or key == "R":
            grid[key] = vals  # a list is a dimension; R always is one
        else:
            fixed[key] = vals[0]
    kind = a.kind or ("solve" if ("Q" in grid or "p" in grid or "Q" in fixed or "p" in fixed) else "trace")
    Q, p = fixed.pop("Q", None), fixed.pop("p", None)
    params = Params(**fixed)
    trace_kwargs = None
    if kind == "trace":
        trace_kwargs = trace_options(a)
    elif a.p_start is not None or a.max_points is not None or a.step is not None:
        raise ValueError("--p-start, --max-points and --step are for --kind trace")
    if a.retry_failed and not a.resume:
        raise ValueError("--retry-failed re-runs the failed points of an earlier sweep: it needs --resume")
    jobs = a.jobs if a.jobs is not None else (os.cpu_count() or 1)
    from ..results.files import check_writable

    out = check_writable(a.output)  # where the write goes (a symlink's target), before any work
    store = a.store or f"{out}.parts"
    # the output is locked (a second sweep writing it says it is busy; the lock file goes with the sweep);
    # the runner locks the store
    with lock(out.with_name(f".{out.name}.lock"), f"output {out}", remove=True):
        try:
            ds = sweep(
                grid,
                kind,
                params=params,
                Q=Q,
                p=p,
                branch=branch_of(a, kind == "trace" or p is not None or "p" in grid),
                trace_kwargs=trace_kwargs,
                jobs=jobs,
                scheduler=a.scheduler,
                store=store,
                resume=a.resume,
                retry_failed=a.retry_failed,
                progress=not a.quiet,
            )
        except KeyboardInterrupt:
            print(f"ektdae: finished points are kept in {store}; rerun with --resume to continue", file=sys.stderr)
            raise
        write_netcdf(ds, a.output)
    report(sweep_summary(ds))
    report(f"wrote {a.output} (finished points in {store})")
    if int(ds["failed"].sum()) == ds["failed"].size:
        print("ektdae: no solution: every point of the sweep failed", file=sys.stderr)
        return 3
    return 0


def add_sweep(sub) -> None:
    from dataclasses import fields

    from ..model.params import Params

    w = sub.add_parser(
        "sweep",
        help="traces or solves over a grid of parameters (resumable; local processes or Dask)",
        description="Comma lists (e.g. --R 10,12,14,16) are swept dimensions; single values are fixed. "
        "Each finished point is written to OUTPUT.parts/ at once, so an interrupted sweep continues with --resume.",
    )
    w.add_argument("--R", required=True, help="half widths, comma-separated (e.g. 10,12,14,16)")
    w.add_argument("--Q", help="flow rates (kind solve)")
    w.add_argument("--p", help="wall pressures (kind solve)")
    g = w.add_argument_group("material and wall parameters, comma lists (defaults: the paper's)")
    for fld in fields(Params):
        follows = "; nu_c follows mu" if fld.name == "mu" else ""
        g.add_argument(
            f"--{fld.name.replace('_', '-')}",
            help=f"{PARAM_HELP[fld.name]}: a comma list (default {default_text(fld.name, fld.default)}{follows})",
        )
    w.add_argument("--kind", choices=("trace", "solve"), help="default: solve if --Q or --p is given, else trace")
    w.add_argument("--branch", choices=("high", "low"), help="solution branch for given Q (default high)")
    w.add_argument("--p-start", type=float, help="traces: wall pressure of the first point (default 0.1 R)")
    w.add_argument("--max-points", type=int, help="traces: largest number of points (default 400)")
    w.add_argument("--step", type=float, help="traces: largest continuation step in ln p or ln Q (default 0.045)")
    w.add_argument("--jobs", type=int, help="local worker processes (default: the core count)")
    w.add_argument("--scheduler", help="address of a dask.distributed scheduler (tcp://...) instead of local processes")
    w.add_argument("--resume", action="store_true", help="reuse the finished points in OUTPUT.parts/")
    w.add_argument("--retry-failed", action="store_true", help="with --resume: compute the failed points again")
    w.add_argument("--store", help="directory of the finished points (default OUTPUT.parts)")
    w.add_argument("-o", "--output", required=True, help="netCDF file of the combined sweep")
    w.set_defaults(func=_cmd_sweep)


def _cmd_figures(a) -> int:
    use_agg()
    from ..paper import MAIN_JOB, run_figures

    only = list(MAIN_JOB) if a.main else ([s.strip() for s in a.only.split(",")] if a.only else None)
    out = Path(a.out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"cannot write the figures into {out}: it is a file, not a folder")
    if not out.parent.is_dir():
        raise FileNotFoundError(f"cannot write the figures into {out}: no such folder {out.parent}")
    if a.jobs is not None and a.jobs < 1:
        raise ValueError(f"--jobs {a.jobs} must be at least 1")
    if a.scheduler is not None and not a.regime:
        raise ValueError("--scheduler is for --regime (the regime map's jobs)")
    drawn = run_figures(out, only=only, quick=a.quick, jobs=a.jobs, progress=not a.quiet, regime=a.regime,
                        scheduler=a.scheduler)  # fmt: skip
    report(f"wrote {len(drawn)} figure(s) and {out / 'REPORT.md'}")
    return 0


def add_figures(sub) -> None:
    f = sub.add_parser("figures", help="regenerate the paper's figures and outputs/REPORT.md")
    f.add_argument("--out", default="outputs", help="output folder (default outputs/)")
    f.add_argument("--only", help="comma-separated figure numbers, e.g. 2,10")
    f.add_argument("--quick", action="store_true", help="coarser traces (fewer points), for tests and previews")
    f.add_argument("--main", action="store_true", help="the main job: figures 2, 5 and 10 with REPORT.md")
    f.add_argument("--jobs", type=int, default=None, help="parallel processes (default: the core count)")
    f.add_argument("--regime", action="store_true",
                   help="also compute the regime map's missing or stale results (long; else drawn from stored ones)")
    f.add_argument("--scheduler", help="with --regime: address of a dask.distributed scheduler for its jobs")
    f.set_defaults(func=_cmd_figures)


def _cmd_validate(a) -> int:
    use_agg()
    from ..paper.validation import command

    return command(a.case, Path(a.out))


def add_validate(sub) -> None:
    v = sub.add_parser("validate", help="compare ektdae with public DEM data (vescovi2014: plane shear)")
    v.add_argument("case", choices=("vescovi2014",), help="vescovi2014: plane shear, Vescovi et al. (2014)")
    v.add_argument("--out", default="outputs", help="folder for the figure, the netCDF files and the table")
    v.set_defaults(func=_cmd_validate)  # ektdae/paper/validation.py
