"""Chebyshev collocation on an interval [a, b]: Gauss-Lobatto nodes, differentiation, interpolation, quadrature."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np


def _cheb(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Lobatto nodes xi_j = cos(pi j / n), j = 0..n, and the differentiation matrix (Trefethen 2000)."""
    j = np.arange(n + 1)
    xi = np.cos(np.pi * j / n)
    c = np.where((j == 0) | (j == n), 2.0, 1.0) * (-1.0) ** j
    dX = xi[:, None] - xi[None, :]
    D = np.outer(c, 1.0 / c) / (dX + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))  # negative sum trick: rows of D annihilate constants exactly
    return xi, D


def barycentric_matrix(nodes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The matrix that maps values at `nodes` to the values of their interpolating polynomial at `points`."""
    diff = nodes[:, None] - nodes[None, :]
    np.fill_diagonal(diff, 1.0)
    lam = 1.0 / np.prod(diff, axis=1)  # barycentric weights (fine for the Chebyshev-like nodes used here)
    d = points[:, None] - nodes[None, :]
    exact = np.isclose(d, 0.0, atol=1e-14 * max(1.0, float(np.max(np.abs(nodes)))))
    d[exact] = 1.0
    M = lam[None, :] / d
    M /= M.sum(axis=1, keepdims=True)
    rows = np.nonzero(exact.any(axis=1))[0]
    M[rows] = exact[rows].astype(float)
    return M


@dataclass(frozen=True)
class Chebyshev:
    """n + 1 Gauss-Lobatto nodes on [a, b], increasing from a to b, and the operators on them.

    The volume fraction lives on the n - 1 interior nodes (a polynomial of degree n - 2: the P_N - P_{N-2}
    pairing, which has no spurious pressure mode; docs/stability.md); `E` extends it to all nodes.
    """

    n: int
    a: float
    b: float
    #: None: the nodes are linear in y. A point y0 < a: the nodes are linear in s = ((y - y0) / (b - y0))^(1/2),
    #: for functions analytic in s, i.e. like (y - y0)^(1/2) next to a (the layer next to a bed surface close to
    #: the singular line of 3.11, `base.layer_pieces`).
    origin: float | None = None

    @cached_property
    def _xi_D(self) -> tuple[np.ndarray, np.ndarray]:
        return _cheb(self.n)

    @cached_property
    def _s0(self) -> float:
        """The mapped coordinate s at a (it is 1 at b)."""
        return math.sqrt((self.a - self.origin) / (self.b - self.origin))

    def _s_nodes(self) -> np.ndarray:
        return self._s0 + (1.0 - self._s0) * (1.0 - self._xi_D[0]) / 2.0

    @cached_property
    def _dy_dxi(self) -> np.ndarray:
        """|dy/dxi| at the nodes of a mapped grid (xi = cos(pi j / n); y increases as xi decreases)."""
        return (self.b - self.origin) * self._s_nodes() * (1.0 - self._s0)

    @cached_property
    def y(self) -> np.ndarray:
        xi = self._xi_D[0]
        if self.origin is None:
            return self.a + (self.b - self.a) * (1.0 - xi) / 2.0
        s = self._s_nodes()
        y = self.origin + (self.b - self.origin) * s * s
        y[0], y[-1] = self.a, self.b
        return y

    @cached_property
    def D(self) -> np.ndarray:
        """d/dy on the nodes."""
        if self.origin is None:
            return -2.0 / (self.b - self.a) * self._xi_D[1]
        return -self._xi_D[1] / self._dy_dxi[:, None]

    @cached_property
    def D2(self) -> np.ndarray:
        return self.D @ self.D

    @cached_property
    def interior(self) -> np.ndarray:
        return np.arange(1, self.n)

    @cached_property
    def E(self) -> np.ndarray:
        """Values at all nodes of the degree n - 2 polynomial through values at the interior nodes."""
        xi = self._xi_D[0]
        return barycentric_matrix(xi[1:-1], xi)

    @cached_property
    def weights(self) -> np.ndarray:
        """Clenshaw-Curtis weights on the nodes (exact for polynomials of degree n)."""
        n = self.n
        theta = np.pi * np.arange(n + 1) / n
        w = np.zeros(n + 1)
        v = np.ones(n - 1)
        if n % 2 == 0:
            w[0] = w[n] = 1.0 / (n * n - 1)
            for k in range(1, n // 2):
                v -= 2.0 * np.cos(2 * k * theta[1:-1]) / (4 * k * k - 1)
            v -= np.cos(n * theta[1:-1]) / (n * n - 1)
        else:
            w[0] = w[n] = 1.0 / (n * n)
            for k in range(1, (n - 1) // 2 + 1):
                v -= 2.0 * np.cos(2 * k * theta[1:-1]) / (4 * k * k - 1)
        w[1:-1] = 2.0 * v / n
        return w * (self.b - self.a) / 2.0 if self.origin is None else w * self._dy_dxi

    def interpolate(self, values: np.ndarray, points: np.ndarray) -> np.ndarray:
        """The interpolating polynomial of node values (last axis... first axis = nodes) at points in [a, b]."""
        if self.origin is not None:
            s = np.sqrt((np.asarray(points, float) - self.origin) / (self.b - self.origin))
            xi_p = 1.0 - 2.0 * (s - self._s0) / (1.0 - self._s0)
        else:
            xi_p = 1.0 - 2.0 * (np.asarray(points, float) - self.a) / (self.b - self.a)
        return barycentric_matrix(self._xi_D[0], xi_p) @ values
