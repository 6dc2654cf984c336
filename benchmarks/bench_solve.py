"""Solves, warm starts, traces and start-up of ektdae against issue 9's figures and solve_bvp (not a test).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_solve.py [--quick]

Writes benchmarks/results_solve.json (merged into results.json and RESULTS.md by report.py). Every case is
run once in this process after the compiled callbacks are loaded (their load, and the start-up of a fresh
process, are benchmarks/bench_startup.py's), timed by wall and process time: the machine is shared, so the
process time is the figure to compare and the floor ratio uses it. Counts (common.Counter): integrations =
IDA runs, their callbacks, and the shooting evaluations (Newton's residual and Jacobian evaluations, every
driver included); the solve Datasets' own attrs (integrations, ida_residual_calls, jacobian_evaluations,
residual_evaluations: the multiple shooting only) are kept beside them.

The solve_bvp trace follows the wall pressures of `ektdae.trace(R=12)` (collocation.py), each point from
the previous point's mesh and solution, and compares p, Q and nu_bar per point with the trace.
--quick: the cold and warm solves given p only, and the first points of the collocation trace.
--smoke: the same paths on a tiny chute (R = 5, a 4-point trace, 2 collocation points): that they run.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
import xarray as xr
from common import SMOKE, Counter, floor_per_call, machine, timed, write_section

import ektdae
from ektdae.engine import integrate as ig
from ektdae.model.params import Params

#: issue 9's "today" column (2026-12-14, before the engine and shooting work), quoted
TODAY = {
    "cold p": "6.6 s, 92 integrations",
    "cold Q high (bed)": "10-18 s (CLI)",
    "cold Q low": "10-18 s (CLI, high branch)",
    "warm p": "37-56 s",
    "warm Q high (bed)": "37-56 s (warm p)",
    "warm Q low": "37-56 s (warm p)",
    "trace R=12": "171 s",
    "trace R=20": "256 s",
}
ATTRS = ("integrations", "ida_residual_calls", "jacobian_evaluations", "residual_evaluations")


def case_row(name: str, args: dict, fn, floor_us: float) -> tuple[dict, object]:
    """Run fn() once under the counters: time, counts, floor ratio."""
    with Counter() as c:
        out, wall, proc = timed(fn)
    floor = c.callbacks * floor_us * 1e-6
    row = {
        "case": name,
        "args": args,
        "wall_s": wall,
        "process_s": proc,
        **c.as_dict(),
        "floor_s": floor,
        "floor_ratio": proc / floor if floor else math.nan,
        "today": TODAY.get(name, ""),
    }
    attrs = getattr(out, "attrs", {})
    for k in ATTRS:
        if k in attrs:
            row[f"attr_{k}"] = int(attrs[k])
    if "corrections" in attrs:
        row["trace_points"] = int(out.sizes["point"])
        row["trace_corrections"] = int(attrs["corrections"])
        row["stop_reason"] = str(attrs["stop_reason"])
        row["p_fold"], row["Q_max"] = float(out["p_fold"]), float(out["Q_max"])
        row["p_onset"] = float(out["p_onset"])
        row["process_s_per_point"] = proc / int(out.sizes["point"])
    elif hasattr(out, "data_vars"):
        row["p"], row["Q"], row["nu_bar"] = float(out["p"]), float(out["Q"]), float(out["nu_bar"])
        row["has_bed"] = bool(int(out["has_bed"])) if "has_bed" in out else bool(int(attrs.get("has_bed", 0)))
        row["branch"] = str(attrs.get("branch", ""))
    print(
        f"{name:28s} wall {wall:7.2f} s  process {proc:7.2f} s  IDA runs {c.integrations:5d}  callbacks "
        f"{c.callbacks:8d}  shooting F/J {c.shoot_res}/{c.shoot_jac}  floor ratio {row['floor_ratio']:.2f}",
        flush=True,
    )
    return row, out


def first_guess(tr, R: float, prm: Params) -> tuple[np.ndarray, np.ndarray]:
    """The collocation's start for the first point: the trace's first profiles on 151 nodes."""
    r = tr["r"].values
    nu, s, u, q, w, current = (tr[f"{k}_profile"].values[0] for k in ("nu", "s", "u", "q", "w", "I"))
    rows = np.vstack([np.log(prm.nu_c - nu), s, u, q / w**2, np.log(w), current])
    t = np.linspace(0.0, 1.0, 151)
    return t, np.vstack([np.interp(t, r, row) for row in rows])


def collocation_trace(tr, R: float, row_ektdae: dict, n_points: int | None, tol: float, kernels, label: str) -> dict:
    """solve_bvp along the trace's wall pressures; per-point agreement and time against the trace."""
    from collocation import follow

    prm = Params()
    n = tr.sizes["point"] if n_points is None else min(n_points, tr.sizes["point"])
    w0, p0 = time.perf_counter(), time.process_time()
    guess = first_guess(tr, R, prm)
    pts = follow(R, tr["p"].values[:n], tr["has_bed"].values[:n].astype(bool), prm, guess, tol=tol, kernels=kernels)
    for pt in pts:
        pt.sol = None  # the interpolants are not kept
    wall, proc = time.perf_counter() - w0, time.process_time() - p0
    per_point = []
    for i, pt in enumerate(pts):
        per_point.append(
            {
                "point": i,
                "p": pt.p,
                "has_bed": pt.has_bed,
                "status": pt.status,
                "nodes": pt.nodes,
                "wall_s": pt.wall_s,
                "process_s": pt.process_s,
                "Q_rel": pt.Q / float(tr["Q"][i]) - 1.0,
                "nu_bar_rel": pt.nu_bar / float(tr["nu_bar"][i]) - 1.0,
                "h2_abs": pt.h2 - float(tr["h2"][i]),
                "message": pt.message if pt.status else "",
            }
        )
    ok = [q for q in per_point if q["status"] == 0]
    worst = max((max(abs(q["Q_rel"]), abs(q["nu_bar_rel"])) for q in ok), default=math.nan)
    row = {
        "case": f"solve_bvp trace R={R:g}, {label} kernels, tol {tol:g}",
        "tol": tol,
        "kernels": kernels.name,
        "points_asked": n,
        "points_converged": len(ok),
        "wall_s": wall,
        "process_s": proc,
        "process_s_per_point": proc / max(len(pts), 1),
        "ektdae_process_s_per_point": row_ektdae["process_s_per_point"],
        "speedup_per_point": (proc / max(len(pts), 1)) / row_ektdae["process_s_per_point"],
        "worst_rel_Q_nu_bar": worst,
        "worst_rel_Q": max((abs(q["Q_rel"]) for q in ok), default=math.nan),
        "worst_rel_nu_bar": max((abs(q["nu_bar_rel"]) for q in ok), default=math.nan),
        "max_nodes": max((q["nodes"] for q in per_point), default=0),
        "per_point": per_point,
        "today": "",
    }
    print(
        f"{row['case']:28s} wall {wall:7.2f} s  process {proc:7.2f} s  {len(ok)}/{n} points, "
        f"{row['process_s_per_point']:.3f} s/point vs ektdae {row_ektdae['process_s_per_point']:.3f} s/point; "
        f"worst |rel| Q, nu_bar {worst:.2e}",
        flush=True,
    )
    return row


