"""Print the measurements of docs/stability.md, "Next to the singular line": the layer next to a bed surface close
to the singular line of (3.11), what the plain piece and the layer's pieces make of it at fixed offsets, and the
limit itself (R = 14, Q = 150, high branch; not a test; analyses the limit state itself, which the package
extrapolates from fixed offsets instead; a minute and a half).

    .venv/bin/python docs/tools/limit_layer.py
"""

from __future__ import annotations

import contextlib
import importlib

import numpy as np
import scipy.linalg

import ektdae
from ektdae.engine.compiled import region_extras
from ektdae.engine.integrate import COLLISIONAL
from ektdae.results.dataset import params_of

steady_mod = importlib.import_module("ektdae.stability.steady")
base_mod = importlib.import_module("ektdae.stability.base")
api_mod = importlib.import_module("ektdae.stability.api")
R, Q, K = 14.0, 150.0, 1e-6


@contextlib.contextmanager
def plain_pieces():
    """The single plain collisional piece at the surface, as before the layer's pieces (NEAR_LINE = 0)."""
    kept, base_mod.NEAR_LINE = base_mod.NEAR_LINE, 0.0
    try:
        yield
    finally:
        base_mod.NEAR_LINE = kept


def singular_ratio_from_surface(steady, distances: np.ndarray) -> np.ndarray:
    """The singular ratio of (3.11) at the given distances above the bed surface."""
    Y = base_mod.states_at(steady.system(), steady.X, COLLISIONAL, steady.h2 + distances)
    return region_extras(Y, COLLISIONAL, steady.params)["singular_ratio"]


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


def dq_dm(ds) -> float:
    """dQ/dM of the family through ds (its own offset) from two solves at p (1 +- 1e-4)."""
    p, prm, width = float(ds.p), params_of(ds), float(ds.attrs["R"])
    a, b = (ektdae.solve(width, p=p * (1 + s), params=prm, guess=ds) for s in (1e-4, -1e-4))
    return (float(a.Q) - float(b.Q)) / (float(b.s[-1]) - float(a.s[-1]))


def checks(ds, n: int) -> str:
    """The largest growth rate at k = 0, the kinematic wave against dQ/dM, and the resolution check at k = 0.1."""
    c = dq_dm(ds)
    st = ektdae.stability(ds, k=[0.0, K, 0.1], n=n, parity="symmetric", modes=5, functions=0, check=True)
    i = int(np.argmin(np.abs(st.frequency.sel(k=K).values + K * c)))
    speed = float(st.phase_speed.sel(k=K)[i]) / c - 1.0
    return (f"largest growth rate at k = 0 {float(st.growth_rate.sel(k=0.0).max()):.3g}, kinematic wave "
            f"{speed:+.1e} off dQ/dM, at k = 0.1 {float(st.growth_rate.sel(k=0.1)[0]):.5f} with n against 1.5 n "
            f"{float(st.resolution_difference.sel(k=0.1).max()):.1e} ({st.verdict.sel(k=0.1).item()})")  # fmt: skip


def main() -> None:
    steady_mod.refuse_the_limit = lambda *args, **kwargs: None  # the limit is analysed here, not by the package
    limit = ektdae.solve(R, Q=Q, params=ektdae.Params(eps_i=0.0), branch="high")
    steady = steady_mod.steady_of(limit)
    offset = float(limit.interface_offset)
    print(f"limit offset {offset:.3g}, h2 = {steady.h2:.4f}")
    sr, depth = base_mod.surface_layer(steady.system(), steady.X, steady.h2)
    print(f"singular ratio {sr:.4f} at the surface, h2 - y0 = {depth:.2g}")
    distances = np.array([1e-6, 1e-4, 1e-2])
    for dist, ratio in zip(distances, singular_ratio_from_surface(steady, distances), strict=True):
        print(f"singular ratio {ratio:.4f} at {dist:g} above the surface")
    default = steady_mod.steady_of(ektdae.solve(R, Q=Q, branch="high"))
    for label, state in (("eps_i = 1e-5", default), ("limit", steady)):
        with plain_pieces():
            piece = base_mod.base_state(state, 96, adapt=False).regions[1]  # the collisional piece at the surface
        nodes = [1, 2, 4, 8, 16]
        ratios = singular_ratio_from_surface(state, piece.grid.y[nodes] - state.h2)
        print(f"{label}: frozen volume-fraction mode, growth rate / singular ratio at",
              ", ".join(f"{piece.grid.y[j] - state.h2:.2g}: {frozen_growth_rate(piece, j):.4g} / {r:.3g}"
                        for j, r in zip(nodes, ratios, strict=True)))  # fmt: skip
    for eps_i in (7e-7, 5e-7, 4.1e-7):
        fixed = ektdae.solve(R, Q=Q, params=ektdae.Params(eps_i=eps_i), branch="high")
        s_fixed = steady_mod.steady_of(fixed)
        print(f"eps_i = {eps_i:g} (surface singular ratio "
              f"{base_mod.surface_layer(s_fixed.system(), s_fixed.X, s_fixed.h2)[0]:.3f}), n = 32:")  # fmt: skip
        with plain_pieces():
            print("  plain pieces:", checks(fixed, 32))
        print("  layer pieces:", checks(fixed, 32))
    for factor in (3.0, 1.4, 1.2, 1.1, 1.05):
        fixed = ektdae.solve(R, p=float(limit.p), params=ektdae.Params(eps_i=factor * offset), guess=limit)
        rates = {n: ektdae.stability(fixed, k=[0.1], n=n, parity="symmetric", modes=2, functions=0, check=False)
                 for n in (32, 48)}  # fmt: skip
        print(f"offset {factor:g} x the limit's, the limit's p: largest growth rate at k = 0.1",
              ", ".join(f"{float(r.growth_rate.values[0, 0]):.4f} (n = {n})" for n, r in rates.items()))
        if factor == 1.4:
            with plain_pieces():
                plain = ektdae.stability(fixed, k=[0.1], n=96, parity="symmetric", modes=2, functions=0, check=False)
            print(f"  the plain piece at n = 96: {float(plain.growth_rate.values[0, 0]):.4f}")
    api_mod.bed_at_limit = lambda steady: False  # the limit state itself, not ektdae.stability's extrapolation
    for label in ("layer pieces", "plain pieces"):
        with plain_pieces() if label == "plain pieces" else contextlib.nullcontext():
            print(f"limit, {label}, n = 32:", checks(limit, 32))


if __name__ == "__main__":
    main()
