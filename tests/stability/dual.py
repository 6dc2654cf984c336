"""Forward-mode differentiation by dual numbers a + b e (e^2 = 0), for the independent linearisation.

A `Dual` carries a value and one derivative. Duals nest: the components of a Dual of level 1 may be Duals of
level 0, which gives second derivatives (a + b e1 + c e2 + d e1 e2) and partial derivatives in two variables.
A Dual of a higher level treats lower levels (and numpy arrays) as constants, so two variables never mix.
Components are numpy arrays, real or complex: a complex step (an imaginary perturbation of the inputs) runs
through every operation, which is what `nonlinear_residual` uses for the first-order part in eps.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


class Dual:
    """a + b e, e^2 = 0, at a nesting level (higher levels are outer variables)."""

    __slots__ = ("a", "b", "level")
    __array_ufunc__ = None  # numpy arrays and scalars defer to the reflected operators below

    def __init__(self, a, b, level: int = 0):
        self.a, self.b, self.level = a, b, level

    def _split(self, other) -> tuple[object, object]:
        """other as (value, derivative) at this level: a Dual of this level, or a constant."""
        if isinstance(other, Dual) and other.level == self.level:
            return other.a, other.b
        return other, 0.0

    def _outer(self, other) -> bool:
        """Whether self is the outer variable of the pair (other of a lower level or not a Dual)."""
        return not (isinstance(other, Dual) and other.level > self.level)

    def __add__(self, o):
        if not self._outer(o):
            return o.__radd__(self)
        a, b = self._split(o)
        return Dual(self.a + a, self.b + b, self.level)

    __radd__ = __add__

    def __neg__(self):
        return Dual(-self.a, -self.b, self.level)

    def __sub__(self, o):
        return self + (-o)

    def __rsub__(self, o):
        return (-self) + o

    def __mul__(self, o):
        if not self._outer(o):
            return o.__rmul__(self)
        a, b = self._split(o)
        return Dual(self.a * a, self.a * b + self.b * a, self.level)

    __rmul__ = __mul__

    def __truediv__(self, o):
        if not self._outer(o):
            return o.__rtruediv__(self)
        a, b = self._split(o)
        return Dual(self.a / a, (self.b * a - self.a * b) / (a * a), self.level)

    def __rtruediv__(self, o):  # o / self, o a constant at this level
        return Dual(o / self.a, -o * self.b / (self.a * self.a), self.level)

    def __pow__(self, c: float):
        if isinstance(c, Dual):
            raise TypeError("a Dual exponent is not needed here")
        if c == 2:
            return self * self
        return Dual(self.a**c, c * self.a ** (c - 1) * self.b, self.level)


def sqrt(x):
    if isinstance(x, Dual):
        r = sqrt(x.a)
        return Dual(r, x.b / (2 * r), x.level)
    return np.sqrt(x)


def exp(x):
    if isinstance(x, Dual):
        e = exp(x.a)
        return Dual(e, e * x.b, x.level)
    return np.exp(x)


def log(x):
    if isinstance(x, Dual):
        return Dual(log(x.a), x.b / x.a, x.level)
    return np.log(x)


def linear(x, fn: Callable[[np.ndarray], np.ndarray]):
    """A linear map of the arrays (e.g. differentiation along x) applied to every component."""
    if isinstance(x, Dual):
        return Dual(linear(x.a, fn), linear(x.b, fn), x.level)
    return fn(np.asarray(x) if not np.isscalar(x) else x)


def real_value(x) -> np.ndarray:
    """The innermost value's real part (the base state's value, for choosing a branch or a sign)."""
    while isinstance(x, Dual):
        x = x.a
    return np.real(x)


def variable(value, level: int):
    """The independent variable of a level at `value`: value + e."""
    return Dual(value, np.ones_like(np.asarray(real_value(value), dtype=float)), level)


def derivative(y, level: int):
    """d/d(the variable of `level`) of y (zero if y does not depend on it)."""
    if isinstance(y, Dual):
        if y.level == level:
            return y.b
        if y.level > level:
            return Dual(derivative(y.a, level), derivative(y.b, level), y.level)
    return 0.0 * real_value(y)


def value(y, level: int):
    """y with the variable of `level` set to zero (its value part)."""
    if isinstance(y, Dual):
        if y.level == level:
            return y.a
        if y.level > level:
            return Dual(value(y.a, level), value(y.b, level), y.level)
    return y
