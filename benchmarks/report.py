"""Merge the benchmarks' results (results_<name>.json) into results.json and RESULTS.md.

    .venv/bin/python benchmarks/report.py

Run by `make bench` after every benchmarks/bench_*.py. RESULTS.md opens with one table of what a user waits for
(docs/performance.md points to it), each row naming the run it comes from, and the runs' machines; the details
of each benchmark follow. A missing results file is left out.
"""

from __future__ import annotations

import json
import math

from common import out_dir

#: the results files report.py reads, in the order of RESULTS.md (their bench_*.py script writes each)
SECTIONS = ("startup", "solve", "engine", "stability", "stability_family", "absolute", "absolute_family", "limit")


def fmt(v: object, spec: str = ".2f") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return format(v, spec) if isinstance(v, int | float) else str(v)


def machine_of(sec: dict) -> dict:
    """The machine a section ran on (bench_absolute.py records it before and after: the first)."""
    return sec.get("machine") or sec.get("machine_before") or {}


def run_row(name: str, sec: dict) -> str:
    """One row of the table of runs: file, script, date (no time of day), machine, Python, how it was run."""
    m = machine_of(sec)
    mode = {True: "--quick", False: "full"}.get(sec.get("quick"), "not recorded")
    mode = "--smoke: not a measurement" if sec.get("smoke") else mode
    script = sec.get("script", f"benchmarks/bench_{name}.py")
    date = str(m.get("date", "")).split(" ")[0]
    return f"| `results_{name}.json` | `{script}` | {date} | {m.get('nproc', '')} cores, {m.get('cpu', '')} | " \
        f"{m.get('python', '')} | {mode} |"  # fmt: skip


def _row(what: str, wall: float | None, process: float | None, work: str, run: str) -> str:
    return f"| {what} | {fmt(wall)} | {fmt(process)} | {work} | {run} |"


#: bench_startup.py's cases in the summary -> what they are
STARTUP_CASES = {
    "ektdae solve --R 14 --Q 150": "`ektdae solve --R 14 --Q 150`, a fresh process",
    "ektdae solve --R 14 --Q 150 -o FILE (netCDF written)": "the same with `-o FILE` (the Dataset made and written)",
    "ektdae solve --R 14 --Q 150, numba's JIT callbacks (EKTDAE_AOT=0)": "the same on numba's JIT path "
    "(`EKTDAE_AOT=0`)",
    "ektdae --help": "`ektdae --help`",
}


def _startup_summary(sec: dict) -> list[str]:
    out = []
    for r in sec["rows"]:
        if r["case"] in STARTUP_CASES:
            out.append(_row(STARTUP_CASES[r["case"]], r["wall_s"], r["process_s"], "", "startup"))
        elif "ratio_process" in r:
            out.append(_row("`from ektdae import solve`, a fresh process", r["import_wall_s"], r["import_process_s"],
                            "", "startup"))  # fmt: skip
            out.append(_row("then its first and a later `solve(14, Q=150)`", r["first_wall_s"], r["first_process_s"],
                            f"later one {fmt(r['second_process_s'])} s", "startup"))  # fmt: skip
    return out


def _solve_summary(sec: dict) -> list[str]:
    names = {
        "cold p": "a cold `solve(R=20, p=10)`",
        "warm p": "a warm `solve(R=20, p=10.5, guess=<p=10>)`",
        "cold Q high (bed)": "a cold `solve(R=14, Q=150)` (high, with a bed)",
        "cold Q low": 'a cold `solve(R=14, Q=150, branch="low")`',
        "warm Q high (bed)": "a warm `solve(R=14, Q=151.5, guess=<Q=150>)` (high)",
        "trace R=12": "`trace(R=12)`",
        "trace R=20": "`trace(R=20)`",
    }
    out = []
    for r in sec["rows"]:
        if r["case"] in names:
            work = f"{r['integrations']} IDA runs, {r['callbacks']} callbacks"
            if "trace_points" in r:
                work += f"; {r['trace_points']} points, {r['process_s_per_point']:.3f} s/point"
            out.append(_row(names[r["case"]], r["wall_s"], r["process_s"], work, "solve"))
        elif r["case"] == "solve_bvp trace R=12, numba kernels, tol 1e-05":
            work = f"{r['process_s_per_point']:.3f} s/point ({r['speedup_per_point']:.2f} x the trace's)"
            out.append(_row("scipy's `solve_bvp` along the same family, compiled node loops, tol 1e-5", r["wall_s"],
                            r["process_s"], work, "solve"))  # fmt: skip
    return out


