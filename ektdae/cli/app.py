"""`ektdae solve|info|check|plot|figures|trace|sweep|compare|export|stability`: the command line.

Every error is one line on stderr with exit code 2 (bad input, unreadable or unwritable files, a busy
store) or 3 (no solution); outputs are checked to be writable before any work and written atomically.
Long work shows a progress bar when stderr is a terminal (not with --quiet); -v shows diagnostics.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from .._version import __version__

#: the command-line names of the Params fields (the defaults are Params', shown in the help)
_PARAM_HELP = {
    "e_n": "normal coefficient of restitution",
    "mu": "friction coefficient",
    "k_n": "dimensionless stiffness",
    "theta": "bumpiness in radians",
    "nu_c": "critical volume fraction",
    "eps_i": "interface offset",
    "model": "closure variant: ekt (the paper's), kt, torquato, johnson-jackson, or a composition such as "
    "kt+torquato (docs/model.md)",
    "specularity": "johnson-jackson wall: specularity phi'",
    "wall_restitution": "johnson-jackson wall: restitution e_w",
}


def _default_text(name: str, default) -> str:
    if default is None:
        return {"nu_c": "from mu"}.get(name, "the model's, if it uses it")
    return default if isinstance(default, str) else f"{default:.6g}"


def _params_args(ap: argparse.ArgumentParser) -> None:
    """One option per Params field; an option not given takes Params' default (not repeated here)."""
    from dataclasses import fields

    from ..model.params import Params

    g = ap.add_argument_group("material and wall parameters (defaults: the paper's)")
    for f in fields(Params):
        kind = str if f.name == "model" else float
        help_text = f"{_PARAM_HELP[f.name]} (default {_default_text(f.name, f.default)})"
        g.add_argument(f"--{f.name.replace('_', '-')}", type=kind, default=None, help=help_text)


def _params(a):
    from dataclasses import fields

    from ..model.params import Params

    given = {f.name: getattr(a, f.name) for f in fields(Params)}
    return Params(**{k: v for k, v in given.items() if v is not None})


def _params_line(ds) -> str:
    from ..results.dataset import params_of

    pp = params_of(ds)
    return (
        f"  params: model = {pp.model}, e_n = {pp.e_n:g}, mu = {pp.mu:g}, k_n = {pp.k_n:g}, "
        f"theta = {pp.theta:.4f}, nu_c = {pp.nu_c:.4f}, eps_i = {pp.eps_i:g}"
    )


def solve_summary(ds) -> str:
    """A one-screen summary of a solve Dataset (or of the `record.Record` it is made from)."""
    a = ds.attrs
    bed = bool(int(ds["has_bed"]))
    lines = [
        f"ektdae {a.get('ektdae_version', '?')} solve: R = {a['R']:g}, branch = {a.get('branch', '?')}, "
        f"{'with an erodible bed' if bed else 'fully collisional'}",
        _params_line(ds),
        f"  wall pressure p     = {float(ds['p']):.6g}",
        f"  flow rate Q         = {float(ds['Q']):.6g}",
        f"  collisional width h1= {float(ds['h1']):.6g}",
        f"  bed width h2        = {float(ds['h2']):.6g}",
        f"  mean nu_bar         = {float(ds['nu_bar']):.6g}",
        f"  u at centre / wall  = {float(ds['u_centre']):.6g} / {float(ds['u_slip']):.6g}",
    ]
    if bed:
        lines.append(
            f"  bed pressure p_bed  = {float(ds['p_bed']):.6g} (jump {100 * float(ds['pressure_jump']):.2f} % at eps_i)"
        )
    lines.append(
        f"  max residual {float(a.get('residual_max', math.nan)):.2e}, "
        f"wall time {float(a.get('wall_time_s', math.nan)):.1f} s"
    )
    return "\n".join(lines)


#: Exit status where stdout's reader went away: 128 + SIGPIPE, as a shell reports a tool killed by it.
EXIT_BROKEN_PIPE = 141

#: --quiet: the summaries and "wrote ..." lines are not printed (what a command is for, e.g. info's summary,
#: compare's table or export to standard output, still is)
_QUIET = {"on": False}


def _report(text: str) -> None:
    """A summary or a 'wrote' line on stdout, unless --quiet."""
    if not _QUIET["on"]:
        print(text)


def _writable(path: str | None) -> None:
    """Before any work: the output can be written (OSError, one line, exit 2, otherwise)."""
    if path:
        from ..results.files import check_writable

        check_writable(path)


