"""Generate the kernels of the linear stability analysis (symbolic/stability.py) into ektdae/_generated/.

    stab_operator.py              the coefficient matrices of the linearised balances, model-independent
    stab_collisional[_...].py     material functions, dissipation (both branches of 2.9), base derivatives
    stab_bed.py                   the same for the erodible bed
    stab_wall[_...].py            the wall conditions (4.1)-(4.4) (or the variant's), linearised
    stab_registry.py              model -> its three per-model modules

All vectorised (numpy) over the collocation nodes. Models whose module of a kind has the same text share it,
as the steady kernels do (symbolic/generate.py: distinct_kernels).
"""

from __future__ import annotations

import sympy as sp

from . import closures as c
from . import generate as g
from . import regions as r
from . import stability as st
from . import variants as vr

#: The per-model kinds of stability module.
STAB_KINDS = ("stab_collisional", "stab_bed", "stab_wall")
PARAMS = list(r.PARAMS)  # e_n, eps, k_n, nu_c
MATERIAL_OUT = tuple(m + d for m in st.MATERIAL for d in st.PARTIALS)


def _fn(name, args, exprs, doc) -> str:
    return g._function(name, args, exprs, doc, g._NumpyPrinter())


def operator_body() -> g.Body:
    """The model-independent coefficient matrices of both regions and of the boundary quantities."""
    args = st.operator_args()
    fns = []
    for region, bed in (("collisional", False), ("bed", True)):
        A, B = st.operator_coefficients(bed)
        doc = (
            f"A of the {region} region, flattened (equation, field, y-order 0..2, power of i k 0..2): "
            "sigma B f = A f."
        )
        fns.append(_fn(f"{region}_A", args, A, doc))
        fns.append(_fn(f"{region}_B", args, B, f"B of the {region} region, flattened (equation, field)."))
    doc = "Perturbations of (s, q, p, -sigma_yy), flattened (quantity, field, y-order 0..1, power of i k 0..1)."
    fns.append(_fn("tractions", args, st.traction_coefficients(), doc))
    fns.append(_fn("traction_slopes", args, st.traction_slopes(), "d/dy of the base (s, q)."))
    consts = (
        f"FIELDS = {st.FIELDS!r}\nEQUATIONS = {st.EQUATIONS!r}\nTRACTIONS = {st.TRACTIONS!r}\n"
        f"K_POWERS = {st.K_POWERS!r}\nARGS = {tuple(str(a) for a in args)!r}\n"
    )
    doc = "Coefficients of the linearised 2-D balances (3.1)-(3.3) about a steady chute flow (symbolic/stability.py)."
    return g._module(doc, "import numpy\n", consts, fns)


def _glue(name: str, inner: str, args: str, pre: str, call: str, doc: str) -> str:
    """A small wrapper kernel (hand-written glue, no coefficient): computes pre, then calls the inner kernel."""
    return f'def {name}({args}):\n    """{doc}"""\n{pre}    return {inner}({call})\n'


def collisional_body() -> g.Body:
    """The collisional flow: kernels in g0's derivatives G0D (symbolic/stability.py) and their glue."""
    P = ", ".join(map(str, PARAMS))
    G = ", ".join(map(str, st.G0D))
    nT = [c.nu, st.Tsym, *st.G0D, *PARAMS]
    nTg = [c.nu, st.Tsym, st.gd_sym, *st.G0D, *PARAMS]
    g0_args = [c.nu, c.nu_c]
    pre = f"    {G}, = _g0_derivatives(nu, nu_c)\n"
    fns = [
        _fn("_g0_derivatives", g0_args, st.g0_derivatives(), "g0 and its nu-derivatives up to the third."),
        _fn("_material", nT, st.collisional_material(), "material() in g0's derivatives."),
        _glue("material", "_material", f"nu, T, {P}", pre, f"nu, T, {G}, {P}",
              "(p, eta, kappa, lam) and their partials in (nu, T): " + ", ".join(MATERIAL_OUT)),
    ]  # fmt: skip
    for branch in ("one", "ell"):
        fns.append(_fn(f"_dissipation_{branch}", nTg, st.collisional_dissipation(branch), "in g0's derivatives."))
        L = "1" if branch == "one" else "f0 gd / w"
        doc = f"(gamma, gamma_n, gamma_T, gamma_g) with L = {L}."
        call = f"nu, T, gd, {G}, {P}"
        fns.append(_glue(f"dissipation_{branch}", f"_dissipation_{branch}", f"nu, T, gd, {P}", pre, call, doc))
    fns.append(_fn("ell", [c.nu, st.Tsym, st.gd_sym, *PARAMS], [st.correlation_ratio_of_shear()],
                   "f0 gd / w, the second argument of the max in (2.9)."))  # fmt: skip
    phys = [c.nu, c.w, r.s, st.q_sym, c.L_symbol, *st.G0D, *PARAMS]
    fns.append(_fn("_base", phys, st.collisional_base_derivatives(), "base() in physical variables."))
    pre_b = (
        "    nu = nu_c - numpy.exp(x)\n    w = numpy.exp(lw)\n    q = z * w * w\n"
        f"    {G}, = _g0_derivatives(nu, nu_c)\n"
    )
    doc = "(" + ", ".join(st.BASE_OUT) + ") of the steady state at a point, from its right-hand side."
    fns.append(_glue("base", "_base", f"x, s, u, z, lw, I, L, {P}", pre_b, f"nu, w, s, q, L, {G}, {P}", doc))
    knots = tuple(float(v_) for v_ in st.kinks(c.g0(c.nu, c.nu_c), c.nu))
    L_kink = c.correlation_length_in_regions(c.nu, c.w, c.du) == c.L_symbol
    consts = (
        f"MATERIAL = {MATERIAL_OUT!r}\nBASE = {st.BASE_OUT!r}\n"
        "#: Volume fractions where a Piecewise closure switches (the base state is not smooth there).\n"
        f"KINKS_NU = {knots!r}\n"
        "#: Whether L = max(1, ell) (2.9) switches where ell = 1.\n"
        f"KINK_ELL = {L_kink!r}\n"
    )
    return g._module("Material functions and base derivatives of the collisional flow, for stability.",
                     "import numpy\n", consts, fns)  # fmt: skip


