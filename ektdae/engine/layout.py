"""The shooting problem's unknowns, drawn once: the head unknowns by name, the joins of the segments with the
state components they hold, and the parametrising condition (Q, p, x0 or the bed onset)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..model.state import State
from .integrate import (
    BED,
    COLLISIONAL,
    REGIONS,
)

#: The rows of F after the joins, in this order, none of them divided by a state scale: the wall's slip
#: and energy conditions (4.1)-(4.4) (already relative, `walls.wall_residuals`) and the condition row.
UNSCALED_TAIL = ("wall slip", "wall energy", "condition")


#: The parametrising equation: I(R) = Q; ln p = ln P; x0 = ln(nu_c - nu(0)) given; bed onset.
CONDITION_KINDS = ("Q", "p", "x0", "onset")


#: Head unknowns (before the joins) of each layout.
HEAD_NO_BED = ("x0", "u0", "lnP")


HEAD_BED = ("lw0", "u0", "h2", "lw_i")


@dataclass(frozen=True)
class Condition:
    """The parametrising equation of a shooting problem: its kind (CONDITION_KINDS) and value.

    "Q": I(R) = value; "p": the wall pressure is value; "x0" (no bed): ln(nu_c - nu(0)) = value;
    "onset" (no bed): nu(0) = nu_c - eps_i, the value unused.
    """

    kind: str
    value: float = math.nan

    def __post_init__(self) -> None:
        if self.kind not in CONDITION_KINDS:
            raise ValueError(f"condition kind {self.kind!r} must be one of {CONDITION_KINDS}")


@dataclass(frozen=True)
class Join:
    """Unknowns X[unknowns] hold the state `components` at the end of segment `segment`.

    `surface` marks the bed surface: the bed's end feeds the start of the collisional flow.
    """

    segment: int
    unknowns: slice
    components: tuple[int, ...]
    surface: bool = False


@dataclass(frozen=True)
class UnknownLayout:
    """The one owner of the unknown vector X: head unknowns by name, then the joins in segment order."""

    has_bed: bool
    m_bed: int
    m_coll: int

    @property
    def head(self) -> tuple[str, ...]:
        return HEAD_BED if self.has_bed else HEAD_NO_BED

    def index(self, name: str) -> int:
        """Position of a head unknown (e.g. "h2", "lnP") in X."""
        return self.head.index(name)

    @property
    def n_segments(self) -> int:
        return (self.m_bed if self.has_bed else 0) + self.m_coll

    def region(self, i: int) -> str:
        return BED if self.has_bed and i < self.m_bed else COLLISIONAL

    @cached_property
    def joins(self) -> tuple[Join, ...]:
        """joins[j] is fed by segment j and starts segment j + 1."""
        out: list[Join] = []
        k = len(self.head)
        for i in range(self.n_segments - 1):
            surface = self.has_bed and i == self.m_bed - 1
            if surface:  # x = ln eps_i is fixed on the collisional side: (s, u, z, I) only
                comps = (State.S, State.U, State.Z, State.I)
            else:
                comps = REGIONS[self.region(i)].differential
            comps = tuple(int(c) for c in comps)
            out.append(Join(i, slice(k, k + len(comps)), comps, surface))
            k += len(comps)
        return tuple(out)

    @property
    def n(self) -> int:
        return self.joins[-1].unknowns.stop if self.joins else len(self.head)

    def residual_divisors(self, scales: np.ndarray) -> np.ndarray:
        """What each shooting residual is divided by: the state scale of a continuity row, else 1.

        In the order of `ShootingSystem.evaluate`'s F: per join the bed-surface row (unscaled) and the
        component rows, then the two wall rows and the condition row.
        """
        d: list[float] = []
        for join in self.joins:
            if join.surface:
                d.append(1.0)
            d.extend(float(scales[c]) for c in join.components)
        d.extend(1.0 for _ in UNSCALED_TAIL)
        return np.asarray(d)


@dataclass(frozen=True)
class ShootingProblem:
    """One multiple-shooting problem: the chute, the layout of its unknowns and its parametrising condition."""

    R: float
    unknowns: UnknownLayout
    condition: Condition

    @property
    def has_bed(self) -> bool:
        return self.unknowns.has_bed

    @property
    def n(self) -> int:
        return self.unknowns.n

    def with_condition(self, condition: Condition) -> ShootingProblem:
        return ShootingProblem(self.R, self.unknowns, condition)


def problem(R: float, has_bed: bool, condition: Condition, segments: tuple[int, int]) -> ShootingProblem:
    """A ShootingProblem with (m_bed, m_coll) = segments."""
    return ShootingProblem(float(R), UnknownLayout(has_bed, int(segments[0]), int(segments[1])), condition)
