"""Check 4: an independent time integration grows or decays at the leading eigenvalue's rate.

The two steady flows at R = 14, Q = 150 (the paper's defaults): the low branch (no bed) and the high branch
(with a bed). The linearised equations on the staggered finite-difference grid (finite_differences.py: its
coefficients from the independent residual, not the generated kernels) are integrated in time by IDA as a
DAE from a random perturbation (fd_time.py). The exponents of the modes that make up the late snapshots
(dynamic mode decomposition) must match the least stable eigenvalue of `ektdae.stability` (Chebyshev
collocation, default n) to 1e-3 relative: at k = 0 (the antisymmetric class, whose leading pair is discrete;
the symmetric one leads with the mass mode, exactly 0) and at k = 0.1 on each branch.
"""

from __future__ import annotations

import fd_time
import finite_differences as fd
import mutants
import numpy as np
import pytest

from ektdae.stability import stability

RELATIVE = 1e-3
SNAPSHOTS = 9
#: Per case: branch, k, parity, cells over the half width (nodes crowded at the piece ends by `grading`), the
#: time window of the snapshots (after the next modes have decayed by e^-15 or more relative to the leading
#: one) and the rank of the decomposition (k = 0: the leading pair and the next, real, mode: -0.154 low,
#: -0.566 high; k = 0.1: the leading mode and the next, 0.40 (low) and 4.1 (high) below it).
CASES = {
    "low-k0": dict(branch="low", k=0.0, parity="antisymmetric", cells=120, grading=0.0, t=(60.0, 64.0), rank=3),
    "high-k0": dict(branch="high", k=0.0, parity="antisymmetric", cells=200, grading=0.0, t=(40.0, 44.0), rank=3),
    "low-k0.1": dict(branch="low", k=0.1, parity="antisymmetric", cells=200, grading=0.5, t=(40.0, 42.0), rank=2),
    "high-k0.1": dict(branch="high", k=0.1, parity="symmetric", cells=120, grading=0.5, t=(3.0, 5.0), rank=2),
}


def agrees(measured: complex, sigma: complex, k: float) -> bool:
    """The check: growth rate within RELATIVE of |Re sigma|, frequency within RELATIVE of |sigma| (at k = 0
    the pair sigma, conj(sigma) is one oscillation: the frequency's sign is not compared)."""
    im = (abs(measured.imag), abs(sigma.imag)) if k == 0.0 else (measured.imag, sigma.imag)
    return abs(measured.real - sigma.real) < RELATIVE * abs(sigma.real) and abs(im[0] - im[1]) < RELATIVE * abs(sigma)


def leading(ds, k: float, parity: str) -> complex:
    """The least stable Chebyshev eigenvalue of one parity (ektdae.stability, default n)."""
    st = stability(ds, k=[k], parity=parity, modes=4, functions=0, check=False)
    return complex(st.growth_rate.values[0, 0], st.frequency.values[0, 0])


def _random_perturbation(size: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.standard_normal(size) + 1j * rng.standard_normal(size)


@pytest.fixture(scope="module")
def integrated(paper_flows):
    """Per case: the measured exponent, the Chebyshev eigenvalue and the finite-difference assembly."""
    out = {}
    for name, c in CASES.items():
        ds = paper_flows[c["branch"]]
        asm = fd.chute(ds, c["cells"], c["k"], c["parity"], c["grading"])
        times = np.linspace(*c["t"], SNAPSHOTS)
        X = fd_time.integrate(asm, _random_perturbation(asm.size, seed=17), times)
        rates = fd_time.dmd_rates(X, times[1] - times[0], c["rank"])
        out[name] = complex(rates[0]), leading(ds, c["k"], c["parity"]), asm
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_time_integration_follows_the_leading_eigenvalue(integrated, name):
    measured, sigma, _ = integrated[name]
    assert agrees(measured, sigma, CASES[name]["k"]), (name, measured, sigma)


@pytest.mark.parametrize("name", list(CASES))
def test_the_integration_reproduces_its_grids_eigenvalue(integrated, name):
    """The rate is the finite-difference grid's own eigenvalue to 1e-6 (docs/stability.md, check 4); the rest
    of the difference from the Chebyshev one is the grid's (check 7)."""
    measured, _, asm = integrated[name]
    own = fd_time.nearest(asm, measured)
    assert abs(measured - own) < 1e-6 * abs(own), (name, measured, own)


def test_the_decomposition_and_the_criterion_detect_a_wrong_rate():
    """Snapshots of a known two-mode signal give back its exponents; a signal growing 1 % faster fails the
    criterion against the true rate, the true one passes it."""
    t = np.linspace(0.0, 4.0, SNAPSHOTS)
    rng = np.random.default_rng(3)
    a, b = rng.standard_normal(40), rng.standard_normal(40)
    s1, s2 = -0.09 + 0.63j, -0.154
    for rate, expected in ((s1, True), (1.01 * s1.real + 1j * s1.imag, False), (s1.real + 1.01j * s1.imag, False)):
        X = np.exp(rate * t)[:, None] * a + np.exp(s2 * t)[:, None] * b
        rates = fd_time.dmd_rates(X, t[1] - t[0], 2)
        assert abs(rates[0] - rate) < 1e-10 and abs(rates[1] - s2) < 1e-10
        assert agrees(complex(rates[0]), s1, 0.1) is expected


def test_the_check_fails_when_the_energy_balance_has_a_wrong_time_coefficient(integrated, paper_flows):
    """(1/2) nu dT/dt for (3/2) nu dT/dt in the generated operator: the Chebyshev eigenvalue leaves the rate
    of the time integration (which does not use the generated operator: check 7) in every case."""
    with mutants.energy_time_coefficient():
        for name, c in CASES.items():
            measured, _, _ = integrated[name]
            assert not agrees(measured, leading(paper_flows[c["branch"]], c["k"], c["parity"]), c["k"]), name


#: |sigma| below which an eigenvalue at k = 0 counts as neutral (the next ones are 0.0079 +- 1.66i and -0.108).
NEUTRAL = 1e-6


@pytest.mark.parametrize("parity", ["symmetric", "antisymmetric"])
def test_both_discretisations_have_the_same_neutral_modes_with_a_bed(paper_flows, parity):
    """At k = 0 a neutral mode is a neighbouring steady solution: the mass mode (symmetric) and nothing else
    (the family has one parameter; docs/stability.md, check 7). The finite-difference grid had one more per
    parity (a spurious pressure mode above the bed surface) when nu at the surface did not replace the first
    cell centre there; this holds the two discretisations to the same count, on a coarse grid."""
    ds = paper_flows["high"]
    fd_sigma = fd_time.eigenvalues(fd.chute(ds, 60, 0.0, parity))
    st = stability(ds, k=[0.0], parity=parity, modes=4, functions=0, check=False)
    cheb = st.growth_rate.values[0] + 1j * st.frequency.values[0]
    expected = 1 if parity == "symmetric" else 0
    assert np.sum(np.abs(cheb) < NEUTRAL) == expected, cheb
    assert np.sum(np.abs(fd_sigma) < NEUTRAL) == expected, fd_sigma[:4]
    first = cheb[np.abs(cheb) >= NEUTRAL][0]  # and the next mode is the same one, to the coarse grid's error
    assert np.min(np.abs(fd_sigma - first)) < 1e-3 * abs(first)
