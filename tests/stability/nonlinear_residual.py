"""The unsteady two-dimensional model as a nonlinear residual, and its first-order part (the independent check).

The balances (3.1)-(3.3) with gravity along +x and the tensorial relations of docs/stability.md ("The
model"): sigma = -p I + 2 eta D°, D° = D - (1/3) tr(D) I, q = -kappa grad T - lam grad nu, gamma(nu, T, gd)
with gd = (2 D°:D°)^(1/2); the bed (region "bed") keeps no working of the stress (3.18). The closures are
`paper_closures`, typed from the paper; nothing here uses symbolic/, `Lin` or the generated stab_* kernels.

A field is base + eps Re(f(y) exp(i k x + sigma t)). The residual is evaluated at NX points over one
wavelength (x-derivatives exact for the first harmonic) with eps = i H (a complex step: the imaginary part
divided by H is the first-order part, to rounding), and y-derivatives are carried by dual numbers (the
value of each field with its y-derivative). The first harmonic of the first-order part is the linear operator
applied to f: `linearised` returns it with sigma = 0 (minus it is A f) and its sigma part (B f), in the
convention of ektdae/stability (sigma B f = A f).

The conditions are nonlinear too: the wall's (4.1), (4.3) (or the variant's) with the wall state; at a join
inside the collisional flow the traction vector, the normal energy flux and the velocity and temperature
continuous at the kink moved with the volume fraction; at the bed surface y = h2 + eta (nu = nu_c on the
bed side defines eta) u and T continuous, the x-component of the traction, the normal energy flux and
the mass flux relative to the moving surface continuous, nu = nu_c - eps_i on the collisional side, and the
time derivative of that, with d nu/dt from (3.1). `base_jets` gives the base state's y-derivatives from its
state by the steady balances (3.8)-(3.10), (3.18) and the relations (2.4), (2.8), (2.15).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from dual import Dual, derivative, linear, sqrt, variable
from paper_closures import Closures

#: The complex step (eps = i H) and the number of x points over one wavelength.
H = 1e-20
NX = 3
FIELDS = ("nu", "u", "v", "T")
EQUATIONS = ("mass", "x_momentum", "y_momentum", "energy")


@dataclass(frozen=True)
class Side:
    """A piece of the base state as the residual sees it: its closures, region and branches."""

    closures: Closures
    bed: bool
    dense: bool  # g0 above its switch
    long: bool  # L = ell in (2.7) (ell > 1)

    def stress(self, nu, T):
        """(p, eta, kappa, lam) at (nu, T): pressure, shear viscosity, conductivity, nu-gradient coefficient."""
        c, d = self.closures, self.dense
        if self.bed:
            return c.bed_pressure(nu, T), c.bed_viscosity(nu, T), c.bed_conductivity(nu, T), 0.0 * nu
        lam = c.nu_gradient_coefficient(nu, T, d)
        return c.pressure(nu, T, d), c.viscosity(nu, T, d), c.conductivity(nu, T, d), lam

    def dissipation(self, nu, T, shear):
        """gamma at (nu, T) and the strain-rate invariant `shear` (2.7) or (2.14)."""
        c = self.closures
        return c.bed_dissipation(nu, T) if self.bed else c.dissipation(nu, T, shear, self.dense, self.long)


def side_of(closures: Closures, region: str, Y: np.ndarray) -> Side:
    """The branches of a piece (state Y at its nodes) from its middle node (a piece ends where one switches)."""
    mid = len(Y) // 2
    if region == "bed":
        return Side(closures, True, True, False)
    nu = closures.nu_c - np.exp(Y[mid, 0])
    dense = bool(nu >= closures.switch)
    T = np.exp(2.0 * Y[mid, 4])
    shear = abs(Y[mid, 1]) / closures.viscosity(nu, T, dense)
    return Side(closures, False, dense, bool(closures.ell(nu, T, shear, dense) > 1.0))


def on_its_side(side: Side, Y: np.ndarray) -> np.ndarray:
    """Y with every node whose nu lies beyond its piece's switch of g0 moved to the switch (1e-13 inside).

    Where the core evaluates the closures of such a node: an end node of a piece at a kink, which the core
    locates to ~1e-12 of the chute where nu' is continuous and to 4e-10 at Torquato's kink, where it jumps
    (its own nu would put 1e-9 of the jump of N'' into the comparison)."""
    if side.bed:
        return Y
    c = side.closures
    nu = c.nu_c - np.exp(Y[:, 0])
    beyond = (nu >= c.switch) != side.dense
    out = Y.copy()
    out[beyond, 0] = np.log(c.nu_c - c.switch - (1e-13 if side.dense else -1e-13))
    return out


def state_fields(side: Side, Y: np.ndarray) -> dict[str, np.ndarray]:
    """nu, s, u, T, q at the nodes from the six-component state (docs/model.md, "State variables")."""
    nu = Y[:, 0] if side.bed else side.closures.nu_c - np.exp(Y[:, 0])
    T = np.exp(2.0 * Y[:, 4])
    return {"nu": nu, "s": Y[:, 1], "u": Y[:, 2], "T": T, "q": Y[:, 3] * T}


def base_jets(side: Side, Y: np.ndarray) -> dict[str, np.ndarray]:
    """N, U, T0 and their first and second y-derivatives at the nodes, from the state by the steady model:
    s = eta u' (2.4, 2.13), q = -kappa T' - lam nu' (2.8, 2.15), p' = 0 (3.8), s' = -nu (3.9),
    q' = s u' - gamma (3.10) or -gamma (3.18), and p'' = 0."""
    st = state_fields(side, Y)
    nu, T, s, q = st["nu"], st["T"], st["s"], st["q"]

    p_n = derivative(side.stress(variable(nu, 1), T)[0], 1)  # dp/dnu and dp/dT at the nodes
    p_T = derivative(side.stress(nu, variable(T, 1))[0], 1)
    _, eta, kappa, lam = side.stress(nu, T)
    det = p_n * kappa - p_T * lam
    N_y, T_y = p_T * q / det, -p_n * q / det
    U_y = s / eta
    jn, jT = Dual(nu, N_y), Dual(T, T_y)  # first-order jets in y
    _, eta_j, kappa_j, lam_j = side.stress(jn, jT)
    U_yy = (-nu - eta_j.b * U_y) / eta
    q_y = -side.dissipation(nu, T, np.abs(U_y)) + (0.0 if side.bed else s * U_y)
    # p'' with N_yy = T_yy = 0, and q' = -(kappa T' + lam nu')': the 2 x 2 system for (N_yy, T_yy)
    hn = Dual(Dual(nu, N_y, 0), Dual(N_y, 0.0 * nu, 0), 1)
    hT = Dual(Dual(T, T_y, 0), Dual(T_y, 0.0 * T, 0), 1)
    p_yy0 = side.stress(hn, hT)[0].b.b
    rest = -q_y - kappa_j.b * T_y - lam_j.b * N_y
    N_yy = (-p_yy0 * kappa - p_T * rest) / det
    T_yy = (p_n * rest + lam * p_yy0) / det
    return {"N": nu, "N_y": N_y, "N_yy": N_yy, "U": st["u"], "U_y": U_y, "U_yy": U_yy, "T0": T, "T0_y": T_y,
            "T0_yy": T_yy, "s": s, "q": q}  # fmt: skip


# --- perturbed fields at NX points over a wavelength ---------------------------------------------------


@functools.lru_cache(maxsize=64)
def x_points(k: float) -> tuple[np.ndarray, np.ndarray]:
    """The phases exp(i k x_j) and the matrix of d/dx on them (exact on 1, cos kx, sin kx); one point at k = 0."""
    if k == 0.0:
        return np.ones(1, dtype=complex), np.zeros((1, 1))
    x = 2.0 * np.pi * np.arange(NX) / (NX * k)
    basis = np.stack([np.ones(NX), np.cos(k * x), np.sin(k * x)], axis=1)
    slopes = np.stack([np.zeros(NX), -k * np.sin(k * x), k * np.cos(k * x)], axis=1)
    return np.exp(1j * k * x), slopes @ np.linalg.inv(basis)


@dataclass
class Fields:
    """nu, u, v, T (value and y-derivative), their y-derivatives (with the second), d/dt, and d/dx."""

    value: dict
    slope: dict
    rate: dict
    Dx: np.ndarray

    def dx(self, F):
        return linear(F, lambda a: _along_x(self.Dx, a))


def _along_x(D: np.ndarray, a) -> np.ndarray:
    """D (x points by x points) applied along the first axis of a (a scalar: a constant, derivative 0)."""
    if not np.ndim(a):
        return 0.0 * a
    return (D @ a.reshape(a.shape[0], -1)).reshape(a.shape)


def perturbed(jets: dict, pert: dict, k: float, sigma: complex) -> Fields:
    """The fields base + i H Re(f exp(i k x)) at the x points; pert: field -> (f, f', f'') at the nodes."""
    phase, Dx = x_points(k)

    def wave(f):
        return 1j * H * np.real(np.multiply.outer(phase, np.asarray(f, dtype=complex)))

    zero = np.zeros_like(jets["N"])
    base = {"nu": ("N", "N_y", "N_yy"), "u": ("U", "U_y", "U_yy"), "T": ("T0", "T0_y", "T0_yy")}
    value, slope, rate = {}, {}, {}
    for f in FIELDS:
        b = [jets[n] for n in base[f]] if f in base else [zero, zero, zero]
        d = pert.get(f, (zero, zero, zero))
        value[f] = Dual(b[0] + wave(d[0]), b[1] + wave(d[1]))
        slope[f] = Dual(b[1] + wave(d[1]), b[2] + wave(d[2]))
        rate[f] = wave(sigma * np.asarray(d[0], dtype=complex))
    return Fields(value, slope, rate, Dx)


def first_harmonic(r: np.ndarray, k: float) -> np.ndarray:
    """The first-order part (imaginary part / H) of samples r over the x points, as the complex amplitude of
    exp(i k x) (at k = 0 the one sample)."""
    lin = np.imag(r) / H
    if k == 0.0:
        return lin[0] + 0j
    phase, _ = x_points(k)
    return 2.0 / NX * (np.conj(phase) @ lin.reshape(NX, -1)).reshape(lin.shape[1:])


# --- stresses, fluxes and the balances ----------------------------------------------------------------------


def constitutive(F: Fields, side: Side) -> dict:
    """Strain rate, stress, energy flux, dissipation and the working of the stress (duals in y)."""
    nu, u, v, T = (F.value[f] for f in FIELDS)
    Dxx, Dyy, Dxy = F.dx(u), F.slope["v"], 0.5 * (F.slope["u"] + F.dx(v))
    div = Dxx + Dyy
    dev_xx, dev_yy, dev_zz = Dxx - div / 3.0, Dyy - div / 3.0, -div / 3.0
    shear = sqrt(2.0 * (dev_xx**2 + dev_yy**2 + dev_zz**2 + 2.0 * Dxy**2)) if side.long else 0.0
    p, eta, kappa, lam = side.stress(nu, T)
    gamma = side.dissipation(nu, T, shear)
    sxx, syy, sxy = -p + 2.0 * eta * dev_xx, -p + 2.0 * eta * dev_yy, 2.0 * eta * Dxy
    qx = -kappa * F.dx(T) - lam * F.dx(nu)
    qy = -kappa * F.slope["T"] - lam * F.slope["nu"]
    work = sxx * Dxx + syy * Dyy + 2.0 * sxy * Dxy  # sigma_ik D_ik (D_zz = 0)
    return {"sxx": sxx, "syy": syy, "sxy": sxy, "qx": qx, "qy": qy, "gamma": gamma, "work": work, "p": p}


def _val(x):
    return x.a if isinstance(x, Dual) else x


def _dy(x):
    return x.b if isinstance(x, Dual) else 0.0


def balances(F: Fields, side: Side) -> dict[str, np.ndarray]:
    """lhs - rhs of (3.1), (3.2) along x and y, (3.3) (the bed: 3.18 with the time derivative)."""
    nu, u, v, T = (F.value[f] for f in FIELDS)
    c = constitutive(F, side)
    N = _val(nu)

    def material(f):  # D f / Dt of a field
        return F.rate[f] + _val(u * F.dx(F.value[f])) + _val(v * F.slope[f])

    mass = F.rate["nu"] + _val(F.dx(nu * u)) + _dy(nu * v)  # (3.1), rho = nu
    xmom = N * material("u") - (_val(F.dx(c["sxx"])) + _dy(c["sxy"]) + N)  # (3.2), gravity along +x
    ymom = N * material("v") - (_val(F.dx(c["sxy"])) + _dy(c["syy"]))
    energy = 1.5 * N * material("T") + _val(F.dx(c["qx"])) + _dy(c["qy"]) + _val(c["gamma"])  # (3.3)
    if not side.bed:
        energy = energy - _val(c["work"])
    return {"mass": mass, "x_momentum": xmom, "y_momentum": ymom, "energy": energy}


def linearised(jets: dict, side: Side, pert: dict, k: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Equation -> (A f, B f) at the nodes: minus the first-order part at sigma = 0, and its sigma part."""
    r0 = balances(perturbed(jets, pert, k, 0.0), side)
    r1 = balances(perturbed(jets, pert, k, 1.0), side)
    out = {}
    for eq in EQUATIONS:
        a, b = first_harmonic(r0[eq], k), first_harmonic(r1[eq], k)
        out[eq] = (-a, b - a)
    return out
