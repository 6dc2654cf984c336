"""Cost of the IDA integrations behind one shooting evaluation, against the callback floor (not a test).

    .venv/bin/python benchmarks/bench_engine.py [--quick]

Writes benchmarks/results.json and benchmarks/RESULTS.md. Times are process times (the development machine
is shared, wall time is noisy), the best of a few repeats. Callback counts come from the integrations
themselves (SegmentResult.nfev/njev/nevents), or, on a tree without those counters, from counting wrappers.
The floor is the process time per residual call of a trivial six-state residual through scikit-sundae,
measured in the same run: a Python callback cannot go below it.
"""

from __future__ import annotations

import json
import math
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

import ektdae  # noqa: E402
from ektdae import integrate as ig  # noqa: E402
from ektdae.params import Params  # noqa: E402
from ektdae.shooting import Layout, Shooter, Tolerances  # noqa: E402

CASES = {  # solve arguments of the converged solutions whose shooting unknowns are re-evaluated
    "R=20 p=10 (no bed)": dict(R=20.0, p=10.0),
    "R=14 p=20 (bed)": dict(R=14.0, p=20.0),
    "R=14 Q=150 high (bed)": dict(R=14.0, Q=150.0),
}


def floor_per_call(repeats: int = 5) -> dict:
    """Process time per residual call of `res[:] = yp + k*y` (six states, 20 units, rtol 1e-10)."""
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
    """Callback counts of the integrations run inside the block."""

    def __init__(self):
        self.res = self.jac = self.ev = self.integrations = 0
        self._orig = {}

    def __enter__(self):
        problem = getattr(ig, "_Problem", None)  # the tree before the compiled callbacks: wrap its methods
        seg = ig.integrate_segment

        direct = getattr(ig, "_integrate_blocks", None) is None  # else counted in counted_blocks below

        def counted_segment(*a, **kw):
            r = seg(*a, **kw)
            if not direct:
                return r
            self.integrations += 1
            if problem is None:
                self.res += r.nfev
                self.jac += r.njev
                self.ev += getattr(r, "nevents", 0)
            return r

        self._orig["integrate_segment"] = (ig, seg)
        for mod in (ig, sys.modules["ektdae.shooting"]):
            mod.integrate_segment = counted_segment
        blocks = getattr(ig, "_integrate_blocks", None)
        if blocks is not None:  # integrate_segments calls the IDA runs directly

            def counted_blocks(*a, **kw):
                out = blocks(*a, **kw)
                self.integrations += 1
                self.res += sum(r.nfev for r in out)
                self.jac += sum(r.njev for r in out)
                self.ev += sum(r.nevents for r in out)
                return out

            self._orig["_integrate_blocks"] = (ig, blocks)
            ig._integrate_blocks = counted_blocks
        if problem is not None:
            for name, attr in (("residual", "res"), ("jacobian", "jac"), ("events", "ev")):
                meth = getattr(problem, name)
                self._orig[name] = (problem, meth)
                setattr(problem, name, self._counting(meth, attr))
        return self

    def _counting(self, meth, attr):
        """A wrapper with the same explicit signature (scikit-sundae rejects *args callbacks)."""

        def bump():
            setattr(self, attr, getattr(self, attr) + 1)

        if attr == "jac":

            def jacobian(prob, t, y, yp, res, cj, JJ):
                bump()
                return meth(prob, t, y, yp, res, cj, JJ)

            return jacobian

        def callback(prob, t, y, yp, out):
            bump()
            return meth(prob, t, y, yp, out)

        return callback

    def __exit__(self, *exc):
        mod_ig, seg = self._orig.pop("integrate_segment")
        for mod in (ig, sys.modules["ektdae.shooting"]):
            mod.integrate_segment = seg
        if "_integrate_blocks" in self._orig:
            ig._integrate_blocks = self._orig.pop("_integrate_blocks")[1]
        for name, (owner, meth) in self._orig.items():
            setattr(owner, name, meth)

    @property
    def callbacks(self) -> int:
        return self.res + self.jac + self.ev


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
        "integrations": c.integrations,
        "residual_calls": c.res,
        "jacobian_calls": c.jac,
        "event_calls": c.ev,
        "us_per_callback": seconds / max(c.callbacks, 1) * 1e6,
        "floor_ratio": seconds / floor if floor else math.nan,
    }


def shooter_for(ds, case: dict) -> tuple[Shooter, np.ndarray]:
    segs = ds.attrs["segments"]
    segs = json.loads(segs) if isinstance(segs, str) else list(segs)
    has_bed = bool(int(ds["has_bed"])) if "has_bed" in ds else bool(ds.attrs["has_bed"])
    given = "p" if "p" in case else "Q"
    layout = Layout(has_bed, given, case["R"], case[given], int(segs[0]), int(segs[1]))
    scales = np.asarray(ds.attrs["state_scales"], dtype=float)
    return Shooter(layout, Params(), Tolerances(), scales), np.asarray(ds.attrs["shooting_unknowns"], dtype=float)


