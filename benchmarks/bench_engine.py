"""Cost of the IDA integrations behind one shooting evaluation, against the callback floor (not a test).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_engine.py [--quick | --smoke]

Writes benchmarks/results_engine.json (merged into results.json and RESULTS.md by report.py). Times are
process times (the development machine is shared, wall time is noisy), the best of a few repeats.
Callback counts come from the integrations themselves (SegmentResult.nfev/njev/nevents, counted by
common.Counter). The floor is the process time per residual call of a trivial six-state residual through
scikit-sundae, measured in the same run: a Python callback cannot go below it. --smoke: every path once on a
small chute (R = 5), the cold start with the kernel cache as it is only (that they run, for the suite).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from common import ROOT, SMOKE, Counter, floor_per_call, machine, write_section

import ektdae
from ektdae.engine import integrate as ig
from ektdae.engine.layout import Condition, problem
from ektdae.engine.shooting import ShootingSystem
from ektdae.engine.tolerances import Tolerances
from ektdae.model.params import Params

CASES = {  # solve arguments of the converged solutions whose shooting unknowns are re-evaluated
    "R=20 p=10 (no bed)": dict(R=20.0, p=10.0),
    "R=14 p=20 (bed)": dict(R=14.0, p=20.0),
    "R=14 Q=150 high (bed)": dict(R=14.0, Q=150.0),
}
#: --smoke: one small case without a bed, one with (R = 5)
SMOKE_CASES = {"R=5 p=2 (no bed)": dict(R=5.0, p=2.0), "R=5 p=10 (bed)": dict(R=5.0, p=10.0)}


def measure(fn, repeats: int) -> tuple[float, Counter]:
    """Best process time of fn() over repeats, with the callback counts of one run."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    with Counter() as c:
        fn()
    return best, c


def row(label: str, seconds: float, c: Counter, floor_us: float) -> dict:
    floor = c.callbacks * floor_us * 1e-6
    return {
        "case": label,
        "seconds": seconds,
        **c.as_dict(),
        "us_per_callback": seconds / max(c.callbacks, 1) * 1e6,
        "floor_ratio": seconds / floor if floor else math.nan,
    }


def system_for(ds, case: dict) -> tuple[ShootingSystem, np.ndarray]:
    """The shooting system of a solved case and its converged unknowns."""
    a = ds.attrs
    segs = json.loads(a["segments"]) if isinstance(a["segments"], str) else list(a["segments"])
    given = "p" if "p" in case else "Q"
    prob = problem(case["R"], bool(int(a["has_bed"])), Condition(given, case[given]), (int(segs[0]), int(segs[1])))
    scales = np.asarray(a["state_scales"], dtype=float)
    return ShootingSystem(prob, Params(), Tolerances(), scales), np.asarray(a["shooting_unknowns"], dtype=float)


def cold_start_seconds(labels: tuple[str, ...] = ("cached", "empty_cache")) -> dict:
    """Fresh processes: import, then the first integration, with the kernel cache as it is and with it empty (the
    callbacks then built ahead of time, `ektdae.engine.aot`, or with numba's cache where EKTDAE_AOT=0)."""
    code = (
        "import time; t0 = time.process_time(); import ektdae.engine.integrate as ig; t1 = time.process_time();"
        "import math, numpy as np; from ektdae import Params; P = Params();"
        "Y = ig.consistent_start(ig.COLLISIONAL, np.array([math.log(P.nu_c - 0.3), 0, 0, 0, 0]), math.log(5.0), P);"
        "ig.integrate_segment(ig.COLLISIONAL, Y, 0.0, 1.0, math.log(5.0), P);"
        "Y = ig.consistent_start(ig.BED, np.array([0, 0, 0, math.log(0.01), 0]), 20.0, P);"
        "ig.integrate_segment(ig.BED, Y, 0.0, 1.0, 20.0, P); t2 = time.process_time();"
        "print(t1 - t0, t2 - t1)"
    )
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as empty:
        clean = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        cached = {**os.environ, "PYTHONPATH": str(ROOT)}
        fresh = {**clean, "PYTHONPATH": str(ROOT), "EKTDAE_CACHE_DIR": empty}
        for label, env in (("cached", cached), ("empty_cache", fresh)):
            if label not in labels:
                continue
            run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env)
            run.check_returncode()
            imp, first = (float(v) for v in run.stdout.split())
            out[f"import_integrate_s_{label}"] = imp
            out[f"first_integrations_s_{label}"] = first
    return out


