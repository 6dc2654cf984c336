"""The unsteady two-dimensional model, linearised about a steady chute flow (issue 17; docs/stability.md).

Fields depend on x (along the chute, the flow direction), y (across) and t. A steady solution gives the
base state N(y) (volume fraction), U(y) (velocity along x), V = 0 and T(y) (granular temperature); a normal
mode adds eps * f(y) exp(i k x + sigma t) to each of nu, u, v, T. The balances (3.1)-(3.3) with the tensorial
constitutive relations

    sigma_ij = -p(nu, T) delta_ij + 2 eta(nu, T) D°_ij        D° = D - (1/3) tr(D) I  (no bulk viscosity)
    q_i      = -kappa(nu, T) dT/dx_i - lam(nu, T) dnu/dx_i     (2.8) / (2.15)
    gamma    = gamma(nu, T, gd),  gd = (2 D°:D°)^(1/2)          (2.7) with |u'| -> gd in L (2.9) / (2.14)

reduce to the paper's relations in steady shear (D°_xy = u'/2, gd = |u'|). The erodible bed keeps (3.18):
no working of the stress in its energy balance, which gains the time derivative.

The linearisation is done once, here, on abstract material functions p, eta, kappa, lam, gamma: the
coefficient of each perturbation (and of its y-derivatives) is an expression in the values and partial
derivatives of those functions and in the base state and its y-derivatives. Two kinds of generated module
follow (symbolic/generate.py writes them):

- ``stab_operator``: the coefficient matrices of the linear operator, model-independent;
- ``stab_<kind>_<closures>``: per model, the material functions and their partial derivatives from the
  closures of section 2, the base state's y-derivatives from the steady right-hand sides (exact, not from
  differentiating interpolants), and the linearised wall conditions.

The derivative d/dx of a perturbation is written K f with the symbol K standing for i k; the operator is
a polynomial in K whose coefficients are real.
"""

from __future__ import annotations

import functools
from contextlib import contextmanager
from dataclasses import dataclass

import sympy as sp

from . import closures as c
from . import regions as r

R_ = sp.Rational

# --- symbols at one point y --------------------------------------------------------------------------

K = sp.Symbol("K")  # i k: d/dx of a normal mode
SIGMA = sp.Symbol("sigma")  # the growth rate, d/dt of a normal mode

#: The base state at a point and its y-derivatives: nu, nu', nu'', u, u', u'', T, T', T''; sgn = sign(u').
BASE = sp.symbols("N N_y N_yy U U_y U_yy T0 T0_y T0_yy sgn", real=True)
N0, N1, N2, U0, U1, U2, T0, T1, T2, SGN = BASE
#: The perturbation fields, in the order of the unknowns of the discretisation.
FIELDS = ("nu", "u", "v", "T")
PERT = {f: sp.symbols(f"{f}1 {f}1_y {f}1_yy", real=True) for f in FIELDS}
#: The equations, in the order of the rows: (3.1) mass, (3.2) x and y momentum, (3.3) fluctuation energy.
EQUATIONS = ("mass", "x_momentum", "y_momentum", "energy")

#: Material functions of (nu, T): pressure, shear viscosity, conductivity, the nu-gradient coefficient of q.
MATERIAL = ("p", "eta", "kappa", "lam")
PARTIALS = ("", "_n", "_T", "_nn", "_nT", "_TT")
MAT = {m: {d: sp.Symbol(m + d, real=True) for d in PARTIALS} for m in MATERIAL}
#: gamma(nu, T, gd) and its first partial derivatives.
GAM = {d: sp.Symbol("gamma" + d, real=True) for d in ("", "_n", "_T", "_g")}


def _material_symbols() -> list[sp.Symbol]:
    return [MAT[m][d] for m in MATERIAL for d in PARTIALS] + list(GAM.values())


