"""Steady plane shear between two walls without gravity: the second geometry (docs/validation.md).

`problem` (the wall, the parameters with the plane-shear kernels, the case), `solve` (shooting and Newton),
`result` (the labelled Dataset) and `check` (its identities recomputed from the Dataset alone).
"""

from .check import check_plane_shear, identity_errors
from .problem import BUMPY, GEOMETRY, ImposedWall
from .result import full_gap
from .solve import solve_plane_shear

__all__ = ["BUMPY", "GEOMETRY", "ImposedWall", "check_plane_shear", "full_gap", "identity_errors", "solve_plane_shear"]
