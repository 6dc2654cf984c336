"""Spatial growth of a convectively unstable flow: the spatial branches k(omega) at real frequencies.

A disturbance forced at one station at the real frequency omega (sigma = -i omega) grows downstream of it like
exp(-Im k+(omega) x) along the downstream branch k+: a root of A(k) f = sigma B f that lies in the upper half of
the k plane where Re sigma exceeds the largest temporal growth rate (Briggs 1964; Huerre & Monkewitz 1990). Each
temporally unstable branch gives one: at its growth maximum (real k_m, sigma_m) the spatial root at sigma_m is
k_m itself; followed at fixed Im sigma_m up to Re sigma = re_end it ends in the upper half plane (a downstream
branch, k+) or in the lower (upstream, k-), and followed down to Re sigma = 0 it gives k+(omega_m),
omega_m = -Im sigma_m, from where it is continued along real omega (`saddle.follow_spatial`, the quadratic
eigenvalue problem in K at each sigma).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .pencil import Eigenpair, Pencil, SpatialPair
from .saddle import BranchLost, dk_dsigma, follow_spatial


@dataclass
class SpatialBranch:
    """One spatial branch k(omega) at real frequencies, from one temporal growth maximum."""

    label: str
    peak: Eigenpair  # the temporal maximum it starts from (real k)
    downstream: bool  # k+ (ends in Im k > 0 at Re sigma = re_end)
    k_end: complex  # where it ends at Re sigma = re_end
    omega: np.ndarray = field(default_factory=lambda: np.zeros(0))
    k: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    failure: str = ""

    @property
    def growth(self) -> np.ndarray:
        """The spatial growth rate -Im k along the flow."""
        return -self.k.imag

    def most_amplified(self) -> tuple[float, float]:
        """(omega, -Im k) where -Im k is largest over the traced frequencies (NaN if none traced)."""
        if len(self.omega) == 0:
            return math.nan, math.nan
        j = int(np.argmax(self.growth))
        return float(self.omega[j]), float(self.growth[j])


def classify(pencil: Pencil, peak: Eigenpair, re_end: float) -> tuple[bool, SpatialPair, complex]:
    """Follow the spatial root through the temporal maximum (k = peak.k at sigma = peak.sigma) to Re sigma =
    re_end at fixed Im sigma: (downstream, the root at Re sigma = 0, the root at re_end), downstream where it ends
    in the upper half plane."""
    sp = pencil.spatial_pair(peak.sigma, peak.k, peak.x, peak.u)
    end, _ = follow_spatial(pencil, sp, complex(re_end, peak.sigma.imag))
    at_zero, _ = follow_spatial(pencil, sp, complex(0.0, peak.sigma.imag))
    return end.k.imag > 0, at_zero, end.k


def trace(pencil: Pencil, start: SpatialPair, omegas: np.ndarray) -> np.ndarray:
    """k(omega) at sigma = -i omega for the increasing frequencies omegas, continued from `start` (at
    sigma = start.sigma on the imaginary axis) outwards on both sides; NaN past where the branch is lost."""
    omega0 = -start.sigma.imag
    out = np.full(len(omegas), np.nan + 0j)
    for side in (np.nonzero(omegas >= omega0)[0], np.nonzero(omegas < omega0)[0][::-1]):
        cur = start
        for j in side:
            try:
                cur, _ = follow_spatial(pencil, cur, complex(0.0, -omegas[j]))
            except BranchLost:
                break
            out[j] = cur.k
    return out


def spatial_branches(
    pencils: dict[str, Pencil], peaks: list[tuple[str, Eigenpair]], re_end: float, omegas: np.ndarray
) -> list[SpatialBranch]:
    """The spatial branch of every temporal maximum (`open_flow.Scan.peaks`), traced at the real frequencies
    omegas (increasing) where it is a downstream branch."""
    out = []
    for label, peak in peaks:
        p = pencils[label]
        try:
            down, at_zero, k_end = classify(p, peak, re_end)
        except BranchLost as exc:
            out.append(SpatialBranch(label, peak, False, complex(math.nan), failure=str(exc)))
            continue
        br = SpatialBranch(label, peak, down, k_end)
        if down:
            br.omega, br.k = np.asarray(omegas, float), trace(p, at_zero, np.asarray(omegas, float))
        out.append(br)
    return out


def group_velocity(pencil: Pencil, sp: SpatialPair) -> complex:
    """d omega/dk = i d sigma/dk of a spatial root (1 / (dk/dsigma) times i)."""
    return 1j / dk_dsigma(pencil, sp)
