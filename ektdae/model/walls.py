"""Wall conditions on a collisional end state: Richman's bumpy wall (4.1)-(4.4) or the model variant's wall.

The kernels are the model's (``params.kernels.wall``) with its trailing arguments ``params.wall_args``.
"""

from __future__ import annotations

import math

import numpy as np

from .params import Params
from .state import N_STATE, State

#: The state components the wall kernels take, in their argument order (x, s, u, z, lw): every state but the
#: partial flow rate I, which no wall condition reads (symbolic/wall.py).
WALL_STATE = (State.X, State.S, State.U, State.Z, State.LW)
#: The wall's two conditions, in the order of the kernels' residuals.
WALL_ROWS = ("slip", "energy")


def _wall_args(Y: np.ndarray) -> list[float]:
    return [float(Y[i]) for i in WALL_STATE]


def wall_residuals(Y: np.ndarray, params: Params) -> tuple[float, float]:
    """(slip, energy) residuals at the wall state Y = (x, s, u, z, lw, I): (4.1), (4.3) for Richman's wall."""
    return params.kernels.wall.residuals(*_wall_args(Y), *params.wall_args)


def wall_jacobian(Y: np.ndarray, params: Params) -> np.ndarray:
    """d(slip, energy)/dY, a (2, 6) matrix (I does not enter)."""
    J = np.zeros((len(WALL_ROWS), N_STATE))
    dJ = np.asarray(params.kernels.wall.jac(*_wall_args(Y), *params.wall_args))
    J[:, list(WALL_STATE)] = dJ.reshape(len(WALL_ROWS), len(WALL_STATE))
    return J


def wall_quantities(Y: np.ndarray, params: Params) -> dict[str, float]:
    """The wall's derived quantities: D (the wall dissipation) and u'_b for every wall, and f (4.2) and L_b for
    Richman's, the friction |s_b| / u_b for Johnson & Jackson's."""
    wall = params.kernels.wall
    return dict(zip(wall.EXTRAS, wall.extras(*_wall_args(Y), *params.wall_args), strict=True))


def slip_velocity(Y: np.ndarray, params: Params) -> float:
    """The u_b that satisfies the slip condition for the rest of the wall state.

    Every wall's slip residual is u / w plus terms free of u (symbolic/wall.py, symbolic/variants.py).
    """
    Y0 = np.array(Y[:N_STATE], dtype=float)
    Y0[State.U] = 0.0
    slip0, _ = wall_residuals(Y0, params)
    return -slip0 * math.exp(Y0[State.LW])
