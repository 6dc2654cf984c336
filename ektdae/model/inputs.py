"""Checks of what a user passes to solve, trace and sweep: one place for the chute, the given Q or p and the branch.

Each check returns the value as a float (or the branch string) or raises ValueError saying what was
expected. Any real number type is accepted (int, float, numpy scalars: numbers.Real); bool is refused.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

BRANCHES = ("high", "low")
DEFAULT_SEGMENTS = (3, 4)  # (m_bed, m_coll): shooting segments in the bed and in the collisional flow


def real(name: str, value: Any) -> float:
    """value as a finite float; ValueError unless it is a real number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} = {value!r} must be a real number, not {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r} must be finite")
    return v


def positive(name: str, value: Any, what: str = "") -> float:
    """A positive finite real number (what: a few words on what it is, for the message)."""
    v = real(name, value)
    if v <= 0:
        raise ValueError(f"{name} = {value!r} must be positive{' (' + what + ')' if what else ''}")
    return v


def check_R(R: Any) -> float:
    """The half width of the chute, in particle diameters."""
    return positive("R", R, "the half width of the chute, in particle diameters")


def check_branch(branch: Any) -> str:
    """'high' (dense, high pressure) or 'low' (dilute, low pressure)."""
    if branch not in BRANCHES:
        raise ValueError(f"branch = {branch!r} must be 'high' or 'low'")
    return str(branch)


def check_given(Q: Any, p: Any) -> tuple[str, float]:
    """Exactly one of Q (total flow rate) or p (wall pressure): ("Q" or "p", its value)."""
    if (Q is None) == (p is None):
        raise ValueError("give exactly one of Q (total flow rate) or p (wall pressure)")
    if Q is not None:
        return "Q", positive("Q", Q, "the total flow rate over the half width")
    return "p", positive("p", p, "the wall pressure")


def check_solve_inputs(R: Any, Q: Any, p: Any, branch: Any) -> tuple[float, str, float, str]:
    """The inputs of one solve: (R, "Q" or "p", its value, branch)."""
    R = check_R(R)
    given, target = check_given(Q, p)
    return R, given, target, check_branch(branch)


def check_segments(segments: Any) -> tuple[int, int]:
    """(m_bed, m_coll), the shooting segments of the bed and of the collisional flow (None: the defaults)."""
    if segments is None:
        return DEFAULT_SEGMENTS
    ok = isinstance(segments, tuple | list) and len(segments) == 2
    ok = ok and all(isinstance(m, numbers.Integral) and not isinstance(m, bool) and m >= 1 for m in segments)
    if not ok:
        raise ValueError(
            f"segments = {segments!r} must be a pair (m_bed, m_coll) of integers >= 1, e.g. {DEFAULT_SEGMENTS}"
        )
    return int(segments[0]), int(segments[1])


def check_p_start(p_start: Any) -> float | None:
    """The wall pressure where a trace starts: None (the default, 0.1 R) or a positive finite number."""
    if p_start is None:
        return None
    return positive("p_start", p_start, "the wall pressure of the first point of the trace")