def _dy_map() -> dict[sp.Symbol, sp.Expr]:
    """d/dy of every point symbol (chain rule through the base state for the material functions)."""
    m: dict[sp.Symbol, sp.Expr] = {N0: N1, N1: N2, U0: U1, U1: U2, T0: T1, T1: T2, SGN: sp.Integer(0)}
    for f in FIELDS:
        a, b, cc = PERT[f]
        m[a], m[b] = b, cc
    for name in MATERIAL:
        s = MAT[name]
        m[s[""]] = s["_n"] * N1 + s["_T"] * T1
        m[s["_n"]] = s["_nn"] * N1 + s["_nT"] * T1
        m[s["_T"]] = s["_nT"] * N1 + s["_TT"] * T1
    return m


_NO_DY = {N2, U2, T2, *(PERT[f][2] for f in FIELDS), *(MAT[m][d] for m in MATERIAL for d in ("_nn", "_nT", "_TT"))}


def dy(expr: sp.Expr) -> sp.Expr:
    """d/dy of an expression in the point symbols; refuses third derivatives (none are needed)."""
    expr = sp.sympify(expr)
    bad = expr.free_symbols & _NO_DY
    if bad:
        raise ValueError(f"d/dy would need the derivative of {sorted(map(str, bad))}")
    m = _dy_map()
    return sp.Add(*[sp.diff(expr, s_) * m[s_] for s_ in expr.free_symbols if s_ in m])


@dataclass(frozen=True)
class Lin:
    """A field to first order: base + eps * pert exp(i k x + sigma t); pert is linear in the perturbations."""

    base: sp.Expr
    pert: sp.Expr

    def __add__(self, o):
        o = _lin(o)
        return Lin(self.base + o.base, self.pert + o.pert)

    __radd__ = __add__

    def __sub__(self, o):
        o = _lin(o)
        return Lin(self.base - o.base, self.pert - o.pert)

    def __rsub__(self, o):
        return _lin(o) - self

    def __neg__(self):
        return Lin(-self.base, -self.pert)

    def __mul__(self, o):
        o = _lin(o)
        return Lin(self.base * o.base, self.base * o.pert + self.pert * o.base)

    __rmul__ = __mul__

    def dx(self) -> Lin:
        return Lin(sp.Integer(0), K * self.pert)  # the base state does not depend on x

    def dy(self) -> Lin:
        return Lin(dy(self.base), dy(self.pert))

    def dt(self) -> Lin:
        return Lin(sp.Integer(0), SIGMA * self.pert)


def _lin(o) -> Lin:
    return o if isinstance(o, Lin) else Lin(sp.sympify(o), sp.Integer(0))


def _fields() -> tuple[Lin, Lin, Lin, Lin]:
    nu = Lin(N0, PERT["nu"][0])
    u = Lin(U0, PERT["u"][0])
    v = Lin(sp.Integer(0), PERT["v"][0])
    T = Lin(T0, PERT["T"][0])
    return nu, u, v, T


def _material(name: str, nu: Lin, T: Lin) -> Lin:
    """A material function of (nu, T) to first order."""
    s = MAT[name]
    return Lin(s[""], s["_n"] * nu.pert + s["_T"] * T.pert)


def _strain(u: Lin, v: Lin) -> dict[tuple[str, str], Lin]:
    """D_ij of the in-plane velocity (D_zz = 0, no z dependence)."""
    half = R_(1, 2)
    return {
        ("x", "x"): u.dx(),
        ("y", "y"): v.dy(),
        ("x", "y"): half * (u.dy() + v.dx()),
    }


