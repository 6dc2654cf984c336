"""Benchmark of ektdae.stability (issue 17): one full spectrum, and the leading modes along a family.

    python benchmarks/bench_stability.py [--quick]

Targets: one full spectrum at the default resolution <= 0.5 s; the leading modes of a 100-point family at 30
wavenumbers <= 90 s with 2 jobs. Writes benchmarks/results_stability.json; prints what it measured.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from common import HERE, machine

import ektdae
from ektdae.stability import base_state
from ektdae.stability.api import DEFAULT_N
from ektdae.stability.spectrum import dense_modes


def _best(fn, repeats: int = 3) -> float:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def full_spectrum(ds) -> dict:
    """Base state on the nodes, then one parity's dense spectrum at k = 0.01; and the whole call for 1 k."""
    t_base = _best(lambda: base_state(ds, DEFAULT_N))
    base = base_state(ds, DEFAULT_N)
    t_spec = _best(lambda: dense_modes(base, 0.01, "symmetric", vectors=0))
    t_call = _best(lambda: ektdae.stability(ds, k=[0.01], check=False, functions=0), repeats=2)
    return {
        "pieces": len(base.regions),
        "base_state_s": round(t_base, 4),
        "one_parity_spectrum_s": round(t_spec, 4),
        "stability_call_one_k_both_parities_s": round(t_call, 4),
    }


def family(points: int, wavenumbers: int, jobs: int) -> dict:
    tr = ektdae.trace(12.0, max_points=points)
    ks = np.concatenate([[0.0], np.logspace(-4, 0, wavenumbers - 1)])
    t0 = time.perf_counter()
    st = ektdae.stability(tr, k=ks, check=False, functions=0, modes=4, jobs=jobs)
    wall = time.perf_counter() - t0
    return {"points": int(tr.sizes["point"]), "wavenumbers": len(ks), "jobs": jobs, "wall_s": round(wall, 2),
            "per_point_s": round(wall / tr.sizes["point"], 3), "method": st.attrs["method"]}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a 10-point family instead of 100")
    args = ap.parse_args()
    low = ektdae.solve(14.0, p=6.163)
    high = ektdae.solve(14.0, p=19.706)
    out = {"machine": machine(), "default_n": DEFAULT_N}
    out["full_spectrum_low_no_bed"] = full_spectrum(low)
    out["full_spectrum_high_bed"] = full_spectrum(high)
    out["family"] = family(10 if args.quick else 100, 30, 2)
    print(json.dumps(out, indent=2))
    (HERE / "results_stability.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
