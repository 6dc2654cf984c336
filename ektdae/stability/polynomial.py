"""The operator as a polynomial in the wavenumber, assembled once per base state and parity.

`discretise` is a polynomial of degree 2 in K = i k in every entry (the generated coefficients multiply K^0,
K^1, K^2; the boundary, join and surface rows are at most linear in K), and B does not depend on k. So
A(k) = A0 + K A1 + K^2 A2 follows exactly from the assembly at K = 0, 1 and -1, and each further wavenumber
costs three matrix sums instead of an assembly (docs/stability.md, "Speed").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import BaseState
from .operator import Discretisation, discretise


@dataclass
class OperatorPolynomial:
    """A(k) = A0 + K A1 + K^2 A2 with K = i k, and B, of one base state and parity."""

    A0: np.ndarray
    A1: np.ndarray
    A2: np.ndarray
    template: Discretisation  # at k = 0: the layout, B, the algebraic rows and the surface row

    @classmethod
    def of(cls, base: BaseState, parity: str) -> OperatorPolynomial:
        d0 = discretise(base, 0.0, parity)
        dp = discretise(base, -1j, parity)  # K = i k = +1
        dm = discretise(base, 1j, parity)  # K = -1
        return cls(d0.A, 0.5 * (dp.A - dm.A), 0.5 * (dp.A + dm.A) - d0.A, d0)

    def at(self, k: float) -> Discretisation:
        """The discretisation at wavenumber k (equal to `discretise(base, k, parity)` to rounding)."""
        K = 1j * k
        A = self.A0 + K * self.A1 + (K * K) * self.A2
        t = self.template
        return Discretisation(A, t.B, t.layouts, t.nodes, t.algebraic, t.eliminated, t.surface, k, t.parity, t.follow)
