"""Check 7: the leading eigenvalues at k > 0 by a second discretisation of an independent linearisation.

The finite-difference operator (finite_differences.py: its coefficients from the nonlinear residual typed from
the paper, not from the generated kernels) on three grids, 100, 200 and 400 cells over the half width (nodes
crowded at the ends of each piece, grading 0.5), gives the eigenvalue nearest the Chebyshev one
(`ektdae.stability`'s discretisation, default n = 32); its convergence order is measured from the three and its
Richardson extrapolation must equal the Chebyshev eigenvalue to 1e-5 relative. At R = 14, Q = 150, the least
stable mode of both parities at k = 1e-3, 0.01, 0.1 and 1, except on the low branch at k = 1 (below).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import fd_time
import finite_differences as fd
import mutants
import numpy as np
import pytest

from ektdae.stability import base_state, discretise
from ektdae.stability.spectrum import dense_modes

GRIDS = (100, 200, 400)
GRADING = 0.5
RELATIVE = 1e-5
#: (branch, k, parity): the least stable mode of both parities (docs/stability.md, results); on the low branch
#: at k = 1 the least stable mode outside the wall family, whose members depend on the discretisation (below).
CASES = [("low", 1e-3, "symmetric"), ("low", 0.01, "symmetric"), ("low", 0.1, "antisymmetric"),
         ("low", 1.0, "symmetric"), ("high", 1e-3, "symmetric"), ("high", 0.01, "symmetric"),
         ("high", 0.1, "symmetric"), ("high", 1.0, "antisymmetric")]  # fmt: skip
#: The isolated mode of the low branch at k = 1 (phase speed 57.7, the core's velocity; Chebyshev, n = 32).
LOW_SHORT_WAVE = -3.99869 - 57.73961j


@dataclass(frozen=True)
class Convergence:
    values: tuple[complex, ...]  # the finite-difference eigenvalue on each grid
    order: float
    extrapolated: complex

    @classmethod
    def of(cls, values) -> Convergence:
        a, b, c = values
        order = float(np.log2(abs(a - b) / abs(b - c)))
        return cls(tuple(values), order, c + (c - b) / (2.0**order - 1.0))

    def agrees(self, sigma: complex) -> bool:
        """The check: converging (order between 1.5 and 6) to sigma within RELATIVE (False for NaN)."""
        return bool(1.5 <= self.order <= 6.0 and abs(self.extrapolated - sigma) <= RELATIVE * abs(sigma))


def chebyshev(base, k: float, parity: str, near: complex | None = None) -> complex:
    sigma = dense_modes(base, k, parity, vectors=0).sigma
    return complex(sigma[0] if near is None else sigma[np.argmin(np.abs(sigma - near))])


def finite_difference(ds, k: float, parity: str, shift: complex) -> Convergence:
    """The finite-difference eigenvalue nearest `shift` on each grid (NaN where none is near enough for inverse
    iteration to settle: then the check fails)."""
    values = []
    for cells in GRIDS:
        try:
            values.append(fd_time.nearest(fd.chute(ds, cells, k, parity, GRADING), shift))
        except RuntimeError:
            values.append(complex(np.nan, np.nan))
    return Convergence.of(values)


def chebyshev_all(flows, near: dict | None = None) -> dict:
    """Per case the Chebyshev eigenvalue: the least stable of its parity (the least stable of both: the results
    table, test_results_table.py), or on the low branch at k = 1 the one nearest LOW_SHORT_WAVE; near: per case
    the one nearest that value instead (for mutants). One base state per branch."""
    out, bases = {}, {}
    for case in CASES:
        branch, k, parity = case
        base = bases.setdefault(branch, base_state(flows[branch], 32))
        target = near[case] if near else (LOW_SHORT_WAVE if (branch, k) == ("low", 1.0) else None)
        out[case] = chebyshev(base, k, parity, target)
    return out


@pytest.fixture(scope="module")
def measured(paper_flows):
    """Per case: the Chebyshev eigenvalue and the finite-difference convergence towards it."""
    sigma = chebyshev_all(paper_flows)
    return {case: (sigma[case], finite_difference(paper_flows[case[0]], *case[1:], sigma[case])) for case in CASES}


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-k{c[1]}-{c[2][:4]}")
def test_finite_differences_converge_to_the_chebyshev_eigenvalue(measured, case):
    """Measured: orders 1.8 (the high branch at k = 1: the bed's cluster) to 4.0; extrapolated within 6.4e-6."""
    sigma, conv = measured[case]
    assert conv.agrees(sigma), (sigma, conv)
    errors = [abs(v - sigma) for v in conv.values]
    assert errors[0] > errors[1] > errors[2]


def test_the_low_branch_short_wave_wall_family_depends_on_the_discretisation(paper_flows):
    """At k = 1 the low branch's least stable eigenvalues (decay ~3.6-3.9, phase speed ~27-28.5: the velocity
    near the wall) are members of a family that neither discretisation resolves: splitting the wall piece in
    five moves the least stable one from -3.649 - 28.395i (n = 48) by 4 %, while the isolated mode
    LOW_SHORT_WAVE and the long waves stay to 1e-7 (docs/stability.md, results)."""
    ds = paper_flows["low"]
    default = base_state(ds, 48)
    cut = default.regions[0].grid.b
    cuts = [0.0, cut, 11.0, 13.0, 13.7, 14.0]
    like = SimpleNamespace(n=32, regions=[SimpleNamespace(region="collisional", grid=SimpleNamespace(a=a, b=b, n=32))
                                          for a, b in zip(cuts[:-1], cuts[1:], strict=False)])  # fmt: skip
    split = base_state(ds, 32, like=like)
    lead_default, lead_split = chebyshev(default, 1.0, "symmetric"), chebyshev(split, 1.0, "symmetric")
    assert abs(lead_split - lead_default) > 0.02 * abs(lead_default)
    iso = chebyshev(default, 1.0, "symmetric", LOW_SHORT_WAVE)
    assert abs(chebyshev(split, 1.0, "symmetric", iso) - iso) < 1e-7 * abs(iso)
    long = chebyshev(default, 0.1, "symmetric")
    assert abs(chebyshev(split, 0.1, "symmetric", long) - long) < 1e-7 * abs(long)


# --- the check fails on mutants of the Chebyshev operator ----------------------------------------------------


def test_the_finite_differences_share_no_generated_coefficient(paper_flows):
    """The finite-difference operator does not change when the generated operator kernels are mutated."""
    ds = paper_flows["high"]
    plain = fd.chute(ds, 60, 0.1, "symmetric", GRADING)
    with mutants.energy_time_coefficient(), mutants.dropped_advection():
        mutated = fd.chute(ds, 60, 0.1, "symmetric", GRADING)
    assert (plain.A != mutated.A).nnz == 0 and (plain.B != mutated.B).nnz == 0


#: The mode of the high branch at k = 1 (the bed's cluster, advected at the bed's speed) moves by less than 1e-8
#: under these three mutants: it is neither the energy balance's nor u's advection nor the surface traction's.
BLIND = {("high", 1.0, "antisymmetric")}


@pytest.mark.parametrize("mutant", ["energy_time_coefficient", "dropped_advection"])
def test_the_check_fails_on_a_mutant_coefficient(measured, paper_flows, mutant):
    """(1/2) nu dT/dt for (3/2) nu dT/dt, or the advection of u dropped: the Chebyshev eigenvalue leaves the
    finite differences' limit (which does not depend on it) in every case but the bed's cluster (measured:
    moved by 2e-3 to 0.3)."""
    with getattr(mutants, mutant)():
        sigma = chebyshev_all(paper_flows, near={case: measured[case][0] for case in CASES})
    assert {case for case in CASES if not measured[case][1].agrees(sigma[case])} == set(CASES) - BLIND


def test_the_check_fails_on_a_wrong_sign_in_the_surface_traction(measured, paper_flows):
    """The surface condition's i k eta (p_bed - p_coll) with the wrong sign (an assembled-matrix mutant): the
    high branch's leading eigenvalue moves by 2.8e-2 at k = 0.01 and 0.26 at k = 0.1."""
    base = base_state(paper_flows["high"], 32)
    failing = set()
    for case in [c for c in CASES if c[0] == "high"]:
        sigma_plain, conv = measured[case]
        disc = mutants.surface_traction_sign(base, discretise(base, case[1], case[2]))
        sigma = dense_modes(base, case[1], case[2], vectors=0, disc=disc).sigma
        if not conv.agrees(complex(sigma[np.argmin(np.abs(sigma - sigma_plain))])):
            failing.add(case)
    assert failing == {c for c in CASES if c[0] == "high"} - BLIND
