"""The eigenvalue problem of the wavenumber: A(k) f = sigma B f, A(k) = A0 + K A1 + K^2 A2, K = i k.

`Pencil` is the interface the saddle search and the pinching test work on (`absolute`, `spatial`): the chute's
operator of one base state and parity (`Pencil.of_chute`, the assembly of `OperatorPolynomial`, B singular on
its algebraic rows) and model dispersion relations (`Pencil.scalar`, `Pencil.quartic`) implement it alike.
Normal modes are f exp(i k x + sigma t); k may be complex (the temporal spectrum continued in k).

Local solves: `eigenpair` refines one eigenvalue sigma(k) with its right and left eigenvectors of the pencil
(two-sided Rayleigh quotient iteration on A - s B, whose algebraic rows the vectors satisfy), and
`Eigenpair.slope` is d sigma/dk = (u^H dA/dk x) / (u^H B x) with dA/dk = i (A1 + 2 K A2). `spatial_pair` solves
the quadratic eigenvalue problem in K at fixed sigma, T(K) f = 0 with T(K) = A0 - sigma B + K A1 + K^2 A2,
near a guess (two-sided Rayleigh functional iteration with T(K) and T'(K) = A1 + 2 K A2); `spatial_roots` all
its finite roots from the companion linearisation [[0, I], [-(A0 - sigma B), -A1]] - K [[I, 0], [0, A2]].
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

#: Relative change of the eigenvalue (and of K) at which the local iterations stop.
LOCAL_TOL = 1e-13
#: ... or where the backward errors of both vectors are at rounding (`_backward`).
BACKWARD_TOL = 1e-14
LOCAL_ITERATIONS = 20
#: Above this modulus a generalised eigenvalue counts as infinite (B singular: the algebraic rows).
INFINITE = 1e12


class OutOfSolves(RuntimeError):
    """A search took more local solves than it was allowed (`Pencil.limit`)."""


@dataclass
class Eigenpair:
    """One eigenvalue sigma of the pencil at wavenumber k with its right (x) and left (u) eigenvectors."""

    k: complex
    sigma: complex
    x: np.ndarray
    u: np.ndarray
    slope: complex  # d sigma / dk
    residual: float  # |(A - sigma B) x| / (|A| |x|)


@dataclass
class SpatialPair:
    """One spatial root: a wavenumber k with A(k) f = sigma B f at the given sigma, its right and left vectors."""

    sigma: complex
    k: complex
    x: np.ndarray
    u: np.ndarray
    residual: float


def _solve_both(M: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """M^-1 b and M^-H c, normalised; None where M is singular to rounding (the iteration has converged)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sla.LinAlgWarning)
        lu = sla.lu_factor(M, check_finite=False)
        x = sla.lu_solve(lu, b, check_finite=False)
        u = sla.lu_solve(lu, c, trans=2, check_finite=False)
    nx, nu = np.linalg.norm(x), np.linalg.norm(u)
    if not (np.isfinite(nx) and np.isfinite(nu)) or nx == 0 or nu == 0:
        return None
    return x / nx, u / nu


def _backward(M: np.ndarray, norm: float, x: np.ndarray, u: np.ndarray) -> float:
    """The larger backward error of the right and left null vectors of M (A - s B, or T(K)): |M x| / (norm |x|)
    and |u^H M| / (norm |u|), norm the size of the terms of M. At rounding level the iteration has converged
    (the eigenvalue is then as accurate as its condition number allows: ~1e-11 absolute for the chute's
    leading modes)."""
    right, left = np.linalg.norm(M @ x) / np.linalg.norm(x), np.linalg.norm(u.conj() @ M) / np.linalg.norm(u)
    return float(max(right, left) / (norm or 1.0))


def overlap(a: np.ndarray, b: np.ndarray) -> float:
    """|a^H b| / (|a| |b|): 1 for parallel vectors, the measure of continuity between neighbouring solves."""
    return float(abs(np.vdot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b)))