def _engine_summary(sec: dict) -> list[str]:
    out = [_row("the callback floor (a trivial residual through scikit-sundae)", None, None,
                f"{sec['floor']['per_call_us']:.2f} us per callback", "engine")]  # fmt: skip
    for r in sec["rows"]:
        if r["case"].startswith("evaluate R=14 Q=150") and "with Jacobian" in r["case"]:
            calls = r["residual_calls"] + r["jacobian_calls"] + r["event_calls"]
            out.append(_row("one shooting evaluation with its Jacobian (R=14, Q=150, bed)", None, r["seconds"],
                            f"{calls} callbacks, floor ratio {r['floor_ratio']:.2f}", "engine"))  # fmt: skip
    return out


def _stability_summary(sec: dict) -> list[str]:
    out = []
    for key, what in (("full_spectrum_high_bed", "R=14, Q=150 high (bed)"), ("full_spectrum_low_no_bed", "low")):
        if key in sec:
            s = sec[key]
            out.append(_row(f"one full spectrum, both parities, one k: {what}", s["target_s"], s["target_process_s"],
                            f"{s['pieces']} pieces, degrees {s['degrees']}", "stability"))  # fmt: skip
    if "family" in sec:
        f = sec["family"]
        out.append(_row(f"leading modes of {f['points']} points of `trace(R=12)` at {f['wavenumbers']} k, "
                        f"{f['jobs']} jobs", f["wall_s"], f["process_s"], f"{f['per_point_s']:.3f} s/point wall",
                        "stability"))  # fmt: skip
    return out


def _stability_family_summary(sec: dict) -> list[str]:
    runs = [sec[key] for key in ("family_R12_one_job", "family_R12") if key in sec]  # (one job: where measured)
    return [_row(f"the stability map: {f['points']} points of `trace(R=12)` at {f['wavenumbers']} k, {f['jobs']} "
                 f"job{'s' if f['jobs'] > 1 else ''}", f["wall_s"], f["process_s_with_workers"],
                 f"{f['jobs_ok']} of {f['jobs_total']} chunks", "stability_family") for f in runs]  # fmt: skip


def _absolute_summary(sec: dict) -> list[str]:
    return [
        _row(f"`absolute_instability` of the {b} solution at R=14, Q=150", sec[b]["wall_s"], sec[b]["process_s"],
             f"regime {sec[b]['regime']}", "absolute")  # fmt: skip
        for b in ("low", "high")
        if b in sec
    ]


def _absolute_family_summary(sec: dict) -> list[str]:
    return [
        _row(f"`absolute_instability` of {sec['family']}, {w} worker{'s' if w > 1 else ''}",
             sec[f"workers_{w}"]["wall_s"], sec[f"workers_{w}"]["process_s"],
             f"{sec['points_per_job']} points per job, same results: {sec['same_results']}",
             "absolute_family")  # fmt: skip
        for w in (1, 2)
        if f"workers_{w}" in sec
    ]


def _limit_summary(sec: dict) -> list[str]:
    out = []
    for label, row in sec.get("solves", {}).items():
        for name in ("default", "limit"):
            work = f"{row[name]['ida_residual_calls']} IDA residual calls"
            out.append(_row(f"a solve {label}, eps_i {name}", None, row[name]["cpu_s"], work, "limit"))
    return out


SUMMARIES = {
    "startup": _startup_summary,
    "solve": _solve_summary,
    "engine": _engine_summary,
    "stability": _stability_summary,
    "stability_family": _stability_family_summary,
    "absolute": _absolute_summary,
    "absolute_family": _absolute_family_summary,
    "limit": _limit_summary,
}


#: the markers around the table and its runs in RESULTS.md
SUMMARY_START, SUMMARY_END = "<!-- the table -->", "<!-- end of the table -->"


