"""Benchmark of the absolute instability of a family on the runner: 1 against 2 workers (issue 27).

    python benchmarks/bench_absolute_family.py [--stride 6] [--points-per-job 5] [--smoke]

Every `stride`-th point of the R = 12 family (the paper's defaults; its last point too), the default scan, edges
and the 1.5 n check: `ektdae.absolute_instability(trace, jobs=w, points_per_job=m)` with w = 1, then 2 local
workers, the same jobs (the cut into runs of m points does not depend on w). Wall and process time (this
process and its reaped workers), the load before and after, the speed-up, whether both runs gave the same
results, and per point what was found. Writes benchmarks/results_absolute_family.json; prints what it measured.
--smoke: the first 2 points of a 3-point family of R = 5, one job per point, a short symmetric scan (that it
runs; not a measurement).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
from common import machine, out_dir

import ektdae


def _c(z) -> list[float]:
    z = complex(z)
    return [z.real, z.imag]


#: --smoke: a short symmetric scan without the 1.5 n check (that the paths run; not a measurement)
SMOKE_KW = {"parity": "symmetric", "k": [0.0, 1e-3, 0.01, 0.1, 0.3], "check": False}


def timed(tr, workers: int, per_job: int, **kw):
    before, t0 = os.times(), time.perf_counter()
    a = ektdae.absolute_instability(tr, jobs=workers, points_per_job=per_job, **kw)
    wall, after = time.perf_counter() - t0, os.times()
    cpu = sum(getattr(after, f) - getattr(before, f) for f in ("user", "system", "children_user", "children_system"))
    return a, {"workers": workers, "wall_s": round(wall, 1), "process_s": round(cpu, 1)}


def points(a) -> list[dict]:
    out = []
    for i in range(a.sizes["point"]):
        x = a.isel(point=i)
        out.append({
            "p": float(x["p"]), "Q": float(x["Q"]), "branch": str(x["branch"].values), "has_bed": int(x["has_bed"]),
            "regime": str(x["regime"].values), "k0": _c(x["k0"]), "sigma0": _c(x["sigma0"]),
            "max_growth_rate": float(x["max_growth_rate"]), "edge_speed_trailing": float(x["edge_speed_trailing"]),
            "edge_speed_leading": float(x["edge_speed_leading"]), "contour_holds": int(x["contour_holds"]),
            "continued": int(x["continued"]), "search_note": str(x["search_note"].values),
            "edges_continued": int(x["edges_continued"]), "wall_time_s": round(float(x["wall_time_s"]), 2),
        })  # fmt: skip
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stride", type=int, default=6)
    ap.add_argument("--points-per-job", type=int, default=5)
    ap.add_argument("--smoke", action="store_true", help="a tiny family (the suite's smoke test)")
    args = ap.parse_args()
    R, per_job = (5.0, 1) if args.smoke else (12.0, args.points_per_job)
    full = ektdae.trace(R, max_points=3) if args.smoke else ektdae.trace(R)
    keep = [0, 1] if args.smoke else sorted(set(range(0, full.sizes["point"], args.stride)) | {full.sizes["point"] - 1})
    tr = full.isel(point=keep)
    out = {"machine_before": machine(), "smoke": args.smoke,
           "family": f"R = {R:g}, defaults: {len(keep)} of {full.sizes['point']} points",
           "points_of_the_trace": keep, "points_per_job": per_job}  # fmt: skip
    runs = {}
    for workers in (1, 2):
        runs[workers], out[f"workers_{workers}"] = timed(tr, workers, per_job, **(SMOKE_KW if args.smoke else {}))
        print(workers, out[f"workers_{workers}"], flush=True)
    compared = ("k0", "sigma0", "regime", "edge_speed_trailing", "edge_speed_leading", "contour_holds")
    same = all(np.array_equal(runs[1][v].values, runs[2][v].values, equal_nan=v != "regime") for v in compared)
    out["same_results"] = bool(same)
    out["speed_up_wall"] = round(out["workers_1"]["wall_s"] / out["workers_2"]["wall_s"], 3)
    out["machine_after"] = machine()
    out["points"] = points(runs[2])
    print(json.dumps(out, indent=1))
    (out_dir() / "results_absolute_family.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
