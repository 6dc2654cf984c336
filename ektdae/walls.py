"""Bumpy-wall conditions (4.1)-(4.4) evaluated on a collisional end state."""

from __future__ import annotations

import math

import numpy as np

from ._generated import wall as _wall
from .params import Params


def wall_residuals(Y: np.ndarray, params: Params) -> tuple[float, float]:
    """(slip (4.1), energy (4.3)) residuals at the wall state Y = (x, s, u, z, lw, I)."""
    return _wall.residuals(*Y[:5].tolist(), *params.kernel_args, params.theta)


def wall_jacobian(Y: np.ndarray, params: Params) -> np.ndarray:
    """d(slip, energy)/dY, a (2, 6) matrix (I does not enter)."""
    J = np.zeros((2, 6))
    J[:, :5] = np.asarray(_wall.jac(*Y[:5].tolist(), *params.kernel_args, params.theta)).reshape(2, 5)
    return J


def wall_quantities(Y: np.ndarray, params: Params) -> dict[str, float]:
    """f (4.2), D (4.4), L_b and u'_b at the wall."""
    return dict(zip(_wall.EXTRAS, _wall.extras(*Y[:5].tolist(), *params.kernel_args, params.theta), strict=True))


def slip_velocity(Y: np.ndarray, params: Params) -> float:
    """The u_b that satisfies (4.1) for the rest of the wall state (the slip residual is linear in u)."""
    Y0 = np.array(Y[:6], dtype=float)
    Y0[2] = 0.0
    slip0, _ = wall_residuals(Y0, params)
    return -slip0 * math.exp(Y0[4])