def summary(merged: dict) -> list[str]:
    """The one table of RESULTS.md, then the runs it comes from."""
    lines = [
        SUMMARY_START,  # docs/performance.md includes what lies between the two markers
        "| what | wall (s) | process (s) | work | run |",
        "|---|---|---|---|---|",
    ]
    for name, sec in merged.items():
        if not sec.get("smoke"):  # a smoke run's cases are not those the rows name, and measure nothing
            lines += SUMMARIES[name](sec)
    lines += [
        "",
        "Each row's run is one results file, written by one script on one machine; rows of different runs (another "
        "date or machine) are not comparable to better than their machines are. Process time is user + system CPU "
        "of the process (with its workers where it has any); on a shared machine it is the figure to compare.",
        "",
        "| run | script | date | machine | Python | how |",
        "|---|---|---|---|---|---|",
    ]
    lines += [run_row(name, sec) for name, sec in merged.items()]
    return lines + [SUMMARY_END]


def startup_table(sec: dict) -> list[str]:
    """bench_startup.py: every command in fresh processes, and the parts of `ektdae solve`'s time."""
    t = sec["targets"]
    lines = [
        "## Start-up (`benchmarks/bench_startup.py`, fresh processes)",
        "",
        f"Best of {sec['repeats']}. Targets: `ektdae solve --R 14 --Q 150` under {t['wall_s']:g} s wall, the first "
        f"solve of a process within {t['ratio']:g} times a later one."
        + (" PYTHONDONTWRITEBYTECODE was set (no bytecode cache): the command is also timed with a bytecode cache "
           "of its own, as an installed package has." if sec.get("pythondontwritebytecode") else ""),
        "",
        "| what | wall (s) | process (s) | target |",
        "|---|---|---|---|",
    ]  # fmt: skip
    for r in sec["rows"]:
        if "parts_s" in r:
            continue
        if "ratio_wall" in r:
            met = "met" if r["ratio_wall"] <= t["ratio"] else "**not met**"
            lines += [
                f"| `from ektdae import solve` | {fmt(r['import_wall_s'])} | {fmt(r['import_process_s'])} | |",
                f"| then the first `solve(14, Q=150)` | {fmt(r['first_wall_s'])} | {fmt(r['first_process_s'])} | |",
                f"| then a second one: first / second {r['ratio_wall']:.2f} wall, {r['ratio_process']:.2f} process "
                f"| {fmt(r['second_wall_s'])} | {fmt(r['second_process_s'])} | <= {t['ratio']:g}: {met} |",
            ]
            continue
        target = ""
        if r["case"].startswith("ektdae solve --R 14 --Q 150") and "-o" not in r["case"]:
            target = f"< {t['wall_s']:g} s: " + ("met" if r["wall_s"] < t["wall_s"] else "**not met**")
        extra = f" (imports: {r['imported']})" if "imported" in r else ""
        lines.append(f"| `{r['case']}`{extra} | {fmt(r['wall_s'])} | {fmt(r['process_s'])} | {target} |")
    for r in sec["rows"]:
        if "parts_s" in r:
            lines += ["", "The parts of `ektdae solve --R 14 --Q 150` (process time, one fresh process):", ""]
            lines += ["| part | process (s) |", "|---|---|"]
            lines += [f"| {name} | {sec_:.2f} |" for name, sec_ in r["parts_s"].items()]
    return lines


