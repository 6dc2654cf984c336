"""The boundary, join and bed-surface conditions of the unsteady model, nonlinear, and their first-order parts.

Each condition is written on the perturbed fields of `nonlinear_residual` (complex step in eps, NX points in
x) at the nodes where it holds, and `first_harmonic` takes its linear part. The row names are those of
ektdae/stability/operator.py, whose algebraic rows these are meant to equal: the equation whose row a
condition takes and the piece and node of that row. Positions displaced by eps (the bed surface
y = h2 + eta, a kink of a closure y_k + zeta) enter through the fields' y-derivatives at the node.
"""

from __future__ import annotations

import numpy as np
from dual import Dual, real_value
from nonlinear_residual import FIELDS, Fields, Side, constitutive, first_harmonic, perturbed


def node(F: Fields, j: int) -> Fields:
    """The fields at node j only (axis 1 kept)."""

    def pick(x):
        return Dual(pick(x.a), pick(x.b), x.level) if isinstance(x, Dual) else np.asarray(x)[:, j : j + 1]

    return Fields({f: pick(F.value[f]) for f in FIELDS}, {f: pick(F.slope[f]) for f in FIELDS},
                  {f: pick(F.rate[f]) for f in FIELDS}, F.Dx)  # fmt: skip


def shifted(F: Fields, dy) -> Fields:
    """The fields at y + dy (dy of order eps): values and y-derivatives to first order. The second
    y-derivative is not carried (no condition differentiates a flux)."""
    value = {f: Dual(F.value[f].a + F.value[f].b * dy, F.slope[f].a + F.slope[f].b * dy) for f in FIELDS}
    slope = {f: Dual(F.slope[f].a + F.slope[f].b * dy, F.slope[f].b) for f in FIELDS}
    return Fields(value, slope, F.rate, F.Dx)


def _val(x):
    return x.a if isinstance(x, Dual) else x


def surface_fluxes(F: Fields, side: Side, slope_x) -> dict:
    """On a surface y = const + zeta(x) with slope zeta_x: the x-component of the traction sigma n and the
    normal traction -n.sigma.n, the energy flux q.n, for n = (-zeta_x, 1) (to first order in zeta)."""
    c = constitutive(F, side)
    sxx, syy, sxy = _val(c["sxx"]), _val(c["syy"]), _val(c["sxy"])
    return {"traction_x": sxy - slope_x * sxx, "normal": -(syy - 2.0 * slope_x * sxy),
            "flux": _val(c["qy"]) - slope_x * _val(c["qx"])}  # fmt: skip


def perturbation(x):
    """The first-order part of a field's value (value minus the base state's)."""
    return _val(x) - real_value(x)


def mass_rate(F: Fields) -> np.ndarray:
    """d nu / dt from (3.1): -div(nu u)."""
    nu, u, v = F.value["nu"], F.value["u"], F.value["v"]
    return -(_val(F.dx(nu * u)) + (nu * v).b)


# --- the conditions: (piece, equation, node) of the row -> samples over x ------------------------------


def centreline(F: Fields, parity: str) -> dict:
    """The perturbation's parity at y = 0 (symmetric: nu, u, T even, v odd; antisymmetric the other way)."""
    if parity == "symmetric":
        return {"x_momentum": perturbation(F.slope["u"]), "y_momentum": perturbation(F.value["v"]),
                "energy": perturbation(F.slope["T"])}  # fmt: skip
    return {"x_momentum": perturbation(F.value["u"]), "y_momentum": perturbation(F.slope["v"]),
            "energy": perturbation(F.value["T"]), "mass": perturbation(F.value["nu"])}  # fmt: skip


def wall(F: Fields, side: Side, long: bool) -> dict:
    """(4.1) and (4.3) (or the variant's wall) in the wall state, shear traction s = sigma_xy and normal flux
    q = q_y; no penetration. long: L_b = ell (its value above 1 at the base state's wall)."""
    c = constitutive(F, side)
    vals = {f: _val(F.value[f]) for f in FIELDS}
    slip, energy = side.closures.wall_residuals(vals["nu"], vals["T"], vals["u"], _val(c["sxy"]), _val(c["qy"]),
                                                side.dense, long)  # fmt: skip
    return {"x_momentum": slip, "y_momentum": vals["v"], "energy": energy}


