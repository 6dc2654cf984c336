"""Print the measurements of docs/stability.md, "The offset's limit is refused": the layer next to the limit
surface at R = 14, Q = 150 (high branch) and what the operator makes of it at fixed offsets approaching the
limit's and at the limit itself (not a test; bypasses the refusal; about five minutes).

    .venv/bin/python docs/tools/limit_layer.py
"""

from __future__ import annotations

import importlib

import numpy as np

import ektdae
from ektdae.engine.compiled import compile_region
from ektdae.engine.integrate import COLLISIONAL
from ektdae.model.regions import region_kernels

steady_mod = importlib.import_module("ektdae.stability.steady")
base_mod = importlib.import_module("ektdae.stability.base")
operator = importlib.import_module("ektdae.stability.operator")
R, Q, K = 14.0, 150.0, 1e-6


def singular_ratio_from_surface(steady, distances: np.ndarray) -> np.ndarray:
    """The singular ratio of (3.11) at the given distances above the bed surface."""
    Y = base_mod.states_at(steady.system(), steady.X, COLLISIONAL, steady.h2 + distances)
    k = region_kernels(COLLISIONAL, steady.params)
    args = np.array([0.0, *steady.params.kernel_args])
    rows = compile_region(k, COLLISIONAL).extras_rows(np.ascontiguousarray(Y), args)
    return rows[:, k.EXTRAS.index("singular_ratio")]


def leading_eigenvalue(steady, n: int) -> float:
    """The largest growth rate at k = 0 (symmetric), every piece at degree n."""
    d = operator.discretise(base_mod.base_state(steady, n, adapt=False), 0.0, "symmetric")
    return float(np.max(np.linalg.eigvals(operator.reduce(d).M).real))


def kinematic_error(ds, n: int) -> float:
    """The mass mode's phase speed at k = 1e-6 against dQ/dM of two solves at p (1 +- 1e-4), relative."""
    p, prm = float(ds.p), ektdae.Params(eps_i=float(ds.attrs["param_eps_i"]))
    a, b = (ektdae.solve(R, p=p * (1 + s), params=prm, guess=ds) for s in (1e-4, -1e-4))
    c = (float(a.Q) - float(b.Q)) / (float(b.s[-1]) - float(a.s[-1]))
    st = ektdae.stability(ds, k=[K], n=n, parity="symmetric", modes=4, functions=0, check=False)
    speed = st.phase_speed.sel(k=K).values[int(np.argmin(np.abs(st.frequency.sel(k=K).values + K * c)))]
    return float(speed / c - 1.0)


def main() -> None:
    steady_mod.refuse_the_limit = lambda *args, **kwargs: None  # the point of this script
    limit = ektdae.solve(R, Q=Q, params=ektdae.Params(eps_i=0.0), branch="high")
    steady = steady_mod.steady_of(limit)
    print(f"limit offset {float(limit.interface_offset):.3g}, h2 = {steady.h2:.4f}")
    sr0, sr1 = singular_ratio_from_surface(steady, np.array([1e-12, 1e-7]))
    print(f"h2 - y0 = {sr0**2 * 1e-7 / (sr1**2 - sr0**2):.2g} (sr^2 linear in y between the surface and 1e-7 above it)")
    distances = np.array([1e-12, 1e-6, 1e-4, 1e-2])
    for dist, sr in zip(distances, singular_ratio_from_surface(steady, distances), strict=True):
        print(f"singular ratio {sr:.4f} at {dist:g} above the surface")
    for eps_i, degrees in ((5e-7, (32, 48)), (4.1e-7, (64, 96, 128, 160))):
        fixed = steady_mod.steady_of(ektdae.solve(R, Q=Q, params=ektdae.Params(eps_i=eps_i), branch="high"))
        print(f"eps_i = {eps_i:g}: largest growth rate at k = 0",
              ", ".join(f"{leading_eigenvalue(fixed, n):.4g} (n = {n})" for n in degrees))
    print("limit: largest growth rate at k = 0", ", ".join(f"{leading_eigenvalue(steady, n):.4g} (n = {n})"
                                                          for n in (16, 32, 64)))
    print("limit: kinematic wave against dQ/dM", ", ".join(f"{kinematic_error(limit, n):+.2%} (n = {n})"
                                                          for n in (24, 32, 64)))


if __name__ == "__main__":
    main()