def solve_tables(sec: dict) -> list[str]:
    """bench_solve.py: solves, warm starts and traces in one process, and the collocation along a family."""
    lines = [
        "## Solves, warm starts, traces (`benchmarks/bench_solve.py`)",
        "",
        f"Each case once in one process after the compiled callbacks are loaded. Callback floor (a trivial "
        f"six-state residual through scikit-sundae, same run): {sec['floor']['per_call_us']:.2f} us per call; "
        "floor ratio = process time / (IDA callbacks x floor). IDA runs count stacked runs once; callbacks are the "
        "residual, Jacobian and events calls; shooting F / J are the evaluations of the shooting residuals without "
        "/ with the Jacobian (all Newton drivers; single shots are integrations only).",
        "",
        "| case | wall (s) | process (s) | IDA runs | IDA callbacks | shooting F / J | floor ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in sec["rows"]:
        if "callbacks" not in r:
            continue
        name = r["case"]
        if "trace_points" in r:
            name += f" ({r['trace_points']} points, {r['process_s_per_point']:.3f} s/point)"
        if "rel_diff_vs_cold" in r:
            name += f" (vs cold: {r['rel_diff_vs_cold']:.1e}; cold {r['cold_same_case_process_s']:.2f} s)"
        lines.append(
            f"| {name} | {fmt(r['wall_s'])} | {fmt(r['process_s'])} | {r['integrations']} | {r['callbacks']} | "
            f"{r['shooting_residual_evaluations']} / {r['shooting_jacobian_evaluations']} | {fmt(r['floor_ratio'])} |"
        )
    bvp = [r for r in sec["rows"] if r["case"].startswith("solve_bvp")]
    if bvp:
        lines += [
            "",
            "scipy's `solve_bvp` as a continuation (`benchmarks/collocation.py`) at the wall pressures of "
            "`trace(R=12)`'s points, each from the previous point's mesh and solution:",
            "",
            "| node loops, tol | points converged | process (s) | s/point | / ektdae's s/point | worst rel. diff. Q, "
            "nu_bar | nodes |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in bvp:
            loops = "compiled" if "numba" in r["case"] else "Python"
            lines.append(
                f"| {loops}, {r['tol']:g} | {r['points_converged']} / {r['points_asked']} | {fmt(r['process_s'])} | "
                f"{r['process_s_per_point']:.3f} | {r['speedup_per_point']:.2f} | {r['worst_rel_Q']:.1e}, "
                f"{r['worst_rel_nu_bar']:.1e} | {r['max_nodes']} |"
            )
    return lines


def engine_table(sec: dict) -> list[str]:
    """bench_engine.py: solves, shooting evaluations and integrations at the converged unknowns."""
    lines = [
        "## Engine: one shooting evaluation (`benchmarks/bench_engine.py`)",
        "",
        f"Process times, best of {sec['repeats']}. Callback floor {sec['floor']['per_call_us']:.2f} us per call "
        "(same run).",
        "",
        "| case | time (ms) | integrations | residual calls | Jacobian calls | event calls | us/callback "
        "| floor ratio |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in sec["rows"]:
        lines.append(
            f"| {r['case']} | {r['seconds'] * 1e3:.1f} | {r['integrations']} | {r['residual_calls']} | "
            f"{r['jacobian_calls']} | {r['event_calls']} | {r['us_per_callback']:.1f} | {r['floor_ratio']:.2f} |"
        )
    cs = sec["cold_start"]
    lines += [
        "",
        f"Fresh process: `import ektdae.engine.integrate` {cs['import_integrate_s_cached']:.2f} s; "
        f"the first two integrations (collisional, bed) {cs['first_integrations_s_cached']:.2f} s "
        "with the kernel cache in place"
        + (
            f", {cs['first_integrations_s_empty_cache']:.2f} s with an empty cache (compilation)."
            if "first_integrations_s_empty_cache" in cs
            else "."
        ),
    ]
    return lines


def absolute_table(sec: dict) -> list[str]:
    """bench_absolute.py: where one absolute_instability call spends its time."""
    lines = ["## Absolute instability (`benchmarks/bench_absolute.py`)", "", "| solution | regime | wall (s) | "
             "process (s) | phases (wall s) | `spatial_growth` wall (s) |", "|---|---|---|---|---|---|"]  # fmt: skip
    for b in ("low", "high"):
        if b in sec:
            r = sec[b]
            lines.append(f"| {b} (p = {r['p']:.4g}) | {r['regime']} | {fmt(r['wall_s'])} | {fmt(r['process_s'])} | "
                         f"{r['phases_s']} | {fmt(r['spatial_wall_s'])} |")  # fmt: skip
    return lines


DETAILS = {"startup": startup_table, "solve": solve_tables, "engine": engine_table, "absolute": absolute_table}


def main() -> None:
    here = out_dir()  # benchmarks/, or EKTDAE_BENCH_OUT (a smoke run's folder)
    merged: dict = {}
    for name in SECTIONS:
        path = here / f"results_{name}.json"
        if path.exists():
            merged[name] = json.loads(path.read_text())
    (here / "results.json").write_text(json.dumps(merged, indent=1))
    lines = [
        "# Benchmarks (`make bench`)",
        "",
        "Written by `benchmarks/report.py` from the `results_<name>.json` files of the `benchmarks/bench_*.py` "
        "scripts (all of them merged in `results.json`). docs/performance.md explains the table.",
        "",
        *summary(merged),
        "",
    ]
    for name, sec in merged.items():
        if name in DETAILS:
            lines += DETAILS[name](sec) + [""]
    (here / "RESULTS.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
