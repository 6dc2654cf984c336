"""Benchmark of the limit of the interface offset (eps_i = 0) against the default offset (docs/model.md).

    python benchmarks/bench_limit.py [--quick]

A solve and a trace point: the section 5.1 flow R = 20, Q = 105 (mu 0.5, e_n 0.7, k_n 1.2e6) and the defaults'
R = 14, Q = 150, cold, each offset the best of REPEATS in one process (the kernels compiled before); the trace of
R = 12 (step 0.12) per point. Process (CPU) times and IDA's residual calls, and their ratio limit / default.
Writes benchmarks/results_limit.json; prints what it measured.
"""

from __future__ import annotations

import json
import sys
import time

from common import HERE, machine

import ektdae

REPEATS = 3
MAT_51 = {"mu": 0.5, "e_n": 0.7, "k_n": 1.2e6}
SOLVES = (("R = 20, Q = 105 (section 5.1)", 20.0, 105.0, MAT_51), ("R = 14, Q = 150 (defaults)", 14.0, 150.0, {}))


def _best(run, repeats: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeats):
        c0 = time.process_time()
        out = run()
        best = min(best, time.process_time() - c0)
    return best, out


def main(quick: bool = False) -> dict:
    repeats = 1 if quick else REPEATS
    out: dict = {"machine": machine(), "solves": {}, "trace": {}}
    ektdae.solve(14.0, Q=150.0)  # the kernels' start, outside the timings
    for label, R, Q, mat in SOLVES[:1] if quick else SOLVES:
        row = {}
        for name, eps_i in (("default", 1e-5), ("limit", 0.0)):
            prm = ektdae.Params(eps_i=eps_i, **mat)
            cpu, ds = _best(lambda prm=prm, R=R, Q=Q: ektdae.solve(R, Q=Q, params=prm), repeats)
            row[name] = {"cpu_s": cpu, "ida_residual_calls": int(ds.attrs["ida_residual_calls"])}
        row["cpu_ratio"] = row["limit"]["cpu_s"] / row["default"]["cpu_s"]
        row["calls_ratio"] = row["limit"]["ida_residual_calls"] / row["default"]["ida_residual_calls"]
        out["solves"][label] = row
        print(f"{label}: default {row['default']['cpu_s']:.2f} s, limit {row['limit']['cpu_s']:.2f} s CPU "
              f"(x{row['cpu_ratio']:.2f}); IDA residual calls x{row['calls_ratio']:.2f}")  # fmt: skip
    if not quick:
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
        (HERE / "results_limit.json").write_text(json.dumps(out, indent=1) + "\n")
    return out


if __name__ == "__main__":
    main(quick="--quick" in sys.argv[1:])