def balances(bed: bool) -> dict[str, Lin]:
    """The residuals (lhs - rhs) of (3.1)-(3.3) for the linearised fields, in one region.

    bed: the erodible bed, whose energy balance (3.18) has no working of the stress.
    """
    nu, u, v, T = _fields()
    D = _strain(u, v)
    div = D["x", "x"] + D["y", "y"]
    third = R_(1, 3)
    p, eta = _material("p", nu, T), _material("eta", nu, T)
    # sigma = -p I + 2 eta D° with D° = D - (1/3) div I (3-D trace: D°_zz = -(1/3) div)
    sxx = -p + 2 * eta * (D["x", "x"] - third * div)
    syy = -p + 2 * eta * (D["y", "y"] - third * div)
    sxy = 2 * eta * D["x", "y"]
    kappa, lam = _material("kappa", nu, T), _material("lam", nu, T)
    qx = -kappa * T.dx() - lam * nu.dx()  # (2.8), (2.15) as vectors
    qy = -kappa * T.dy() - lam * nu.dy()
    # gd = (2 D°:D°)^(1/2): to first order about simple shear, |u'| + sign(u') (du/dy + dv/dx)
    gd = Lin(sp.Abs(U1), SGN * (2 * D["x", "y"]).pert)
    gamma = Lin(GAM[""], GAM["_n"] * nu.pert + GAM["_T"] * T.pert + GAM["_g"] * gd.pert)

    def material_derivative(f: Lin) -> Lin:
        return f.dt() + u * f.dx() + v * f.dy()

    mass = nu.dt() + (nu * u).dx() + (nu * v).dy()  # (3.1) for rho = nu
    xmom = nu * material_derivative(u) - (sxx.dx() + sxy.dy() + nu)  # (3.2), gravity along +x
    ymom = nu * material_derivative(v) - (sxy.dx() + syy.dy())
    # sigma:D = -p div + 2 eta D°:D (the working of the stress)
    dd = D["x", "x"] * D["x", "x"] + D["y", "y"] * D["y", "y"] + 2 * D["x", "y"] * D["x", "y"]
    working = -p * div + 2 * eta * (dd - third * div * div)
    energy = R_(3, 2) * nu * material_derivative(T) + qx.dx() + qy.dy() + gamma
    if not bed:
        energy = energy - working  # (3.3); the bed drops the working of the stress, (3.18)
    return {"mass": mass, "x_momentum": xmom, "y_momentum": ymom, "energy": energy}


def steady_residuals(bed: bool) -> dict[str, sp.Expr]:
    """The base parts of the balances: they vanish on a steady solution (a check of the derivation)."""
    return {k: v.base for k, v in balances(bed).items()}


#: Highest power of K (i k) in the operator.
K_POWERS = (0, 1, 2)


def operator_coefficients(bed: bool) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """Flattened coefficients of the linear operator sigma B f = A f of one region.

    A[eq][field][order][power]: the coefficient of K**power * d^order f/dy^order in -(pert of eq) at
    sigma = 0, flattened in the order (equation, field, order, power); B[eq][field]: the coefficient of
    sigma * f (no derivatives of f carry sigma).
    """
    bal = balances(bed)
    A: list[sp.Expr] = []
    B: list[sp.Expr] = []
    for eq in EQUATIONS:
        pert = sp.expand(bal[eq].pert)
        poly_sigma = sp.Poly(pert, SIGMA)
        assert poly_sigma.degree() <= 1, eq
        rest = pert.subs(SIGMA, 0)
        with_sigma = sp.expand(pert - rest) / SIGMA
        for f in FIELDS:
            for order, sym in enumerate(PERT[f]):
                coeff = sp.expand(rest).coeff(sym)
                poly = sp.Poly(coeff, K)
                assert poly.degree() <= max(K_POWERS), (eq, f, order)
                for power in K_POWERS:
                    A.append(-sp.factor_terms(poly.coeff_monomial(K**power)))
            b = sp.expand(with_sigma)
            assert all(not b.coeff(s_).has(*PERT[f]) for s_ in PERT[f])
            B.append(b.coeff(PERT[f][0]))
            assert b.coeff(PERT[f][1]) == 0 and b.coeff(PERT[f][2]) == 0
        # linear and complete: nothing left over
        leftover = sp.expand(rest - sum(sp.expand(rest).coeff(s_) * s_ for f in FIELDS for s_ in PERT[f]))
        assert leftover == 0, (eq, leftover)
    return A, B


#: Boundary quantities: the shear traction sigma_xy, the normal energy flux q_y, the pressure p, and the
#: normal traction -sigma_yy, each linear in (f, f') of the fields (and K).
TRACTIONS = ("s", "q", "p", "normal_stress")


