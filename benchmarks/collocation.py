"""The family of one chute by collocation (scipy.integrate.solve_bvp) used as a continuation (not a test).

The formulation is that of tests/chute/test_collocation.py (copied, not imported): the same generated
kernels in explicit ODE form instead of IDA's DAE form. In the collisional flow the state is
(x, s, u, z, lw, I), x = ln(nu_c - nu), z = q / w^2, lw = ln w, with x' from (3.11) and lw' = w'/w from
(3.16) (the kernels' extras); in the bed it is (nu, s, u, z, lw, I) with nu' from (3.19). Uniform pressure
is an invariant of the ODEs, fixed by one boundary condition. Each region is mapped onto t in [0, 1]: a bed
and a collisional flow form one 12-component BVP whose unknown parameter is the bed width h2.

Here the wall pressure p is given at every point (the pressures of an ektdae trace) and each point starts
from the previous point's mesh and solution. The first point with a bed starts from the last fully
collisional one: a bed of width `h2_start` holding the centreline state, the collisional flow unchanged.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_bvp

from ektdae._generated import bed as bedk
from ektdae._generated import closures as cl
from ektdae._generated import collisional as collk
from ektdae.model.params import Params
from ektdae.model.walls import wall_residuals

I_DLW = collk.EXTRAS.index("dlw")
I_DNU = bedk.EXTRAS.index("dnu")
#: solve_bvp's tolerance on the relative collocation residual; below ~5e-7 it stalls at the C0 points of
#: the right-hand sides (nu = 0.4 in g0 (2.5)-(2.6), ell = 1 in (2.9)): tests/chute/test_collocation.py.
BVP_TOL = 1e-6
BC_TOL = 1e-8
MAX_NODES = 100000
GAUSS_T, GAUSS_W = np.polynomial.legendre.leggauss(5)


def coll_rate(Y: np.ndarray, kargs) -> np.ndarray:
    """(x, s, u, z, lw, I)' of the collisional flow as an explicit ODE."""
    out = np.empty_like(Y)
    for j in range(Y.shape[1]):
        args = (*Y[:, j].tolist(), 0.0, *kargs)  # the pressure argument enters only the algebraic row
        out[:, j] = collk.rhs(*args)
        out[4, j] = collk.extras(*args)[I_DLW]
    return out


def bed_rate(Y: np.ndarray, kargs) -> np.ndarray:
    """(nu, s, u, z, lw, I)' of the bed as an explicit ODE."""
    out = np.empty_like(Y)
    for j in range(Y.shape[1]):
        args = (*Y[:, j].tolist(), 1.0, *kargs)
        out[:, j] = bedk.rhs(*args)
        out[0, j] = bedk.extras(*args)[I_DNU]
    return out


def coll_jac(Y: np.ndarray, kargs) -> np.ndarray:
    """d(rate)/d(state) of coll_rate, (6, 6, m), from the kernels' exact Jacobians."""
    out = np.empty((6, 6, Y.shape[1]))
    for j in range(Y.shape[1]):
        args = (*Y[:, j].tolist(), 0.0, *kargs)
        J = np.asarray(collk.jac(*args)).reshape(6, 6)
        J[4] = np.asarray(collk.extras_jac(*args)).reshape(len(collk.EXTRAS), 6)[I_DLW]
        out[:, :, j] = J
    return out


def bed_dnu_coefficients(kargs) -> tuple[float, float, float]:
    """(C, a, b) with nu' = C z w / (a w + b), (3.19) for z = q / w^2."""
    e_n, _, k_n, _ = kargs
    return math.sqrt(math.pi) * (1 + e_n) / (4 * float(cl.M_inf(e_n))), 5 / 6 * (1 + e_n) * math.sqrt(k_n), 6e-4 * k_n


def bed_jac(Y: np.ndarray, kargs) -> np.ndarray:
    """d(rate)/d(state) of bed_rate, (6, 6, m)."""
    C, a, b = bed_dnu_coefficients(kargs)
    out = np.empty((6, 6, Y.shape[1]))
    for j in range(Y.shape[1]):
        args = (*Y[:, j].tolist(), 1.0, *kargs)
        J = np.asarray(bedk.jac(*args)).reshape(6, 6)
        z, w = Y[3, j], math.exp(Y[4, j])
        J[0] = (0.0, 0.0, 0.0, C * w / (a * w + b), C * z * b * w / (a * w + b) ** 2, 0.0)
        out[:, :, j] = J
    return out


@dataclass(frozen=True)
class Kernels:
    """The four node loops the BVP calls: (Y, kargs) -> rates (6, m) or Jacobians (6, 6, m)."""

    name: str
    coll_rate: object
    coll_jac: object
    bed_rate: object
    bed_jac: object


PYTHON = Kernels("Python (the generated math kernels, a loop over the nodes)", coll_rate, coll_jac, bed_rate, bed_jac)


