"""The generated linear operator at k = 0, sigma = 0 is the derivative of the steady balances (3.8)-(3.10),
computed here by central differences of the steady closures (the generated `closures` kernels)."""

from __future__ import annotations

import numpy as np

from ektdae.engine.integrate import COLLISIONAL
from ektdae.stability import base_state
from ektdae.stability.base import RegionBase, nodal, stability_kernels
from ektdae.stability.operator import EQUATIONS, PieceLayout, _Piece
from ektdae.stability.spectral import Chebyshev


def _fluxes_and_sources(params, grid, base, pert, eps):
    """The steady closures at base + eps pert: the fluxes s (2.4), p (2.3), q (2.8) and the sources nu,
    gamma (2.7), s u' of (3.8)-(3.10). The y-derivatives of base and pert are taken apart and added: D is
    linear, and D of base + eps pert in floating point would put the base's rounding into the quotient."""
    cl = params.kernels.closures
    e_n, eps_r, k_n, nu_c = params.kernel_args
    nu, u, T = (base[f] + eps * pert[f] for f in ("nu", "u", "T"))
    dnu, du, dT = (grid.D @ base[f] + eps * (grid.D @ pert[f]) for f in ("nu", "u", "T"))
    w = np.sqrt(T)
    s = cl.shear_stress_collisional(nu, w, du, e_n, nu_c, k_n)
    p = cl.pressure_collisional(nu, w, e_n, nu_c, k_n)
    chi = cl.contact_factor(nu, w, nu_c, k_n)
    q = -cl.f4(nu, e_n, nu_c) * w * dT / chi - cl.f5(nu, e_n, nu_c) * w**3 * dnu / chi
    gamma = cl.dissipation_collisional(nu, w, du, e_n, eps_r, nu_c, k_n)
    return {"s": s, "p": p, "q": q, "nu": nu, "gamma": gamma, "work": s * du}


def _steady_derivative(params, grid, base, pert, h):
    """d/deps at 0 of -(s' + nu), p', q' + gamma - s u' (the base parts of symbolic/stability.balances), by
    central differences of the closures; the outer d/dy applied to the differences."""
    a = _fluxes_and_sources(params, grid, base, pert, h)
    b = _fluxes_and_sources(params, grid, base, pert, -h)
    d = {k: (a[k] - b[k]) / (2 * h) for k in a}
    return {
        "x_momentum": -(grid.D @ d["s"] + d["nu"]),
        "y_momentum": grid.D @ d["p"],
        "energy": grid.D @ d["q"] + d["gamma"] - d["work"],
    }


def test_k0_operator_is_the_derivative_of_the_steady_balances(request):
    """On a fine grid the closures' products are resolved: the two sides agree to the FD and spectral error."""
    ds = request.getfixturevalue("low_no_bed")
    base = base_state(ds, 16)
    coarse = base.regions[-1]  # the dilute piece, out to the wall
    params = base.params
    a, b = coarse.grid.a, coarse.grid.b
    g = Chebyshev(64, a + 0.1 * (b - a), b)  # clear of the start of the piece, where g0 switches (nu = 0.4)
    m = g.n + 1
    # the base state: the polynomials through the coarse node values (differentiated exactly by D)
    N, U, T = (coarse.grid.interpolate(coarse.args[f], g.y) for f in ("N", "U", "T0"))
    prm = params.kernel_args
    mod = stability_kernels(params.model)["stab_collisional"]
    args = {"N": N, "U": U, "T0": T, "N_y": g.D @ N, "N_yy": g.D2 @ N, "U_y": g.D @ U, "U_yy": g.D2 @ U,
            "T0_y": g.D @ T, "T0_yy": g.D2 @ T, "sgn": np.sign(g.D @ U)}  # fmt: skip
    args.update({k: nodal(v, m) for k, v in zip(mod.MATERIAL, mod.material(N, T, *prm), strict=True)})
    gd = np.abs(args["U_y"])
    assert np.all(nodal(mod.ell(N, T, gd, *prm), m) < 1.0)  # L = 1 on this piece
    gam = mod.dissipation_one(N, T, gd, *prm)
    args.update({k: nodal(v, m) for k, v in zip(("gamma", "gamma_n", "gamma_T", "gamma_g"), gam, strict=True)})
    rb = RegionBase(COLLISIONAL, g, np.zeros((m, 6)), args)
    lay = PieceLayout(0, g.n, tuple(range(m)))  # nu at every node
    piece = _Piece(rb, lay, 0.0, lay.size)
    t = (g.y - g.a) / (g.b - g.a)
    f = {"nu": 1e-2 * np.cos(3 * t), "u": np.sin(2 * t) + t, "T": T * (0.3 + t**2)}  # smooth perturbations
    x = np.zeros(lay.size)
    for name, v in f.items():
        x[lay.field(name)] = v
    fd_all = _steady_derivative(params, g, {"nu": N, "u": U, "T": T}, f, 1e-5)
    for e, eq in enumerate(EQUATIONS):
        if eq == "mass":
            continue
        A, _ = piece.equation_block(e)
        linear = -(A @ x).real  # sigma B f = A f: A is minus the first-order part
        fd = fd_all[eq]
        assert np.max(np.abs(linear - fd)) < 1e-6 * np.max(np.abs(fd)), eq
