"""An independent solution by collocation (scipy.integrate.solve_bvp) agrees with the multiple shooting.

The collocation uses the same generated kernels, but in explicit ODE form instead of IDA's DAE form: in
the collisional flow the state is (x, s, u, z, lw, I), x = ln(nu_c - nu), z = q / w^2, lw = ln w, with
x' from (3.11) and lw' = w'/w from (3.16) (the kernels' extras); in the bed it is (nu, s, u, z, lw, I) with
nu' from (3.19). Uniform pressure is then an invariant of the ODEs and is fixed by one boundary condition.
Each region is mapped onto t in [0, 1], so that a bed and a collisional flow form one 12-component BVP
whose unknown parameter is the bed width h2. Without a bed, for given Q, the parameter is ln P.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp

import ektdae
from ektdae._generated import bed as bedk
from ektdae._generated import closures as cl
from ektdae._generated import collisional as collk
from ektdae.model.walls import wall_residuals

I_DLW = collk.EXTRAS.index("dlw")
I_DNU = bedk.EXTRAS.index("dnu")


def coll_rate(Y, kargs):
    """(x, s, u, z, lw, I)' of the collisional flow as an explicit ODE."""
    out = np.empty_like(Y)
    for j in range(Y.shape[1]):
        args = (*Y[:, j].tolist(), 0.0, *kargs)  # the pressure argument enters only the algebraic row
        F = collk.rhs(*args)
        out[:, j] = F
        out[4, j] = collk.extras(*args)[I_DLW]
    return out


def bed_rate(Y, kargs):
    """(nu, s, u, z, lw, I)' of the bed as an explicit ODE."""
    out = np.empty_like(Y)
    for j in range(Y.shape[1]):
        args = (*Y[:, j].tolist(), 1.0, *kargs)
        out[:, j] = bedk.rhs(*args)
        out[0, j] = bedk.extras(*args)[I_DNU]
    return out


def coll_jac(Y, kargs):
    """d(rate)/d(state) of coll_rate, (6, 6, m), from the kernels' exact Jacobians."""
    out = np.empty((6, 6, Y.shape[1]))
    for j in range(Y.shape[1]):
        args = (*Y[:, j].tolist(), 0.0, *kargs)
        J = np.asarray(collk.jac(*args)).reshape(6, 6)
        J[4] = np.asarray(collk.extras_jac(*args)).reshape(len(collk.EXTRAS), 6)[I_DLW]
        out[:, :, j] = J
    return out


def bed_dnu_coefficients(kargs):
    """(C, a, b) with nu' = C z w / (a w + b), (3.19) for z = q / w^2."""
    e_n, _, k_n, _ = kargs
    return math.sqrt(math.pi) * (1 + e_n) / (4 * float(cl.M_inf(e_n))), 5 / 6 * (1 + e_n) * math.sqrt(k_n), 6e-4 * k_n


def bed_jac(Y, kargs):
    C, a, b = bed_dnu_coefficients(kargs)
    out = np.empty((6, 6, Y.shape[1]))
    for j in range(Y.shape[1]):
        args = (*Y[:, j].tolist(), 1.0, *kargs)
        J = np.asarray(bedk.jac(*args)).reshape(6, 6)
        z, w = Y[3, j], math.exp(Y[4, j])
        J[0] = (0.0, 0.0, 0.0, C * w / (a * w + b), C * z * b * w / (a * w + b) ** 2, 0.0)
        out[:, :, j] = J
    return out


def test_bed_dnu_form(default_params):
    kargs = default_params.kernel_args
    C, a, b = bed_dnu_coefficients(kargs)
    for z, lw in ((-800.0, -4.1), (-3.0, -9.0)):
        dnu = bedk.extras(0.62, -1.0, 0.1, z, lw, 0.0, 1.0, *kargs)[I_DNU]
        assert dnu == pytest.approx(C * z * math.exp(lw) / (a * math.exp(lw) + b), rel=1e-12)


