"""Benchmark and record of ektdae.absolute_instability and ektdae.spatial_growth (issue 27).

    python benchmarks/bench_absolute.py [--smoke]

For both steady solutions at R = 14, Q = 150 (the paper's defaults): one absolute_instability call (the whole
search: temporal scan, saddles, pinching, contour check, edges), its wall and process (CPU) times per step and
what it found (regime, k0, sigma0, the edge speeds, the mode branch); one spatial_growth call. The load before
and after. Writes benchmarks/results_absolute.json; prints what it measured. --smoke: the same calls on a small
chute (R = 5, p = 2, n = 16, three wavenumbers, two frequencies), once (that they run, for the suite).
"""

from __future__ import annotations

import json
import time

from common import SMOKE, machine, out_dir

import ektdae


def _c(z) -> list[float]:
    z = complex(z)
    return [z.real, z.imag]


#: --smoke: the small case and the calls' reduced arguments
SMOKE_SOLVE = dict(R=5.0, p=2.0)
SMOKE_ARGS = dict(n=16, k=[0.0, 0.05, 0.3])


def one(branch: str, smoke: bool = False) -> dict:
    ds = ektdae.solve(**SMOKE_SOLVE) if smoke else ektdae.solve(14.0, Q=150.0, branch=branch)
    more = SMOKE_ARGS if smoke else {}
    t0, c0 = time.perf_counter(), time.process_time()
    a = ektdae.absolute_instability(ds, **more)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    t0 = time.perf_counter()
    sp = ektdae.spatial_growth(ds, **more, **({"omega": [0.1, 0.2]} if smoke else {}))
    spatial_s = time.perf_counter() - t0
    return {
        "p": float(ds["p"]), "h2": float(ds["h2"]),
        "regime": str(a["regime"].values), "k0": _c(a["k0"].values), "sigma0": _c(a["sigma0"].values),
        "absolute_growth_rate": float(a["absolute_growth_rate"]), "max_growth_rate": float(a["max_growth_rate"]),
        "k_max_growth": float(a["k_max_growth"]), "mode_parity": str(a["mode_parity"].values),
        "mode_origin": str(a["mode_origin"].values), "d2sigma_dk2": _c(a["d2sigma_dk2"].values),
        "pinch_k_end": [_c(z) for z in a["pinch_k_end"].values], "pinch_sigma_end": _c(a["pinch_sigma_end"].values),
        "contour_growth_rate": float(a["contour_growth_rate"]), "contour_holds": int(a["contour_holds"]),
        "resolution_difference": float(a["resolution_difference"]), "converged": int(a["converged"]),
        "edge_speed_trailing": float(a["edge_speed_trailing"]), "edge_speed_leading": float(a["edge_speed_leading"]),
        "edges_complete": int(a["edges_complete"]), "edge_failures": a.attrs["edge_failures"],
        "saddles": [{"k0": _c(k), "sigma0": _c(s), "parity": str(p), "origin": str(o), "pinches": int(q)}
                    for k, s, p, o, q in zip(a["saddle_k0"].values, a["saddle_sigma0"].values,
                                             a["saddle_parity"].values, a["saddle_origin"].values,
                                             a["saddle_pinches"].values, strict=True)],
        "wall_s": round(wall, 2), "process_s": round(cpu, 2), "phases_s": a.attrs["phases_s"],
        "spatial": [{"parity": str(sp["branch_parity"][i].values), "downstream": int(sp["downstream"][i]),
                     "peak_k": float(sp["peak_k"][i]), "most_amplified_omega": float(sp["most_amplified_omega"][i]),
                     "most_amplified_growth": float(sp["most_amplified_growth"][i])}
                    for i in range(sp.sizes["branch_index"])],
        "spatial_wall_s": round(spatial_s, 2),
    }  # fmt: skip


def main(smoke: bool = False) -> None:
    out = {"machine_before": machine(), "smoke": smoke}
    for branch in ("p given",) if smoke else ("low", "high"):
        out[branch] = one(branch, smoke)
        print(branch, json.dumps(out[branch], indent=1))
    out["machine_after"] = machine()
    (out_dir() / "results_absolute.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main(smoke=SMOKE)