def compiled_kernels() -> Kernels:
    """The same node loops in numba, calling the package's own compiled kernels (ektdae.engine.integrate.compile_region
    compiles every function of the generated modules): what solve_bvp costs without Python per node."""
    import numba

    from ektdae.engine import aot
    from ektdae.engine import integrate as ig

    # numba's path (not the extension built ahead of time, which holds only IDA's callbacks): it imports the
    # wrapper module, whose helpers (the kernels' functions, numba-compiled) the loops below call
    ig.compile_region(collk, ig.COLLISIONAL, ahead_of_time=False)
    ig.compile_region(bedk, ig.BED, ahead_of_time=False)

    def module(region: str) -> dict:
        prefix = f"ektdae_jit_{region}_{region}_"
        (name,) = (n for n in sys.modules if n.startswith(prefix) and not n.endswith(aot.SUFFIX))
        return sys.modules[name].__dict__

    c, b = module(ig.COLLISIONAL), module(ig.BED)
    assert I_DLW == 4 and len(collk.EXTRAS) == 11 and I_DNU == 3  # the literal indices below
    c_ell, c_rhs, c_extras, c_state_jac = c["_ell"], c["_rhs"], c["_extras"], c["_state_jac"]
    c_xjac, c_xdl, c_ellg = c["_extras_jac"], c["_extras_dL"], c["_ell_grad"]
    b_rhs, b_extras, b_state_jac = b["rhs"], b["extras"], b["_state_jac"]

    @numba.njit(cache=False)
    def n_coll_rate(Y, e_n, eps, k_n, nu_c):
        out = np.empty((6, Y.shape[1]))
        for j in range(Y.shape[1]):
            x, s_, u, z, lw, cur = Y[0, j], Y[1, j], Y[2, j], Y[3, j], Y[4, j], Y[5, j]
            ell = c_ell(x, s_, u, z, lw, cur, 0.0, e_n, eps, k_n, nu_c)
            L = ell if ell > 1.0 else 1.0
            F = c_rhs(x, s_, u, z, lw, cur, 0.0, e_n, eps, k_n, nu_c, L)
            E = c_extras(x, s_, u, z, lw, cur, 0.0, e_n, eps, k_n, nu_c, L)
            out[0, j], out[1, j], out[2, j], out[3, j], out[5, j] = F[0], F[1], F[2], F[3], F[5]
            out[4, j] = E[4]  # dlw
        return out

    @numba.njit(cache=False)
    def n_coll_jac(Y, e_n, eps, k_n, nu_c):
        out = np.empty((6, 6, Y.shape[1]))
        p = np.array([0.0, e_n, eps, k_n, nu_c])
        y = np.empty(6)
        for j in range(Y.shape[1]):
            for i in range(6):
                y[i] = Y[i, j]
            J = c_state_jac(y, 0, p)
            for i in range(36):
                out[i // 6, i % 6, j] = J[i]
            x, s_, u, z, lw, cur = y[0], y[1], y[2], y[3], y[4], y[5]
            ell = c_ell(x, s_, u, z, lw, cur, 0.0, e_n, eps, k_n, nu_c)
            L = ell if ell > 1.0 else 1.0
            X = c_xjac(x, s_, u, z, lw, cur, 0.0, e_n, eps, k_n, nu_c, L)  # row 4 (dlw): entries 24..29
            row = (float(X[24]), float(X[25]), float(X[26]), float(X[27]), float(X[28]), float(X[29]))
            if ell > 1.0:  # the kink of L = max(1, ell) (2.9)
                d = float(c_xdl(x, s_, u, z, lw, cur, 0.0, e_n, eps, k_n, nu_c, L)[4])
                g = c_ellg(x, s_, u, z, lw, cur, 0.0, e_n, eps, k_n, nu_c)
                row = (row[0] + d * g[0], row[1] + d * g[1], row[2] + d * g[2], row[3] + d * g[3],
                       row[4] + d * g[4], row[5] + d * g[5])  # fmt: skip
            for k in range(6):
                out[4, k, j] = row[k]
        return out

    @numba.njit(cache=False)
    def n_bed_rate(Y, e_n, eps, k_n, nu_c):
        out = np.empty((6, Y.shape[1]))
        for j in range(Y.shape[1]):
            a = (Y[0, j], Y[1, j], Y[2, j], Y[3, j], Y[4, j], Y[5, j])
            F = b_rhs(a[0], a[1], a[2], a[3], a[4], a[5], 1.0, e_n, eps, k_n, nu_c)
            E = b_extras(a[0], a[1], a[2], a[3], a[4], a[5], 1.0, e_n, eps, k_n, nu_c)
            out[1, j], out[2, j], out[3, j], out[4, j], out[5, j] = F[1], F[2], F[3], F[4], F[5]
            out[0, j] = E[3]  # dnu
        return out

    @numba.njit(cache=False)
    def n_bed_jac(Y, e_n, eps, k_n, nu_c, C, a, b):
        out = np.empty((6, 6, Y.shape[1]))
        p = np.array([1.0, e_n, eps, k_n, nu_c])
        y = np.empty(6)
        for j in range(Y.shape[1]):
            for i in range(6):
                y[i] = Y[i, j]
            J = b_state_jac(y, 0, p)
            for i in range(36):
                out[i // 6, i % 6, j] = J[i]
            z, w = y[3], math.exp(y[4])
            out[0, 0, j], out[0, 1, j], out[0, 2, j], out[0, 5, j] = 0.0, 0.0, 0.0, 0.0
            out[0, 3, j] = C * w / (a * w + b)
            out[0, 4, j] = C * z * b * w / (a * w + b) ** 2
        return out

    # compile the loops now (numba compiles on the first call): the compilation is not a point's cost
    Yc = np.array([[math.log(0.05)], [-0.1], [1.0], [-1.0], [0.0], [0.1]]) * np.ones((6, 3))
    Yb = Yc.copy()
    Yb[0] = 0.6
    kargs = Params().kernel_args
    n_coll_rate(Yc, *kargs), n_coll_jac(Yc, *kargs), n_bed_rate(Yb, *kargs)
    n_bed_jac(Yb, *kargs, *bed_dnu_coefficients(kargs))
    return Kernels(
        "numba (the package's compiled kernels, a compiled loop over the nodes)",
        lambda Y, kargs: n_coll_rate(np.ascontiguousarray(Y, dtype=float), *kargs),
        lambda Y, kargs: n_coll_jac(np.ascontiguousarray(Y, dtype=float), *kargs),
        lambda Y, kargs: n_bed_rate(np.ascontiguousarray(Y, dtype=float), *kargs),
        lambda Y, kargs: n_bed_jac(np.ascontiguousarray(Y, dtype=float), *kargs, *bed_dnu_coefficients(kargs)),
    )


def ln_p_coll(x: float, lw: float, prm: Params) -> float:
    """ln of the collisional pressure at x = ln(nu_c - nu), lw = ln w."""
    return math.log(cl.pressure_collisional(prm.nu_c - math.exp(x), math.exp(lw), prm.e_n, prm.nu_c, prm.k_n))


@dataclass
class CollocationPoint:
    """One converged (or failed) point of the collocation continuation."""

    p: float
    Q: float
    nu_bar: float
    has_bed: bool
    h2: float
    nodes: int
    status: int
    message: str
    wall_s: float
    process_s: float
    x: np.ndarray  # the mesh on t in [0, 1]
    y: np.ndarray  # the solution on it, (6 or 12, nodes)
    params: np.ndarray  # [] or [h2]
    sol: object = None  # solve_bvp's result (its .sol interpolates the solution)


def _mean(sol, rows: slice, value) -> float:
    """The integral over t in [0, 1] of value(rows of sol.sol(t)), Gauss-Legendre on every mesh interval."""
    a, b = sol.x[:-1], sol.x[1:]
    t = (0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * GAUSS_T[None, :]).ravel()
    w = (0.5 * (b - a)[:, None] * GAUSS_W[None, :]).ravel()
    return float(np.sum(w * value(sol.sol(t)[rows])))


def solve_collisional(R: float, P: float, prm: Params, x: np.ndarray, Y: np.ndarray, tol: float, k: Kernels):
    """A fully collisional flow at wall pressure P from the mesh x and guess Y (6, m)."""
    kargs, lnP = prm.kernel_args, math.log(P)

    def fun(t, Y):
        return R * k.coll_rate(Y, kargs)

    def jac(t, Y):
        return R * k.coll_jac(Y, kargs)

    def bc(ya, yb):
        slip, energy = wall_residuals(yb, prm)
        return np.array([ya[1], ya[3], ya[5], ln_p_coll(ya[0], ya[4], prm) - lnP, slip, energy])

    return solve_bvp(fun, bc, x, Y, fun_jac=jac, tol=tol, bc_tol=BC_TOL, max_nodes=MAX_NODES)


def solve_with_bed(
    R: float, P: float, prm: Params, x: np.ndarray, Y: np.ndarray, h2: float, tol: float, k: Kernels
):  # fmt: skip
    """A bed [0, h2] under a collisional flow [h2, R] at wall pressure P, from the mesh x and guess Y (12, m)."""
    kargs, lnP = prm.kernel_args, math.log(P)

    def fun(t, Y, p):
        h2 = p[0]
        return np.vstack([h2 * k.bed_rate(Y[:6], kargs), (R - h2) * k.coll_rate(Y[6:], kargs)])

    def jac(t, Y, p):
        h2 = p[0]
        dfdy = np.zeros((12, 12, Y.shape[1]))
        dfdy[:6, :6] = h2 * k.bed_jac(Y[:6], kargs)
        dfdy[6:, 6:] = (R - h2) * k.coll_jac(Y[6:], kargs)
        dfdp = np.vstack([k.bed_rate(Y[:6], kargs), -k.coll_rate(Y[6:], kargs)])[:, None, :]
        return dfdy, dfdp

    def bc(ya, yb, p):
        slip, energy = wall_residuals(yb[6:], prm)
        return np.array(
            [
                ya[1], ya[3], ya[5],  # centreline: s = q = I = 0
                yb[0] - prm.nu_c,  # bed side of the surface: nu = nu_c
                ya[6] - math.log(prm.eps_i),  # collisional side: nu = nu_c - eps_i (ERRATA 5)
                *(yb[1:6] - ya[7:12]),  # s, u, z (with w: q), lw, I continuous
                slip, energy,  # wall (4.1), (4.3)
                ln_p_coll(ya[6], ya[10], prm) - lnP,  # the given wall pressure
            ]
        )  # fmt: skip

    return solve_bvp(fun, bc, x, Y, p=[h2], fun_jac=jac, tol=tol, bc_tol=BC_TOL, max_nodes=MAX_NODES)


def _point(sol, R: float, P: float, prm: Params, has_bed: bool, wall: float, proc: float) -> CollocationPoint:
    nu_c = prm.nu_c
    if has_bed:
        h2 = float(sol.p[0])
        Q = float(sol.sol(1.0)[11])
        nu_bed = _mean(sol, slice(0, 1), lambda Y: Y[0])
        nu_coll = _mean(sol, slice(6, 7), lambda Y: nu_c - np.exp(Y[0]))
        nu_bar = (h2 * nu_bed + (R - h2) * nu_coll) / R
        params = np.asarray(sol.p, dtype=float)
    else:
        h2, Q = 0.0, float(sol.sol(1.0)[5])
        nu_bar = _mean(sol, slice(0, 1), lambda Y: nu_c - np.exp(Y[0]))
        params = np.zeros(0)
    return CollocationPoint(
        P, Q, nu_bar, has_bed, h2, int(sol.x.size), int(sol.status), str(sol.message), wall, proc,
        np.asarray(sol.x), np.asarray(sol.y), params, sol,
    )  # fmt: skip


def bed_guess(prev: CollocationPoint, prm: Params) -> tuple[np.ndarray, np.ndarray]:
    """A 12-row guess from a fully collisional point: a bed holding its centreline state (nu = nu_c)."""
    Yc = prev.y
    centre = Yc[:, 0]
    Yb = np.zeros_like(Yc)
    Yb[0] = prm.nu_c
    Yb[2], Yb[4] = centre[2], centre[4]
    return prev.x, np.vstack([Yb, Yc])


def follow(
    R: float,
    pressures: list[float] | np.ndarray,
    has_bed: list[bool] | np.ndarray,
    prm: Params,
    first: tuple[np.ndarray, np.ndarray],
    *,
    tol: float = BVP_TOL,
    h2_start: float = 0.01,
    kernels: Kernels = PYTHON,
    max_start_nodes: int | None = 400,
    restart_nodes: int = 201,
    log=None,
) -> list[CollocationPoint]:
    """Collocation solutions at the wall pressures in order, each from the previous one (the first from
    `first` = (mesh, 6-row guess)). has_bed says which form (6 or 12 rows) each point takes; a failed point
    ends the continuation. A previous mesh of more than max_start_nodes nodes is replaced by restart_nodes
    uniform nodes holding the previous solution: solve_bvp refines at the C0 points of the right-hand sides
    (nu = 0.4, ell = 1), which move with p, so a mesh carried along unchanged only grows (None: carry it)."""
    out: list[CollocationPoint] = []
    x, Y = first
    h2 = h2_start
    for P, bed in zip(pressures, has_bed, strict=True):
        if bed and (not out or not out[-1].has_bed):
            x, Y = bed_guess(out[-1], prm)
            h2 = h2_start
        w0, p0 = time.perf_counter(), time.process_time()
        if bed:
            sol = solve_with_bed(R, float(P), prm, x, Y, h2, tol, kernels)
        else:
            sol = solve_collisional(R, float(P), prm, x, Y, tol, kernels)
        pt = _point(sol, R, float(P), prm, bed, time.perf_counter() - w0, time.process_time() - p0)
        out.append(pt)
        if log is not None:
            log(pt)
        if sol.status != 0:
            break
        x, Y = pt.x, pt.y
        if max_start_nodes is not None and x.size > max_start_nodes:
            x = np.linspace(0.0, 1.0, restart_nodes)
            Y = sol.sol(x)
        if bed:
            h2 = pt.h2
    return out
