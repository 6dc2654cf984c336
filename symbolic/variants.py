"""Closure variants: small named sets of closures put in place of the paper's, each generated into kernels.

The paper's model is ``ekt``. A variant replaces the closures of one or more *slots*; components that touch
different slots compose (``kt+torquato``), and every composition is generated:

    kt               slot correlation_length   classical kinetic theory: L = 1 in (2.7) and at the wall (4.4)
    torquato         slot g0                   Torquato (1995) above the freezing point, Carnahan-Starling below
    johnson-jackson  slot wall                 Johnson & Jackson (1987) wall instead of Richman's (4.1)-(4.4)

The closures (symbolic/closures.py), the regions (symbolic/regions.py) and the wall (symbolic/wall.py) read the
active variant's slots through ``closures.variant_closure``; ``Variant.active()`` sets them while its kernels
are generated, and ``Variant.closure_names()`` says which closure is in each slot: models that agree on the
slots a kernel module reads share that module (symbolic/generate.py). The equations and sources are in
docs/model.md, "Closure variants"; how to add a variant is in docs/adding-a-closure.md.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import sympy as sp

from . import closures as c
from . import regions as r
from . import wall as wl

BASE = "ekt"

# --- torquato: g0 of Torquato (1995) ----------------------------------------------------------------------


def g0_torquato(nu=c.nu, nu_c=c.nu_c):
    """Torquato (1995): g0 = g_CS(nu) below the freezing point nu_f = 0.49, above it

    g0 = g_CS(nu_f) (nu_c - nu_f) / (nu_c - nu), with g_CS the Carnahan-Starling form (2.5).
    """
    nu_f = c.FREEZING
    dense = c.g0_carnahan_starling(nu_f) * (nu_c - nu_f) / (nu_c - nu)
    return sp.Piecewise((c.g0_carnahan_starling(nu), nu < nu_f), (dense, True))


# --- kt: classical kinetic theory, no correlation length ----------------------------------------------------


def correlation_length_kinetic(nu=c.nu, w=c.w, du=c.du, e_n=c.e_n, eps=c.eps, nu_c=c.nu_c):
    """Classical kinetic theory: L = 1 in (2.7) and in the wall dissipation (4.4), whatever the shear rate."""
    return sp.Integer(1)


# --- johnson-jackson: the wall of Johnson & Jackson (1987) -------------------------------------------------

#: phi', the specularity coefficient: the fraction of the slip momentum that a particle-wall collision transfers.
specularity = sp.Symbol("specularity", positive=True)
#: e_w, the normal coefficient of restitution of particle-wall collisions.
wall_restitution = sp.Symbol("wall_restitution", positive=True)
u_slip = sp.Symbol("u", nonnegative=True)


def jj_friction(nu=c.nu, w=c.w, nu_c=c.nu_c, phi=specularity):
    """Johnson & Jackson (1987) wall shear per unit slip velocity, (pi sqrt(3) / (6 nu_max)) phi' nu g0 T^(1/2).

    nu_max is the packing at which g0 diverges: nu_c in this model.
    """
    return sp.pi * sp.sqrt(3) / (6 * nu_c) * phi * nu * c.g0(nu, nu_c) * w


def jj_wall_shear_stress(nu=c.nu, w=c.w, u=u_slip, nu_c=c.nu_c, phi=specularity):
    """Johnson & Jackson (1987): |s_b| = (pi sqrt(3) / (6 nu_max)) phi' nu g0 T^(1/2) u_b, u_b the slip velocity."""
    return jj_friction(nu, w, nu_c, phi) * u


def jj_wall_dissipation(nu=c.nu, w=c.w, nu_c=c.nu_c, e_w=wall_restitution):
    """Johnson & Jackson (1987): D = (pi sqrt(3) / (4 nu_max)) (1 - e_w^2) nu g0 T^(3/2), lost in wall collisions."""
    return sp.pi * sp.sqrt(3) / (4 * nu_c) * (1 - e_w**2) * nu * c.g0(nu, nu_c) * w**3


def jj_wall_residuals():
    """(slip, energy) residuals of the Johnson & Jackson wall in the collisional state (x, s, u, z, lw).

    For the magnitudes acting on the flow (ERRATA 6), with F = jj_friction at the wall state:

        slip:    u_b / w_b - |s_b| / (F w_b)                  (|s_b| = F u_b)
        energy:  (q_b + F u_b^2 - D) / (p_b w_b)               (-q_b = F u_b^2 - D: slip work minus dissipation)

    normalised as Richman's (4.1), (4.3) in symbolic/wall.py, so that the slip residual is u/w plus terms
    free of u (ektdae.walls.slip_velocity relies on it).
    """
    reg = r.collisional_region()
    ex = reg.extras
    nu, w, p = ex["nu"], ex["w"], ex["p"]

    def at_wall(e):  # nu_c - nu must become exp(x) exactly, as in the region equations
        return e.subs({c.nu_c - c.nu: sp.exp(r.x)}).subs(c.nu, nu)

    F = at_wall(jj_friction(c.nu, w, c.nu_c, specularity))
    D = at_wall(jj_wall_dissipation(c.nu, w, c.nu_c, wall_restitution))
    abs_s = -r.s  # ERRATA 6: s_b < 0 in the flow
    q = r.z * w**2
    slip = r.u / w - abs_s / (F * w)
    energy = (q + F * r.u**2 - D) / (p * w)
    return (slip, energy), {"friction": F, "D": D, "du": ex["du"]}


# --- the walls a variant can choose -----------------------------------------------------------------------