def _write(ds, path: str | None) -> None:
    if path:
        from ..results.files import write_netcdf

        write_netcdf(ds, path)
        _report(f"wrote {path}")


def _branch(a, p_given: bool) -> str:
    """--branch (default high); refused where no Q is given (with p the solution is unique)."""
    if a.branch is not None and p_given:
        raise ValueError(f"--branch {a.branch} is for a given Q: with a given p (or a trace) there is one solution")
    return a.branch or "high"


def _cmd_solve(a) -> int:
    from ..chute.solve import solve_chute  # the verified Record: xarray is imported only to write a file

    if (a.Q is None) == (a.p is None):
        raise ValueError("give exactly one of --Q or --p")
    params = _params(a)
    _writable(a.output)
    rec = solve_chute(a.R, a.Q, a.p, params, _branch(a, a.p is not None))
    _report(solve_summary(rec))
    if a.output:
        _write(rec.to_dataset(), a.output)
    return 0


def _cmd_info(a) -> int:
    from ..results.dataset import open_dataset

    ds = open_dataset(a.file)  # checks the kind and its variables (dataset.REQUIRED)
    kind = ds.attrs["ektdae_kind"]
    if kind == "solve":
        print(solve_summary(ds))
    elif kind == "trace":
        print(trace_summary(ds))
    elif kind == "stability":
        from .stability import summary

        print(summary(ds))
    else:
        from ..runs.sweep import sweep_summary

        print(sweep_summary(ds))
    return 0


def _cmd_check(a) -> int:
    from ..chute.check import check
    from ..results.dataset import open_dataset

    ds = open_dataset(a.file)
    kind = ds.attrs["ektdae_kind"]
    if kind != "solve":
        raise ValueError(f"{a.file} is a {kind} result: ektdae check verifies solve results")
    check(ds, reintegrate=not a.no_integrate)  # SolveError (exit 3) naming what failed
    what = "re-integrated shooting residuals, " if not a.no_integrate else ""
    print(f"{a.file}: verified ({what}wall conditions, I(R) = Q, s(R) = -R nu_bar, interface, ranges)")
    return 0


def _cmd_validate(a) -> int:
    _use_agg()
    from ..paper.validation import command

    return command(a.case, Path(a.out))


def _use_agg() -> None:
    """The CLI writes image files and opens no window: the Agg backend, chosen before pyplot is imported."""
    import matplotlib

    matplotlib.use("Agg")


def _cmd_plot(a) -> int:
    _use_agg()
    from ..results.dataset import open_dataset
    from ..views.plotting import plot, save_figure

    ds = open_dataset(a.file)
    out = a.output or str(Path(a.file).with_suffix(".png"))
    _writable(out)
    fig = plot(ds)
    save_figure(fig, out)
    _report(f"wrote {out}")
    return 0


def _cmd_figures(a) -> int:
    _use_agg()
    from ..paper import MAIN_JOB, run_figures

    only = list(MAIN_JOB) if a.main else ([s.strip() for s in a.only.split(",")] if a.only else None)
    out = Path(a.out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"cannot write the figures into {out}: it is a file, not a folder")
    if not out.parent.is_dir():
        raise FileNotFoundError(f"cannot write the figures into {out}: no such folder {out.parent}")
    if a.jobs is not None and a.jobs < 1:
        raise ValueError(f"--jobs {a.jobs} must be at least 1")
    drawn = run_figures(out, only=only, quick=a.quick, jobs=a.jobs, progress=not a.quiet)
    _report(f"wrote {len(drawn)} figure(s) and {out / 'REPORT.md'}")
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


def _trace_kwargs(a) -> dict[str, float | int]:
    """--p-start, --max-points, --step of a trace (or a sweep of traces), checked."""
    from ..model.inputs import check_p_start

    kw: dict[str, float | int] = {}
    if a.p_start is not None:
        kw["p_start"] = check_p_start(a.p_start)
    if a.max_points is not None:
        if a.max_points < 1:
            raise ValueError(f"--max-points {a.max_points} must be at least 1")
        kw["max_points"] = a.max_points
    if a.step is not None:
        if not (isinstance(a.step, float) and 0.0 < a.step <= 1.0):
            raise ValueError(f"--step {a.step} must be in (0, 1]")
        kw["step"] = a.step
    return kw


def _cmd_trace(a) -> int:
    from ..chute.families import trace

    kw = _trace_kwargs(a)
    params = _params(a)
    _writable(a.output)
    # a progress bar when stderr is a terminal (ektdae.progress.bar), diagnostics with -v
    ds = trace(a.R, params, progress=not a.quiet, **kw)
    _report(trace_summary(ds))
    _write(ds, a.output)
    return 0


