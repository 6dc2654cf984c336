"""Print the measurements of docs/stability.md on the closure variants at the offset's limit and on the layer's end
(base.LAYER_REACH): the mass mode and the kinematic wave at the limit for each closure variant and composition at
R = 14, Q = 150 (high branch, n = 32; at Q = 60 where Q = 150 has no bed), and, at 1.1 times the limit's offset,
kt's and the section 5.1 flow's (R = 20, Q = 105, its material) long waves against the state's own dQ/dM without
the layer's end and with it (not a test; four minutes).

    .venv/bin/python docs/tools/limit_variants.py
"""

from __future__ import annotations

import importlib
import math

import numpy as np
from limit_layer import dq_dm  # docs/tools (the script's folder)

import ektdae
from ektdae.paper.runs import MAT_51

base_mod = importlib.import_module("ektdae.stability.base")
R, Q, K = 14.0, 150.0, 1e-6
VARIANTS = ("kt", "torquato", "johnson-jackson", "kt+torquato", "kt+johnson-jackson", "torquato+johnson-jackson",
            "kt+torquato+johnson-jackson")
#: The flow rates tried in turn for a bed at the limit (Johnson-Jackson's wall: none at Q = 150).
FLOW_RATES = (Q, 60.0)


def long_waves(ds, n: int) -> str:
    """The largest growth rate at k = 0 (the mass mode's 0 is right) and the kinematic wave against dQ/dM."""
    c = dq_dm(ds)
    st = ektdae.stability(ds, k=[0.0, K], n=n, parity="symmetric", modes=3, functions=0, check=False)
    i = int(np.nanargmin(np.abs(st.phase_speed.sel(k=K).values - c)))
    return (f"largest growth rate at k = 0 {float(st.growth_rate.sel(k=0.0).max()):+.2g}, kinematic wave "
            f"{float(st.phase_speed.sel(k=K)[i]) / c - 1.0:+.1e} off dQ/dM")  # fmt: skip


def main() -> None:
    for model in VARIANTS:
        for flow_rate in FLOW_RATES:
            prm = ektdae.Params(eps_i=0.0, model=model)
            lim = ektdae.solve(R, Q=flow_rate, branch="high", params=prm)
            if not int(lim.has_bed):
                print(f"{model}, Q = {flow_rate:g}: no bed at the limit")
                continue
            st = ektdae.stability(lim, k=[0.0, K], parity="symmetric", modes=3, functions=0, check=True)
            c = dq_dm(lim)
            i = int(np.nanargmin(np.abs(st.phase_speed.sel(k=K).values - c)))
            known = int(st.limit_known.sel(k=0.0)[0]), int(st.limit_known.sel(k=K)[i])
            print(f"{model}, Q = {flow_rate:g}, at the limit: mass mode {float(st.growth_rate.sel(k=0.0)[0]):+.2g} "
                  f"(known {known[0]}), kinematic wave {float(st.phase_speed.sel(k=K)[i]) / c - 1:+.1e} off dQ/dM "
                  f"(known {known[1]}), verdicts {st.verdict.values}")  # fmt: skip
            break
    cases = (("kt", R, Q, {"model": "kt"}), ("the section 5.1 material", 20.0, 105.0, MAT_51))
    for label, r, q, material in cases:
        lim = ektdae.solve(r, Q=q, branch="high", params=ektdae.Params(eps_i=0.0, **material))
        prm = ektdae.Params(eps_i=1.1 * float(lim.interface_offset), **material)
        fixed = ektdae.solve(r, p=float(lim.p), params=prm, guess=lim)
        for reach in (math.inf, base_mod.LAYER_REACH):
            kept, base_mod.LAYER_REACH = base_mod.LAYER_REACH, reach
            try:
                for n in (32, 48, 64):
                    print(f"{label}, R = {r:g}, Q = {q:g}, 1.1 x the limit's offset, LAYER_REACH = {reach:g}, "
                          f"n = {n}: {long_waves(fixed, n)}")
            finally:
                base_mod.LAYER_REACH = kept


if __name__ == "__main__":
    main()
