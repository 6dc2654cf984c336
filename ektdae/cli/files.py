"""The subcommands that read a result file: `info`, `check`, `plot`, `compare` and `export`."""

from __future__ import annotations

from pathlib import Path

from .common import report, use_agg, writable
from .summaries import plane_shear_summary, result_summary, solve_summary, trace_summary


def _cmd_info(a) -> int:
    from ..results.dataset import open_dataset

    ds = open_dataset(a.file)  # checks the kind and its variables (dataset.REQUIRED)
    kind = ds.attrs["ektdae_kind"]
    if kind == "solve":
        print(solve_summary(ds))
    elif kind == "plane-shear":
        print(plane_shear_summary(ds))
    elif kind == "trace":
        print(trace_summary(ds))
    elif kind == "stability":
        from .stability import summary

        print(summary(ds))
    elif kind == "absolute-instability":
        from .absolute import summary as absolute_summary

        print(absolute_summary(ds))
    elif kind == "sweep":
        from ..runs.sweep import sweep_summary

        print(sweep_summary(ds))
    else:
        print(result_summary(ds))
    return 0


def add_info(sub) -> None:
    i = sub.add_parser("info", help="print the summary of a result file")
    i.add_argument("file")
    i.set_defaults(func=_cmd_info)


#: what `ektdae check` verified, by the kind of the file
VERIFIED = {
    "solve": "wall conditions, I(R) = Q, s(R) = -R nu_bar, interface, ranges",
    "plane-shear": "uniform p(nu, T), s = eta u' and q' = s u' - gamma integrated from the profiles, I = int nu dy, "
    "the wall conditions, every stored quantity",
}


def _cmd_check(a) -> int:
    from ..results.dataset import open_dataset
    from ..solver import check

    ds = open_dataset(a.file)
    kind = ds.attrs["ektdae_kind"]
    if kind not in VERIFIED:
        raise ValueError(f"{a.file} is a result of kind {kind!r}: ektdae check verifies solve and plane-shear results")
    check(ds, reintegrate=not a.no_integrate)  # SolveError (exit 3) naming what failed
    what = "re-integrated shooting residuals, " if not a.no_integrate else ""
    print(f"{a.file}: verified ({what}{VERIFIED[kind]})")
    return 0


def add_check(sub) -> None:
    c = sub.add_parser("check", help="verify a chute or plane-shear solve from what it holds (exit 3 naming a failure)")
    c.add_argument("file")
    c.add_argument("--no-integrate", action="store_true", help="skip re-integrating the shooting equations")
    c.set_defaults(func=_cmd_check)


def _cmd_plot(a) -> int:
    use_agg()
    from ..results.dataset import open_dataset
    from ..views.plotting import plot, save_figure

    ds = open_dataset(a.file)
    out = a.output or str(Path(a.file).with_suffix(".png"))
    writable(out)
    fig = plot(ds)
    save_figure(fig, out)
    report(f"wrote {out}")
    return 0


def add_plot(sub) -> None:
    p = sub.add_parser("plot", help="draw a result file")
    p.add_argument("file")
    p.add_argument("-o", "--output", help="PNG to write (default: beside the file)")
    p.set_defaults(func=_cmd_plot)


def _cmd_compare(a) -> int:
    from ..views.compare import format_comparison, plot_overlay
    from ..views.members import kind_of, load_cases, parse_selection

    select = parse_selection(a.select or [])
    writable(a.output)
    kinds = {spec: kind_of(spec) for spec in a.files}
    other = sorted(set(kinds.values()) - set(COMPARED))
    if other:
        raise ValueError(f"compare takes {', '.join(COMPARED)} results, not {', '.join(other)} (export writes them)")
    if "stability" in kinds.values():
        return _compare_spectra(a, kinds, select)
    cases = [case for spec in a.files for case in load_cases(spec, select)]
    if len(cases) < 2:
        raise ValueError(f"nothing to compare: {' '.join(a.files)} gives one case; give two or more")
    geometries = {c.coordinate for c in cases}
    if len(geometries) > 1:
        raise ValueError("chute and plane-shear results do not compare: other geometries, units and scalars")
    print(format_comparison(cases))
    if a.output:
        report(f"wrote {plot_overlay(cases, a.output)}")
    return 0