def main(quick: bool = False, smoke: bool = False) -> None:
    repeats = 1 if smoke else 2 if quick else 4
    floor = floor_per_call()
    fu = floor["per_call_us"]
    rows: list[dict] = []
    for region in ig.REGIONS:  # load the compiled callbacks first: the cold start is measured apart
        ig.compile_region(ig.region_kernels(region, Params()), region)
    tol = Tolerances()
    cases = SMOKE_CASES if smoke else dict(list(CASES.items())[:1]) if quick else CASES
    for label, case in cases.items():
        t0 = time.process_time()
        with Counter() as c:
            ds = ektdae.solve(**case)
        rows.append(row(f"solve {label}", time.process_time() - t0, c, fu))
        sh, X = system_for(ds, case)
        for jac in (False, True):
            sec, c = measure(lambda sh=sh, X=X, jac=jac: sh.evaluate(X, jac=jac), repeats)
            rows.append(row(f"evaluate {label}, {'with Jacobian' if jac else 'residual only'}", sec, c, fu))
        P = sh.params
        tasks = [sh.task(sg) for sg in sh.segments(X)]
        for sens in (False, True):
            for stacked in (False, True):

                def run(tasks=tasks, sens=sens, stacked=stacked, P=P):
                    return ig.integrate_segments(
                        tasks, P, sensitivities=sens, stacked=stacked, rtol=tol.rtol, atol=tol.atol
                    )

                sec, c = measure(run, repeats)
                what = f"{'stacked' if stacked else 'one by one'}{', sensitivities' if sens else ''}"
                rows.append(row(f"integrate_segments {label}, {what}", sec, c, fu))
    # one integration of the whole collisional width from the converged centreline state
    whole_case = next(iter(cases.values())) if smoke else CASES["R=20 p=10 (no bed)"]
    ds = ektdae.solve(**whole_case)
    X = np.asarray(ds.attrs["shooting_unknowns"], dtype=float)
    P = Params()
    lnP = float(X[2])
    Y0 = ig.consistent_start(ig.COLLISIONAL, np.array([X[0], 0.0, X[1], 0.0, 0.0]), lnP, P)
    R_whole = float(whole_case["R"])
    for sens in (False, True):

        def whole(sens=sens):
            return ig.integrate_segment(
                ig.COLLISIONAL, Y0, 0.0, R_whole, lnP, P, sensitivities=sens, rtol=tol.rtol, atol=tol.atol
            )

        sec, c = measure(whole, repeats)
        what = ", 6 sensitivity columns" if sens else ""
        rows.append(row(f"one integration R={R_whole:g} p={whole_case['p']:g} [0, R] at rtol {tol.rtol:g}{what}",
                        sec, c, fu))  # fmt: skip
    result = {
        "script": "benchmarks/bench_engine.py",
        "quick": quick,
        "smoke": smoke,
        "repeats": repeats,
        "machine": machine(),
        "ektdae": ig.__file__,
        "floor": floor,
        "cold_start": cold_start_seconds(("cached",) if smoke else ("cached", "empty_cache")),
        "rows": rows,
    }
    path = write_section("engine", result)
    for r in rows:
        print(
            f"{r['case']:70s} {r['seconds'] * 1e3:8.1f} ms {r['callbacks']:7d} callbacks "
            f"{r['us_per_callback']:5.1f} us/cb  floor ratio {r['floor_ratio']:.2f}"
        )
    print(f"floor {fu:.2f} us per callback; cold start {result['cold_start']}; wrote {path}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv, smoke=SMOKE)
