"""Linear stability of the steady chute flows (docs/stability.md).

`stability` is the public entry (``ektdae.stability``); `base_state` and `discretise` give the base state on the
collocation nodes and the discretised operator (A, B, nodes, layout) for other uses (a time integration).
"""

from __future__ import annotations

from .api import stability
from .base import BaseState, base_state
from .operator import Discretisation, discretise, reduce
from .steady import Steady, steady_of, steady_points

__all__ = [
    "BaseState",
    "Discretisation",
    "Steady",
    "base_state",
    "discretise",
    "reduce",
    "stability",
    "steady_of",
    "steady_points",
]
