"""Where a solve's and a trace's time goes: stage times, then cProfile's top entries (not a test).

    .venv/bin/python benchmarks/profile_cases.py [N]

First the process time spent in named stages (inclusive, measured without the profiler by wrapping the
functions), then cProfile (process-time clock) of each case: the N (default 25) entries with the largest
own time and cumulative time. The numbers quoted in docs/performance.md come from this script.
"""

from __future__ import annotations

import cProfile
import io
import pstats
import sys
import time

from common import machine

import ektdae
from ektdae.chute import families, guess, solution, walk
from ektdae.chute import solve as chute
from ektdae.engine import integrate as ig
from ektdae.model.params import Params

CASES = {
    "solve(R=14, Q=150, branch='high')": lambda: ektdae.solve(R=14, Q=150.0, branch="high"),
    "trace(R=12)": lambda: ektdae.trace(R=12),
}
#: (module, function) whose inclusive process time is reported; nested stages overlap
STAGES = [
    (chute, "_cold_start"),
    (chute, "_warm_start"),
    (chute, "single_shot_for_Q"),
    (guess, "single_shoot_given_p"),
    (chute, "newton_from_shot"),
    (chute, "reach_flow_rate"),
    (walk, "solve_given_p"),
    (walk, "step"),
    (chute, "build_record"),
    (chute, "check"),
    (families, "_trace_dataset"),
    (families, "build_record"),
    (solution, "_segment_profile"),
]


def stage_times(fn) -> tuple[float, dict[str, float]]:
    """(total, {stage: inclusive process seconds}) of one run of fn()."""
    spent: dict[str, float] = {}
    saved = []
    for mod, name in STAGES:
        orig = getattr(mod, name)
        key = f"{mod.__name__.split('.')[-1]}.{name}"

        def wrapped(*a, _orig=orig, _key=key, **kw):
            t0 = time.process_time()
            try:
                return _orig(*a, **kw)
            finally:
                spent[_key] = spent.get(_key, 0.0) + time.process_time() - t0

        saved.append((mod, name, orig))
        setattr(mod, name, wrapped)
    try:
        t0 = time.process_time()
        fn()
        total = time.process_time() - t0
    finally:
        for mod, name, orig in saved:
            setattr(mod, name, orig)
    return total, spent


def main(n: int = 25) -> None:
    for region in ig.REGIONS:  # the compiled callbacks' load is not part of the profile
        ig.compile_region(ig.region_kernels(region, Params()), region)
    print(machine())
    ektdae.solve(R=20, p=10.0)  # the first Dataset imports xarray's duck-array modules (dask): not measured
    warm_from = ektdae.solve(R=20, p=10.0)
    stage_cases = {**CASES, "solve(R=20, p=10.5, guess=<p=10>)": lambda: ektdae.solve(R=20, p=10.5, guess=warm_from)}
    for name, fn in stage_cases.items():
        total, spent = stage_times(fn)
        print(f"=== {name}: {total:.2f} s process time; inclusive stage times:")
        for key, sec in sorted(spent.items(), key=lambda kv: -kv[1]):
            print(f"    {key:32s} {sec:7.3f} s  {100 * sec / total:5.1f} %")
    for name, fn in CASES.items():
        prof = cProfile.Profile(time.process_time)
        t0 = time.process_time()
        prof.runcall(fn)
        total = time.process_time() - t0
        for key in ("tottime", "cumulative"):
            buf = io.StringIO()
            pstats.Stats(prof, stream=buf).sort_stats(key).print_stats(n)
            print(f"=== {name}: {total:.2f} s process time under the profiler, sorted by {key}")
            print(buf.getvalue())


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 25)
