"""Start-up: what a command-line user waits for, in fresh processes, against issue 18's targets (not a test).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_startup.py [--quick | --smoke]

Targets (issue 18): `ektdae solve --R 14 --Q 150` in a fresh process under 1.5 s wall, and the first solve in
a process within 1.5 times a later one. Every command runs in a fresh process, `repeats` times, and the best
wall and process (user + system) times are kept; the load average is recorded before and after, since the
machine may be shared (wall time then counts the other processes too, process time much less).

Python writes no bytecode cache where PYTHONDONTWRITEBYTECODE is set (as on the development machine): every
module of ektdae (and the numba wrapper modules of the kernel cache) is then compiled from source in every
process. An installed package has its bytecode; so the command is also timed with a bytecode cache of its own
(PYTHONPYCACHEPREFIX in a temporary folder, filled by one untimed run), and both are printed.

The parts of the command's time come from one more fresh process, in the order the command meets them
(process time): the interpreter, the command line (ektdae.cli, the parser, Params), the libraries the solve
needs (numpy, scipy via scikit-sundae, each apart; the command imports no xarray or pandas), ektdae's modules,
the compiled callbacks (the extension modules built ahead of time, ektdae/engine/aot.py), the rest of the import of
ektdae.chute (the solve path), the solve, its summary.
The command is timed once more on numba's just-in-time path (``EKTDAE_AOT=0``: numba's start and its cache),
the way it ran before.

Writes benchmarks/results_startup.json (merged into results.json and RESULTS.md by report.py). --smoke: each
kind of measurement once, of a small solve (R = 5, p = 2), the numba and bytecode variants left out (that they run).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time

from common import ROOT, SMOKE, machine, write_section

#: issue 18's targets
TARGET_WALL_S = 1.5
TARGET_RATIO = 1.5
#: the command of the target, as a user types it (--smoke: a small solve), and the same solve in a process
SOLVE_ARGS = ["solve", "--R", "5", "--p", "2"] if SMOKE else ["solve", "--R", "14", "--Q", "150"]
SOLVE_CALL = "solve(5, p=2)" if SMOKE else "solve(14, Q=150)"
COMMAND = "ektdae " + " ".join(SOLVE_ARGS)
#: the figures before issue 18's start-up work (main at 6bb3a16, docs/performance.md "Start-up"), quoted
TODAY = {
    "ektdae solve --R 14 --Q 150": "2.3-2.7 s wall on a quiet machine (main 6bb3a16); 3.8 s when issue 18 was filed",
    "first / later solve": "1.2 (main 6bb3a16, quiet); 1.4-1.5 on a loaded machine",
}

#: the first and a later cold solve in one fresh process, after the solver's import (which loads the default
#: model's compiled callbacks and xarray's duck-array modules, ektdae/solver.py)
FIRST_SOLVE = """
import time
w0, p0 = time.perf_counter(), time.process_time()
from ektdae import solve
w1, p1 = time.perf_counter(), time.process_time()
SOLVE_CALL
w2, p2 = time.perf_counter(), time.process_time()
SOLVE_CALL
w3, p3 = time.perf_counter(), time.process_time()
print(w1 - w0, p1 - p0, w2 - w1, p2 - p1, w3 - w2, p3 - p2)
""".replace("SOLVE_CALL", SOLVE_CALL)

#: the parts of `ektdae solve --R 14 --Q 150` in the order the command meets them (process time per part); the
#: command imports no xarray (ektdae.chute builds a Record, docs/architecture.md), which the last line checks
PARTS = """
import sys, time
t = [time.process_time()]
import ektdae.cli.app as cli
from ektdae.cli.common import params_of_args
from ektdae.cli.summaries import solve_summary
a = cli.build_parser().parse_args(SOLVE_ARGS)
params = params_of_args(a)
t.append(time.process_time())
cli._hide_dask()  # as the command does (ektdae.cli.app.run)
import numpy
t.append(time.process_time())
import scipy.sparse
t.append(time.process_time())
import scipy.optimize
t.append(time.process_time())
import sksundae.ida
t.append(time.process_time())
import scipy.integrate
t.append(time.process_time())
import ektdae.engine.integrate
t.append(time.process_time())
from ektdae.engine.compiled import compile_region, load_callbacks
from ektdae.model.params import Params
load_callbacks(Params())
t.append(time.process_time())
from ektdae.chute.solve import solve_chute
t.append(time.process_time())
from ektdae.model.regions import REGIONS, region_kernels
aot = all(compile_region(region_kernels(r, Params()), r).ahead_of_time for r in REGIONS)
numba = "numba" in sys.modules
t.append(time.process_time())
rec = solve_chute(a.R, a.Q, a.p, params, "high")
t.append(time.process_time())
solve_summary(rec)
t.append(time.process_time())
xarray = "xarray" in sys.modules or "pandas" in sys.modules
print(int(aot), int(numba), int(xarray), t[0], *(b - a for a, b in zip(t, t[1:])))
""".replace("SOLVE_ARGS", repr(SOLVE_ARGS))
PART_NAMES = (
    "interpreter start",
    "command line: ektdae.cli, the parser, Params (which imports numpy)",
    "numpy (imported already by Params)",
    "scipy.sparse (scikit-sundae imports it)",
    "scipy.optimize (scikit-sundae imports scipy.optimize._numdiff)",
    "scikit-sundae",
    "scipy.integrate (simpson)",
    "ektdae's modules up to integrate",
    "the 8 compiled callbacks of the default model (collisional, bed)",
    "the rest of ektdae.chute (its modules)",
    "(which callbacks: a look-up)",
    f"the solve (chute.solve_chute, {COMMAND}: shooting, Record, check)",
    "the summary",
)


def _env(bytecode: bool | None, pycache: str) -> dict[str, str]:
    """The environment of a fresh process: as this one (None), or with / without a bytecode cache."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    if bytecode is True:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = pycache
    elif bytecode is False:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def fresh(name: str, argv: list[str], repeats: int, env: dict[str, str]) -> dict:
    """Best wall and process (children's user + system) time of a command in a fresh process."""
    walls, procs = [], []
    for _ in range(repeats):
        before = os.times()
        w0 = time.perf_counter()
        run = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, env=env)
        walls.append(time.perf_counter() - w0)
        after = os.times()
        procs.append((after.children_user - before.children_user) + (after.children_system - before.children_system))
        if run.returncode != 0:
            raise RuntimeError(f"{argv} failed: {run.stderr[-2000:]}")
    row = {"case": name, "argv": argv, "wall_s": min(walls), "process_s": min(procs), "walls_s": walls}
    print(f"{name:62s} wall {row['wall_s']:6.2f} s  process {row['process_s']:6.2f} s  (best of {repeats})", flush=True)
    return row