def bed_body() -> g.Body:
    nT = [c.nu, st.Tsym, *PARAMS]
    nTg = [c.nu, st.Tsym, st.gd_sym, *PARAMS]
    dis = st.bed_dissipation()
    region = r.bed_region()
    fns = [
        _fn("material", nT, st.bed_material(), "(p, eta, kappa, lam) and their partials in (nu, T): "
            + ", ".join(MATERIAL_OUT)),
        _fn("dissipation_one", nTg, dis, "(gamma, gamma_n, gamma_T, gamma_g) of (2.14)."),
        _fn("dissipation_ell", nTg, dis, "(gamma, gamma_n, gamma_T, gamma_g) of (2.14) (no L in the bed)."),
        _fn("ell", nTg, [sp.Integer(0)], "0: no correlation length in the bed."),
        _fn("base", [*region.states, c.L_symbol, *PARAMS], st.base_derivatives(region),
            "(" + ", ".join(st.BASE_OUT) + ") of the steady state at a point, from its right-hand side (exact)."),
    ]  # fmt: skip
    consts = f"MATERIAL = {MATERIAL_OUT!r}\nBASE = {st.BASE_OUT!r}\nKINKS_NU = ()\nKINK_ELL = False\n"
    return g._module("Material functions and base derivatives of the erodible bed, for stability.",
                     "import numpy\n", consts, fns)  # fmt: skip


def wall_body(variant: vr.Variant) -> g.Body:
    wall = variant.wall
    (slip, energy), _ = wall.residuals()
    args = [*st.WALL_VARS, c.L_symbol, *PARAMS, *wall.params]
    lin = st.wall_linearisation((slip, energy))
    names = ", ".join(str(v_) for v_ in st.WALL_VARS)
    fns = [
        _fn("linearisation", args, lin,
            f"d(slip, energy)/d({names}) at fixed L (row-major 2x5), then d(slip, energy)/dL."),
        _fn("ell_gradient", [*st.WALL_VARS, *PARAMS], st.wall_ell_gradient(),
            f"ell of (2.9) at the wall with u' from (3.14) and d ell / d({names})."),
    ]  # fmt: skip
    consts = f"PARAMS = {tuple(str(s_) for s_ in wall.params)!r}\nVARS = {tuple(str(v_) for v_ in st.WALL_VARS)!r}\n"
    return g._module(f"The {wall.doc}, linearised for stability.", "import numpy\n", consts, fns)


#: The slots each kind reads: models that agree on them share the body, which is built once (a cache, not a
#: claim: distinct_kernels still checks that the bodies split by slots this way).
_READS = {"stab_collisional": ("g0", "correlation_length"), "stab_bed": (), "stab_wall": vr.SLOTS}
_BUILT: dict[tuple, g.Body] = {}


def stab_bodies(variant: vr.Variant) -> dict[str, g.Body]:
    makers = {"stab_collisional": collisional_body, "stab_bed": bed_body, "stab_wall": lambda: wall_body(variant)}
    names = variant.closure_names()
    out = {}
    with variant.active():
        for kind, make in makers.items():
            key = (kind, *(names[slot] for slot in _READS[kind]))
            if key not in _BUILT:
                _BUILT[key] = make()
            out[kind] = _BUILT[key]
    return out


def build() -> dict[str, str]:
    """Path (relative to ektdae/_generated/) -> text of the stability kernels and their registry."""
    variants = vr.all_variants()
    kernels = g.distinct_kernels(variants, STAB_KINDS, stab_bodies)
    files = {f"{k.name}.py": k.text() for k in kernels}
    op = g.Kernel("stab_operator", (), tuple(v.name for v in variants), operator_body())
    files["stab_operator.py"] = op.text()
    module_of = {(k.kind, m): k.name for k in kernels for m in k.models}
    text = g.header(f"The registry of the stability kernels: each model's modules (sympy {sp.__version__}).")
    text += '"""Stability kernels of each model (symbolic/stability.py): model -> kind -> module."""\n\n'
    text += "STAB_MODELS = {\n"
    for v in variants:
        text += f"    {v.name!r}: {({kind: module_of[kind, v.name] for kind in STAB_KINDS})!r},\n"
    text += "}\n"
    files["stab_registry.py"] = text
    return files