#: sweep flags that take comma lists -> grid keys
def _sweep_lists() -> tuple[str, ...]:
    """The sweep's options that take comma lists: R, Q, p and the numeric Params fields."""
    from dataclasses import fields

    from ..model.params import Params

    return ("R", "Q", "p", *(f.name for f in fields(Params) if f.name != "model"))


def _floats(flag: str, text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--{flag.replace('_', '-')} {text!r} is not a comma-separated list of numbers") from None
    if not vals:
        raise ValueError(f"--{flag.replace('_', '-')} {text!r} holds no numbers")
    return vals


def _cmd_sweep(a) -> int:
    from ..model.params import Params
    from ..results.files import write_netcdf
    from ..runs.runner import lock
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
        trace_kwargs = _trace_kwargs(a)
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
                branch=_branch(a, kind == "trace" or p is not None or "p" in grid),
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
    _report(sweep_summary(ds))
    _report(f"wrote {a.output} (finished points in {store})")
    if int(ds["failed"].sum()) == ds["failed"].size:
        print("ektdae: no solution: every point of the sweep failed", file=sys.stderr)
        return 3
    return 0


def _cmd_compare(a) -> int:
    from ..views.compare import format_comparison, load_cases, parse_selection, plot_overlay

    select = parse_selection(a.select or [])
    _writable(a.output)
    cases = [case for spec in a.files for case in load_cases(spec, select)]
    if len(cases) < 2:
        raise ValueError(f"nothing to compare: {' '.join(a.files)} gives one case; give two or more")
    print(format_comparison(cases))
    if a.output:
        _report(f"wrote {plot_overlay(cases, a.output)}")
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
    from ..views.compare import export_csv

    if a.output and a.output != "-":
        _writable(a.output)
    path = export_csv(a.file, a.output, scalars_only=a.scalars)
    if path is not None:  # "-": the CSV went to standard output, alone
        _report(f"wrote {path}")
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
    e.add_argument(
        "-o", "--output", help="CSV to write, - for standard output (default: FILE.csv or FILE.scalars.csv, by FILE)"
    )
    e.set_defaults(func=_cmd_export)


def _add_solve(sub) -> None:
    s = sub.add_parser("solve", help="one steady solution for a flow rate Q or wall pressure p")
    s.add_argument("--R", type=float, required=True, help="half width of the chute, in particle diameters")
    s.add_argument("--Q", type=float, help="total volume flow rate over the half width")
    s.add_argument("--p", type=float, help="wall pressure (instead of --Q)")
    s.add_argument("--branch", choices=("high", "low"), help="solution branch for given Q (default high)")
    s.add_argument("-o", "--output", help="write the Dataset to this netCDF file")
    _params_args(s)
    s.set_defaults(func=_cmd_solve)


def _add_info(sub) -> None:
    i = sub.add_parser("info", help="print the summary of a result file")
    i.add_argument("file")
    i.set_defaults(func=_cmd_info)


def _add_check(sub) -> None:
    c = sub.add_parser("check", help="verify a solve result from what it holds (exit 3 naming what fails)")
    c.add_argument("file")
    c.add_argument("--no-integrate", action="store_true", help="skip re-integrating the shooting equations")
    c.set_defaults(func=_cmd_check)


def _add_plot(sub) -> None:
    p = sub.add_parser("plot", help="draw a result file")
    p.add_argument("file")
    p.add_argument("-o", "--output", help="PNG to write (default: beside the file)")
    p.set_defaults(func=_cmd_plot)


def _add_figures(sub) -> None:
    f = sub.add_parser("figures", help="regenerate the paper's figures and outputs/REPORT.md")
    f.add_argument("--out", default="outputs", help="output folder (default outputs/)")
    f.add_argument("--only", help="comma-separated figure numbers, e.g. 2,10")
    f.add_argument("--quick", action="store_true", help="coarser traces (fewer points), for tests and previews")
    f.add_argument("--main", action="store_true", help="the main job: figures 2, 5 and 10 with REPORT.md")
    f.add_argument("--jobs", type=int, default=None, help="parallel processes (default: the core count)")
    f.set_defaults(func=_cmd_figures)


def _add_trace(sub) -> None:
    t = sub.add_parser("trace", help="follow the whole family of solutions of one chute (fold, bed onset)")
    t.add_argument("--R", type=float, required=True, help="half width of the chute, in particle diameters")
    t.add_argument("--p-start", type=float, help="wall pressure of the first (dilute) point (default 0.1 R)")
    t.add_argument("--max-points", type=int, help="largest number of points along the family (default 400)")
    t.add_argument("--step", type=float, help="largest continuation step in ln p or ln Q (default 0.045)")
    t.add_argument("-o", "--output", help="write the Dataset to this netCDF file")
    _params_args(t)
    t.set_defaults(func=_cmd_trace)


def _add_sweep(sub) -> None:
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
            help=f"{_PARAM_HELP[fld.name]}: a comma list (default {_default_text(fld.name, fld.default)}{follows})",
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


def _add_validate(sub) -> None:
    v = sub.add_parser("validate", help="compare ektdae with public DEM data (vescovi2014: plane shear)")
    v.add_argument("case", choices=("vescovi2014",), help="vescovi2014: plane shear, Vescovi et al. (2014)")
    v.add_argument("--out", default="outputs", help="folder for the figure, the netCDF files and the table")
    v.set_defaults(func=_cmd_validate)  # ektdae/paper/validation.py


def _add_stability(sub) -> None:
    from .stability import add_parser  # `ektdae stability` (its own module)

    add_parser(sub)


#: The subcommands in the order of `ektdae --help`: each function adds its parser (with `set_defaults(func=
#: _cmd_...)`). A new subcommand is one such function appended here.
COMMANDS = [
    _add_solve,
    _add_info,
    _add_check,
    _add_plot,
    _add_figures,
    _add_trace,
    _add_sweep,
    _add_compare,
    _add_export,
    _add_validate,
    _add_stability,
]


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
    for add in COMMANDS:
        add(sub)
    return ap


def _subparser(common: argparse.ArgumentParser) -> type[argparse.ArgumentParser]:
    """Subcommand parsers that all take the common options (-v, --quiet)."""

    class Sub(argparse.ArgumentParser):
        def __init__(self, *args, **kw):
            kw.setdefault("parents", [common])
            super().__init__(*args, **kw)

    return Sub


def uses_dask(a: argparse.Namespace) -> bool:
    """Whether a parsed command may use dask: a sweep on a dask.distributed scheduler (ektdae/runner.py). The
    others run in a process of their own as if dask were not installed (see `run`)."""
    return a.command == "sweep" and a.scheduler is not None


#: The packages `run` hides from a command that does not use dask: xarray would import them on its own.
_DASK_PACKAGES = ("dask", "distributed")


def _hide_dask() -> None:
    """Make dask look not installed to this process (import raises ImportError), as in a plain
    `pip install ektdae`. Where dask is installed, xarray imports dask.array when it builds its first
    Dataset and dask.distributed in every to_netcdf (its scheduler check), ~0.2-0.7 s, for arrays that are
    all numpy here. Done by `run` only, in a process the command owns; a package already imported stays."""
    for name in _DASK_PACKAGES:
        sys.modules.setdefault(name, None)  # type: ignore[arg-type]  # None in sys.modules: "not installed"


def main(argv: Sequence[str] | None = None, *, own_process: bool = False) -> int:
    """Parse argv (default sys.argv[1:]), run the subcommand, return the exit status. With own_process (the
    `ektdae` command and `python -m ektdae`, through `run`), a subcommand that does not use dask runs with
    dask hidden (`_hide_dask`); called in a Python session (tests, scripts), main changes nothing global."""
    ap = build_parser()
    a = ap.parse_args(argv)
    from ..errors import Busy, SolveError, one_line
    from ..progress import configure_logging

    if own_process and not uses_dask(a):
        _hide_dask()
    configure_logging(a.verbose, a.quiet)
    _QUIET["on"] = bool(a.quiet)
    try:
        return int(a.func(a) or 0)
    except BrokenPipeError:  # before OSError, of which it is one
        # the reader of stdout went away (`ektdae export f.nc --csv -o - | head`): stop quietly, as cat does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except SolveError as exc:
        print(f"ektdae: no solution: {one_line(exc)}", file=sys.stderr)
        return 3
    except (ValueError, OSError, NotImplementedError, Busy) as exc:
        print(f"ektdae: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ektdae: interrupted", file=sys.stderr)
        return 130


def run() -> int:
    """The entry point of the `ektdae` command and of `python -m ektdae`: `main` in a process of its own."""
    return main(own_process=True)


if __name__ == "__main__":
    sys.exit(run())
