"""Spectra and time integration of the finite-difference DAE B x' = A x (finite_differences.py).

`integrate`: IDA (scikit-sundae, BDF) on the DAE as it stands, complex unknowns split into real and imaginary
parts, the conditions' unknowns algebraic. `nearest`: the eigenvalue nearest a shift, by inverse iteration on
the sparse pencil. `eigenvalues`: every eigenvalue (dense; small grids). `dmd_rates`: the exponents of the
modes that make up evenly spaced snapshots (dynamic mode decomposition).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spl


def _split(asm) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The algebraic rows, the unknowns no time derivative reaches, and the others."""
    B = sps.csc_matrix(asm.B)
    alg = np.array(asm.algebraic)
    fixed = np.nonzero(np.diff(B.indptr) == 0)[0]
    if len(fixed) != len(alg):
        raise RuntimeError(f"{len(alg)} algebraic rows for {len(fixed)} unknowns without a time derivative")
    return alg, fixed, np.setdiff1d(np.arange(asm.size), fixed)


def consistent(asm, x0: np.ndarray) -> np.ndarray:
    """x0 with the unknowns the algebraic rows fix solved from them."""
    A = sps.csr_matrix(asm.A)
    alg, fixed, free = _split(asm)
    x = np.asarray(x0, dtype=complex).copy()
    Af = A[alg][:, fixed].toarray()
    x[fixed] = -np.linalg.solve(Af, A[alg][:, free] @ x[free])
    return x


def integrate(asm, x0: np.ndarray, times: np.ndarray, rtol: float = 1e-8) -> np.ndarray:
    """x(t) of B x' = A x from x0 (its algebraic part made consistent first) by IDA, complex split in two, the
    unknowns and rows ordered by position so that the Jacobian cj B - A is banded."""
    from sksundae.ida import IDA

    n = asm.size
    A, B = sps.csr_matrix(asm.A), sps.csr_matrix(asm.B)
    alg, fixed, free = _split(asm)
    x = consistent(asm, x0)
    diff_rows = np.setdiff1d(np.arange(n), alg)
    xp = np.zeros(n, dtype=complex)
    xp[free] = spl.spsolve(B[diff_rows][:, free].tocsc(), (A @ x)[diff_rows])
    order = np.argsort(asm.positions(), kind="stable")
    re_im = np.empty(2 * n, dtype=int)
    re_im[0::2], re_im[1::2] = order, order + n
    Ar = sps.bmat([[A.real, -A.imag], [A.imag, A.real]]).tocsr()[re_im][:, re_im].tocsc()
    Br = sps.bmat([[B.real, -B.imag], [B.imag, B.real]]).tocsr()[re_im][:, re_im].tocsc()
    pattern = (abs(Ar) + abs(Br)).tocsc()
    pattern.sort_indices()
    rows, cols = pattern.indices, np.repeat(np.arange(2 * n), np.diff(pattern.indptr))
    A_data, B_data = np.asarray(Ar[rows, cols]).ravel(), np.asarray(Br[rows, cols]).ravel()
    band = int(np.max(np.abs(rows - cols)))
    As, Bs = Ar.tocsr(), Br.tocsr()

    def residual(t, y, yp, res):
        res[:] = Bs @ yp - As @ y

    def jacobian(t, y, yp, res, cj, JJ):  # only the pattern: the rest of the template stays zero
        JJ[rows, cols] = cj * B_data - A_data

    where = np.argsort(re_im)
    algebraic = np.sort(where[np.concatenate([fixed, fixed + n])])
    solver = IDA(
        residual, jacfn=jacobian, rtol=rtol, atol=rtol * 1e-3 * float(np.max(np.abs(x))), linsolver="band",
        lband=band, uband=band, algebraic_idx=algebraic, max_num_steps=100000,
    )  # fmt: skip
    y0 = np.concatenate([x.real, x.imag])[re_im]
    yp0 = np.concatenate([xp.real, xp.imag])[re_im]
    sol = solver.solve(np.concatenate([[0.0], times]), y0, yp0)
    if not sol.success:
        raise RuntimeError(f"IDA failed: {sol.message}")
    Y = np.empty_like(sol.y[1:])
    Y[:, re_im] = sol.y[1:]
    return Y[:, :n] + 1j * Y[:, n:]


def nearest(asm, shift: complex, iterations: int = 500) -> complex:
    """The eigenvalue of the pencil (A, B) nearest to shift: inverse iteration x <- (A - shift B)^-1 B x
    (the conditions' infinite eigenvalues go to 0), stopped when it moves by less than 1e-13 of itself."""
    A, B = sps.csc_matrix(asm.A), sps.csc_matrix(asm.B)
    lu = spl.splu((A - shift * B).tocsc())
    x = np.random.default_rng(0).standard_normal(asm.size) + 0j
    sigma = None
    for _ in range(iterations):
        z = lu.solve(B @ x)
        mu = np.vdot(x, z) / np.vdot(x, x)
        x = z / np.linalg.norm(z)
        new = shift + 1.0 / mu
        if sigma is not None and abs(new - sigma) < 1e-13 * abs(new):
            return complex(new)
        sigma = new
    raise RuntimeError(f"inverse iteration at {shift} did not converge (last {sigma})")


def eigenvalues(asm) -> np.ndarray:
    """Every eigenvalue of the DAE (least stable first): the unknowns that no time derivative reaches eliminated
    through the algebraic rows, a standard eigenproblem on one BLAS thread. Dense: small grids only."""
    from threadpoolctl import threadpool_limits

    A, B = asm.A.toarray(), asm.B.toarray()
    alg, fixed, free = _split(asm)
    rows = np.setdiff1d(np.arange(asm.size), alg)
    P = np.zeros((asm.size, len(free)), dtype=complex)
    P[free, np.arange(len(free))] = 1.0
    P[fixed] = -np.linalg.solve(A[np.ix_(alg, fixed)], A[np.ix_(alg, free)])
    with threadpool_limits(limits=1, user_api="blas"):
        sigma = np.linalg.eigvals(np.linalg.solve(B[np.ix_(rows, free)], A[rows] @ P))
    return sigma[np.argsort(-sigma.real)]


def dmd_rates(snapshots: np.ndarray, dt: float, rank: int) -> np.ndarray:
    """The exponents sigma of the `rank` modes that make up evenly spaced snapshots (rows), by dynamic mode
    decomposition: the propagator over dt restricted to the snapshots' span, and its eigenvalues exp(sigma dt)."""
    X0, X1 = snapshots[:-1].T, snapshots[1:].T
    U, s, Vh = np.linalg.svd(X0, full_matrices=False)
    U, s, Vh = U[:, :rank], s[:rank], Vh[:rank]
    Atilde = U.conj().T @ X1 @ Vh.conj().T / s
    sig = np.log(np.linalg.eigvals(Atilde)) / dt
    return sig[np.argsort(-sig.real)]
