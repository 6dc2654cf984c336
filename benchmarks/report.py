"""Merge the benchmark sections (results_engine.json, results_solve.json) into results.json and RESULTS.md.

    .venv/bin/python benchmarks/report.py

Run by `make bench` after every benchmarks/bench_*.py. A missing section is left out of the table.
"""

from __future__ import annotations

import json
import math

from common import HERE, out_dir

SECTIONS = ("startup", "solve", "engine")


def fmt(v: object, spec: str = ".2f") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return format(v, spec) if isinstance(v, int | float) else str(v)


def _mode(sec: dict) -> str:
    """How a section was run: in full, --quick, or --smoke (the suite's test that it runs; not a measurement)."""
    return " (--smoke: not a measurement)" if sec.get("smoke") else " (--quick)" if sec.get("quick") else ""


def solve_tables(sec: dict) -> list[str]:
    rows = sec["rows"]
    m = sec["machine"]
    lines = [
        "## Solves, warm starts, traces (`benchmarks/bench_solve.py`)",
        "",
        f"Run {m['date']}{_mode(sec)}: {m['nproc']} cores ({m['cpu']}), load average "
        f"{m['load_average_1_5_15']} at the end of the run (the machine is shared: compare process times), Python "
        f"{m['python']}. Callback floor (trivial six-state residual through scikit-sundae, same run): "
        f"{sec['floor']['per_call_us']:.2f} us per call. Floor ratio = process time / (IDA callbacks x floor). "
        "Integrations are IDA runs (a stacked run integrates several segments); callbacks are the residual, "
        "Jacobian and events calls of all of them; shooting F / J are the evaluations of the shooting residuals "
        "without / with the Jacobian (all Newton drivers, the scans' single shots are integrations only); "
        "attrs are the solve Dataset's own `jacobian_evaluations` / `residual_evaluations` (the final Newton).",
        "",
        "| case | wall (s) | process (s) | IDA runs | IDA callbacks | shooting F / J (attrs J / F) | floor ratio "
        "| today (issue 9) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if "callbacks" not in r:
            continue
        newton = f"{r['shooting_residual_evaluations']} / {r['shooting_jacobian_evaluations']}"
        if "attr_jacobian_evaluations" in r:
            newton += f" ({r['attr_jacobian_evaluations']} / {r['attr_residual_evaluations']})"
        name = r["case"]
        if "trace_points" in r:
            name += f" ({r['trace_points']} points, {r['process_s_per_point']:.2f} s/point)"
        if "rel_diff_vs_cold" in r:
            name += f" (vs cold: {r['rel_diff_vs_cold']:.1e}; cold {r['cold_same_case_process_s']:.2f} s)"
        lines.append(
            f"| {name} | {fmt(r['wall_s'])} | {fmt(r['process_s'])} | {r['integrations']} | {r['callbacks']} | "
            f"{newton} | {fmt(r['floor_ratio'])} | {r['today']} |"
        )
    for r in rows:
        if r["case"].startswith("solve_bvp"):
            lines += [
                "",
                f"### {r['case']}: scipy solve_bvp as a continuation (`benchmarks/collocation.py`)",
                "",
                f"At the wall pressures of `trace(R=12)`'s points, each from the previous point's mesh and solution, "
                f"node loops: {r.get('kernels', 'Python')}"
                + (
                    f" (compiled once in {r['compile_process_s']:.1f} s, not counted)"
                    if "compile_process_s" in r
                    else ""
                )
                + f", tol {r['tol']:g}: {r['points_converged']} of {r['points_asked']} points converged; "
                f"{fmt(r['process_s'])} s process ({fmt(r['wall_s'])} s wall), {r['process_s_per_point']:.3f} s per "
                f"point against ektdae's {r['ektdae_process_s_per_point']:.3f} s per trace point (time per point, "
                f"solve_bvp / ektdae: {r['speedup_per_point']:.2f}). Worst relative difference from the trace: "
                f"Q {r['worst_rel_Q']:.1e}, nu_bar {r['worst_rel_nu_bar']:.1e} (p is given); up to {r['max_nodes']} "
                "nodes.",
            ]
            if r["tol"] != 1e-6 or "numba" in r["case"]:
                continue
            lines += [
                "",
                "| point | p | bed | status | nodes | process (s) | Q rel. diff. | nu_bar rel. diff. |",
                "|---|---|---|---|---|---|---|---|",
            ]
            for q in r["per_point"]:
                lines.append(
                    f"| {q['point']} | {q['p']:.6g} | {int(q['has_bed'])} | {q['status']} | {q['nodes']} | "
                    f"{q['process_s']:.3f} | {q['Q_rel']:.1e} | {q['nu_bar_rel']:.1e} |"
                )
    fresh = [r for r in rows if "callbacks" not in r and not r["case"].startswith("solve_bvp") and "wall_s" in r]
    if fresh:
        lines += ["", "### Start-up (fresh processes, best of the repeats)", ""]
        lines += ["| what | wall (s) | process (s) | today |", "|---|---|---|---|"]
        for r in (r for r in rows if "ratio_process" in r):
            lines.append(
                f"| `from ektdae import solve` | {fmt(r['import_wall_s'])} | {fmt(r['import_process_s'])} | |\n"
                f"| then the first cold `solve(R=14, Q=150)` | {fmt(r['first_wall_s'])} | "
                f"{fmt(r['first_process_s'])} | {r['today']} |\n"
                f"| then a second one (ratio first / second: wall {r['ratio_wall']:.2f}, process "
                f"{r['ratio_process']:.2f}; target <= 1.5) | {fmt(r['second_wall_s'])} | "
                f"{fmt(r['second_process_s'])} | |"
            )
        for r in fresh:
            extra = f" (imports: {r['imported']})" if "imported" in r else ""
            lines.append(f"| `{r['case']}`{extra} | {fmt(r['wall_s'])} | {fmt(r['process_s'])} | {r['today']} |")
    return lines


def startup_table(sec: dict) -> list[str]:
    """issue 18's start-up figures (bench_startup.py) against their targets."""
    m, t = sec["machine"], sec["targets"]
    lines = [
        "## Start-up (`benchmarks/bench_startup.py`, fresh processes)",
        "",
        f"Run {m['date']}{_mode(sec)}: {m['nproc']} cores ({m['cpu']}), load average "
        f"{m['load_average_before']} before and {m['load_average_1_5_15']} after (wall time counts the other "
        f"processes of a shared machine), Python {m['python']}, best of {sec['repeats']}; the command is "
        f"`{' '.join(sec['command'])}`. Targets (issue 18): `ektdae solve --R 14 --Q 150` under {t['wall_s']:g} s "
        f"wall, the first solve of a process within {t['ratio']:g} times a later one."
        + (" This environment sets PYTHONDONTWRITEBYTECODE (no bytecode cache): the command is also timed with a "
           "bytecode cache of its own, as an installed package has." if sec.get("pythondontwritebytecode") else ""),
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
    lines += ["", "Before: " + "; ".join(f"{k}: {v}" for k, v in sec.get("today", {}).items()) + "."]
    return lines


def engine_table(sec: dict) -> list[str]:
    m = sec["machine"]
    lines = [
        "## Engine: one shooting evaluation (`benchmarks/bench_engine.py`)",
        "",
        f"Run {m['date']}{_mode(sec)}: {m['nproc']} cores ({m['cpu']}), load "
        f"{m['load_average_1_5_15']}; process times, best of {sec['repeats']}. Callback floor "
        f"{sec['floor']['per_call_us']:.2f} us per call (same run).",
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
        "with numba's cache in place"
        + (
            f", {cs['first_integrations_s_empty_cache']:.2f} s with an empty cache (compilation)."
            if "first_integrations_s_empty_cache" in cs
            else " (--smoke: not measured with an empty cache)."
        ),
    ]
    return lines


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
        "Written by benchmarks/report.py from results_startup.json, results_solve.json and results_engine.json (raw "
        "numbers in "
        "results.json). The \"today\" column quotes issue 9's table (before this session's engine and shooting "
        "work, same machine).",
        "",
    ]
    if "startup" in merged:
        lines += startup_table(merged["startup"]) + [""]
    if "solve" in merged:
        lines += solve_tables(merged["solve"]) + [""]
    if "engine" in merged:
        lines += engine_table(merged["engine"]) + [""]
    before = HERE / "RESULTS_before.md"  # committed, read only
    if before.exists():
        lines += [
            "## Engine before (bench_engine.py on the tree before the compiled callbacks, commit 0d09643)",
            "",
            before.read_text().replace("# Engine", "### Engine", 1),
        ]
    (here / "RESULTS.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