def ln_p_coll(x, lw, prm):
    return math.log(cl.pressure_collisional(prm.nu_c - math.exp(x), math.exp(lw), prm.e_n, prm.nu_c, prm.k_n))


def coll_state(ds_part, prm):
    """(x, s, u, z, lw, I) rows from Dataset profiles."""
    nu, w = ds_part["nu"].values, ds_part["w"].values
    return np.vstack(
        [np.log(prm.nu_c - nu), ds_part["s"].values, ds_part["u"].values, ds_part["q"].values / w**2, np.log(w),
         ds_part["I"].values]
    )


def bed_state(ds_part):
    w = ds_part["w"].values
    return np.vstack(
        [ds_part["nu"].values, ds_part["s"].values, ds_part["u"].values, ds_part["q"].values / w**2, np.log(w),
         ds_part["I"].values]
    )


def interp_rows(t_new, t, Y):
    return np.vstack([np.interp(t_new, t, row) for row in Y])


def rel_max(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))))


N_MESH = 151
#: solve_bvp's tolerance on the relative collocation residual. 1e-8 is out of reach: the right-hand sides
#: are only C0 in y where nu crosses 0.4 (g0 (2.6) joins (2.5) with a jump in its second derivative) and
#: where ell crosses 1 (L = max(1, ell), (2.9)). There the defect of the cubic collocation falls only like
#: h * [f'], so solve_bvp bisects that interval down to h ~ 1e-10, where the round-off of the derivative of the
#: interpolant (~1e-16 |y| / h) dominates and the residual grows again (measured: it stalls at ~5e-7 with
#: ~1300 nodes at y = 2.805, nu = 0.4, then diverges past 1e5 nodes). At 1e-6 it converges in ~300 nodes, and
#: the agreement asserted below (1e-5 relative) is still far above the resulting error (~1e-9 in p).
BVP_TOL = 1e-6
BC_TOL = 1e-8
MAX_NODES = 100000


@pytest.fixture(scope="module")
def bed_collocation(bed_14_p20):
    ds = bed_14_p20
    prm = ektdae.params_of(ds)
    kargs = prm.kernel_args
    R, P = ds.attrs["R"], float(ds["p"])
    h2 = float(ds["h2"])
    bed = ds.where(ds["region"] == "bed", drop=True)
    coll = ds.where(ds["region"] == "collisional", drop=True)
    # the collisional guess starts at the bed surface with x = ln eps_i and the bed's other components
    Yc = coll_state(coll, prm)
    Yi = bed_state(bed.isel(y=[-1]))
    Yi[0, 0] = math.log(prm.eps_i)
    Yc = np.hstack([Yi, Yc])
    tc = np.concatenate([[0.0], (coll["y"].values - h2) / (R - h2)])
    tb = bed["y"].values / h2
    t = np.linspace(0.0, 1.0, N_MESH)
    Y0 = np.vstack([interp_rows(t, tb, bed_state(bed)), interp_rows(t, tc, Yc)])

    def fun(t, Y, p):
        h2 = p[0]
        return np.vstack([h2 * bed_rate(Y[:6], kargs), (R - h2) * coll_rate(Y[6:], kargs)])

    def jac(t, Y, p):
        h2 = p[0]
        dfdy = np.zeros((12, 12, Y.shape[1]))
        dfdy[:6, :6] = h2 * bed_jac(Y[:6], kargs)
        dfdy[6:, 6:] = (R - h2) * coll_jac(Y[6:], kargs)
        dfdp = np.vstack([bed_rate(Y[:6], kargs), -coll_rate(Y[6:], kargs)])[:, None, :]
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
                ln_p_coll(ya[6], ya[10], prm) - math.log(P),  # the given wall pressure
            ]
        )  # fmt: skip

    sol = solve_bvp(fun, bc, t, Y0, p=[h2], fun_jac=jac, tol=BVP_TOL, bc_tol=BC_TOL, max_nodes=MAX_NODES)
    return ds, prm, sol