#: the kinds `compare` takes (stability files with stability files only)
COMPARED = ("solve", "trace", "sweep", "plane-shear", "stability")


def _compare_spectra(a, kinds: dict[str, str], select: dict[str, str]) -> int:
    """compare of stability files: the leading modes per k side by side, the spectra overlaid (-o)."""
    from ..views.spectra import format_spectra, load_spectra, plot_spectra

    other = sorted({k for k in kinds.values() if k != "stability"})
    if other:
        raise ValueError(f"stability files compare with stability files, not with {', '.join(other)} results")
    spectra = [sp for spec in a.files for sp in load_spectra(spec, select)]
    if len(spectra) < 2:
        raise ValueError(f"nothing to compare: {' '.join(a.files)} gives one spectrum; give two or more")
    print(format_spectra(spectra))
    if a.output:
        report(f"wrote {plot_spectra(spectra, a.output)}")
    return 0


def add_compare(sub) -> None:
    c = sub.add_parser(
        "compare",
        help="scalars and profiles of results side by side, with differences (and an overlay plot)",
        description="Compare solves, trace points and sweep members. A case is FILE or FILE:name=value[,...]: "
        "trace.nc:point=3 (index along the trace), trace.nc:point=fold or point=onset, sweep.nc:R=12 "
        "(by value of a swept parameter), sweep.nc:R=12,point=3. A file left unselected gives all its "
        "members (at most 12). Differences are from the first case (A); profiles are compared on a common "
        "grid of y/R (2y/H for plane-shear files). Stability files compare with stability files: the leading "
        "modes per k side by side (stab.nc:point=3 selects a family's point, k=0.01 one wavenumber) and with -o "
        "their spectra overlaid.",
    )
    c.add_argument("files", nargs="+", metavar="FILE[:SEL]", help="result files, each optionally with a selection")
    c.add_argument("--select", action="append", metavar="NAME=VALUE", help="select in every file that has NAME")
    c.add_argument("-o", "--output", help="PNG of the profiles of all cases over each other")
    c.set_defaults(func=_cmd_compare)


def _cmd_export(a) -> int:
    from ..views.export import export

    if a.output and a.output != "-":
        writable(a.output)
    for path in export(a.file, a.output, scalars_only=a.scalars, table=a.table):  # none for "-": standard output
        report(f"wrote {path}")
    return 0


def add_export(sub) -> None:
    e = sub.add_parser(
        "export",
        help="write a result as CSV (for spreadsheets, MATLAB, R)",
        description="One row per grid point of each member: the member's coordinates (R, point, ...), y, r = y/R, "
        "the parameters, the profiles (nu, s, u, q, w, I, ...), then the member's scalars (p, Q, h1, h2, "
        "nu_bar, ...) repeated on each of its rows. --scalars: one row per member, no profiles. FILE:name=value "
        "selects members as in 'ektdae compare'. A plane-shear file: its profiles on y and its scalars. A "
        "stability file is one table per set of dimensions, each to its own file (FILE.modes.csv: k, mode; "
        "FILE.eigenfunctions.csv: k, lead, y; FILE.surface.csv; FILE.check.csv: the convergence check per k; "
        "FILE.convergence.csv; a family's per point too), or the one --table names.",
    )
    e.add_argument("file", metavar="FILE[:SEL]")
    e.add_argument("--csv", action="store_true", required=True, help="write CSV (the one format for now)")
    e.add_argument("--scalars", action="store_true", help="one row per member: parameters and scalars only")
    e.add_argument("--table", help="of a stability file, only this table (modes, eigenfunctions, check, ...)")
    e.add_argument(
        "-o", "--output", help="CSV to write, - for standard output (default: FILE.csv or FILE.scalars.csv, by FILE)"
    )
    e.set_defaults(func=_cmd_export)
