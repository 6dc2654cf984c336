"""Benchmark of the stability map as `make run` computes it: the leading modes along a family through
`ektdae.runs.runner` (chunks of MAP_CHUNK points in parallel worker processes, with the map's solver and modes).

    python benchmarks/bench_stability_family.py [--quick | --smoke] [--points N] [--wavenumbers K] [--jobs J]

Issue 17's target: the leading modes of a 100-point family at 30 wavenumbers <= 90 s with 2 jobs. Writes
benchmarks/results_stability_family.json; prints what it measured (wall and process time, per point x k,
split by points with and without a bed). benchmarks/bench_stability.py times the library call itself.
--smoke: 2 points of a 3-point family of R = 5 at 2 wavenumbers, one job (that it runs).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from common import machine, out_dir

import ektdae
from ektdae.paper.stability_figures import MAP_CHUNK, MAP_METHOD, MAP_MODES, compute_stability
from ektdae.runs.runner import run as run_jobs
from ektdae.runs.store import Job


def measure(points: int, wavenumbers: int, jobs: int, chunk: int, smoke: bool = False) -> dict:
    tr = ektdae.trace(5.0, max_points=3) if smoke else ektdae.trace(12.0)
    idx = np.unique(np.linspace(0, tr.sizes["point"] - 1, min(points, tr.sizes["point"])).round().astype(int))
    tr = tr.isel(point=idx)
    ks = np.concatenate([[0.0], np.logspace(-4, 0, wavenumbers - 1)])

    todo = [
        Job(f"chunk{s}", compute_stability, {"base": tr.isel(point=slice(s, s + chunk)), "k": tuple(ks),
            "method": MAP_METHOD, "check": False, "modes": MAP_MODES, "functions": 0})
        for s in range(0, tr.sizes["point"], chunk)
    ]  # fmt: skip
    with tempfile.TemporaryDirectory() as store:
        t0, c0, before = time.perf_counter(), time.process_time(), os.times()
        outcomes = run_jobs(todo, Path(store), workers=jobs, progress=False, desc="stability bench")
        wall = time.perf_counter() - t0
        after = os.times()
    cpu = sum(getattr(after, f) - getattr(before, f) for f in ("user", "system", "children_user", "children_system"))
    ok = [o for o in outcomes.values() if o.ok]
    job_s = [o.wall_time_s for o in outcomes.values()]
    bed = int(np.sum(tr["h2"].values > 0))
    return {
        "points": int(tr.sizes["point"]), "points_with_bed": bed, "wavenumbers": len(ks), "jobs": jobs,
        "chunk": chunk, "wall_s": round(wall, 2), "parent_process_s": round(time.process_time() - c0, 2),
        "process_s_with_workers": round(cpu, 2),
        "job_wall_s_sum": round(float(np.sum(job_s)), 2), "jobs_ok": len(ok), "jobs_total": len(todo),
        "per_point_and_k_s": round(wall * jobs / (tr.sizes["point"] * len(ks)), 4),
        "target_s": 90.0 if (tr.sizes["point"] >= 100 and len(ks) >= 30 and jobs == 2) else None,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10 points at 6 wavenumbers instead of 100 at 30")
    ap.add_argument("--points", type=int)
    ap.add_argument("--wavenumbers", type=int)
    ap.add_argument("--jobs", type=int, default=None, help="worker processes (default 2; 1 with --smoke)")
    ap.add_argument("--smoke", action="store_true", help="a tiny family, one job (the suite's smoke test)")
    args = ap.parse_args()
    points = args.points or (2 if args.smoke else 10 if args.quick else 100)
    ks = args.wavenumbers or (2 if args.smoke else 6 if args.quick else 30)
    jobs = args.jobs or (1 if args.smoke else 2)
    key = "family_R5_smoke" if args.smoke else "family_R12"
    out = {"machine": machine(), "smoke": args.smoke, key: measure(points, ks, jobs, chunk=MAP_CHUNK, smoke=args.smoke)}
    out["machine_after"] = machine()
    print(json.dumps(out, indent=2))
    (out_dir() / "results_stability_family.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
