"""Time one solve with and without a bed, cold and warm-started (not a test).

.venv/bin/python benchmarks/bench_solve.py
"""

from __future__ import annotations

import time

import ektdae


def run(label: str, **kw) -> ektdae.solve:
    t0 = time.perf_counter()
    ds = ektdae.solve(**kw)
    dt = time.perf_counter() - t0
    a = ds.attrs
    print(
        f"{label:32s} {dt:7.2f} s  integrations {a['integrations']:5d}  IDA residual calls {a['ida_residual_calls']:8d}"
        f"  Newton Jacobians {a['jacobian_evaluations']:3d}  residual evals {a['residual_evaluations']:3d}"
    )
    return ds


def main() -> None:
    cases = {
        "with a bed (R=14, Q=150 high)": dict(R=14, Q=150.0, branch="high"),
        "fully collisional (R=14, Q=150 low)": dict(R=14, Q=150.0, branch="low"),
    }
    for label, kw in cases.items():
        ds = run("cold: " + label, **kw)
        run("warm (Q*1.01): " + label, **{**kw, "Q": kw["Q"] * 1.01}, guess=ds)


if __name__ == "__main__":
    main()
