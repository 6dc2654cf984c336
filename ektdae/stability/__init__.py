"""Linear stability of the steady chute flows (docs/stability.md).

`stability` is the entry for one steady solution or a family in one process (``ektdae.stability`` runs a
family as jobs of the runner), `absolute_instability` and `spatial_growth` those of the open-flow analysis of
one solution (docs/stability.md, "Open flows"; a family: ``ektdae.absolute_instability``); `base_state` and
`discretise` give the base state on the collocation nodes and the discretised operator (A, B, nodes, layout) for
other uses (a time integration).
"""

from __future__ import annotations

from .absolute import absolute_instability, spatial_growth
from .api import stability
from .base import BaseState, base_state
from .operator import Discretisation, discretise, reduce
from .steady import Steady, steady_of, steady_points

__all__ = [
    "BaseState",
    "absolute_instability",
    "Discretisation",
    "Steady",
    "base_state",
    "discretise",
    "reduce",
    "spatial_growth",
    "stability",
    "steady_of",
    "steady_points",
]
