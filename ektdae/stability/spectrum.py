"""Eigenvalues and eigenfunctions of the discretised operator: the full (dense) spectrum."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from threadpoolctl import ThreadpoolController

from .base import BaseState
from .operator import FIELDS, Discretisation, Reduced, discretise, reduce, surface_displacement
from .spectral import barycentric_matrix


@dataclass
class Modes:
    """Eigenvalues of one parity and wavenumber, least stable first, with their full eigenvectors."""

    sigma: np.ndarray  # (m,) complex
    vectors: np.ndarray  # (size, m) complex, full unknown vectors (columns); (size, 0) if not computed
    disc: Discretisation
    reduced: Reduced | None = None  # the reduced problem (dense solves), for `with_vectors`


def with_vectors(modes: Modes, which: np.ndarray) -> Modes:
    """The modes `which` (indices into modes.sigma) with their eigenvectors and their eigenvalues refined
    (`refined`: inverse iteration on the reduced problem kept by `dense_modes`); as they are if their vectors
    are there already."""
    which = np.asarray(which, dtype=int)
    if modes.vectors.shape[1] >= len(modes.sigma) or modes.reduced is None:
        return Modes(modes.sigma[which], modes.vectors[:, which], modes.disc, modes.reduced)
    with one_blas_thread():
        sigma, Z = refined(modes.reduced.M, modes.sigma, which)
        x = modes.reduced.P @ Z
    return Modes(sigma, x, modes.disc, modes.reduced)


def _ordered(sigma: np.ndarray, Z: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    keep = np.isfinite(sigma)
    sigma = sigma[keep]
    order = np.lexsort((sigma.imag, -sigma.real))  # least stable first; ties by frequency
    return sigma[order], None if Z is None else Z[:, keep][:, order]


#: BLAS threads in the eigensolves: on a loaded machine OpenBLAS threads contend and a 400 x 400 eig took
#: 20 s with two threads against 0.4 s with one (measured on 2 busy cores); the work is too small to share.
BLAS_THREADS = 1


_CONTROLLER: list[ThreadpoolController] = []


def one_blas_thread():
    """A context in which BLAS runs BLAS_THREADS threads (the libraries are looked up once per process:
    threadpoolctl's lookup reads the process's maps, ~10 ms, more than a small solve)."""
    if not _CONTROLLER:
        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0].limit(limits=BLAS_THREADS, user_api="blas")


#: Inverse iterations per mode (from one fixed start vector): the shift is LAPACK's eigenvalue, within ~1e-7 of
#: the true one, so each iteration multiplies the other modes' share by ~1e-7 / their distance.
INVERSE_ITERATIONS = 3


def refined(M: np.ndarray, spectrum: np.ndarray, which: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The eigenvalues spectrum[which] of M refined, and their right eigenvectors (columns).

    LAPACK's QR iteration is backward stable in norm: its eigenvalues are off by ~ eps |M| times their condition,
    and |M| grows like n^4 / h^2 with the degree n of a piece of width h (the second derivatives): at k = 0.01 on
    the high branch at R = 14, Q = 150 the leading modes moved by 2e-9 (n = 24) to 2e-7 (n = 96) under the
    refinement, which made a finer n look less accurate (docs/stability.md, "Resolution"). Inverse iteration on
    M - s I from LAPACK's eigenvalue s gives the right and left vectors x, u, and the two-sided Rayleigh quotient
    u^H M x / u^H x is accurate to eps |u|^T |M| |x| / |u^H x| (the rounding of M x, entry by entry; ~1e-10 there).
    The quotient is kept only where it stays nearer to s than half the distance to the next eigenvalue of the
    spectrum (it then belongs to s's mode)."""
    m = M.shape[0]
    start = np.random.default_rng(17).standard_normal(m) + 0j  # one start for every mode: the same vector whatever
    # the other modes asked for
    out = np.asarray(spectrum, dtype=complex)[which].copy()
    Z = np.empty((m, len(out)), dtype=complex)
    for j, (i, s_) in enumerate(zip(which, out, strict=True)):
        lu = sla.lu_factor(M - (s_ + 1e-10 * max(1.0, abs(s_))) * np.eye(m), check_finite=False)
        x, u = start, start
        for _ in range(INVERSE_ITERATIONS):
            x = sla.lu_solve(lu, x, check_finite=False)
            x /= np.linalg.norm(x)
            u = sla.lu_solve(lu, u, trans=2, check_finite=False)
            u /= np.linalg.norm(u)
        Z[:, j] = x
        quotient = complex(np.vdot(u, M @ x) / np.vdot(u, x))
        others = np.abs(np.delete(spectrum, i) - s_)
        if np.isfinite(quotient) and (not len(others) or abs(quotient - s_) < 0.5 * float(np.min(others))):
            out[j] = quotient
    return out, Z


