"""Shared solver fixtures: each case is solved once per test session and shared by all solver tests.

A solve takes several seconds, so the solutions are cached by their arguments (session scope): the
collocation check and the solution tests reuse the same shooting results.
"""

from __future__ import annotations

import pytest

import ektdae
from ektdae import Params

_CACHE: dict = {}


def solve_cached(R, *, Q=None, p=None, branch="high", params=None, **kw):
    """ektdae.solve memoised on its arguments (the Datasets are treated as read-only by the tests)."""
    key = (R, Q, p, branch, params, repr(sorted(kw.items())))
    if key not in _CACHE:
        _CACHE[key] = ektdae.solve(R, Q=Q, p=p, params=params, branch=branch, **kw)
    return _CACHE[key]


@pytest.fixture(scope="session")
def high_14_150():
    """Defaults, R = 14, Q = 150, high-pressure branch: a bed and a collisional flow."""
    return solve_cached(14, Q=150, branch="high")


@pytest.fixture(scope="session")
def low_14_150():
    """Defaults, R = 14, Q = 150, low-pressure branch: fully collisional."""
    return solve_cached(14, Q=150, branch="low")


@pytest.fixture(scope="session")
def bed_14_p20():
    """Defaults, R = 14, wall pressure p = 20 (with a bed)."""
    return solve_cached(14, p=20)


@pytest.fixture(scope="session")
def high_16_250():
    return solve_cached(16, Q=250, branch="high")


@pytest.fixture(scope="session")
def high_14_250():
    return solve_cached(14, Q=250, branch="high")


@pytest.fixture(scope="session")
def default_params():
    return Params()


@pytest.fixture(scope="session")
def solve():
    """The memoised ektdae.solve (for cases used by a single test)."""
    return solve_cached