def import_ektdae(repeats: int, env: dict[str, str]) -> dict:
    """`import ektdae` in a fresh process (timed inside it), and whether it imported the heavy libraries."""
    heavy = ("matplotlib", "dask", "numba", "xarray", "scipy")
    code = (
        "import time, sys; w = time.perf_counter(); p = time.process_time(); import ektdae; "
        f"print(time.perf_counter() - w, time.process_time() - p, *(int(m in sys.modules) for m in {heavy!r}))"
    )
    runs = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env)
        out.check_returncode()
        runs.append(out.stdout.split())
    best = min(runs, key=lambda r: float(r[1]))
    row = {
        "case": "import ektdae",
        "wall_s": min(float(r[0]) for r in runs),
        "process_s": float(best[1]),
        "imported": dict(zip(heavy, map(int, best[2:]), strict=True)),
    }
    print(f"{'import ektdae (inside the process)':62s} wall {row['wall_s']:6.2f} s  process {row['process_s']:6.2f} s  "
          f"imports {row['imported']}", flush=True)  # fmt: skip
    return row


def first_solve(repeats: int, env: dict[str, str]) -> dict:
    """Import, first and second cold solve(R=14, Q=150) in a fresh process: the best of the repeats (by the
    first solve's process time) and the first/second ratio."""
    runs = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", FIRST_SOLVE], capture_output=True, text=True, cwd=ROOT, env=env)
        out.check_returncode()
        runs.append([float(v) for v in out.stdout.split()[-6:]])
    best = min(runs, key=lambda r: r[3])
    row = {
        "case": f"first vs second {SOLVE_CALL}, fresh process",
        "import_wall_s": best[0],
        "import_process_s": best[1],
        "first_wall_s": best[2],
        "first_process_s": best[3],
        "second_wall_s": best[4],
        "second_process_s": best[5],
        "ratio_process": best[3] / best[5],
        "ratio_wall": best[2] / best[4],
        "ratios_wall": [r[2] / r[4] for r in runs],
    }
    print(
        f"{'from ektdae import solve; ' + SOLVE_CALL + ' twice':62s} import {best[0]:.2f} s ({best[1]:.2f}); first "
        f"{best[2]:.2f} s ({best[3]:.2f}), second {best[4]:.2f} s ({best[5]:.2f}) wall (process)",
        flush=True,
    )
    return row


def parts(repeats: int, env: dict[str, str]) -> dict:
    """The command's process time per part (PART_NAMES), the best of the repeats by the total."""
    runs = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", PARTS], capture_output=True, text=True, cwd=ROOT, env=env)
        out.check_returncode()
        words = out.stdout.split()[-len(PART_NAMES) - 3 :]
        runs.append((bool(int(words[0])), bool(int(words[1])), bool(int(words[2])), [float(v) for v in words[3:]]))
    aot, numba, xarray, best = min(runs, key=lambda r: sum(r[3]))
    how = "built ahead of time, numba not imported" if aot and not numba else f"ahead of time {aot}, numba {numba}"
    for name, sec in zip(PART_NAMES, best, strict=True):
        print(f"  {name:86s} {sec:6.2f} s", flush=True)
    print(f"  (the callbacks: {how}; xarray or pandas imported: {xarray})", flush=True)
    return {
        "case": "parts of the command (process time)",
        "parts_s": dict(zip(PART_NAMES, best, strict=True)),
        "callbacks_ahead_of_time": aot,
        "numba_imported": numba,
        "xarray_imported": xarray,
    }