def cold_start_seconds() -> dict:
    """Fresh processes: import, then the first integration, with numba's cache as it is and with it empty."""
    import os
    import tempfile

    code = (
        "import time; t0 = time.process_time(); import ektdae.integrate as ig; t1 = time.process_time();"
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
        for label, env in (("cached", dict(os.environ)), ("empty_cache", {**clean, "EKTDAE_CACHE_DIR": empty})):
            run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env)
            run.check_returncode()
            imp, first = (float(v) for v in run.stdout.split())
            out[f"import_integrate_s_{label}"] = imp
            out[f"first_integrations_s_{label}"] = first
    return out


def main(quick: bool = False) -> None:
    repeats = 2 if quick else 4
    floor = floor_per_call()
    fu = floor["per_call_us"]
    rows: list[dict] = []
    if hasattr(ig, "compile_region"):  # load the compiled callbacks first: the cold start is measured apart
        for region, spec in ig.REGIONS.items():
            ig.compile_region(spec.kernels, region)
    for label, case in CASES.items():
        t0 = time.process_time()
        with Counter() as c:
            ds = ektdae.solve(**case)
        rows.append(row(f"solve {label}", time.process_time() - t0, c, fu))
        sh, X = shooter_for(ds, case)
        for jac in (False, True):
            sec, c = measure(lambda sh=sh, X=X, jac=jac: sh.evaluate(X, jac=jac), repeats)
            rows.append(row(f"evaluate {label}, {'with Jacobian' if jac else 'residual only'}", sec, c, fu))
        if hasattr(ig, "integrate_segments"):  # the same segments through integrate_segments
            P = Params()
            tasks = [
                ig.SegmentTask(
                    sg.region,
                    ig.consistent_start(sg.region, sg.start, sg.pressure, P),
                    sg.y_a,
                    sg.y_b,
                    sg.pressure,
                    sg.region == ig.COLLISIONAL,
                )
                for sg in sh._segments(X)
            ]
            for sens in (False, True):
                for stacked in (False, True):

                    def run(tasks=tasks, sens=sens, stacked=stacked, P=P):
                        return ig.integrate_segments(tasks, P, sensitivities=sens, stacked=stacked)

                    sec, c = measure(run, repeats)
                    what = f"{'stacked' if stacked else 'one by one'}{', sensitivities' if sens else ''}"
                    rows.append(row(f"integrate_segments {label}, {what}", sec, c, fu))
    # one integration of the whole collisional width from the converged centreline state (PERFORMANCE.md)
    ds = ektdae.solve(**CASES["R=20 p=10 (no bed)"])
    X = np.asarray(ds.attrs["shooting_unknowns"], dtype=float)
    P = Params()
    lnP = float(X[2])
    Y0 = ig.consistent_start(ig.COLLISIONAL, np.array([X[0], 0.0, X[1], 0.0, 0.0]), lnP, P)
    for sens in (False, True):

        def whole(sens=sens):
            return ig.integrate_segment(
                ig.COLLISIONAL, Y0, 0.0, 20.0, lnP, P, sensitivities=sens, rtol=1e-10, atol=1e-13
            )

        sec, c = measure(whole, repeats)
        rows.append(row(f"one integration R=20 p=10 [0, R]{', 6 sensitivity columns' if sens else ''}", sec, c, fu))
    result = {
        "ektdae": ig.__file__,
        "python": platform.python_version(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "floor": floor,
        "cold_start": cold_start_seconds(),
        "rows": rows,
    }
    (HERE / "results.json").write_text(json.dumps(result, indent=1))
    lines = [
        "# Engine benchmark (`benchmarks/bench_engine.py`)",
        "",
        f"Run {result['date']}, Python {result['python']}; process times, best of {repeats}. Callback floor "
        f"(trivial six-state residual through scikit-sundae, same run): {fu:.2f} us per call. "
        f"Floor ratio = time / (callbacks x floor).",
        "",
        "| case | time (ms) | integrations | residual calls | Jacobian calls | event calls | us/callback "
        "| floor ratio |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['seconds'] * 1e3:.1f} | {r['integrations']} | {r['residual_calls']} | "
            f"{r['jacobian_calls']} | {r['event_calls']} | {r['us_per_callback']:.1f} | {r['floor_ratio']:.2f} |"
        )
    cs = result["cold_start"]
    lines += [
        "",
        f"Fresh process: `import ektdae.integrate` {cs['import_integrate_s_cached']:.2f} s; the first two "
        f"integrations (collisional, bed) {cs['first_integrations_s_cached']:.2f} s with numba's cache in place, "
        f"{cs['first_integrations_s_empty_cache']:.2f} s with an empty cache (compilation).",
        "",
    ]
    before = HERE / "RESULTS_before.md"
    if before.exists():
        lines += [
            "## Before (the same script on the tree before the compiled callbacks)",
            "",
            before.read_text().replace("# Engine", "### Engine", 1),
        ]
    (HERE / "RESULTS.md").write_text("\n".join(lines))
    print("\n".join(lines[:-1] if before.exists() else lines))


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
