"""`ektdae solve|info|check|plot|figures|trace|sweep|compare|export|stability`: the command line.

Every error is one line on stderr with exit code 2 (bad input, unreadable or unwritable files, a busy
store) or 3 (no solution); outputs are checked to be writable before any work and written atomically.
Long work shows a progress bar when stderr is a terminal (not with --quiet); -v shows diagnostics.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from ._version import __version__


def _params_args(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("material and wall parameters (defaults: the paper's)")
    g.add_argument("--e-n", type=float, default=0.85, help="normal coefficient of restitution (default 0.85)")
    g.add_argument("--mu", type=float, default=0.15, help="friction coefficient (default 0.15)")
    g.add_argument("--k-n", type=float, default=3e6, help="dimensionless stiffness (default 3e6)")
    g.add_argument("--theta", type=float, default=math.pi / 5, help="bumpiness in radians (default pi/5)")
    g.add_argument("--nu-c", type=float, default=None, help="critical volume fraction (default from mu)")
    g.add_argument("--eps-i", type=float, default=None, help="interface offset (default 1e-5)")
    g.add_argument(
        "--model",
        default="ekt",
        help="closure variant: ekt (the paper's, default), kt, torquato, johnson-jackson, or a composition "
        "such as kt+torquato (docs/model.md)",
    )
    g.add_argument("--specularity", type=float, default=None, help="johnson-jackson wall: specularity phi'")
    g.add_argument("--wall-restitution", type=float, default=None, help="johnson-jackson wall: restitution e_w")


def _params(a):
    from .params import DEFAULT_EPS_I, Params

    return Params(
        e_n=a.e_n,
        mu=a.mu,
        k_n=a.k_n,
        theta=a.theta,
        nu_c=a.nu_c,
        eps_i=DEFAULT_EPS_I if a.eps_i is None else a.eps_i,
        model=a.model,
        specularity=a.specularity,
        wall_restitution=a.wall_restitution,
    )


def _params_line(ds) -> str:
    from .dataset import params_of

    pp = params_of(ds)
    return (
        f"  params: e_n = {pp.e_n:g}, mu = {pp.mu:g}, k_n = {pp.k_n:g}, "
        f"theta = {pp.theta:.4f}, nu_c = {pp.nu_c:.4f}, eps_i = {pp.eps_i:g}"
    )


def solve_summary(ds) -> str:
    """A one-screen summary of a solve Dataset."""
    a = ds.attrs
    bed = bool(int(ds["has_bed"]))
    lines = [
        f"ektdae {a.get('ektdae_version', '?')} solve: R = {a['R']:g}, branch = {a.get('branch', '?')}, "
        f"{'with an erodible bed' if bed else 'fully collisional'}",
        _params_line(ds),
        f"  wall pressure p     = {float(ds.p):.6g}",
        f"  flow rate Q         = {float(ds.Q):.6g}",
        f"  collisional width h1= {float(ds.h1):.6g}",
        f"  bed width h2        = {float(ds.h2):.6g}",
        f"  mean nu_bar         = {float(ds.nu_bar):.6g}",
        f"  u at centre / wall  = {float(ds.u_centre):.6g} / {float(ds.u_slip):.6g}",
    ]
    if bed:
        lines.append(
            f"  bed pressure p_bed  = {float(ds.p_bed):.6g} (jump {100 * float(ds.pressure_jump):.2f} % at eps_i)"
        )
    lines.append(
        f"  max residual {float(a.get('residual_max', math.nan)):.2e}, "
        f"wall time {float(a.get('wall_time_s', math.nan)):.1f} s"
    )
    return "\n".join(lines)


def _writable(path: str | None) -> None:
    """Before any work: the output can be written (OSError, one line, exit 2, otherwise)."""
    if path:
        from .dataset import check_writable

        check_writable(path)


def _write(ds, path: str | None) -> None:
    if path:
        from .dataset import write_netcdf

        write_netcdf(ds, path)
        print(f"wrote {path}")


def _cmd_solve(a) -> int:
    from .solver import solve

    if (a.Q is None) == (a.p is None):
        raise ValueError("give exactly one of --Q or --p")
    params = _params(a)
    _writable(a.output)
    ds = solve(a.R, Q=a.Q, p=a.p, params=params, branch=a.branch)
    print(solve_summary(ds))
    _write(ds, a.output)
    return 0


def _cmd_info(a) -> int:
    from .dataset import open_dataset

    ds = open_dataset(a.file)  # checks the kind and its variables (dataset.REQUIRED)
    kind = ds.attrs["ektdae_kind"]
    if kind == "solve":
        print(solve_summary(ds))
    elif kind == "trace":
        print(trace_summary(ds))
    elif kind == "stability":
        from .cli_stability import summary

        print(summary(ds))
    else:
        from .sweep import sweep_summary

        print(sweep_summary(ds))
    return 0


def _cmd_check(a) -> int:
    from .check import check
    from .dataset import open_dataset

    ds = open_dataset(a.file)
    kind = ds.attrs["ektdae_kind"]
    if kind != "solve":
        raise ValueError(f"{a.file} is a {kind} result: ektdae check verifies solve results")
    check(ds, reintegrate=not a.no_integrate)  # SolveError (exit 3) naming what failed
    what = "re-integrated shooting residuals, " if not a.no_integrate else ""
    print(f"{a.file}: verified ({what}wall conditions, I(R) = Q, s(R) = -R nu_bar, interface, ranges)")
    return 0


def _use_agg() -> None:
    """The CLI writes image files and opens no window: the Agg backend, chosen before pyplot is imported."""
    import matplotlib

    matplotlib.use("Agg")


def _cmd_plot(a) -> int:
    _use_agg()
    from .dataset import open_dataset
    from .plotting import plot, save_figure

    ds = open_dataset(a.file)
    out = a.output or str(Path(a.file).with_suffix(".png"))
    _writable(out)
    fig = plot(ds)
    save_figure(fig, out)
    print(f"wrote {out}")
    return 0


def _cmd_figures(a) -> int:
    _use_agg()
    from .paper import MAIN_JOB, run_figures

    only = list(MAIN_JOB) if a.main else ([s.strip() for s in a.only.split(",")] if a.only else None)
    out = Path(a.out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"cannot write the figures into {out}: it is a file, not a folder")
    if not out.parent.is_dir():
        raise FileNotFoundError(f"cannot write the figures into {out}: no such folder {out.parent}")
    if a.jobs is not None and a.jobs < 1:
        raise ValueError(f"--jobs {a.jobs} must be at least 1")
    drawn = run_figures(out, only=only, quick=a.quick, jobs=a.jobs, progress=not a.quiet)
    print(f"wrote {len(drawn)} figure(s) and {out / 'REPORT.md'}")
    return 0


def trace_summary(ds) -> str:
    """A one-screen summary of a trace Dataset: points, fold, bed onset, stop reason."""
    a = ds.attrs
    n = ds.sizes.get("point", 0)
    n_bed = int(ds["has_bed"].sum()) if "has_bed" in ds else 0
    lines = [
        f"ektdae {a.get('ektdae_version', '?')} trace: R = {a['R']:g}, {n} points ({n_bed} with an erodible bed)",
        _params_line(ds),
    ]
    if n:
        lines.append(
            f"  p from {float(ds.p.min()):.6g} to {float(ds.p.max()):.6g}, Q from {float(ds.Q.min()):.6g} "
            f"to {float(ds.Q.max()):.6g}"
        )
    if math.isfinite(float(ds.Q_max)):
        lines.append(f"  fold: Q_max = {float(ds.Q_max):.8g} at p = {float(ds.p_fold):.8g}")
    else:
        lines.append("  fold: not reached")
    if math.isfinite(float(ds.p_onset)):
        lines.append(f"  bed onset: p = {float(ds.p_onset):.8g}, Q = {float(ds.Q_onset):.8g}")
    else:
        lines.append("  bed onset: not reached")
    lines.append(f"  stopped: {a.get('stop_reason', '?')}; wall time {float(a.get('wall_time_s', math.nan)):.1f} s")
    return "\n".join(lines)


def _cmd_trace(a) -> int:
    from .families import trace

    kw = {}
    if a.p_start is not None:
        kw["p_start"] = a.p_start
    if a.max_points is not None:
        if a.max_points < 1:
            raise ValueError(f"--max-points {a.max_points} must be at least 1")
        kw["max_points"] = a.max_points
    if a.step is not None:
        if not (isinstance(a.step, float) and 0.0 < a.step <= 1.0):
            raise ValueError(f"--step {a.step} must be in (0, 1]")
        kw["step"] = a.step
    params = _params(a)
    _writable(a.output)
    # a progress bar when stderr is a terminal (ektdae.progress.bar), diagnostics with -v
    ds = trace(a.R, params, progress=not a.quiet, **kw)
    print(trace_summary(ds))
    _write(ds, a.output)
    return 0


#: sweep flags that take comma lists -> grid keys
_SWEEP_LISTS = (
    ("R", "R"),
    ("Q", "Q"),
    ("p", "p"),
    ("e_n", "e_n"),
    ("mu", "mu"),
    ("k_n", "k_n"),
    ("theta", "theta"),
    ("nu_c", "nu_c"),
    ("eps_i", "eps_i"),
)


def _floats(flag: str, text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--{flag.replace('_', '-')} {text!r} is not a comma-separated list of numbers") from None
    if not vals:
        raise ValueError(f"--{flag.replace('_', '-')} {text!r} holds no numbers")
    return vals


def _cmd_sweep(a) -> int:
    import os

    from .dataset import write_netcdf
    from .params import Params
    from .runner import lock
    from .sweep import sweep, sweep_summary

    grid: dict[str, list[float]] = {}
    fixed: dict[str, float] = {}
    if a.model is not None:
        models = [m.strip() for m in a.model.split(",") if m.strip()]
        if len(models) > 1:
            grid["model"] = models  # type: ignore[assignment]
        elif models:
            fixed["model"] = models[0]  # type: ignore[assignment]
    for attr, key in _SWEEP_LISTS:
        text = getattr(a, attr)
        if text is None:
            continue
        vals = _floats(attr, text)
        if len(vals) > 1 or key == "R":
            grid[key] = vals  # a list is a dimension; R always is one
        else:
            fixed[key] = vals[0]
    kind = a.kind or ("solve" if ("Q" in grid or "p" in grid or "Q" in fixed or "p" in fixed) else "trace")
    Q, p = fixed.pop("Q", None), fixed.pop("p", None)
    params = Params(**fixed)
    trace_kwargs = None
    if kind == "trace":
        trace_kwargs = {"p_start": a.p_start, "max_points": a.max_points}
    elif a.p_start is not None or a.max_points is not None:
        raise ValueError("--p-start and --max-points are for --kind trace")
    jobs = a.jobs if a.jobs is not None else (os.cpu_count() or 1)
    store = a.store or f"{a.output}.parts"
    _writable(a.output)
    out = Path(a.output)
    # the output is locked (a second sweep writing it says it is busy); the runner locks the store
    with lock(out.with_name(f".{out.name}.lock"), f"output {out}"):
        try:
            ds = sweep(
                grid,
                kind,
                params=params,
                Q=Q,
                p=p,
                branch=a.branch,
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
    print(sweep_summary(ds))
    print(f"wrote {a.output} (finished points in {store})")
    if int(ds["failed"].sum()) == ds["failed"].size:
        print("ektdae: no solution: every point of the sweep failed", file=sys.stderr)
        return 3
    return 0


def _cmd_compare(a) -> int:
    from .compare import format_comparison, load_cases, parse_selection, plot_overlay

    select = parse_selection(a.select or [])
    cases = [case for spec in a.files for case in load_cases(spec, select)]
    if len(cases) < 2:
        raise ValueError(f"nothing to compare: {' '.join(a.files)} gives one case; give two or more")
    print(format_comparison(cases))
    if a.output:
        plot_overlay(cases, a.output)
        print(f"wrote {a.output}")
    return 0


def _add_compare(sub) -> None:
    c = sub.add_parser(
        "compare",
        help="scalars and profiles of results side by side, with differences (and an overlay plot)",
        description="Compare solves, trace points and sweep members. A case is FILE or FILE:name=value[,...]: "
        "trace.nc:point=3 (index along the trace), trace.nc:point=fold or point=onset, sweep.nc:R=12 "
        "(by value of a swept parameter), sweep.nc:R=12,point=3. A file left unselected gives all its "
        "members (at most 12). Differences are from the first case (A); profiles are compared on a common "
        "grid of y/R.",
    )
    c.add_argument("files", nargs="+", metavar="FILE[:SEL]", help="result files, each optionally with a selection")
    c.add_argument("--select", action="append", metavar="NAME=VALUE", help="select in every file that has NAME")
    c.add_argument("-o", "--output", help="PNG of the profiles of all cases over each other")
    c.set_defaults(func=_cmd_compare)


def _cmd_export(a) -> int:
    from .compare import export_csv

    print(f"wrote {export_csv(a.file, a.output, scalars_only=a.scalars)}")
    return 0


def _add_export(sub) -> None:
    e = sub.add_parser(
        "export",
        help="write a result as CSV (for spreadsheets, MATLAB, R)",
        description="One row per grid point of each member: the member's coordinates (R, point, ...), y, r = y/R, "
        "the parameters, the profiles (nu, s, u, q, w, I, ...), then the member's scalars (p, Q, h1, h2, "
        "nu_bar, ...) repeated on each of its rows. --scalars: one row per member, no profiles. FILE:name=value "
        "selects members as in 'ektdae compare'.",
    )
    e.add_argument("file", metavar="FILE[:SEL]")
    e.add_argument("--csv", action="store_true", required=True, help="write CSV (the one format for now)")
    e.add_argument("--scalars", action="store_true", help="one row per member: parameters and scalars only")
    e.add_argument("-o", "--output", help="CSV to write (default: FILE.csv, or FILE.scalars.csv, beside FILE)")
    e.set_defaults(func=_cmd_export)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="ektdae",
        description="Extended kinetic theory of dense granular flow in a vertical chute between bumpy walls.",
    )
    ap.add_argument("--version", action="version", version=f"ektdae {__version__}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", action="count", default=0, help="diagnostics on stderr (-vv: more)")
    common.add_argument("--quiet", action="store_true", help="no progress bar, warnings and errors only")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_subparser(common))

    s = sub.add_parser("solve", help="one steady solution for a flow rate Q or wall pressure p")
    s.add_argument("--R", type=float, required=True, help="half width of the chute, in particle diameters")
    s.add_argument("--Q", type=float, help="total volume flow rate over the half width")
    s.add_argument("--p", type=float, help="wall pressure (instead of --Q)")
    s.add_argument("--branch", choices=("high", "low"), default="high", help="solution branch for given Q")
    s.add_argument("-o", "--output", help="write the Dataset to this netCDF file")
    _params_args(s)
    s.set_defaults(func=_cmd_solve)

    i = sub.add_parser("info", help="print the summary of a result file")
    i.add_argument("file")
    i.set_defaults(func=_cmd_info)

    c = sub.add_parser("check", help="verify a solve result from what it holds (exit 3 naming what fails)")
    c.add_argument("file")
    c.add_argument("--no-integrate", action="store_true", help="skip re-integrating the shooting equations")
    c.set_defaults(func=_cmd_check)

    p = sub.add_parser("plot", help="draw a result file")
    p.add_argument("file")
    p.add_argument("-o", "--output", help="PNG to write (default: beside the file)")
    p.set_defaults(func=_cmd_plot)

    f = sub.add_parser("figures", help="regenerate the paper's figures and outputs/REPORT.md")
    f.add_argument("--out", default="outputs", help="output folder (default outputs/)")
    f.add_argument("--only", help="comma-separated figure numbers, e.g. 2,10")
    f.add_argument("--quick", action="store_true", help="coarser traces (fewer points), for tests and previews")
    f.add_argument("--main", action="store_true", help="the main job: figures 2, 5 and 10 with REPORT.md")
    f.add_argument("--jobs", type=int, default=None, help="parallel processes (default: the core count)")
    f.set_defaults(func=_cmd_figures)

    t = sub.add_parser("trace", help="follow the whole family of solutions of one chute (fold, bed onset)")
    t.add_argument("--R", type=float, required=True, help="half width of the chute, in particle diameters")
    t.add_argument("--p-start", type=float, help="wall pressure of the first (dilute) point (default 0.1 R)")
    t.add_argument("--max-points", type=int, help="largest number of points along the family (default 400)")
    t.add_argument("--step", type=float, help="largest continuation step in ln p or ln Q (default 0.045)")
    t.add_argument("-o", "--output", help="write the Dataset to this netCDF file")
    _params_args(t)
    t.set_defaults(func=_cmd_trace)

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
    g.add_argument("--e-n", help="normal coefficients of restitution (default 0.85)")
    g.add_argument("--mu", help="friction coefficients (default 0.15; nu_c follows mu)")
    g.add_argument("--k-n", help="dimensionless stiffnesses (default 3e6)")
    g.add_argument("--theta", help="bumpiness in radians (default pi/5)")
    g.add_argument("--nu-c", help="critical volume fractions (default from mu)")
    g.add_argument("--eps-i", help="interface offsets (default 1e-5)")
    g.add_argument("--model", help="closure variants, comma-separated (default ekt; e.g. ekt,kt)")
    w.add_argument("--kind", choices=("trace", "solve"), help="default: solve if --Q or --p is given, else trace")
    w.add_argument("--branch", choices=("high", "low"), default="high", help="solution branch for given Q")
    w.add_argument("--p-start", type=float, help="traces: wall pressure of the first point (default 0.1 R)")
    w.add_argument("--max-points", type=int, help="traces: largest number of points (default 400)")
    w.add_argument("--jobs", type=int, help="local worker processes (default: the core count)")
    w.add_argument("--scheduler", help="address of a dask.distributed scheduler (tcp://...) instead of local processes")
    w.add_argument("--resume", action="store_true", help="reuse the finished points in OUTPUT.parts/")
    w.add_argument("--retry-failed", action="store_true", help="with --resume: compute the failed points again")
    w.add_argument("--store", help="directory of the finished points (default OUTPUT.parts)")
    w.add_argument("-o", "--output", required=True, help="netCDF file of the combined sweep")
    w.set_defaults(func=_cmd_sweep)
    _add_compare(sub)
    _add_export(sub)
    from .cli_stability import add_parser as add_stability  # `ektdae stability` (its own module)

    add_stability(sub)
    return ap


def _subparser(common: argparse.ArgumentParser) -> type[argparse.ArgumentParser]:
    """Subcommand parsers that all take the common options (-v, --quiet)."""

    class Sub(argparse.ArgumentParser):
        def __init__(self, *args, **kw):
            kw.setdefault("parents", [common])
            super().__init__(*args, **kw)

    return Sub


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def main(argv: Sequence[str] | None = None) -> int:
    ap = build_parser()
    a = ap.parse_args(argv)
    from .errors import SolveError
    from .progress import configure_logging
    from .runner import Busy

    configure_logging(a.verbose, a.quiet)
    try:
        return int(a.func(a) or 0)
    except SolveError as exc:
        print(f"ektdae: no solution: {_one_line(exc)}", file=sys.stderr)
        return 3
    except (ValueError, OSError, NotImplementedError, Busy) as exc:
        print(f"ektdae: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ektdae: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
