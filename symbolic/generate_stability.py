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
    consts = (
        f"FIELDS = {st.FIELDS!r}\nEQUATIONS = {st.EQUATIONS!r}\nTRACTIONS = {st.TRACTIONS!r}\n"
        f"K_POWERS = {st.K_POWERS!r}\nARGS = {tuple(str(a) for a in args)!r}\n"
    )
    doc = "Coefficients of the linearised 2-D balances (3.1)-(3.3) about a steady chute flow (symbolic/stability.py)."
    return g._module(doc, "import numpy\n", consts, fns)


def _material_fns(material, dissipation_one, dissipation_ell, ell, base_region) -> list[str]:
    nT = [c.nu, st.Tsym, *PARAMS]
    nTg = [c.nu, st.Tsym, st.gd_sym, *PARAMS]
    fns = [
        _fn("material", nT, material, "(p, eta, kappa, lam) and their partials in (nu, T): " + ", ".join(MATERIAL_OUT)),
        _fn("dissipation_one", nTg, dissipation_one, "(gamma, gamma_n, gamma_T, gamma_g) with L = 1 in (2.9)."),
        _fn("dissipation_ell", nTg, dissipation_ell, "(gamma, gamma_n, gamma_T, gamma_g) with L = f0 gd / w."),
        _fn("ell", nTg, [ell], "f0 gd / w, the second argument of the max in (2.9) (0 where L is not used)."),
    ]
    states = list(base_region.states)
    fns.append(
        _fn("base", [*states, c.L_symbol, *PARAMS], st.base_derivatives(base_region),
            "(" + ", ".join(st.BASE_OUT) + ") of the steady state at a point, from its right-hand side (exact).")
    )  # fmt: skip
    return fns


def collisional_body() -> g.Body:
    fns = _material_fns(
        st.collisional_material(),
        st.collisional_dissipation("one"),
        st.collisional_dissipation("ell"),
        st.correlation_ratio_of_shear(),
        r.collisional_region(),
    )
    consts = f"MATERIAL = {MATERIAL_OUT!r}\nBASE = {st.BASE_OUT!r}\n"
    return g._module("Material functions and base derivatives of the collisional flow, for stability.",
                     "import numpy\n", consts, fns)  # fmt: skip


def bed_body() -> g.Body:
    dis = st.bed_dissipation()
    fns = _material_fns(st.bed_material(), dis, dis, sp.Integer(0), r.bed_region())
    consts = f"MATERIAL = {MATERIAL_OUT!r}\nBASE = {st.BASE_OUT!r}\n"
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


def stab_bodies(variant: vr.Variant) -> dict[str, g.Body]:
    with variant.active():
        return {"stab_collisional": collisional_body(), "stab_bed": bed_body(), "stab_wall": wall_body(variant)}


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