@dataclass
class Pencil:
    """A(k) = A0 + K A1 + K^2 A2 (K = i k) and B, with every eigenvalue at k from `eigenvalues`.

    all_eigenvalues: a faster solver of every finite eigenvalue at k (the chute's reduced standard problem);
    None: the generalised problem (A(k), B) by QZ, infinite eigenvalues dropped.
    """

    A0: np.ndarray
    A1: np.ndarray
    A2: np.ndarray
    B: np.ndarray
    label: str = ""
    all_eigenvalues: Callable[[complex], np.ndarray] | None = field(default=None, repr=False)
    solves: int = field(default=0, repr=False, compare=False)  # local solves so far (`eigenpair`, `spatial_pair`)
    limit: int | None = field(default=None, repr=False, compare=False)  # `OutOfSolves` past this many solves

    @property
    def size(self) -> int:
        return self.A0.shape[0]

    @property
    def real(self) -> bool:
        """Real coefficients (A0, A1, A2, B): then sigma(-conj k) = conj sigma(k), and real k >= 0 suffice."""
        return all(not np.any(np.imag(M)) for M in (self.A0, self.A1, self.A2, self.B))

    def A(self, k: complex) -> np.ndarray:
        K = 1j * k
        return self.A0 + K * self.A1 + (K * K) * self.A2

    def dA(self, k: complex) -> np.ndarray:
        """dA/dk = i (A1 + 2 K A2)."""
        return 1j * (self.A1 + 2j * k * self.A2)

    def eigenvalues(self, k: complex) -> np.ndarray:
        """Every finite eigenvalue at k, least stable first (ties by frequency)."""
        if self.all_eigenvalues is not None:
            sig = np.asarray(self.all_eigenvalues(k))
        else:
            sig = sla.eigvals(self.A(k), self.B, check_finite=False)
        sig = sig[np.isfinite(sig) & (np.abs(sig) < INFINITE)]
        return sig[np.lexsort((sig.imag, -sig.real))]

    # --- local solves ---------------------------------------------------------------------------------

    def _count(self) -> None:
        self.solves += 1
        if self.limit is not None and self.solves > self.limit:
            raise OutOfSolves(f"more than {self.limit} local solves")

    def eigenpair(
        self, k: complex, sigma: complex, x: np.ndarray | None = None, u: np.ndarray | None = None, fixed: int = 1
    ) -> Eigenpair:
        """The eigenvalue nearest sigma at k, refined with its right and left vectors (start vectors x, u: the
        neighbouring solve's; None: random). The first `fixed` iterations keep the shift at sigma."""
        self._count()
        A, B = self.A(k), self.B
        rng = np.random.default_rng(11)
        m = self.size
        x = rng.standard_normal(m) + 0j if x is None else np.array(x, dtype=complex)
        u = rng.standard_normal(m) + 0j if u is None else np.array(u, dtype=complex)
        s = complex(sigma)
        scale = max(1.0, abs(s))
        for it in range(LOCAL_ITERATIONS):
            shift = s + (1e-14 * scale if it == 0 else 0.0)  # an exact eigenvalue as shift would be singular
            solved = _solve_both(A - shift * B, B @ x, B.conj().T @ u)
            if solved is None:  # the shift is an eigenvalue to rounding: x and u are its vectors already
                break
            x, u = solved
            new = complex(np.vdot(u, A @ x) / np.vdot(u, B @ x))
            norm = np.linalg.norm(A, 1) + abs(new) * np.linalg.norm(B, 1)
            done = abs(new - s) <= LOCAL_TOL * max(1.0, abs(new)) or _backward(A - new * B, norm, x, u) <= BACKWARD_TOL
            if it >= fixed - 1:
                s = new
            if done and it >= fixed - 1:
                break
        return self._pair(k, s, x, u)

    def _pair(self, k: complex, s: complex, x: np.ndarray, u: np.ndarray) -> Eigenpair:
        A = self.A(k)
        norm = (np.linalg.norm(A, 1) + abs(s) * np.linalg.norm(self.B, 1)) * np.linalg.norm(x)
        res = float(np.linalg.norm(A @ x - s * (self.B @ x)) / norm)
        slope = complex(np.vdot(u, self.dA(k) @ x) / np.vdot(u, self.B @ x))
        return Eigenpair(complex(k), complex(s), x, u, slope, res)

    def leading_pairs(self, k: complex, count: int) -> list[Eigenpair]:
        """The `count` least stable eigenvalues at k (every eigenvalue solved), each with its vectors."""
        return [self.eigenpair(k, s) for s in self.eigenvalues(k)[:count]]

    def spatial_pair(
        self, sigma: complex, k: complex, x: np.ndarray | None = None, u: np.ndarray | None = None
    ) -> SpatialPair:
        """The root K = i k of T(K) = A0 - sigma B + K A1 + K^2 A2 nearest the guess k (the local solve of the
        linearised quadratic eigenvalue problem), with T's right and left null vectors."""
        self._count()
        base = self.A0 - sigma * self.B
        rng = np.random.default_rng(13)
        m = self.size
        x = rng.standard_normal(m) + 0j if x is None else np.array(x, dtype=complex)
        u = rng.standard_normal(m) + 0j if u is None else np.array(u, dtype=complex)
        K = 1j * complex(k)
        scale = max(1.0, abs(K))
        for it in range(LOCAL_ITERATIONS):
            T = base + K * self.A1 + (K * K) * self.A2
            dT = self.A1 + 2.0 * K * self.A2
            solved = _solve_both(T + (1e-14 * scale if it == 0 else 0.0) * dT, dT @ x, dT.conj().T @ u)
            if solved is None:
                break
            x, u = solved
            step = complex(np.vdot(u, T @ x) / np.vdot(u, dT @ x))
            K = K - step
            T = base + K * self.A1 + (K * K) * self.A2
            norm = sum(abs(K) ** j * np.linalg.norm(M, 1) for j, M in enumerate((base, self.A1, self.A2)))
            if abs(step) <= LOCAL_TOL * max(scale, abs(K)) or _backward(T, norm, x, u) <= BACKWARD_TOL:
                break
        kk = complex(K / 1j)
        T = base + K * self.A1 + (K * K) * self.A2
        res = float(np.linalg.norm(T @ x) / (np.linalg.norm(T, 1) + np.linalg.norm(self.B, 1) * abs(sigma)))
        return SpatialPair(complex(sigma), kk, x, u, res)

    def spatial_roots(self, sigma: complex) -> np.ndarray:
        """Every finite k with A(k) f = sigma B f: the companion linearisation of the quadratic in K (QZ)."""
        m = self.size
        eye, zero = np.eye(m), np.zeros((m, m))
        L0 = np.block([[zero, eye], [-(self.A0 - sigma * self.B), -self.A1]])
        L1 = np.block([[eye, zero], [zero, self.A2]])
        K = sla.eigvals(L0, L1, check_finite=False)
        K = K[np.isfinite(K) & (np.abs(K) < INFINITE)]
        return K / 1j

    # --- constructors ---------------------------------------------------------------------------------

    @classmethod
    def scalar(cls, c0: complex, c1: complex, c2: complex, label: str = "") -> Pencil:
        """The 1 x 1 dispersion relation sigma = c0 + c1 K + c2 K^2 (K = i k)."""
        a = [np.array([[complex(c)]]) for c in (c0, c1, c2)]
        return cls(a[0], a[1], a[2], np.eye(1, dtype=complex), label)

    @classmethod
    def quartic(cls, c: tuple[complex, ...], label: str = "") -> Pencil:
        """sigma = c0 + c1 K + c2 K^2 + c3 K^3 + c4 K^4 as a 2 x 2 pencil of degree 2 in K: unknowns f and
        g = K^2 f, whose defining row 0 = K^2 f - g is algebraic (B singular, A depending on K there)."""
        c0, c1, c2, c3, c4 = (complex(v) for v in c)
        A0 = np.array([[c0, 0.0], [0.0, -1.0]], dtype=complex)
        A1 = np.array([[c1, c3], [0.0, 0.0]], dtype=complex)
        A2 = np.array([[c2, c4], [1.0, 0.0]], dtype=complex)
        B = np.array([[1.0, 0.0], [0.0, 0.0]], dtype=complex)
        return cls(A0, A1, A2, B, label)

    @classmethod
    def of_chute(cls, base, parity: str) -> Pencil:
        """The chute's operator of one base state and parity (`OperatorPolynomial`), every eigenvalue from its
        reduced standard problem as `ektdae.stability` solves it (`spectrum.dense_modes`)."""
        from .polynomial import OperatorPolynomial
        from .spectrum import dense_modes

        poly = OperatorPolynomial.of(base, parity)

        def every(k: complex) -> np.ndarray:
            return dense_modes(base, k, parity, vectors=0, disc=poly.at(k)).sigma

        return cls(poly.A0, poly.A1, poly.A2, poly.template.B, parity, every)