def traction_coefficients() -> list[sp.Expr]:
    """Coefficients of the perturbations of TRACTIONS, flattened as (quantity, field, order 0..1, power)."""
    nu, u, v, T = _fields()
    D = _strain(u, v)
    div = D["x", "x"] + D["y", "y"]
    p, eta = _material("p", nu, T), _material("eta", nu, T)
    kappa, lam = _material("kappa", nu, T), _material("lam", nu, T)
    quantities = {
        "s": (2 * eta * D["x", "y"]).pert,
        "q": (-kappa * T.dy() - lam * nu.dy()).pert,
        "p": p.pert,
        "normal_stress": (p - 2 * eta * (D["y", "y"] - R_(1, 3) * div)).pert,
    }
    out = []
    for name in TRACTIONS:
        e = sp.expand(quantities[name])
        for f in FIELDS:
            for order in (0, 1):
                poly = sp.Poly(e.coeff(PERT[f][order]), K)
                out += [poly.coeff_monomial(K**pw) for pw in (0, 1)]
            assert e.coeff(PERT[f][2]) == 0
    return out


def traction_slopes() -> list[sp.Expr]:
    """d/dy of the base shear stress and normal energy flux (for conditions at a displaced surface)."""
    nu, u, v, T = _fields()
    eta, kappa, lam = _material("eta", nu, T), _material("kappa", nu, T), _material("lam", nu, T)
    s_base = (2 * eta * _strain(u, v)["x", "y"]).base
    q_base = (-kappa * T.dy() - lam * nu.dy()).base
    return [dy(s_base), dy(q_base)]


def kinks(expr: sp.Expr, var: sp.Symbol) -> list[sp.Expr]:
    """The values of var at which a Piecewise inside expr switches (conditions var < value)."""
    out = []
    for pw in expr.atoms(sp.Piecewise):
        for _, cond in pw.args:
            if isinstance(cond, sp.core.relational.Relational) and cond.lhs == var:
                out.append(cond.rhs)
    return sorted(set(out), key=float)


def operator_args() -> list[sp.Symbol]:
    return [*BASE, *_material_symbols()]


# --- per model: material functions from the closures ------------------------------------------------

Tsym = sp.Symbol("T", positive=True)
q_sym = sp.Symbol("q", real=True)
gd_sym = sp.Symbol("gd", nonnegative=True)


#: g0 and its first three derivatives in nu, as symbols: the collisional kernels are generated in them
#: (compact expressions, quick common-subexpression elimination) and a small kernel computes them.
G0_ORDER = 3
G0D = sp.symbols(f"g0_0:{G0_ORDER + 1}", real=True)
_g0f = sp.Function("g0f")


def g0_derivatives() -> list[sp.Expr]:
    """g0 (the active variant's) and its derivatives d^j g0 / dnu^j, j = 0..G0_ORDER."""
    g = c.g0(c.nu, c.nu_c)
    return [sp.diff(g, c.nu, j) for j in range(G0_ORDER + 1)]


@contextmanager
def g0_as_function():
    """Within: the closures see g0 as an undefined function g0f(nu) (the active variant's other slots kept)."""
    table = dict(c._VARIANT_CLOSURES.get() or {})
    table["g0"] = lambda nu, nu_c: _g0f(nu)
    token = c._VARIANT_CLOSURES.set(table)
    try:
        yield
    finally:
        c._VARIANT_CLOSURES.reset(token)


def in_g0_symbols(expr: sp.Expr) -> sp.Expr:
    """expr as built (inside g0_as_function, g0 is already the function g0f)."""
    return sp.sympify(expr)


def g0_symbols_back(expr: sp.Expr) -> sp.Expr:
    """Replace g0f(nu) and its nu-derivatives by the symbols G0D."""
    expr = sp.sympify(expr)
    reps = {sp.Derivative(_g0f(c.nu), (c.nu, j)): G0D[j] for j in range(G0_ORDER, 0, -1)}
    out = expr.xreplace(reps).xreplace({_g0f(c.nu): G0D[0]})
    assert not out.has(_g0f), "a derivative of g0 beyond G0_ORDER"
    return out


