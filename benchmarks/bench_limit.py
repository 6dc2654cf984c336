"""Benchmark of the limit of the interface offset (eps_i = 0) against the default offset (docs/model.md).

    python benchmarks/bench_limit.py [--quick | --smoke]

A solve and a trace point: the section 5.1 flow R = 20, Q = 105 (mu 0.5, e_n 0.7, k_n 1.2e6) and the defaults'
R = 14, Q = 150, cold, each offset the best of REPEATS in one process (the kernels compiled before); the trace of
R = 12 (step 0.12) per point. Process (CPU) times and IDA's residual calls, and their ratio limit / default.
Writes benchmarks/results_limit.json; prints what it measured. --smoke: one solve with a bed (R = 14, p = 20) at
each offset, once, no trace (that it runs, for the suite).
"""

from __future__ import annotations

import json
import sys
import time

from common import SMOKE, machine, out_dir

import ektdae

REPEATS = 3
MAT_51 = {"mu": 0.5, "e_n": 0.7, "k_n": 1.2e6}
SOLVES = (("R = 20, Q = 105 (section 5.1)", 20.0, 105.0, MAT_51), ("R = 14, Q = 150 (defaults)", 14.0, 150.0, {}))
#: --smoke: a solve given p with a bed (the defaults)
SMOKE_SOLVES = (("R = 14, p = 20 (defaults, --smoke)", 14.0, 20.0, {}),)


def _best(run, repeats: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeats):
        c0 = time.process_time()
        out = run()
        best = min(best, time.process_time() - c0)
    return best, out


def main(quick: bool = False, smoke: bool = False) -> dict:
    repeats = 1 if quick or smoke else REPEATS
    out: dict = {"machine": machine(), "solves": {}, "trace": {}, "smoke": smoke}
    ektdae.solve(5.0, p=2.0) if smoke else ektdae.solve(14.0, Q=150.0)  # the kernels' start, outside the timings
    given = "p" if smoke else "Q"
    for label, R, value, mat in SMOKE_SOLVES if smoke else SOLVES[:1] if quick else SOLVES:
        row = {}
        for name, eps_i in (("default", 1e-5), ("limit", 0.0)):
            prm = ektdae.Params(eps_i=eps_i, **mat)
            run = lambda prm=prm, R=R, v=value: ektdae.solve(R, params=prm, **{given: v})  # noqa: E731
            cpu, ds = _best(run, repeats)
            row[name] = {"cpu_s": cpu, "ida_residual_calls": int(ds.attrs["ida_residual_calls"])}
        row["cpu_ratio"] = row["limit"]["cpu_s"] / row["default"]["cpu_s"]
        row["calls_ratio"] = row["limit"]["ida_residual_calls"] / row["default"]["ida_residual_calls"]
        out["solves"][label] = row
        print(f"{label}: default {row['default']['cpu_s']:.2f} s, limit {row['limit']['cpu_s']:.2f} s CPU "
              f"(x{row['cpu_ratio']:.2f}); IDA residual calls x{row['calls_ratio']:.2f}")  # fmt: skip
    if not (quick or smoke):
        for name, eps_i in (("default", 1e-5), ("limit", 0.0)):
            c0 = time.process_time()
            tr = ektdae.trace(12.0, params=ektdae.Params(eps_i=eps_i), step=0.12)
            cpu = time.process_time() - c0
            n = int(tr.sizes["point"])
            out["trace"][name] = {"cpu_s": cpu, "points": n, "cpu_per_point_s": cpu / n}
        ratio = out["trace"]["limit"]["cpu_per_point_s"] / out["trace"]["default"]["cpu_per_point_s"]
        out["trace"]["cpu_per_point_ratio"] = ratio
        d, m = out["trace"]["default"], out["trace"]["limit"]
        print(f"trace R = 12: default {d['cpu_per_point_s']:.3f} s/point ({d['points']} points), limit "
              f"{m['cpu_per_point_s']:.3f} s/point ({m['points']} points): x{ratio:.2f}")  # fmt: skip
    out["machine_after"] = machine()
    if not quick:
        (out_dir() / "results_limit.json").write_text(json.dumps(out, indent=1) + "\n")
    return out


if __name__ == "__main__":
    main(quick="--quick" in sys.argv[1:], smoke=SMOKE)
