"""ektdae: extended kinetic theory of dense granular flow in a vertical chute with bumpy walls."""

from __future__ import annotations

from ._version import __version__
from .check import check
from .dataset import open_dataset, params_of
from .errors import SolveError
from .families import trace
from .params import Params
from .plotting import plot
from .solver import solve
from .sweep import sweep
from .tolerances import Tolerances

__all__ = [
    "Params",
    "SolveError",
    "Tolerances",
    "__version__",
    "check",
    "open_dataset",
    "params_of",
    "plot",
    "solve",
    "sweep",
    "trace",
]
