"""A result's variables and attributes before they are an xarray Dataset.

`ektdae solve` on the command line verifies and prints a solution without importing xarray and pandas (0.35-0.4 s
of the command's 1.7 s, docs/performance.md); the Dataset is made (`Record.to_dataset`) where one is returned
or written. A Record reads like the Dataset it becomes, for what `check`, `dataset.annotate`, `params_of` and
the summaries use: ``rec[name].values``, ``.dims``, ``.dtype``, ``.attrs``, ``float(rec[name])``,
``rec.attrs``, ``rec.variables``, ``rec.data_vars``, ``name in rec``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import xarray as xr


@dataclass
class Variable:
    """One variable: its dimensions, its values (as xarray will hold them) and its attributes."""

    dims: tuple[str, ...]
    values: np.ndarray
    attrs: dict[str, Any] = field(default_factory=dict)

    @property
    def dtype(self) -> np.dtype:
        return self.values.dtype

    def __float__(self) -> float:
        return float(self.values)

    def __int__(self) -> int:
        return int(self.values)


def _variable(spec: tuple | np.ndarray, name: str) -> Variable:
    """A Variable from what xarray's constructor takes: (dims, values[, attrs]), or for a coordinate its values
    alone (a dimension coordinate named by itself)."""
    if isinstance(spec, np.ndarray):
        spec = (name, spec)
    dims, values, *attrs = spec
    dims = (dims,) if isinstance(dims, str) else tuple(dims)
    return Variable(dims, np.asarray(values), dict(attrs[0]) if attrs else {})


class Record:
    """Data variables and coordinates (in xarray's constructor form) with global attributes; `to_dataset`
    makes the xarray Dataset that holds the same values, dims and attributes in the same order."""

    def __init__(self, data: dict[str, tuple], coords: dict[str, tuple | np.ndarray], attrs: dict[str, Any]):
        self.data_vars = {name: _variable(spec, name) for name, spec in data.items()}
        self.coords = {name: _variable(spec, name) for name, spec in coords.items()}
        self.attrs = dict(attrs)

    @property
    def variables(self) -> dict[str, Variable]:
        """Every variable, data variables first and then the coordinates, as xarray orders them."""
        return {**self.data_vars, **self.coords}

    def __getitem__(self, name: str) -> Variable:
        if name in self.data_vars:
            return self.data_vars[name]
        return self.coords[name]  # KeyError naming it where neither has it, as a Dataset raises

    def __contains__(self, name: object) -> bool:
        return name in self.data_vars or name in self.coords

    def __iter__(self) -> Iterator[str]:
        return iter(self.data_vars)

    def to_dataset(self) -> xr.Dataset:
        """The xarray Dataset (xarray is imported here, on first use)."""
        import xarray as xr

        def spec(v: Variable) -> tuple:
            return (v.dims, v.values, dict(v.attrs))

        data = {name: spec(v) for name, v in self.data_vars.items()}
        coords = {name: spec(v) for name, v in self.coords.items()}
        return xr.Dataset(data, coords=coords, attrs=dict(self.attrs))