def verdict(what: str, value: float, unit: str, target: float, strict: bool) -> str:
    """'wall 1.93 s (target < 1.5 s): NOT met' and the like; strict: the value must be below the target."""
    met = value < target if strict else value <= target
    sign = "<" if strict else "<="
    return f"{what} {value:.2f}{unit} (target {sign} {target:g}{unit}): {'met' if met else 'NOT met'}"


def variants(command: list[str], repeats: int, here: dict[str, str]) -> list[dict]:
    """The command on numba's just-in-time path, and the libraries it needs imported alone (and with xarray)."""
    jit = {**here, "EKTDAE_AOT": "0"}
    subprocess.run([*command, *SOLVE_ARGS], capture_output=True, cwd=ROOT, env=jit)  # numba's cache filled
    rows = [fresh(f"{COMMAND}, numba's JIT callbacks (EKTDAE_AOT=0)", [*command, *SOLVE_ARGS], repeats, jit)]
    libs = "import numpy, scipy.optimize, scipy.integrate, sksundae.ida"
    rows.append(fresh("the libraries the command needs, imported alone", [sys.executable, "-c", libs], repeats, here))
    rows.append(fresh("the same and xarray (what `ektdae.solve` needs)", [sys.executable, "-c", libs + ", xarray"],
                      repeats, here))  # fmt: skip
    return rows


def main(quick: bool = False, smoke: bool = False) -> None:
    repeats = 1 if quick or smoke else 3
    load_before = machine()["load_average_1_5_15"]
    print(f"start-up (fresh processes), {os.cpu_count()} cores, load average {load_before} before", flush=True)
    beside = os.path.join(os.path.dirname(sys.executable), "ektdae")  # the console script of this venv
    script = [beside] if os.path.exists(beside) else ([shutil.which("ektdae")] if shutil.which("ektdae") else [])
    command = script or [sys.executable, "-m", "ektdae"]
    no_bytecode_here = bool(os.environ.get("PYTHONDONTWRITEBYTECODE"))
    rows: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="ektdae-pycache-") as pycache, tempfile.TemporaryDirectory() as tmp:
        here = _env(None, pycache)
        cached = _env(True, pycache)
        if not smoke:
            subprocess.run([*command, *SOLVE_ARGS], capture_output=True, cwd=ROOT, env=cached)  # fills the cache
        rows.append(fresh("python -c pass (the interpreter)", [sys.executable, "-c", "pass"], repeats, here))
        rows.append(import_ektdae(repeats, here))
        rows.append(fresh("ektdae --help", [*command, "--help"], repeats, here))
        head = fresh(COMMAND, [*command, *SOLVE_ARGS], repeats, here)
        head["bytecode_cache"] = not no_bytecode_here
        rows.append(head)
        if smoke:  # the variants below time the same command in other environments
            no_bytecode_here = False
        elif no_bytecode_here:
            with_cache = fresh(f"{COMMAND}, with a bytecode cache", [*command, *SOLVE_ARGS],
                               repeats, cached)  # fmt: skip
            with_cache["bytecode_cache"] = True
            rows.append(with_cache)
        out = os.path.join(tmp, "solve.nc")
        rows.append(fresh(f"{COMMAND} -o FILE (netCDF written)", [*command, *SOLVE_ARGS, "-o", out], repeats, here))
        if not smoke:
            rows += variants(command, repeats, here)
        rows.append(parts(repeats, here))
        ratio = first_solve(repeats, here)
        rows.append(ratio)
    load_after = machine()["load_average_1_5_15"]
    print(f"issue 18's targets (load average {load_before} before, {load_after} after; command: {' '.join(command)}):")
    for r in rows:
        if r["case"].startswith(COMMAND) and "-o" not in r["case"] and "AOT" not in r["case"]:
            cache = "with a bytecode cache" if r["bytecode_cache"] else "no bytecode cache (PYTHONDONTWRITEBYTECODE)"
            met = verdict("wall", r["wall_s"], " s", TARGET_WALL_S, strict=True)
            print(f"  {COMMAND}, fresh process, {cache}: {met} (process {r['process_s']:.2f} s)")
    met = verdict("wall ratio", ratio["ratio_wall"], "", TARGET_RATIO, strict=False)
    print(f"  first / later {SOLVE_CALL} in one process: {met} (process {ratio['ratio_process']:.2f})")
    result = {
        "script": "benchmarks/bench_startup.py",
        "quick": quick,
        "smoke": smoke,
        "repeats": repeats,
        "machine": {**machine(), "load_average_before": load_before},
        "command": command,
        "pythondontwritebytecode": no_bytecode_here,
        "targets": {"wall_s": TARGET_WALL_S, "ratio": TARGET_RATIO},
        "today": TODAY,
        "rows": rows,
    }
    print(f"wrote {write_section('startup', result)}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv, smoke=SMOKE)