def kink(lo: Fields, hi: Fields, side_lo: Side, side_hi: Side) -> tuple[dict, dict]:
    """A join inside the collisional flow, moved with the volume fraction by zeta = -nu' / N' (lo side):
    u, v, T continuous there (rows of lo's end node), the traction vector and the normal energy flux
    continuous (rows of hi's first node)."""
    zeta = (real_value(lo.value["nu"]) - lo.value["nu"].a) / lo.value["nu"].b
    slope_x = lo.dx(zeta)
    a, b = shifted(lo, zeta), shifted(hi, zeta)
    ta, tb = surface_fluxes(a, side_lo, slope_x), surface_fluxes(b, side_hi, slope_x)
    lo_rows = {eq: _val(a.value[f]) - _val(b.value[f]) for eq, f in (("x_momentum", "u"), ("y_momentum", "v"),
                                                                   ("energy", "T"))}  # fmt: skip
    hi_rows = {"x_momentum": ta["traction_x"] - tb["traction_x"], "y_momentum": ta["normal"] - tb["normal"],
               "energy": ta["flux"] - tb["flux"]}  # fmt: skip
    return lo_rows, hi_rows


def bed_surface(bed: Fields, coll: Fields, side_bed: Side, side_coll: Side) -> tuple[dict, dict]:
    """The bed surface y = h2 + eta, nu_bed(h2 + eta) = nu_c defining eta (docs/stability.md, "The model").

    Rows of the bed's end node: u, the x-component of the traction, T continuous at the displaced surface.
    Rows of the collisional flow's first node: the mass flux nu (v - u eta_x - eta_t) and the energy flux q.n
    continuous, nu = nu_c - eps_i on the collisional side (its base value) and its time derivative, with
    d nu / dt of each side from (3.1).
    """
    nb = bed.value["nu"]
    eta = (real_value(nb) - nb.a) / nb.b
    eta_x = bed.dx(eta)
    eta_t = -mass_rate(bed) / nb.b
    a, b = shifted(bed, eta), shifted(coll, eta)
    ta, tb = surface_fluxes(a, side_bed, eta_x), surface_fluxes(b, side_coll, eta_x)

    def mass_flux(F):
        return _val(F.value["nu"]) * (_val(F.value["v"]) - _val(F.value["u"]) * eta_x - eta_t)

    bed_rows = {
        "x_momentum": _val(a.value["u"]) - _val(b.value["u"]),
        "y_momentum": ta["traction_x"] - tb["traction_x"],
        "energy": _val(a.value["T"]) - _val(b.value["T"]),
    }
    coll_rows = {
        "x_momentum": mass_flux(a) - mass_flux(b),
        "energy": ta["flux"] - tb["flux"],
        "mass": perturbation(b.value["nu"]),
        "y_momentum": mass_rate(coll) + coll.value["nu"].b * eta_t,
    }
    return bed_rows, coll_rows


def responses(samples: dict, k: float) -> dict:
    """The first-order amplitude (of exp(i k x)) of each condition."""
    return {name: complex(np.ravel(first_harmonic(v, k))[0]) for name, v in samples.items()}


def amplitudes(samples: dict, k: float) -> dict:
    """The first-order amplitudes of each condition, flattened (e.g. one per probe of finite_differences)."""
    return {name: np.ravel(first_harmonic(v, k)) for name, v in samples.items()}


def at_ends(jets: list[dict], perts: list[dict], k: float) -> list[Fields]:
    """Perturbed fields of each piece (jets, pert at its nodes), sigma = 0 (conditions carry no sigma)."""
    return [perturbed(j, p, k, 0.0) for j, p in zip(jets, perts, strict=True)]