#: --smoke: (R, cold p, warm p, trace points, collocation points)
SMOKE_CASE = (5.0, 2.0, 2.1, 4, 2)


def main(quick: bool = False, smoke: bool = False) -> None:
    for region in ig.REGIONS:  # load the compiled callbacks: their load is in the fresh processes
        ig.compile_region(ig.region_kernels(region, Params()), region)
    # xarray imports its duck-array modules (dask, ~0.2 s) when the first Dataset is made: once per process,
    # measured with the fresh processes, not charged to the first case
    xr.Dataset({"warm_up": ("x", np.zeros(2))})
    floor = floor_per_call()
    fu = floor["per_call_us"]
    rows: list[dict] = []

    def run(name: str, fn, **args):
        r, out = case_row(name, args, fn, fu)
        rows.append(r)
        return out

    quick = quick or smoke
    R, p_cold, p_warm, trace_points, colloc_points = SMOKE_CASE if smoke else (20.0, 10.0, 10.5, None, 5)
    cold_p = run("cold p", lambda: ektdae.solve(R=R, p=p_cold), R=R, p=p_cold)
    run("warm p", lambda: ektdae.solve(R=R, p=p_warm, guess=cold_p), R=R, p=p_warm, guess="cold p")
    if not quick:
        high = run(
            "cold Q high (bed)", lambda: ektdae.solve(R=14, Q=150.0, branch="high"), R=14, Q=150.0, branch="high"
        )
        low = run("cold Q low", lambda: ektdae.solve(R=14, Q=150.0, branch="low"), R=14, Q=150.0, branch="low")
        run(
            "warm Q high (bed)",
            lambda: ektdae.solve(R=14, Q=151.5, branch="high", guess=high),
            R=14, Q=151.5, branch="high", guess="cold Q high (bed)",
        )  # fmt: skip
        run(
            "warm Q low",
            lambda: ektdae.solve(R=14, Q=151.5, branch="low", guess=low),
            R=14, Q=151.5, branch="low", guess="cold Q low",
        )  # fmt: skip
        # the warm results against cold solves of the same cases (accuracy of the warm start)
        for name, kw in (
            ("warm p", dict(R=20, p=10.5)),
            ("warm Q high (bed)", dict(R=14, Q=151.5, branch="high")),
            ("warm Q low", dict(R=14, Q=151.5, branch="low")),
        ):
            r = next(x for x in rows if x["case"] == name)
            ds, wall, proc = timed(lambda kw=kw: ektdae.solve(**kw))
            r["cold_same_case_process_s"] = proc
            r["rel_diff_vs_cold"] = max(abs(r[k] / float(ds[k]) - 1.0) for k in ("p", "Q", "nu_bar"))
            print(f"  {name}: vs a cold solve of the same case {r['rel_diff_vs_cold']:.2e}; cold {proc:.2f} s")
    R_trace = SMOKE_CASE[0] if smoke else 12.0
    more = {} if trace_points is None else {"max_points": trace_points}
    tr12 = run(f"trace R={R_trace:g}", lambda: ektdae.trace(R=R_trace, **more), R=R_trace, **more)
    if not quick:
        run("trace R=20", lambda: ektdae.trace(R=20), R=20)
    r12 = next(x for x in rows if x["case"] == f"trace R={R_trace:g}")
    # the tolerance solve_bvp needs: its own (1e-6, the test's), then looser ones on the same points; the
    # node loops in Python (the test's formulation) and compiled (numba, the package's compiled kernels)
    import collocation

    (kernels_c, _), _, compile_s = timed(lambda: (collocation.compiled_kernels(), None))
    for kernels, label in ((collocation.PYTHON, "Python"), (kernels_c, "numba")):
        for tol in (1e-6,) if quick else (1e-6, 1e-5, 1e-4):
            row = collocation_trace(tr12, R_trace, r12, colloc_points if quick else None, tol, kernels, label)
            if label == "numba":
                row["compile_process_s"] = compile_s  # once per process, not in the per-point times
            rows.append(row)
    # the start-up (fresh processes: import, --help, the CLI solve, the first solve of a process) is
    # benchmarks/bench_startup.py
    result = {
        "script": "benchmarks/bench_solve.py",
        "quick": quick,
        "smoke": smoke,
        "machine": machine(),
        "ektdae": ektdae.__file__,
        "floor": floor,
        "rows": rows,
    }
    print(f"floor {fu:.2f} us per callback; wrote {write_section('solve', result)}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv, smoke=SMOKE)