def dense_modes(
    base: BaseState, k: complex, parity: str, vectors: int | None = None, disc: Discretisation | None = None
) -> Modes:
    """The full spectrum (LAPACK on the reduced standard eigenproblem), least stable first, with the
    eigenvectors of the first `vectors` modes (all if None; those `vectors` eigenvalues `refined`). `disc`: the
    discretisation at k if already made (`OperatorPolynomial.at`)."""
    disc = discretise(base, k, parity) if disc is None else disc
    with one_blas_thread():
        red = reduce(disc)  # (its products are BLAS calls too)
        if vectors is None:
            sigma, Z = sla.eig(red.M, check_finite=False)
            sigma, Z = _ordered(sigma, Z)
        else:
            # at k = 0 the matrix is real: LAPACK's real solver, about half the work of the complex one
            M = red.M.real if not np.any(red.M.imag) else red.M
            sigma, _ = _ordered(sla.eigvals(M, check_finite=False), None)
            sigma[:vectors], Z = refined(red.M, sigma, np.arange(min(vectors, len(sigma))))
        x = red.P @ Z
    return Modes(sigma, x, disc, red)


def eigenfunctions(base: BaseState, modes: Modes, which: np.ndarray, y: np.ndarray) -> dict[str, np.ndarray]:
    """The fields (nu, u, v, T) of the modes `which` at positions y, and the bed surface displacement eta.

    Normalised so that the largest of max|nu'|/max N, max|u'|/max U, max|v'|/max U, max|T'|/max T is 1,
    real and positive there.
    """
    disc = modes.disc
    out = {f: np.zeros((len(which), len(y)), dtype=complex) for f in FIELDS}
    eta = np.zeros(len(which), dtype=complex)
    scale = {
        "nu": max(float(np.max(rb.args["N"])) for rb in base.regions),
        "u": max(float(np.max(np.abs(rb.args["U"]))) for rb in base.regions),
        "T": max(float(np.max(rb.args["T0"])) for rb in base.regions),
    }
    scale["v"] = scale["u"]
    piece_of = np.searchsorted([rb.grid.b for rb in base.regions], y, side="left")
    piece_of = np.minimum(piece_of, len(base.regions) - 1)
    for j, col in enumerate(which):
        x = modes.vectors[:, col]
        vals = {}
        for f in FIELDS:
            v = np.zeros(len(y), dtype=complex)
            for i, (rb, lay) in enumerate(zip(base.regions, disc.layouts, strict=True)):
                sel = piece_of == i
                if not np.any(sel):
                    continue
                g = rb.grid
                nodes_xi = np.cos(np.pi * np.arange(g.n + 1) / g.n)
                at = 1.0 - 2.0 * (y[sel] - g.a) / (g.b - g.a)

                src = nodes_xi[list(lay.nu_nodes)] if f == "nu" else nodes_xi
                v[sel] = barycentric_matrix(src, at) @ x[lay.field(f)]
            vals[f] = v
        rel = {f: np.max(np.abs(vals[f])) / scale[f] for f in FIELDS}
        big = max(rel, key=rel.get)
        i_max = int(np.argmax(np.abs(vals[big])))
        norm = vals[big][i_max] / scale[big]
        for f in FIELDS:
            out[f][j] = vals[f] / norm
        eta[j] = surface_displacement(disc, x) / norm
    out["eta"] = eta
    return out


def mass_content(base: BaseState, modes: Modes) -> np.ndarray:
    """|integral of nu' over the half width| / (R max|nu'| at the nodes), per mode: the share of mass a mode moves.

    At k = 0 only the mass mode (the family's tangent) carries mass: every other eigenvector has sigma != 0 and
    conserves mass, so its integral vanishes.
    """
    disc = modes.disc
    total = np.zeros(modes.vectors.shape[1], dtype=complex)
    peak = np.zeros(modes.vectors.shape[1])
    for rb, lay in zip(base.regions, disc.layouts, strict=True):
        g = rb.grid
        nodes_xi = np.cos(np.pi * np.arange(g.n + 1) / g.n)

        E = barycentric_matrix(nodes_xi[list(lay.nu_nodes)], nodes_xi)
        nu = E @ modes.vectors[lay.field("nu")]
        total += g.weights @ nu
        peak = np.maximum(peak, np.max(np.abs(nu), axis=0))
    if disc.surface is not None:  # the moving bed surface carries the volume-fraction jump N_bed - N_coll
        i = next(j for j in range(len(base.regions) - 1) if base.regions[j].region != base.regions[j + 1].region)
        jump = float(base.regions[i].args["N"][-1] - base.regions[i + 1].args["N"][0])
        total += jump * (disc.surface @ modes.vectors)
    if disc.parity == "antisymmetric":  # odd nu: its integral over the whole width vanishes
        return np.zeros(len(peak))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.abs(total) / (base.R * peak)
