"""ektdae: extended kinetic theory of dense granular flow in a vertical chute with bumpy walls.

The public names are loaded on first use (PEP 562), so that `import ektdae` and `ektdae --help` stay
quick: the solver (scikit-sundae, scipy, numba), xarray and matplotlib are imported when needed.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING

from ._version import __version__

if TYPE_CHECKING:  # for type checkers and readers: what each public name is
    from .check import check
    from .dataset import open_dataset, params_of
    from .errors import SolveError
    from .families import trace
    from .params import Params
    from .plotting import plot
    from .solver import solve
    from .stability import absolute_instability, spatial_growth, stability
    from .sweep import sweep
    from .tolerances import Tolerances

#: public name -> the module that defines it
_PUBLIC = {
    "Params": "params",
    "SolveError": "errors",
    "absolute_instability": "stability",
    "Tolerances": "tolerances",
    "check": "check",
    "open_dataset": "dataset",
    "params_of": "dataset",
    "plot": "plotting",
    "solve": "solver",
    "spatial_growth": "stability",
    "stability": "stability",
    "sweep": "sweep",
    "trace": "families",
}

__all__ = [
    "Params",
    "SolveError",
    "Tolerances",
    "__version__",
    "absolute_instability",
    "check",
    "open_dataset",
    "params_of",
    "plot",
    "solve",
    "spatial_growth",
    "stability",
    "sweep",
    "trace",
]
assert set(__all__) == {"__version__", *_PUBLIC}


def __getattr__(name: str):
    if name in _PUBLIC:
        value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
        globals()[name] = value  # loaded once
        return value
    raise AttributeError(f"module 'ektdae' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))


class _Package(types.ModuleType):
    """`ektdae.check`, `ektdae.stability` and `ektdae.sweep` are functions named like their modules: importing
    the module sets the package attribute to the module, so the function is put back on access."""

    def __getattribute__(self, name: str):
        value = super().__getattribute__(name)
        if name in _PUBLIC and isinstance(value, types.ModuleType) and value.__name__ == f"{__name__}.{name}":
            value = getattr(value, name)
            super().__setattr__(name, value)
        return value


sys.modules[__name__].__class__ = _Package
