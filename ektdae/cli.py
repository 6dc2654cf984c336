"""`ektdae solve|info|plot|figures|trace|sweep`: the command line."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from . import __version__


def _params_args(ap: argparse.ArgumentParser) -> None:
    g = ap.add_argument_group("material and wall parameters (defaults: the paper's)")
    g.add_argument("--e-n", type=float, default=0.85, help="normal coefficient of restitution (default 0.85)")
    g.add_argument("--mu", type=float, default=0.15, help="friction coefficient (default 0.15)")
    g.add_argument("--k-n", type=float, default=3e6, help="dimensionless stiffness (default 3e6)")
    g.add_argument("--theta", type=float, default=math.pi / 5, help="bumpiness in radians (default pi/5)")
    g.add_argument("--nu-c", type=float, default=None, help="critical volume fraction (default from mu)")
    g.add_argument("--eps-i", type=float, default=None, help="interface offset (default 1e-5)")


def _params(a):
    from .params import DEFAULT_EPS_I, Params

    return Params(
        e_n=a.e_n,
        mu=a.mu,
        k_n=a.k_n,
        theta=a.theta,
        nu_c=a.nu_c,
        eps_i=DEFAULT_EPS_I if a.eps_i is None else a.eps_i,
    )


def summary(ds) -> str:
    """A one-screen summary of a solve Dataset."""
    a = ds.attrs
    bed = bool(int(ds["has_bed"]))
    lines = [
        f"ektdae {a.get('ektdae_version', '?')} solve: R = {a['R']:g}, branch = {a['branch']}, "
        f"{'with an erodible bed' if bed else 'fully collisional'}",
        f"  params: e_n = {a['param_e_n']:g}, mu = {a['param_mu']:g}, k_n = {a['param_k_n']:g}, "
        f"theta = {a['param_theta']:.4f}, nu_c = {a['param_nu_c']:.4f}, eps_i = {a['eps_i']:g}",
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
    lines.append(f"  max residual {a['residual_max']:.2e}, wall time {a['wall_time_s']:.1f} s")
    return "\n".join(lines)


def _cmd_solve(a) -> int:
    from .solver import solve

    if (a.Q is None) == (a.p is None):
        raise ValueError("give exactly one of --Q or --p")
    ds = solve(a.R, Q=a.Q, p=a.p, params=_params(a), branch=a.branch)
    print(summary(ds))
    if a.output:
        ds.to_netcdf(a.output)
        print(f"wrote {a.output}")
    return 0


def _cmd_info(a) -> int:
    from .dataset import open_dataset

    ds = open_dataset(a.file)
    kind = ds.attrs.get("ektdae_kind")
    if kind == "solve":
        print(summary(ds))
    else:
        print(f"ektdae {kind} result with variables: {', '.join(sorted(ds.data_vars))}")
    return 0


def _cmd_plot(a) -> int:
    from .dataset import open_dataset
    from .plotting import plot

    ds = open_dataset(a.file)
    fig = plot(ds)
    out = a.output or str(Path(a.file).with_suffix(".png"))
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


def _cmd_figures(a) -> int:
    from .figures import MAIN_JOB, run_figures

    only = list(MAIN_JOB) if a.main else ([s.strip() for s in a.only.split(",")] if a.only else None)
    run_figures(Path(a.out), only=only, quick=a.quick)
    return 0


def _not_yet(name: str):
    def run(a) -> int:
        raise NotImplementedError(f"'ektdae {name}' is not implemented yet (see the open issue on solution families)")

    return run


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="ektdae",
        description="Extended kinetic theory of dense granular flow in a vertical chute between bumpy walls.",
    )
    ap.add_argument("--version", action="version", version=f"ektdae {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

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

    p = sub.add_parser("plot", help="draw a result file")
    p.add_argument("file")
    p.add_argument("-o", "--output", help="PNG to write (default: beside the file)")
    p.set_defaults(func=_cmd_plot)

    f = sub.add_parser("figures", help="regenerate the paper's figures and outputs/REPORT.md")
    f.add_argument("--out", default="outputs", help="output folder (default outputs/)")
    f.add_argument("--only", help="comma-separated figure numbers, e.g. 2,10")
    f.add_argument("--quick", action="store_true", help="fewer points, for tests")
    f.add_argument("--main", action="store_true", help="the main job: the representative set")
    f.set_defaults(func=_cmd_figures)

    for name, text in (("trace", "follow a whole family of solutions"), ("sweep", "grids of parameters")):
        t = sub.add_parser(name, help=f"{text} (not implemented yet)")
        t.set_defaults(func=_not_yet(name))
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    ap = build_parser()
    a = ap.parse_args(argv)
    from .shooting import SolveError

    try:
        return int(a.func(a) or 0)
    except SolveError as exc:
        print(f"ektdae: no solution: {exc}", file=sys.stderr)
        return 3
    except (ValueError, FileNotFoundError, NotImplementedError) as exc:
        print(f"ektdae: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ektdae: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
