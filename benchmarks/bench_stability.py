"""Benchmark of ektdae.stability (issue 17): one full spectrum, and the leading modes along a family.

    python benchmarks/bench_stability.py [--quick | --smoke]

Targets: one full spectrum at the default resolution <= 0.5 s (`target_s`: the base state on the nodes and the
dense spectrum of both parities at one k, R = 14, Q = 150, both solutions); the leading modes of a 100-point
family at 30 wavenumbers <= 90 s with 2 jobs (the whole R = 12 trace, 107 points). Wall and process (CPU)
times, and the load before and after. Writes benchmarks/results_stability.json; prints what it measured.
--smoke: the same paths on a small chute (R = 5), once, a 2-point family at 3 wavenumbers (that they run).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
from common import machine, out_dir

import ektdae
from ektdae.stability import base_state
from ektdae.stability.api import DEFAULT_N
from ektdae.stability.spectrum import dense_modes, one_blas_thread

#: repeats of each timing (1 with --smoke)
REPEATS = {"value": 3}


def _best(fn, repeats: int | None = None) -> tuple[float, float]:
    """The least wall time and the least process (CPU) time of `repeats` calls."""
    wall, cpu = [], []
    for _ in range(REPEATS["value"] if repeats is None else repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu)


def full_spectrum(ds) -> dict:
    """Issue 17's 'one full spectrum': the base state on the nodes (re-integration, breakpoints, material
    functions) and then the dense spectrum (every eigenvalue, no eigenvectors) of both parities at k = 0.01,
    as `target_s` / `target_process_s`; and its parts, and the whole `ektdae.stability` call for one k (with
    12 modes' eigenvectors for the mass content, no eigenfunctions, no convergence estimate)."""
    one_blas = one_blas_thread()  # as ektdae.stability runs them

    def spectrum():
        base = base_state(ds, DEFAULT_N)
        for parity in ("symmetric", "antisymmetric"):
            dense_modes(base, 0.01, parity, vectors=0)

    with one_blas:
        t_base = _best(lambda: base_state(ds, DEFAULT_N))
        base = base_state(ds, DEFAULT_N)
        t_spec = _best(lambda: dense_modes(base, 0.01, "symmetric", vectors=0))
        t_target = _best(spectrum)
    t_call = _best(lambda: ektdae.stability(ds, k=[0.01], check=False, functions=0), repeats=min(2, REPEATS["value"]))
    return {
        "pieces": len(base.regions),
        "degrees": [rb.grid.n for rb in base.regions],
        "target_s": round(t_target[0], 4),
        "target_process_s": round(t_target[1], 4),
        "base_state_s": round(t_base[0], 4),
        "base_state_process_s": round(t_base[1], 4),
        "one_parity_spectrum_s": round(t_spec[0], 4),
        "one_parity_spectrum_process_s": round(t_spec[1], 4),
        "stability_call_one_k_both_parities_s": round(t_call[0], 4),
        "stability_call_one_k_both_parities_process_s": round(t_call[1], 4),
    }


def family(points: int | None, wavenumbers: int, jobs: int, R: float = 12.0) -> dict:
    """The leading modes (4 kept, their mass content; no eigenfunctions, no convergence estimate) of the first
    `points` points of the R = 12 trace (all of it if None) at `wavenumbers` k, with `jobs` worker processes.
    The process time adds the workers' (reaped when the pool closes)."""
    tr = ektdae.trace(R) if points is None else ektdae.trace(R, max_points=points)
    ks = np.concatenate([[0.0], np.logspace(-4, 0, wavenumbers - 1)])
    before = os.times()
    t0 = time.perf_counter()
    st = ektdae.stability(tr, k=ks, check=False, functions=0, modes=4, jobs=jobs)
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = sum(getattr(after, f) - getattr(before, f) for f in ("user", "system", "children_user", "children_system"))
    npt = int(tr.sizes["point"])
    return {"points": npt, "points_with_bed": int(np.sum(tr["h2"].values > 0)), "wavenumbers": len(ks),
            "jobs": jobs, "wall_s": round(wall, 2), "process_s": round(cpu, 2), "per_point_s": round(wall / npt, 3),
            "per_point_process_s": round(cpu / npt, 3), "method": st.attrs["method"]}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a 10-point family instead of the whole one (107 points)")
    ap.add_argument("--points", type=int, help="the first points of the family (default: all; 10 with --quick)")
    ap.add_argument("--smoke", action="store_true", help="every path once on small cases (the suite's smoke test)")
    args = ap.parse_args()
    R, p_low, p_high = (5.0, 2.0, 10.0) if args.smoke else (14.0, 6.163, 19.706)
    REPEATS["value"] = 1 if args.smoke else 3
    low = ektdae.solve(R, p=p_low)
    high = ektdae.solve(R, p=p_high)
    out = {"machine": machine(), "default_n": DEFAULT_N, "smoke": args.smoke}
    out["full_spectrum_low_no_bed"] = full_spectrum(low)
    out["full_spectrum_high_bed"] = full_spectrum(high)
    if args.smoke:
        out["family"] = family(2, 3, 1, R=R)
    else:
        out["family"] = family(args.points or (10 if args.quick else None), 30, 2)
    out["machine_after"] = machine()
    print(json.dumps(out, indent=2))
    (out_dir() / "results_stability.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
