"""Saddle points of sigma(k) and the pinching test, on any `Pencil` (docs/stability.md, "Open flows").

A branch sigma(k) is followed by continuity: from one local solve to the next along a segment in the complex k
plane, a step is kept where the new eigenvector overlaps the previous one (`OVERLAP_MIN`) and the two values and
slopes agree with the trapezoidal rule, sigma_b - sigma_a = (sigma'_a + sigma'_b) (k_b - k_a) / 2 to
`TRAPEZOID_TOL` of the change (an eigenvalue of another branch nearby fails one or the other); else the step is
halved. The saddle: Newton on d sigma/dk = 0, with d2 sigma/dk2 from a central difference of the eigenvector
formula. The pinching test follows the two spatial branches k(sigma) that meet at k0, from sigma0 + delta
(k = k0 +- (2 delta / sigma'')^(1/2)) to Re sigma = `re_end` at Im sigma = Im sigma0, each a root of the
quadratic eigenvalue problem in K at fixed sigma (`Pencil.spatial_pair`); the saddle pinches where they end in
opposite halves of the k plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .pencil import Eigenpair, Pencil, SpatialPair, overlap

#: Least overlap |x_a^H x_b| / (|x_a| |x_b|) of the eigenvectors of two consecutive solves of one branch.
OVERLAP_MIN = 0.9
#: Largest mismatch of the trapezoidal rule between two consecutive solves, relative to the change.
TRAPEZOID_TOL = 0.1
#: The smallest step, as a fraction of the segment, before a branch counts as lost.
MIN_FRACTION = 1e-5
#: Central-difference step of d2 sigma/dk2, relative to max(|k|, the problem's wavenumber scale).
CURVATURE_STEP = 1e-4
#: Newton on d sigma/dk = 0: converged where the step is below NEWTON_TOL of max(|k|, the wavenumber scale);
#: a step that does not reduce |d sigma/dk| is halved up to NEWTON_HALVINGS times.
NEWTON_TOL = 1e-11
NEWTON_ITERATIONS = 40
NEWTON_HALVINGS = 12
#: Where no shorter step reduces |d sigma/dk| (its rounding: the chute's eigenvalues carry ~1e-11 absolute), a
#: Newton step below NEWTON_FLOOR of max(|k|, scale) counts as converged.
NEWTON_FLOOR = 1e-7
#: Local solves one Newton run may take, and the iterations in which it must halve |d sigma/dk| (a start far
#: from any saddle is abandoned).
NEWTON_BUDGET = 80
NEWTON_STALL = 8
#: The pinching test starts its two spatial branches PINCH_SPLIT of the wavenumber scale from k0.
PINCH_SPLIT = 1e-3


class BranchLost(RuntimeError):
    """A branch could not be followed: no step short enough kept the eigenvector and the trapezoidal rule."""


def _floor(*values: complex) -> float:
    return 1e-11 * max(1.0, *(abs(v) for v in values))


def follow(
    pencil: Pencil, pair: Eigenpair, k_to: complex, max_steps: int = 400, path: list | None = None, longest: float = 1.0
) -> Eigenpair:
    """The branch of `pair` continued along the straight segment from pair.k to k_to (module doc); every kept solve
    appended to `path` if given; no step longer than the fraction `longest` of the segment."""
    k_from = pair.k
    cur, t, dt = pair, 0.0, longest
    for _ in range(max_steps):
        if t >= 1.0 - 1e-12:
            return cur
        dt = min(dt, 1.0 - t)
        k_new = k_from + (t + dt) * (k_to - k_from) if t + dt < 1.0 - 1e-12 else complex(k_to)
        dk = k_new - cur.k
        new = pencil.eigenpair(k_new, cur.sigma + cur.slope * dk, cur.x, cur.u)
        change = abs(new.sigma - cur.sigma) + 0.5 * (abs(cur.slope) + abs(new.slope)) * abs(dk)
        mismatch = abs(new.sigma - cur.sigma - 0.5 * (cur.slope + new.slope) * dk)
        if overlap(cur.x, new.x) >= OVERLAP_MIN and mismatch <= TRAPEZOID_TOL * change + _floor(new.sigma):
            cur, t, dt = new, (t + dt if k_new != k_to else 1.0), min(2.0 * dt, longest)
            if path is not None:
                path.append(cur)
        else:
            dt *= 0.5
            if dt < MIN_FRACTION:
                break
    raise BranchLost(f"the branch of sigma = {pair.sigma:.6g} at k = {pair.k:.6g} lost on the way to k = {k_to:.6g}")


@dataclass
class Saddle:
    """A saddle point k0 of one branch: d sigma/dk = 0, with sigma0 and d2 sigma/dk2 there."""

    pair: Eigenpair  # at k0
    curvature: complex  # d2 sigma/dk2 at k0
    iterations: int

    @property
    def k(self) -> complex:
        return self.pair.k

    @property
    def sigma(self) -> complex:
        return self.pair.sigma


def curvature(pencil: Pencil, pair: Eigenpair, scale: float) -> complex:
    """d2 sigma/dk2 at pair.k: the central difference of d sigma/dk (eigenvector formula) over +-h."""
    h = CURVATURE_STEP * max(abs(pair.k), scale)
    plus, minus = follow(pencil, pair, pair.k + h), follow(pencil, pair, pair.k - h)
    return (plus.slope - minus.slope) / (2.0 * h)


def find_saddle(pencil: Pencil, pair: Eigenpair, scale: float, v: float = 0.0, max_step: float = math.inf) -> Saddle:
    """Newton on d sigma/dk = -i v from `pair`, following its branch: the saddle of sigma(k) + i k v, at v = 0
    that of sigma(k). A step that does not reduce |d sigma/dk + i v| (or on which the branch is lost) is
    halved, up to NEWTON_HALVINGS times; RuntimeError if Newton fails.

    scale: the wavenumber scale of the problem (the least |k| that counts as a change of k); max_step: the
    longest Newton step.
    """
    outer = pencil.limit
    pencil.limit = pencil.solves + NEWTON_BUDGET if outer is None else min(outer, pencil.solves + NEWTON_BUDGET)
    try:
        return _newton(pencil, pair, scale, v, max_step)
    finally:
        pencil.limit = outer


def _newton(pencil: Pencil, pair: Eigenpair, scale: float, v: float, max_step: float) -> Saddle:
    cur = pair
    history = [abs(pair.slope + 1j * v)]
    for it in range(NEWTON_ITERATIONS):
        if len(history) > NEWTON_STALL and history[-1] > 0.5 * history[-1 - NEWTON_STALL]:
            raise RuntimeError(f"Newton on d sigma/dk = {-1j * v:.6g}: |d sigma/dk| not halved in {NEWTON_STALL} "
                               f"steps (at k = {cur.k:.6g})")  # fmt: skip
        c = curvature(pencil, cur, scale)
        if c == 0 or not np.isfinite(c):
            raise RuntimeError(f"d2 sigma/dk2 = {c} at k = {cur.k:.6g}: no Newton step")
        dk = -(cur.slope + 1j * v) / c
        if abs(dk) > max_step:
            dk *= max_step / abs(dk)
        residual, full = abs(cur.slope + 1j * v), abs(dk)
        for _ in range(NEWTON_HALVINGS):
            try:
                new = follow(pencil, cur, cur.k + dk)
            except BranchLost:
                dk *= 0.5
                continue
            if abs(new.slope + 1j * v) < residual or abs(dk) <= NEWTON_TOL * max(abs(cur.k), scale):
                break
            dk *= 0.5
        else:
            if full <= NEWTON_FLOOR * max(abs(cur.k), scale):  # |d sigma/dk| at its rounding: converged
                return Saddle(cur, c, it + 1)
            raise RuntimeError(f"Newton on d sigma/dk = {-1j * v:.6g} stalled at k = {cur.k:.6g}")
        cur = new
        history.append(abs(cur.slope + 1j * v))
        if abs(dk) <= NEWTON_TOL * max(abs(cur.k), scale):
            return Saddle(cur, curvature(pencil, cur, scale), it + 1)
    raise RuntimeError(f"Newton on d sigma/dk = 0 did not converge from k = {pair.k:.6g} in {NEWTON_ITERATIONS} steps")


# --- spatial branches: k(sigma) at fixed sigma ---------------------------------------------------------


def dk_dsigma(pencil: Pencil, sp: SpatialPair) -> complex:
    """dk/dsigma of a spatial root: u^H B x / (u^H T'(K) x) / i, T'(K) = A1 + 2 K A2."""
    K = 1j * sp.k
    return complex(np.vdot(sp.u, pencil.B @ sp.x) / np.vdot(sp.u, (pencil.A1 + 2.0 * K * pencil.A2) @ sp.x)) / 1j


def follow_spatial(
    pencil: Pencil, sp: SpatialPair, sigma_to: complex, max_steps: int = 400, growth: float = 2.0
) -> tuple[SpatialPair, list[SpatialPair]]:
    """The spatial root continued along the straight segment from sp.sigma to sigma_to; its path (the kept
    solves). Steps are kept as in `follow`, with the roles of k and sigma exchanged; they start at
    |sigma_to - sp.sigma| / 2^20 and grow by `growth` where kept (the root moves like (sigma - sigma0)^(1/2)
    near a saddle)."""
    s_from = sp.sigma
    cur, t, dt = sp, 0.0, 2.0**-20
    slope = dk_dsigma(pencil, cur)
    path = [cur]
    for _ in range(max_steps):
        if t >= 1.0:
            return cur, path
        dt = min(dt, 1.0 - t)
        s_new = s_from + (t + dt) * (sigma_to - s_from) if t + dt < 1.0 else complex(sigma_to)
        ds = s_new - cur.sigma
        new = pencil.spatial_pair(s_new, cur.k + slope * ds, cur.x, cur.u)
        new_slope = dk_dsigma(pencil, new)
        change = abs(new.k - cur.k) + 0.5 * (abs(slope) + abs(new_slope)) * abs(ds)
        mismatch = abs(new.k - cur.k - 0.5 * (slope + new_slope) * ds)
        if overlap(cur.x, new.x) >= OVERLAP_MIN and mismatch <= TRAPEZOID_TOL * change + _floor(new.k):
            cur, slope, t, dt = new, new_slope, t + dt, growth * dt
            path.append(cur)
        else:
            dt *= 0.5
            if dt < MIN_FRACTION * 2.0**-20:
                break
    raise BranchLost(f"the spatial root k = {sp.k:.6g} at sigma = {sp.sigma:.6g} lost on the way to {sigma_to:.6g}")


@dataclass
class Pinch:
    """The pinching evidence of a saddle: its two spatial branches at sigma0 + delta and at Re sigma = re_end."""

    start: tuple[complex, complex]  # k of the two branches at sigma0 + delta
    end: tuple[complex, complex]  # at sigma_end
    sigma_end: complex
    pinches: bool  # the two end in opposite halves of the k plane
    downstream: SpatialPair | None  # the branch that ends with Im k > 0 (k+), if they pinch
    paths: tuple[list[SpatialPair], list[SpatialPair]]


def opposite_halves(k_a: complex, k_b: complex) -> bool:
    """The pinching condition on the two end points: Im k of opposite signs, neither on the real axis."""
    return k_a.imag * k_b.imag < 0.0


def pinch_test(pencil: Pencil, saddle: Saddle, re_end: float, scale: float) -> Pinch:
    """Follow the two spatial branches that meet at the saddle from sigma0 + delta (delta > 0 real) to
    sigma_end = re_end + i Im sigma0 and say whether they end in opposite halves of the k plane.

    re_end must exceed the largest temporal growth rate over real k (no spatial root crosses the real axis
    above it), so the ends' half planes are those the branches come from (Briggs 1964; Bers 1983).
    """
    k0, s0, c = saddle.k, saddle.sigma, saddle.curvature
    if not re_end > s0.real:
        raise ValueError(f"re_end = {re_end} must exceed Re sigma0 = {s0.real}")
    split = PINCH_SPLIT * max(abs(k0), scale)
    delta = 0.5 * abs(c) * split * split
    root = np.sqrt(2.0 * delta / c)
    sigma_start = s0 + delta
    sigma_end = complex(re_end, s0.imag)
    starts, ends, paths, spatial = [], [], [], []
    for sign in (1.0, -1.0):
        sp = pencil.spatial_pair(sigma_start, k0 + sign * root, saddle.pair.x, saddle.pair.u)
        if abs(sp.k - (k0 + sign * root)) > 0.5 * abs(root):
            raise BranchLost(f"the spatial branch k0 {'+-'[sign < 0]} (2 delta/sigma'')^(1/2) not found at {sp.k}")
        end, path = follow_spatial(pencil, sp, sigma_end)
        starts.append(sp.k)
        ends.append(end.k)
        paths.append(path)
        spatial.append(end)
    if abs(starts[0] - starts[1]) < 0.5 * abs(root):
        raise BranchLost("the two spatial branches at the saddle converged to one root")
    pinches = opposite_halves(ends[0], ends[1])
    down = None
    if pinches:
        down = spatial[0] if ends[0].imag > 0 else spatial[1]
    return Pinch((starts[0], starts[1]), (ends[0], ends[1]), sigma_end, pinches, down, (paths[0], paths[1]))


def ray_growth(saddle: Saddle, v: float) -> float:
    """Re[sigma(k*) + i k* v] at the saddle k* of sigma(k) + i k v: the growth rate along the ray x = v t."""
    return float((saddle.sigma + 1j * saddle.k * v).real)
