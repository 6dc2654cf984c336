"""The response of one branch to a wavepacket by quadrature, for checks of the saddle search that do not use it.

I(v, t) = integral of W(k) exp(t [sigma(k) + i k v]) dk along a line k = k_r + i k_i (k_i = 0: the real axis):
the response along the ray x = v t of one branch to the initial wavepacket whose spectrum is the Gaussian
W(k) = exp(-(k - c)^2 / (2 w^2)) (entire: it changes the prefactor, not the growth rate along a ray, and it keeps
the far ends and the branch's mirror half out of the integral). The branch is sampled by continuity
(`saddle.follow`, its value and d sigma/dk at each kept solve), interpolated by cubic Hermite polynomials and
integrated by the trapezoidal rule on a fine grid.

Steepest descent: |I| ~ |W| (2 pi / (|sigma''| t))^(1/2) exp(lambda(v) t), so the growth rate along the ray is
lambda = [ln|I(t2)| - ln|I(t1)| + ln(t2/t1) / 2] / (t2 - t1), without sigma'' (`ray_growth_rate`).

What it shares with the saddle search: the pencil, the local solves and the branch following (and, on a line
through k0, the line). Not the Newton on d sigma/dk, the pinching test or the ray saddles.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from ektdae.stability.pencil import Eigenpair, Pencil
from ektdae.stability.saddle import follow


def sample(pencil: Pencil, pair: Eigenpair, k_to: complex, step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The branch of `pair` along the segment to k_to, every kept solve no farther than `step` apart: (k, sigma,
    d sigma/dk) at the solves, from pair.k on."""
    path: list[Eigenpair] = [pair]
    follow(pencil, pair, k_to, max_steps=100000, path=path, longest=step / abs(k_to - pair.k))
    return (np.array([p.k for p in path]), np.array([p.sigma for p in path]), np.array([p.slope for p in path]))


def log_packet(k: np.ndarray, sigma: np.ndarray, slope: np.ndarray, v: float, t: float, centre: float,
               width: float, points: int = 40001) -> float:  # fmt: skip
    """ln|integral of W(k) exp(t [sigma + i k v]) dk_r| over the sampled stretch of a horizontal line (the largest
    exponent factored out, so that neither exp(t sigma) overflows nor underflows)."""
    order = np.argsort(k.real)
    kr, sig, d = k.real[order], sigma[order], slope[order]  # d sigma/dk = d sigma/dk_r along the line
    spline = CubicHermiteSpline(kr, sig, d)
    x = np.linspace(kr[0], kr[-1], points)
    kk = x + 1j * k.imag[0]
    exponent = t * (spline(x) + 1j * kk * v) - (kk - centre) ** 2 / (2.0 * width**2)
    top = float(np.max(exponent.real))
    return top + math.log(abs(complex(np.trapezoid(np.exp(exponent - top), x))))


def ray_growth_rate(samples, v: float, t1: float, t2: float, centre: float, width: float) -> float:
    """The growth rate along the ray x = v t from the quadrature at two times (module doc)."""
    a, b = (log_packet(*samples, v, t, centre, width) for t in (t1, t2))
    return (b - a + 0.5 * math.log(t2 / t1)) / (t2 - t1)
