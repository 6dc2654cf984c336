"""What a spectrum says of stability: unstable, neutral, stable, or unresolved where n and 1.5 n disagree.

A mode is resolved where its eigenvalue at the Chebyshev degree n and the nearest one of the same parity at
1.5 n agree to RESOLVED_RTOL relative or RESOLVED_ATOL absolute (the convergence estimate of
`ektdae.stability`). A verdict rests only on resolved modes: a wavenumber is unstable where one of its checked
modes grows and is resolved; otherwise, where a checked mode is not resolved, it is unresolved (an unresolved
least stable mode cannot say stable, nor neutral, however large its growth rate's modulus); otherwise the least
stable mode decides. Without the convergence estimate (check=False) the least stable mode decides alone.
"""

from __future__ import annotations

import numpy as np

#: |growth rate| at or below this is neutral (the mass mode at k = 0 sits at ~1e-10), unless the mode's
#: convergence estimate is larger.
NEUTRAL = 1e-8
#: A mode agrees between n and 1.5 n (is resolved) to this relative or absolute difference of sigma.
RESOLVED_RTOL = 1e-6
RESOLVED_ATOL = 1e-8
UNRESOLVED = "unresolved"
VERDICTS = ("unstable", "neutral", "stable", UNRESOLVED, "no mode")


def resolved(difference: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Where |sigma(n) - sigma(1.5 n)| = difference meets the tolerance (a bool array of difference's shape)."""
    difference, sigma = np.asarray(difference, float), np.asarray(sigma)
    return (difference <= RESOLVED_RTOL * np.abs(sigma)) | (difference <= RESOLVED_ATOL)


def verdict(growth_rate: float, uncertainty: float = 0.0) -> str:
    """'unstable', 'neutral' or 'stable' for a growth rate known to within `uncertainty`."""
    if not np.isfinite(growth_rate):
        return "no mode"
    tol = max(NEUTRAL, uncertainty if np.isfinite(uncertainty) else 0.0)
    if growth_rate > tol:
        return "unstable"
    return "neutral" if growth_rate >= -tol else "stable"


def verdict_at_k(
    growth: np.ndarray,
    difference: np.ndarray | None = None,
    sigma: np.ndarray | None = None,
    ok: np.ndarray | None = None,
) -> str:
    """The verdict at one wavenumber from its modes' growth rates, least stable first (both parities merged), and
    the convergence estimate of the first len(difference) of them (None: not checked); module docstring.
    ok: where those modes are settled, if not by `resolved` (a bed at the offset's limit: `limit.known` too)."""
    growth = np.asarray(growth, float)
    if difference is None or not len(difference):
        return verdict(float(growth[0]) if len(growth) else np.nan)
    difference = np.asarray(difference, float)
    ok = resolved(difference, sigma) if ok is None else np.asarray(ok, bool)
    checked = [verdict(float(g), float(d)) for g, d in zip(growth, difference, strict=False)]
    if any(v == "unstable" and good for v, good in zip(checked, ok, strict=False)):
        return "unstable"
    if not np.all(ok):
        return UNRESOLVED
    return checked[0]


def overall(verdicts: list[str]) -> str:
    """The verdict over several wavenumbers (a family point): unstable at one resolved k is unstable; else an
    unresolved k leaves it unresolved; else neutral at one k (the mass mode at k = 0), else stable."""
    for word in ("unstable", UNRESOLVED, "neutral", "stable"):
        if word in verdicts:
            return word
    return "no mode"