@dataclass(frozen=True)
class Wall:
    """A wall condition: its residuals, the trailing parameters of its kernels, its extras and closures."""

    name: str
    residuals: Callable[[], tuple[tuple[sp.Expr, sp.Expr], dict[str, sp.Expr]]]  # (slip, energy), extras
    params: tuple[sp.Symbol, ...]  # after the region parameters (e_n, eps, k_n, nu_c); named as in ektdae.Params
    extras: tuple[str, ...]  # derived quantities the wall kernels report
    closures: Callable[[], dict[str, tuple[list[sp.Symbol], sp.Expr, str]]]  # vectorised closures, by name
    doc: str


def _richman_closures():
    return {
        "slip_function": ([c.nu, c.e_n, c.nu_c, c.theta], wl.slip_function(), "(4.2), ERRATA 1"),
        "wall_group": ([c.theta], wl.wall_group(), "2(1 - cos theta)/sin^2 theta"),
    }


def _jj_closures():
    nu, w, nu_c = c.nu, c.w, c.nu_c
    return {
        "jj_friction": ([nu, w, nu_c, specularity], jj_friction(), "Johnson & Jackson (1987): |s_b| / u_b"),
        "jj_wall_shear_stress": (
            [nu, w, u_slip, nu_c, specularity],
            jj_wall_shear_stress(),
            "Johnson & Jackson (1987): |s_b|",
        ),
        "jj_wall_dissipation": ([nu, w, nu_c, wall_restitution], jj_wall_dissipation(), "Johnson & Jackson (1987): D"),
    }


RICHMAN = Wall(
    "richman",
    wl.richman_residuals,
    (c.theta,),
    ("f", "D", "L_b", "du"),
    _richman_closures,
    "bumpy-wall conditions (4.1)-(4.4)",
)
JOHNSON_JACKSON = Wall(
    "johnson-jackson",
    jj_wall_residuals,
    (specularity, wall_restitution),
    ("friction", "D", "du"),
    _jj_closures,
    "Johnson & Jackson (1987) wall conditions",
)

# --- components and their compositions ---------------------------------------------------------------------


@dataclass(frozen=True)
class Component:
    """One named change to the paper's model: the closure it puts in one slot."""

    name: str
    slot: str  # "g0", "correlation_length" or "wall"
    closure: Callable  # what the slot's reader calls (for "wall": the residual builder)
    source: str
    wall: Wall | None = None  # for slot "wall"


COMPONENTS: dict[str, Component] = {
    comp.name: comp
    for comp in (
        Component("kt", "correlation_length", correlation_length_kinetic, "classical kinetic theory, L = 1"),
        Component("torquato", "g0", g0_torquato, "Torquato (1995), Phys. Rev. E 51, 3170"),
        Component(
            "johnson-jackson",
            "wall",
            jj_wall_residuals,
            "Johnson & Jackson (1987), J. Fluid Mech. 176, 67-93; as implemented in MFiX (model/bc_theta.f)",
            JOHNSON_JACKSON,
        ),
    )
}

#: The slots that components replace, in the order of COMPONENTS.
SLOTS: tuple[str, ...] = tuple(dict.fromkeys(comp.slot for comp in COMPONENTS.values()))


@dataclass(frozen=True)
class Variant:
    """The paper's model with some components in place: its name, the closure in each slot and its wall."""

    components: tuple[Component, ...]  # in COMPONENTS order

    @property
    def name(self) -> str:
        return "+".join(comp.name for comp in self.components) or BASE

    def closure_names(self) -> dict[str, str]:
        """slot -> the closure in it: a component's name, or BASE for the paper's; every slot, in SLOTS order."""
        mine = {comp.slot: comp.name for comp in self.components}
        return {slot: mine.get(slot, BASE) for slot in SLOTS}

    @property
    def wall(self) -> Wall:
        walls = [comp.wall for comp in self.components if comp.slot == "wall"]
        return walls[0] if walls else RICHMAN

    @contextmanager
    def active(self) -> Iterator[Variant]:
        """Put this variant's closures in their slots for the symbolic layer (closures.variant_closure)."""
        token = c._VARIANT_CLOSURES.set({comp.slot: comp.closure for comp in self.components})
        try:
            yield self
        finally:
            c._VARIANT_CLOSURES.reset(token)


def variant(name: str) -> Variant:
    """The variant called `name`: 'ekt' or components joined by '+' in any order, e.g. 'torquato+kt'."""
    parts = [part.strip() for part in name.split("+")]
    if parts == [BASE]:
        return Variant(())
    unknown = [part for part in parts if part not in COMPONENTS]
    if unknown:
        raise ValueError(f"unknown closure variant {unknown[0]!r} in {name!r}; known: {BASE}, {', '.join(COMPONENTS)}")
    if len(set(parts)) != len(parts):
        raise ValueError(f"closure variant {name!r} names a component twice")
    comps = [COMPONENTS[part] for part in COMPONENTS if part in parts]
    slots = [comp.slot for comp in comps]
    for slot in set(slots):
        if slots.count(slot) > 1:
            clash = [comp.name for comp in comps if comp.slot == slot]
            raise ValueError(f"closure variants {' and '.join(clash)} both replace {slot}: they do not compose")
    return Variant(tuple(comps))


def all_variants() -> list[Variant]:
    """The paper's model and every composition of components that touch different slots."""
    out = []
    names = list(COMPONENTS)
    for k in range(len(names) + 1):
        for combo in itertools.combinations(names, k):
            slots = [COMPONENTS[n].slot for n in combo]
            if len(set(slots)) == len(slots):
                out.append(variant("+".join(combo)) if combo else variant(BASE))
    return out
