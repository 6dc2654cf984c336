"""Shared pieces of the benchmarks (not a test): the machine, the callback floor, call counters, timers.

Every IDA run of ektdae goes through `ektdae.engine.integrate._integrate_blocks` (integrate_segment and
integrate_segments look it up at call time), so one wrapper there counts every integration and the
calls of its compiled callbacks (SegmentResult.nfev/njev/nevents, reported on a run's first block).
`ShootingSystem.evaluate` is wrapped the same way to count the shooting residual and Jacobian
evaluations (Newton's work) of solves and traces alike.
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def machine() -> dict[str, Any]:
    """nproc, the CPU model, the load when measured, Python."""
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    return {
        "nproc": os.cpu_count(),
        "cpu": model,
        "load_average_1_5_15": [round(v, 2) for v in load],
        "python": platform.python_version(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    }


def floor_per_call(repeats: int = 5) -> dict[str, float]:
    """Process time per callback of a trivial six-state residual `res[:] = yp + k*y` through scikit-sundae.

    20 units at rtol 1e-10, the best of `repeats`: what IDA and scikit-sundae's wrapper cost per Python
    callback; nothing written in Python goes below it.
    """
    from sksundae.ida import IDA

    k = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])

    def residual(t, y, yp, res):
        res[:] = yp + k * y

    best, calls = math.inf, 0
    for _ in range(repeats):
        solver = IDA(residual, rtol=1e-10, atol=1e-13, max_num_steps=100000)
        t0 = time.process_time()
        sol = solver.solve(np.linspace(0.0, 20.0, 3), np.ones(6), -k)
        dt = time.process_time() - t0
        best, calls = min(best, dt), int(sol.nfev) + int(sol.njev)
    return {"seconds": best, "callbacks": calls, "per_call_us": best / calls * 1e6}


class Counter:
    """Integrations (IDA runs), segments, callbacks and shooting evaluations made inside the block."""

    def __init__(self) -> None:
        self.integrations = self.segments = 0
        self.res = self.jac = self.ev = 0
        self.shoot_res = self.shoot_jac = 0
        self._saved: list[tuple[object, str, object]] = []

    def __enter__(self) -> Counter:
        from ektdae.engine import integrate as ig
        from ektdae.engine.shooting import ShootingSystem

        blocks = ig._integrate_blocks
        evaluate = ShootingSystem.evaluate

        def counted_blocks(tasks, *a, **kw):
            out = blocks(tasks, *a, **kw)
            self.integrations += 1
            self.segments += len(tasks)
            self.res += sum(r.nfev for r in out)
            self.jac += sum(r.njev for r in out)
            self.ev += sum(r.nevents for r in out)
            return out

        def counted_evaluate(system, X, jac=True, n_out=None):
            if jac:
                self.shoot_jac += 1
            else:
                self.shoot_res += 1
            return evaluate(system, X, jac=jac, n_out=n_out)

        self._saved = [(ig, "_integrate_blocks", blocks), (ShootingSystem, "evaluate", evaluate)]
        ig._integrate_blocks = counted_blocks
        ShootingSystem.evaluate = counted_evaluate
        return self

    def __exit__(self, *exc) -> None:
        for owner, name, orig in self._saved:
            setattr(owner, name, orig)

    @property
    def callbacks(self) -> int:
        return self.res + self.jac + self.ev

    def as_dict(self) -> dict[str, int]:
        return {
            "integrations": self.integrations,
            "segments": self.segments,
            "residual_calls": self.res,
            "jacobian_calls": self.jac,
            "event_calls": self.ev,
            "callbacks": self.callbacks,
            "shooting_residual_evaluations": self.shoot_res,
            "shooting_jacobian_evaluations": self.shoot_jac,
        }


def timed(fn: Callable[[], Any]) -> tuple[Any, float, float]:
    """(fn(), wall seconds, process seconds)."""
    w0, p0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - p0


#: `--smoke`: every script runs one tiny case of each of its paths, so that the suite notices when one stops running
#: (tests/project/test_benchmarks.py); nothing is timed against a target and the benchmark's results are left alone
SMOKE = "--smoke" in sys.argv
#: where the results go: benchmarks/, or the folder this variable names (a smoke run without it: a temporary one)
OUT_ENV = "EKTDAE_BENCH_OUT"


def out_dir() -> Path:
    """The folder of the results_<name>.json files (and of report.py's results.json and RESULTS.md)."""
    if os.environ.get(OUT_ENV):
        return Path(os.environ[OUT_ENV])
    if SMOKE:
        import tempfile

        os.environ[OUT_ENV] = tempfile.mkdtemp(prefix="ektdae-bench-smoke-")
        return Path(os.environ[OUT_ENV])
    return HERE


def write_section(name: str, data: dict[str, Any]) -> Path:
    """results_<name>.json in `out_dir()`: one script's results, merged by report.py."""
    path = out_dir() / f"results_{name}.json"
    path.write_text(json.dumps(data, indent=1, default=float))
    return path
