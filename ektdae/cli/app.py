"""`ektdae solve|info|check|plot|figures|trace|sweep|compare|export|validate|stability|absolute`: the command line.

Every error is one line on stderr with exit code 2 (bad input, unreadable or unwritable files, a busy
store) or 3 (no solution); outputs are checked to be writable before any work and written atomically.
Long work shows a progress bar when stderr is a terminal (not with --quiet); -v shows diagnostics.
The subcommands are grouped by what they do: `compute` (solve, trace, sweep, figures, validate), `files`
(info, check, plot, compare, export), `stability` and `absolute`; `common` holds what they share.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from .._version import __version__
from .common import EXIT_BROKEN_PIPE, QUIET
from .compute import add_figures, add_solve, add_sweep, add_trace, add_validate
from .files import add_check, add_compare, add_export, add_info, add_plot


def _add_stability(sub) -> None:
    from .stability import add_parser  # `ektdae stability` (its own module)

    add_parser(sub)


def _add_absolute(sub) -> None:
    from .absolute import add_parser  # `ektdae absolute` (its own module)

    add_parser(sub)


#: The subcommands in the order of `ektdae --help`: each function adds its parser (with `set_defaults(func=
#: _cmd_...)`). A new subcommand is one such function appended here.
COMMANDS = [
    add_solve,
    add_info,
    add_check,
    add_plot,
    add_figures,
    add_trace,
    add_sweep,
    add_compare,
    add_export,
    add_validate,
    _add_stability,
    _add_absolute,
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
    """Whether a parsed command may use dask: a sweep, stability or absolute on a dask.distributed scheduler
    (ektdae/runs/runner.py). The others run in a process of their own as if dask were not installed (see `run`)."""
    return getattr(a, "scheduler", None) is not None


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
    QUIET["on"] = bool(a.quiet)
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