@pytest.fixture(scope="module")
def collisional_collocation(low_14_150):
    ds = low_14_150
    prm = ektdae.params_of(ds)
    kargs = prm.kernel_args
    R, Q = ds.attrs["R"], float(ds["Q"])
    t = np.linspace(0.0, 1.0, N_MESH)
    Y0 = interp_rows(t, ds["y"].values / R, coll_state(ds, prm))

    def fun(t, Y, p):
        return R * coll_rate(Y, kargs)

    def jac(t, Y, p):
        return R * coll_jac(Y, kargs), np.zeros((6, 1, Y.shape[1]))

    def bc(ya, yb, p):
        slip, energy = wall_residuals(yb, prm)
        return np.array([ya[1], ya[3], ya[5], ln_p_coll(ya[0], ya[4], prm) - p[0], slip, energy, yb[5] / Q - 1.0])

    lnP0 = [math.log(float(ds["p"]))]
    sol = solve_bvp(fun, bc, t, Y0, p=lnP0, fun_jac=jac, tol=BVP_TOL, bc_tol=BC_TOL, max_nodes=MAX_NODES)
    return ds, prm, sol


@pytest.mark.slow
def test_collocation_with_bed(bed_collocation):
    ds, prm, sol = bed_collocation
    assert sol.status == 0, sol.message
    R = ds.attrs["R"]
    h2 = float(sol.p[0])
    Yb_end = sol.sol(1.0)
    Q = float(Yb_end[11])
    w_i = math.exp(float(sol.sol(0.0)[10]))
    p = cl.pressure_collisional(prm.nu_c - prm.eps_i, w_i, prm.e_n, prm.nu_c, prm.k_n)
    p_bed = cl.pressure_bed(prm.nu_c, w_i, prm.e_n, prm.nu_c, prm.k_n)
    print(f"collocation with bed: {sol.x.size} nodes, h2 = {h2:.10g}, Q = {Q:.10g}, p_bed = {p_bed:.10g}")
    assert rel_max(p, ds["p"]) < 1e-5
    assert rel_max(p_bed, ds["p_bed"]) < 1e-5
    assert rel_max(Q, ds["Q"]) < 1e-5
    assert rel_max(R - h2, ds["h1"]) < 1e-5
    assert rel_max(h2, ds["h2"]) < 1e-5
    # profiles on the shooting grid, each region from its own half of the BVP
    y = ds["y"].values
    in_bed = ds["region"].values == "bed"
    tb = np.clip(y[in_bed] / h2, 0.0, 1.0)
    tc = np.clip((y[~in_bed] - h2) / (R - h2), 0.0, 1.0)
    Yb, Yc = sol.sol(tb)[:6], sol.sol(tc)[6:]
    nu = np.concatenate([Yb[0], prm.nu_c - np.exp(Yc[0])])
    u = np.concatenate([Yb[2], Yc[2]])
    w = np.exp(np.concatenate([Yb[4], Yc[4]]))
    assert rel_max(nu, ds["nu"].values) < 1e-5
    assert rel_max(u, ds["u"].values) < 1e-5
    assert rel_max(w, ds["w"].values) < 1e-5


@pytest.mark.slow
def test_collocation_without_bed(collisional_collocation):
    ds, prm, sol = collisional_collocation
    assert sol.status == 0, sol.message
    R = ds.attrs["R"]
    P = math.exp(float(sol.p[0]))
    Q = float(sol.sol(1.0)[5])
    print(f"collocation without bed: {sol.x.size} nodes, p = {P:.10g}, Q = {Q:.10g}")
    assert rel_max(P, ds["p"]) < 1e-5
    assert rel_max(Q, ds["Q"]) < 1e-5
    assert float(ds["h1"]) == R
    Y = sol.sol(ds["y"].values / R)
    assert rel_max(prm.nu_c - np.exp(Y[0]), ds["nu"].values) < 1e-5
    assert rel_max(Y[2], ds["u"].values) < 1e-5
    assert rel_max(np.exp(Y[4]), ds["w"].values) < 1e-5