# One set of partials per expression, shared by every model: with g0 a function they do not depend on its closure.
@functools.cache
def _partials_of(e: sp.Expr) -> tuple[sp.Expr, ...]:
    n, T = c.nu, Tsym
    out = [e, sp.diff(e, n), sp.diff(e, T), sp.diff(e, n, 2), sp.diff(e, n, T), sp.diff(e, T, 2)]
    return tuple(g0_symbols_back(x) for x in out)


def _partials(expr: sp.Expr) -> list[sp.Expr]:
    """(f, f_n, f_T, f_nn, f_nT, f_TT) of an expression in c.nu and Tsym (g0 as G0D symbols); a new list each call."""
    return list(_partials_of(in_g0_symbols(expr)))


def collisional_material() -> list[sp.Expr]:
    """p (2.3), eta from (2.4), kappa and lam from (2.8), each with its partials, in (nu, T) and G0D."""
    with g0_as_function():
        return _collisional_material()


def _collisional_material() -> list[sp.Expr]:
    nu, w = c.nu, sp.sqrt(Tsym)
    chi = c.contact_factor(nu, w, c.nu_c, c.k_n)
    p = c.pressure_collisional(nu, w, c.e_n, c.nu_c, c.k_n)
    eta = c.f2(nu, c.e_n, c.nu_c) * w / chi  # (2.4): s = eta u'
    kappa = c.f4(nu, c.e_n, c.nu_c) * w / chi  # (2.8): coefficient of -T'
    lam = c.f5(nu, c.e_n, c.nu_c) * w**3 / chi  # (2.8): coefficient of -nu'
    out: list[sp.Expr] = []
    for e in (p, eta, kappa, lam):
        out += _partials(e)
    return out


def collisional_dissipation(branch: str) -> list[sp.Expr]:
    """gamma (2.7) and its partials in (nu, T, gd) with L = 1 (branch "one") or L = f0 gd / w ("ell").

    A variant that replaces L (kinetic theory, L = 1) gives its own closure on both branches.
    """
    with g0_as_function():
        return _collisional_dissipation(branch)


def _collisional_dissipation(branch: str) -> list[sp.Expr]:
    nu, w = c.nu, sp.sqrt(Tsym)
    chi = c.contact_factor(nu, w, c.nu_c, c.k_n)
    L = c.correlation_length_in_regions(nu, w, gd_sym)
    if L == c.L_symbol:  # the max of (2.9), one branch at a time
        L = sp.Integer(1) if branch == "one" else c.correlation_ratio(nu, w, gd_sym, c.e_n, c.eps, c.nu_c)
    L = L.replace(c.abs_real, lambda a: a)  # gd >= 0
    gamma = in_g0_symbols(c.f3(nu, c.eps, c.nu_c) * w**3 / (L * chi))
    out = [gamma, sp.diff(gamma, nu), sp.diff(gamma, Tsym), sp.diff(gamma, gd_sym)]
    return [g0_symbols_back(x) for x in out]


def collisional_base_derivatives() -> list[sp.Expr]:
    """(nu, nu', nu'', u', u'', T, T', T'') of the steady collisional flow at (nu, w, s, q), exact.

    The rates (3.9), (3.11), (3.14)-(3.16) and their chain rule; L enters only through q' (an argument).
    """
    with g0_as_function():
        return _collisional_base_derivatives()


def _collisional_base_derivatives() -> list[sp.Expr]:
    q = q_sym
    rates = r.collisional_rates(q)
    dnu, du, dw = (in_g0_symbols(rates[k]) for k in ("dnu", "du", "dw"))
    dq = in_g0_symbols(rates["dq"])
    nu, w = c.nu, c.w
    speed = {nu: dnu, w: dw, r.s: -nu, q: dq}  # (3.11), (3.16), (3.9), (3.15)
    T, dT = w**2, 2 * w * dw

    def d_dy(e):
        return sum(sp.diff(e, v_) * rate for v_, rate in speed.items())

    # d/dnu of g0f(nu) appears through d_dy: nu' * g0f'(nu)
    out = [nu, dnu, d_dy(dnu), du, d_dy(du), T, dT, d_dy(dT)]
    return [g0_symbols_back(x) for x in out]


