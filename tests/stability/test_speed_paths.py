"""The faster paths of the stability analysis give what the direct ones give (docs/stability.md, "Speed")."""

from __future__ import annotations

import math

import numpy as np

from ektdae.engine.integrate import BED
from ektdae.stability import base_state, discretise
from ektdae.stability.base import (
    DEGREE_LADDER,
    MIN_DEGREE,
    _switch_quantities,
    breakpoints,
    smooth_degree,
    stability_kernels,
    states_at,
    steady_of,
)
from ektdae.stability.polynomial import OperatorPolynomial
from ektdae.stability.spectrum import dense_modes, with_vectors

N = 32


def test_the_operator_polynomial_in_k_is_the_assembly(high_bed):
    base = base_state(high_bed, N)
    for parity in ("symmetric", "antisymmetric"):
        poly = OperatorPolynomial.of(base, parity)
        for k in (3e-3, 0.7):
            direct, fast = discretise(base, k, parity), poly.at(k)
            assert np.max(np.abs(fast.A - direct.A)) <= 1e-12 * np.max(np.abs(direct.A))
            assert np.array_equal(fast.B, direct.B) and fast.algebraic == direct.algebraic


def test_breakpoints_are_zeros_of_the_switch_quantities(high_bed):
    steady = steady_of(high_bed)
    system, kernels = steady.system(), stability_kernels(steady.params.model)
    cuts = breakpoints(system, steady.X, "collisional", steady.h2, steady.R, kernels)
    assert len(cuts) == 3  # g0's switch and L = max(1, ell) twice, at R = 14, Q = 150 (high branch)
    for y in cuts:
        F = _switch_quantities(system, steady.X, "collisional", np.array([steady.h2, y]), kernels)[1]
        assert np.min(np.abs(F)) < 1e-11, (y, F)


def test_only_smooth_collisional_pieces_get_fewer_nodes(high_bed):
    base = base_state(high_bed, N)
    degrees = [rb.grid.n for rb in base.regions]
    assert degrees == [32, 12, 32, 24, 12]  # the bed and the long core piece keep N; short pieces 12, a medium one 24
    full = base_state(high_bed, N, adapt=False)
    steady = steady_of(high_bed)
    system = steady.system()
    for rb, rb_full in zip(base.regions, full.regions, strict=True):
        assert rb.region != BED or rb.grid.n == N
        assert (rb.grid.a, rb.grid.b) == (rb_full.grid.a, rb_full.grid.b)
        if rb.grid.n < N:  # the least degree of the ladder whose limit the base state's smoothness meets
            rung = [i for i, (q, _) in enumerate(DEGREE_LADDER) if rb.grid.n == max(MIN_DEGREE, math.ceil(q * N))]
            assert smooth_degree(rb_full) <= DEGREE_LADDER[rung[0]][1] * N
            assert all(smooth_degree(rb_full) > limit * N for _, limit in DEGREE_LADDER[: rung[0]])
            # the states at its nodes are those of an integration at them alone
            assert np.array_equal(rb.Y, states_at(system, steady.X, rb.region, rb.grid.y))
    fine = base_state(high_bed, 48, like=base)
    assert [rb.grid.n for rb in fine.regions] == [48, 18, 48, 36, 18]
    assert [rb.grid.b for rb in fine.regions] == [rb.grid.b for rb in base.regions]


def test_eigenvectors_on_demand_are_those_of_the_dense_solve(low_no_bed):
    base = base_state(low_no_bed, N)
    direct = dense_modes(base, 0.01, "symmetric", vectors=3)
    later = with_vectors(dense_modes(base, 0.01, "symmetric", vectors=0), np.array([0, 2]))
    assert np.array_equal(later.sigma, direct.sigma[[0, 2]])
    for c, j in enumerate((0, 2)):
        a, b = direct.vectors[:, j], later.vectors[:, c]
        scale = np.vdot(a, b) / np.vdot(a, a)  # the same up to a complex factor
        assert np.linalg.norm(b - scale * a) <= 1e-8 * np.linalg.norm(b)


def test_the_degree_ladder_keeps_the_least_stable_modes(high_bed):
    """Fewer nodes on smooth pieces moves the 5 least stable eigenvalues (both parities) by less than check 1's
    tolerance from degree N on every piece, also at k = 0.3 where the short-wave mode of the core grows (with
    24 nodes on the core piece it moved by 1e-5; docs/stability.md, "Degrees per piece")."""
    ladder, uniform = base_state(high_bed, N), base_state(high_bed, N, adapt=False)
    assert sum(rb.grid.n for rb in ladder.regions) < sum(rb.grid.n for rb in uniform.regions)
    for k in (0.01, 0.3):
        lead = []
        for base in (ladder, uniform):
            sig = np.concatenate([dense_modes(base, k, p, vectors=0).sigma for p in ("symmetric", "antisymmetric")])
            lead.append(sig[np.lexsort((sig.imag, -sig.real))][:20])
        for s in lead[0][:5]:
            assert np.min(np.abs(lead[1] - s)) <= 1e-6 * abs(s), (k, s)
