"""Print the measurements of docs/stability.md, "The offset's limit is refused": the layer next to the limit
surface at R = 14, Q = 150 (high branch) and what the operator makes of it at fixed offsets approaching the
limit's and at the limit itself (not a test; bypasses the refusal; about three minutes).

    .venv/bin/python docs/tools/limit_layer.py
"""

from __future__ import annotations

import importlib

import numpy as np
import scipy.linalg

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


def frozen_growth_rate(rb, node: int, m: float = 1e5) -> float:
    """The volume-fraction mode of the operator frozen at one node (d/dy -> i m, m large): the root of the
    symbol that stays bounded as m grows. nu has no diffusion of its own, so these form a continuum over y."""
    name = "collisional" if rb.region == COLLISIONAL else "bed"
    ops = base_mod.OPERATOR
    coef_A = [base_mod.nodal(c, rb.grid.n + 1)[node] for c in getattr(ops, f"{name}_A")(*rb.arg_list())]
    coef_B = [base_mod.nodal(c, rb.grid.n + 1)[node] for c in getattr(ops, f"{name}_B")(*rb.arg_list())]
    powers = len(ops.K_POWERS)
    A, B = np.zeros((4, 4), complex), np.zeros((4, 4), complex)
    for e in range(4):
        for f in range(4):
            A[e, f] = sum(coef_A[(e * 4 + f) * 3 * powers + order * powers] * (1j * m) ** order for order in range(3))
            B[e, f] = coef_B[e * 4 + f]
    roots = scipy.linalg.eigvals(A, B)
    roots = roots[np.isfinite(roots)]
    return float(roots[np.argmin(np.abs(roots))].real)


def leading_growth(ds, n: int) -> float:
    """The largest growth rate at k = 0.1 (symmetric) of a solve Dataset at degree n."""
    st = ektdae.stability(ds, k=[0.1], n=n, parity="symmetric", modes=2, functions=0, check=False)
    return float(st.growth_rate.values[0, 0])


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
    default = steady_mod.steady_of(ektdae.solve(R, Q=Q, branch="high"))
    for label, state in (("eps_i = 1e-5", default), ("limit", steady)):
        piece = base_mod.base_state(state, 96, adapt=False).regions[1]  # the collisional piece at the surface
        nodes = [1, 2, 4, 8, 16]
        sr = singular_ratio_from_surface(state, piece.grid.y[nodes] - state.h2)
        print(f"{label}: frozen volume-fraction mode, growth rate / singular ratio at",
              ", ".join(f"{piece.grid.y[j] - state.h2:.2g}: {frozen_growth_rate(piece, j):.4g} / {r:.3g}"
                        for j, r in zip(nodes, sr, strict=True)))
    for eps_i, degrees in ((5e-7, (32, 48)), (4.1e-7, (64, 96, 128, 160))):
        fixed = steady_mod.steady_of(ektdae.solve(R, Q=Q, params=ektdae.Params(eps_i=eps_i), branch="high"))
        print(f"eps_i = {eps_i:g}: largest growth rate at k = 0",
              ", ".join(f"{leading_eigenvalue(fixed, n):.4g} (n = {n})" for n in degrees))
    print("limit: largest growth rate at k = 0", ", ".join(f"{leading_eigenvalue(steady, n):.4g} (n = {n})"
                                                          for n in (16, 32, 64)))
    growth = {}
    for factor, degrees in ((3.0, (32,)), (2.0, (32, 64)), (1.6, (48, 96)), (1.4, (64, 96)), (1.2, (64, 96))):
        fixed = ektdae.solve(R, p=float(limit.p), params=ektdae.Params(eps_i=factor * float(limit.interface_offset)))
        rates = [leading_growth(fixed, n) for n in degrees]
        growth[factor] = rates[-1]
        print(f"offset {factor:g} x the limit's, same p: largest growth rate at k = 0.1",
              ", ".join(f"{rate:.4f} (n = {n})" for rate, n in zip(rates, degrees, strict=True)))
    delta = np.array([f - 1.0 for f in (1.2, 1.4, 1.6)])
    fit = np.linalg.solve(np.stack([np.ones(3), np.sqrt(delta), delta], axis=1), [growth[f] for f in (1.2, 1.4, 1.6)])
    print(f"sigma0 + a delta^(1/2) + b delta through the last three: sigma0 = {fit[0]:.3f}, a = {fit[1]:.3f}")
    print("limit: kinematic wave against dQ/dM", ", ".join(f"{kinematic_error(limit, n):+.2%} (n = {n})"
                                                          for n in (24, 32, 64)))


if __name__ == "__main__":
    main()