def correlation_ratio_of_shear() -> sp.Expr:
    """f0 gd / w, the second argument of the max in (2.9), at the strain-rate invariant gd."""
    return c.f0(c.nu, c.e_n, c.eps, c.nu_c) * gd_sym / sp.sqrt(Tsym)


def bed_material() -> list[sp.Expr]:
    """p (2.12), eta from (2.13), kappa (2.15), lam = 0, with their partials in (nu, T)."""
    nu, w = c.nu, sp.sqrt(Tsym)
    p = c.pressure_bed(nu, w, c.e_n, c.nu_c, c.k_n)
    eta = sp.diff(c.shear_stress_bed(p, w, c.du, c.e_n), c.du)  # (2.13): s = eta u'
    kappa = c.conductivity_bed(nu, c.e_n, c.k_n)  # (2.15)
    out: list[sp.Expr] = []
    for e in (p, eta, kappa, sp.Integer(0)):
        out += _partials(sp.sympify(e))
    return out


def bed_dissipation() -> list[sp.Expr]:
    """gamma (2.14) and its partials in (nu, T, gd)."""
    gamma = c.dissipation_bed(c.nu, sp.sqrt(Tsym), c.e_n, c.eps, c.nu_c, c.k_n)
    return [gamma, sp.diff(gamma, c.nu), sp.diff(gamma, Tsym), sp.Integer(0)]


# --- per model: the base state's y-derivatives from the steady right-hand sides ----------------------


def base_derivatives(region: r.Region) -> list[sp.Expr]:
    """(nu, nu', nu'', u', u'', T, T', T'') at a point of the steady state (region.states), exact.

    y' of the state is the region's right-hand side with its algebraic component's rate from the extras;
    second derivatives by the chain rule through it. L (collisional) enters only through z' and is an
    argument (the max of (2.9) is taken numerically).
    """
    ex = region.extras
    rates = list(region.rhs)
    rates[region.algebraic_index] = ex["dlw"] if region.name == "collisional" else ex["dnu"]
    nu, w = ex["nu"], ex["w"]
    T = w**2
    dnu, du = ex["dnu"], ex["du"]
    dT = 2 * T * ex["dlw"]

    def d_dy(e):
        return sum(sp.diff(e, s_) * rate for s_, rate in zip(region.states, rates, strict=True))

    return [nu, dnu, d_dy(dnu), du, d_dy(du), T, dT, d_dy(dT)]


BASE_OUT = ("nu", "nu_y", "nu_yy", "u_y", "u_yy", "T", "T_y", "T_yy")


# --- per model: the wall conditions, linearised ---------------------------------------------------------

WALL_VARS = (c.nu, Tsym, r.u, r.s, q_sym)


def wall_linearisation(residuals: tuple[sp.Expr, sp.Expr]) -> list[sp.Expr]:
    """d(slip, energy)/d(nu, T, u, s, q) at fixed L, d/dL, for residuals in the collisional state.

    The state (x, s, u, z, lw) is written in the physical wall quantities: x = ln(nu_c - nu), lw = ln T / 2,
    z = q / T. Flattened as (residual, variable) then (residual) for d/dL.
    """
    sub = {r.x: sp.log(c.nu_c - c.nu), r.lw: sp.log(Tsym) / 2, r.z: q_sym / Tsym}
    out: list[sp.Expr] = []
    in_phys = [sp.sympify(e).subs(sub) for e in residuals]
    for e in in_phys:
        out += [sp.diff(e, v_) for v_ in WALL_VARS]
    out += [sp.diff(e, c.L_symbol) for e in in_phys]
    return out


def wall_ell_gradient() -> list[sp.Expr]:
    """ell (2.9) at the wall with u' = chi s / (f2 w) (3.14) and d ell / d(nu, T, u, s, q)."""
    w = sp.sqrt(Tsym)
    du = c.contact_factor(c.nu, w, c.nu_c, c.k_n) * r.s / (c.f2(c.nu, c.e_n, c.nu_c) * w)
    ell = (c.f0(c.nu, c.e_n, c.eps, c.nu_c) * (-du) / w)  # u' < 0 at the wall: |u'| = -u'
    return [ell] + [sp.diff(ell, v_) for v_ in WALL_VARS]
