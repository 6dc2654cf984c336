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
    from .chute.families import trace
    from .engine.tolerances import Tolerances
    from .errors import SolveError
    from .model.params import Params
    from .results.dataset import open_dataset, params_of
    from .runs.stability_runs import absolute_instability, stability
    from .runs.sweep import sweep
    from .solver import check, solve
    from .stability import spatial_growth
    from .views.plotting import plot

#: public name -> the module that defines it
_PUBLIC = {
    "Params": "model.params",
    "SolveError": "errors",
    "Tolerances": "engine.tolerances",
    "absolute_instability": "runs.stability_runs",
    "check": "solver",
    "open_dataset": "results.dataset",
    "params_of": "results.dataset",
    "plot": "views.plotting",
    "solve": "solver",
    "spatial_growth": "stability",
    "stability": "runs.stability_runs",
    "sweep": "runs.sweep",
    "trace": "chute.families",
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
    """`ektdae.stability` is a function named like its subpackage: importing the subpackage sets the package
    attribute to the module, so the function (from the module _PUBLIC names) is put back on access."""

    def __getattribute__(self, name: str):
        value = super().__getattribute__(name)
        if name in _PUBLIC and isinstance(value, types.ModuleType) and value.__name__ == f"{__name__}.{name}":
            value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
            super().__setattr__(name, value)
        return value


sys.modules[__name__].__class__ = _Package
