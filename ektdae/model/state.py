"""Names of the six state components shared by both regions (symbolic/regions.py)."""

from __future__ import annotations

from enum import IntEnum


class State(IntEnum):
    """Index of each state component.

    V is x = ln(nu_c - nu) in the collisional flow and nu in the bed; S the shear stress, U the mean
    velocity, Z = q / T, LW = ln w, I the partial flow rate int_0^y nu u dy.
    """

    V = 0
    X = 0  # collisional: x = ln(nu_c - nu) (an alias of V)
    NU = 0  # bed: the volume fraction nu, algebraic there (an alias of V)
    S = 1
    U = 2
    Z = 3
    LW = 4
    I = 5  # noqa: E741


N_STATE = len(State)
