"""Check 4 of issue 17: an independent time integration grows or decays at the leading eigenvalue's rate.

One steady solution per branch at R = 14, Q = 150 (the paper's defaults): the low branch (no bed) and the
high branch (with a bed). The linearised equations are integrated in time from a random perturbation on a
staggered finite-difference grid, the boundary and join conditions kept as algebraic equations of the DAE
that IDA integrates (finite_differences.py). The exponents of the modes that make up the late snapshots
(dynamic mode decomposition) must match the least stable eigenvalue of `ektdae.stability` (Chebyshev
collocation) to 1e-3 relative. The grids are moderate: the finite-difference eigenvalues differ from the
Chebyshev ones by ~1e-5 to 4e-4 relative there (docs/stability.md, "Check 4").
"""

from __future__ import annotations

import finite_differences as fd
import numpy as np
import pytest

import ektdae
from ektdae.stability import stability

R, Q = 14.0, 150.0
RELATIVE = 1e-3
#: The case of each branch: the wavenumber, the parity, the cells over the half width and the time window
#: (after the faster modes have decayed by e^-15 or more) where the snapshots are taken. The cells: the
#: grid's own eigenvalue within 1e-4 (low) and 4.4e-4 (high: its small growth rate converges like the
#: grid spacing squared, 1.2e-3 off at 120 cells) of the Chebyshev one, for a couple of seconds of IDA.
CASES = {
    "low": dict(k=0.0, parity="antisymmetric", cells=120, t=(60.0, 64.0)),
    "high": dict(k=0.0, parity="antisymmetric", cells=200, t=(40.0, 44.0)),
}
SNAPSHOTS = 9
#: Modes kept in the decomposition of the snapshots: the leading pair (k = 0: sigma and its conjugate) and
#: the next slowest (a real mode: -0.154 on the low branch, -0.566 on the high one).
RANK = 3


_SOLVED: dict = {}


def _solved(branch: str):
    if branch not in _SOLVED:
        _SOLVED[branch] = ektdae.solve(R, Q=Q, branch=branch)
    return _SOLVED[branch]


_SPECTRA: dict = {}


def _spectrum(branch: str, parity: str) -> np.ndarray:
    """The Chebyshev eigenvalues at k = 0 of one branch and parity (default n), least stable first."""
    if (branch, parity) not in _SPECTRA:
        st = stability(_solved(branch), k=[0.0], parity=parity, modes=4, functions=0, check=False)
        _SPECTRA[branch, parity] = st.growth_rate.values[0] + 1j * st.frequency.values[0]
    return _SPECTRA[branch, parity]


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    branch = request.param
    ds = _solved(branch)
    assert bool(ds["has_bed"]) == (branch == "high")
    return branch, ds


def _random_perturbation(size: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.standard_normal(size) + 1j * rng.standard_normal(size)


def test_time_integration_follows_the_leading_eigenvalue(case):
    branch, ds = case
    c = CASES[branch]
    assert c["k"] == 0.0
    sigma = complex(_spectrum(branch, c["parity"])[0])
    asm = fd.chute(ds, c["cells"], c["k"], c["parity"])
    times = np.linspace(*c["t"], SNAPSHOTS)
    X = fd.integrate(asm, _random_perturbation(asm.size, seed=17), times)
    rates = fd.dmd_rates(X, times[1] - times[0], RANK)
    measured = rates[0]
    assert abs(measured.real - sigma.real) < RELATIVE * abs(sigma.real), (branch, measured, sigma)
    assert abs(abs(measured.imag) - abs(sigma.imag)) < RELATIVE * abs(sigma), (branch, measured, sigma)


def test_the_decomposition_detects_a_wrong_rate():
    """The check can fail: snapshots of a known two-mode signal give back its exponents, not others."""
    t = np.linspace(0.0, 4.0, SNAPSHOTS)
    rng = np.random.default_rng(3)
    a, b = rng.standard_normal(40), rng.standard_normal(40)
    s1, s2 = -0.09 + 0.63j, -0.154
    X = np.exp(s1 * t)[:, None] * a + np.exp(s2 * t)[:, None] * b
    rates = fd.dmd_rates(X, t[1] - t[0], 2)
    assert abs(rates[0] - s1) < 1e-10 and abs(rates[1] - s2) < 1e-10
    assert abs(rates[0].real - 1.01 * s1.real) > RELATIVE * abs(s1.real)


#: |sigma| below which an eigenvalue at k = 0 counts as neutral (the next ones are 0.0079 +- 1.66i and -0.108).
NEUTRAL = 1e-6


@pytest.mark.parametrize("parity", ["symmetric", "antisymmetric"])
def test_both_discretisations_have_the_same_neutral_modes_with_a_bed(parity):
    """At k = 0 a neutral mode is a neighbouring steady solution: the mass mode (symmetric) and nothing else
    (the family has one parameter; docs/stability.md, check 4). The finite-difference grid had one more per
    parity (a spurious pressure mode above the bed surface) before nu at the surface replaced the first
    cell centre there; this holds the two discretisations to the same count, on a coarse grid."""
    ds = _solved("high")
    fd_sigma = fd.eigenvalues(fd.chute(ds, 60, 0.0, parity))
    cheb = _spectrum("high", parity)
    expected = 1 if parity == "symmetric" else 0
    assert np.sum(np.abs(cheb) < NEUTRAL) == expected, cheb
    assert np.sum(np.abs(fd_sigma) < NEUTRAL) == expected, fd_sigma[:4]
    first = cheb[np.abs(cheb) >= NEUTRAL][0]  # and the next mode is the same one, to the coarse grid's error
    assert np.min(np.abs(fd_sigma - first)) < 1e-3 * abs(first)
