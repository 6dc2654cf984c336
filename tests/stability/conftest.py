"""Shared base states for the stability tests: each steady case is solved once per session."""

from __future__ import annotations

import pytest

import ektdae

_CACHE: dict = {}


def solved(R: float, p: float, model: str = "ekt", guess=None):
    """ektdae.solve at a given wall pressure, memoised (the Datasets are read-only in the tests)."""
    key = (R, p, model, guess is None)
    if key not in _CACHE:
        _CACHE[key] = ektdae.solve(R, p=p, params=ektdae.Params(model=model), guess=guess)
    return _CACHE[key]


def at_flow_rate(R: float, Q: float, branch: str):
    """ektdae.solve at a given flow rate on one branch, memoised."""
    key = (R, "Q", Q, branch)
    if key not in _CACHE:
        _CACHE[key] = ektdae.solve(R, Q=Q, branch=branch)
    return _CACHE[key]


@pytest.fixture(scope="session")
def paper_flows():
    """The two steady flows at R = 14, Q = 150 (the paper's defaults): {"low": no bed, "high": a bed}."""
    return {branch: at_flow_rate(14.0, 150.0, branch) for branch in ("low", "high")}


@pytest.fixture(scope="session")
def low_no_bed():
    """R = 14, p = 6.2: the low branch next to Q = 150 (fully collisional)."""
    return solved(14.0, 6.2)


@pytest.fixture(scope="session")
def high_bed():
    """R = 14, p = 20: the high branch with a bed (h2 ~ 2)."""
    return solved(14.0, 20.0)


def kinematic_speed(ds, model: str = "ekt", rel: float = 1e-4, warm: bool = True) -> float:
    """dQ/dM of the family through ds from two steady solves at p (1 +- rel), warm-started from ds or cold.

    M = R nu_bar is taken as -s(R), the momentum balance (3.9) integrated (s' = -nu, s(0) = 0): the integrated
    state at the wall, exact to the integration tolerance, where R nu_bar by Simpson's rule is accurate to ~1e-7
    only and the difference over 2e-4 in p would lose 1e-3 of dQ/dM near a kink of g0 (Torquato's at 0.49).
    Cold solves: their convergence errors do not cancel in the difference as a warm pair's do (1e-8 to 2e-6 of
    dQ/dM at R = 8, p = 6 in the eight variants, against 1e-4 asked), but through Torquato's kink a warm start
    costs 3 to 4 times a cold solve (4.3-6.3 s against 1.5-2.4 s of CPU for the pair); elsewhere warm is the
    faster (0.12 s against 0.5 s).
    """
    R, p = float(ds.attrs["R"]), float(ds["p"])
    guess = ds if warm else None
    a = solved(R, p * (1 + rel), model, guess=guess)
    b = solved(R, p * (1 - rel), model, guess=guess)
    return (float(a["Q"]) - float(b["Q"])) / (float(b["s"][-1]) - float(a["s"][-1]))


@pytest.fixture(scope="session")
def dQ_dM():
    """kinematic_speed: dQ/dM of the family through a solve Dataset."""
    return kinematic_speed


@pytest.fixture(scope="session")
def solve_at():
    """solved: a memoised solve at a given wall pressure (R, p, model)."""
    return solved


@pytest.fixture(scope="session")
def short_waves(low_no_bed):
    """The low branch's spectrum at a long wave (resolved) and at k = 1 and 1e3 (n = 32 and 48 disagree)."""
    return ektdae.stability(low_no_bed, k=[0.01, 1.0, 1e3], modes=6, functions=0)

