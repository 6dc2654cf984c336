"""Wall conditions on a collisional end state: Richman's bumpy wall (4.1)-(4.4) or the model variant's wall.

The kernels are the model's (``params.kernels.wall``) with its trailing arguments ``params.wall_args``.
"""

from __future__ import annotations

import math

import numpy as np

from .params import Params


def wall_residuals(Y: np.ndarray, params: Params) -> tuple[float, float]:
    """(slip, energy) residuals at the wall state Y = (x, s, u, z, lw, I): (4.1), (4.3) for Richman's wall."""
    return params.kernels.wall.residuals(*Y[:5].tolist(), *params.wall_args)


def wall_jacobian(Y: np.ndarray, params: Params) -> np.ndarray:
    """d(slip, energy)/dY, a (2, 6) matrix (I does not enter)."""
    J = np.zeros((2, 6))
    J[:, :5] = np.asarray(params.kernels.wall.jac(*Y[:5].tolist(), *params.wall_args)).reshape(2, 5)
    return J


def wall_quantities(Y: np.ndarray, params: Params) -> dict[str, float]:
    """The wall's derived quantities: D (the wall dissipation) and u'_b for every wall, and f (4.2) and L_b for
    Richman's, the friction |s_b| / u_b for Johnson & Jackson's."""
    wall = params.kernels.wall
    return dict(zip(wall.EXTRAS, wall.extras(*Y[:5].tolist(), *params.wall_args), strict=True))


def slip_velocity(Y: np.ndarray, params: Params) -> float:
    """The u_b that satisfies the slip condition for the rest of the wall state.

    Every wall's slip residual is u / w plus terms free of u (symbolic/wall.py, symbolic/variants.py).
    """
    Y0 = np.array(Y[:6], dtype=float)
    Y0[2] = 0.0
    slip0, _ = wall_residuals(Y0, params)
    return -slip0 * math.exp(Y0[4])
