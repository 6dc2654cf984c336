"""What the subcommands share: the parameter options, the output checks and writes, --quiet, the branch."""

from __future__ import annotations

import argparse

#: the command-line names of the Params fields (the defaults are Params', shown in the help)
PARAM_HELP = {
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


def default_text(name: str, default) -> str:
    if default is None:
        return {"nu_c": "from mu"}.get(name, "the model's, if it uses it")
    return default if isinstance(default, str) else f"{default:.6g}"


def params_args(ap: argparse.ArgumentParser) -> None:
    """One option per Params field; an option not given takes Params' default (not repeated here)."""
    from dataclasses import fields

    from ..model.params import Params

    g = ap.add_argument_group("material and wall parameters (defaults: the paper's)")
    for f in fields(Params):
        kind = str if f.name == "model" else float
        help_text = f"{PARAM_HELP[f.name]} (default {default_text(f.name, f.default)})"
        g.add_argument(f"--{f.name.replace('_', '-')}", type=kind, default=None, help=help_text)


def params_of_args(a):
    from dataclasses import fields

    from ..model.params import Params

    given = {f.name: getattr(a, f.name) for f in fields(Params)}
    return Params(**{k: v for k, v in given.items() if v is not None})


#: Exit status where stdout's reader went away: 128 + SIGPIPE, as a shell reports a tool killed by it.
EXIT_BROKEN_PIPE = 141


#: --quiet: the summaries and "wrote ..." lines are not printed (what a command is for, e.g. info's summary,
#: compare's table or export to standard output, still is)
QUIET = {"on": False}


def report(text: str) -> None:
    """A summary or a 'wrote' line on stdout, unless --quiet."""
    if not QUIET["on"]:
        print(text)


def writable(path: str | None) -> None:
    """Before any work: the output can be written (OSError, one line, exit 2, otherwise)."""
    if path:
        from ..results.files import check_writable

        check_writable(path)


def write(ds, path: str | None) -> None:
    if path:
        from ..results.files import write_netcdf

        write_netcdf(ds, path)
        report(f"wrote {path}")


def branch_of(a, p_given: bool) -> str:
    """--branch (default high); refused where no Q is given (with p the solution is unique)."""
    if a.branch is not None and p_given:
        raise ValueError(f"--branch {a.branch} is for a given Q: with a given p (or a trace) there is one solution")
    return a.branch or "high"


def use_agg() -> None:
    """The CLI writes image files and opens no window: the Agg backend, chosen before pyplot is imported."""
    import matplotlib

    matplotlib.use("Agg")


def floats(flag: str, text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--{flag.replace('_', '-')} {text!r} is not a comma-separated list of numbers") from None
    if not vals:
        raise ValueError(f"--{flag.replace('_', '-')} {text!r} holds no numbers")
    return vals


def trace_options(a) -> dict[str, float | int]:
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
