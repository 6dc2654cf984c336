"""The spectrum of a bed at the offset's limit (eps_i = 0): an extrapolation over three fixed offsets.

The limit surface sits next to the singular line of (3.11), in a layer that no collocation resolves
(docs/stability.md, "Next to the singular line"). Its spectrum is therefore taken from three steady states at
the limit's wall pressure p whose offsets are LIMIT_FACTORS times the limit surface's (singular ratios ~0.09,
0.16 and 0.27 at the surface, where the layer's pieces resolve the long waves at the default n; at 1.05 times
the offset the mass mode at k = 0 is 5e-10 at n = 32, against 1e-14 at 1.1), mode by mode: each eigenvalue of
the nearest state is matched to the nearest one of the same parity of the others, and extrapolated linearly in
the offset to the limit. The steady solution approaches its limit at order 1 in the offset (docs/model.md), and
so do the long waves' eigenvalues (measured: linear to leading order over 1.05-1.4 times the offset). A mode
whose error estimate exceeds LIMIT_RTOL of its eigenvalue is not known at the limit, and a verdict resting on it
is "unresolved" (`verdict.verdict_at_k`). Some modes move ever faster towards the limit: the high branch's
short-wave mode roughly like 1 / sr with the surface's singular ratio sr (2.49, 2.19 and 1.66 at k = 0.1 at
1.2, 1.1 and 1.05 times the offset), which no extrapolation carries to the limit."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..chute.solution import N_OUT, dense_evaluation, dense_profile
from ..engine.layout import Condition, problem
from ..engine.newton import newton_warm
from ..errors import SolveError
from .steady import Steady

#: The offsets of the three states, in units of the limit surface's offset (nearest first): the line through the
#: first two gives the limit, the third tests that the eigenvalue follows it.
LIMIT_FACTORS = (1.1, 1.2, 1.4)
#: An extrapolated eigenvalue is known at the limit where its error estimate is at most this relative to |sigma|
#: (or LIMIT_ATOL): the long waves' are ~1e-4 relative; the short-wave mode's ~0.5.
LIMIT_RTOL = 1e-3
LIMIT_ATOL = 1e-8


def surface_offset(steady: Steady) -> float:
    """nu_c - nu on the collisional side of the bed surface (the limit surface's own offset)."""
    system = steady.system()
    return float(system.surface(steady.X).offset)


def near_limit(steady: Steady, factor: float, offset: float) -> Steady:
    """The steady state at the limit's p with the fixed offset `factor` times the limit surface's (`offset`), by
    Newton from the limit's unknowns; SolveError where it does not converge."""
    params = replace(steady.params, eps_i=factor * offset)
    prob = problem(steady.R, True, Condition("p", steady.p), steady.segments)
    nr = newton_warm(prob, steady.X, params, steady.tol, steady.scales, n_out=N_OUT)
    if not nr.success:
        raise SolveError(
            f"the state at {factor:g} times the limit's offset (eps_i = {params.eps_i:.4g}, p = {steady.p:.8g}) for "
            f"the limit's spectrum did not converge: {nr.message}",
            reason="no_convergence",
        )
    ev = dense_evaluation(nr)
    _, nu_bar = dense_profile(ev, params, steady.R)
    h2 = float(nr.X[nr.system.unknowns.index("h2")])
    return replace(steady, params=params, X=nr.X, Q=float(ev.Q), nu_bar=nu_bar, h2=h2, tangent=None)


def near_states(steady: Steady) -> list[Steady]:
    """The states at the limit's p at the LIMIT_FACTORS offsets, nearest first (`near_limit`)."""
    offset = surface_offset(steady)
    return [near_limit(steady, f, offset) for f in LIMIT_FACTORS]


def extrapolated(sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sigma at the limit, its error estimate) from the eigenvalues at the LIMIT_FACTORS offsets (last axis).

    The line in the offset through the first two gives the limit; the estimate is the larger of its correction
    and the third state's distance from the line (zero for an eigenvalue linear in the offset; for a quadratic
    one three times the limit's error)."""
    (f1, f2, f3), s1, s2, s3 = LIMIT_FACTORS, sigma[..., 0], sigma[..., 1], sigma[..., 2]
    slope = (s2 - s1) / (f2 - f1)
    limit = s1 - (f1 - 1.0) * slope
    off_line = np.abs(s3 - (s1 + (f3 - f1) * slope))
    return limit, np.fmax(np.abs(limit - s1), off_line)


def known(error: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Where an extrapolated eigenvalue's error estimate meets LIMIT_RTOL (or LIMIT_ATOL): a bool array."""
    error, sigma = np.asarray(error, float), np.asarray(sigma)
    return (error <= LIMIT_RTOL * np.abs(sigma)) | (error <= LIMIT_ATOL)
