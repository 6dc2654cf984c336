"""Deliberately wrong variants of the Chebyshev operator, for showing that a check fails on them.

Each patches one coefficient: in the generated kernels of ektdae/_generated/stab_operator.py (replaced on the
module for the duration of a `with`, never edited), or in an assembled matrix. A base state built inside the
`with` carries the mutant (a base state keeps the coefficients at its nodes once computed: build a new one).
"""

from __future__ import annotations

import importlib
from contextlib import contextmanager
from dataclasses import replace

from ektdae import _generated

OPERATOR = importlib.import_module(f"{_generated.__name__}.stab_operator")
FIELDS, EQUATIONS, POWERS = OPERATOR.FIELDS, OPERATOR.EQUATIONS, len(OPERATOR.K_POWERS)


def a_index(equation: str, field: str, order: int, power: int) -> int:
    """Position of a coefficient in the flattened A (equation, field, y-order, power of i k)."""
    return ((EQUATIONS.index(equation) * len(FIELDS) + FIELDS.index(field)) * 3 + order) * POWERS + power


def b_index(equation: str, field: str) -> int:
    return EQUATIONS.index(equation) * len(FIELDS) + FIELDS.index(field)


@contextmanager
def scaled(kernels: tuple[str, ...], index: int, factor: float):
    """Multiply entry `index` of the generated kernels' output (e.g. 'collisional_B') by factor."""
    originals = {name: getattr(OPERATOR, name) for name in kernels}

    def wrap(fn):
        def mutant(*args):
            out = list(fn(*args))
            out[index] = out[index] * factor
            return tuple(out)

        return mutant

    for name, fn in originals.items():
        setattr(OPERATOR, name, wrap(fn))
    try:
        yield
    finally:
        for name, fn in originals.items():
            setattr(OPERATOR, name, fn)


def energy_time_coefficient(factor: float = 1.0 / 3.0):
    """(3/2) nu dT/dt of (3.3), (3.18) made (1/2) nu dT/dt (factor 1/3) in both regions: the defect that
    left the earlier suite passing."""
    return scaled(("collisional_B", "bed_B"), b_index("energy", "T"), factor)


def dropped_advection():
    """The advection N U du/dx of (3.2) along x dropped (its K^1 coefficient of u set to 0), both regions."""
    return scaled(("collisional_A", "bed_A"), a_index("x_momentum", "u", 0, 1), 0.0)


def surface_pressure_term(base, disc, factor: float):
    """A copy of disc whose bed-surface traction condition has its term i k eta (p_bed - p_coll) times factor:
    1 is the operator's x-component of the traction, s + i k eta p (docs/stability.md, "The bed surface"), 0 the
    tangential component, -1 the term with the wrong sign."""
    i = next(j for j in range(len(base.regions) - 1) if base.regions[j].region != base.regions[j + 1].region)
    lo, hi = base.regions[i], base.regions[i + 1]
    row = disc.layouts[i].row("y_momentum", lo.grid.n)
    A = disc.A.copy()
    A[row] += (factor - 1.0) * 1j * disc.k * (lo.args["p"][-1] - hi.args["p"][0]) * disc.surface
    return replace(disc, A=A)


def surface_traction_sign(base, disc):
    """A copy of disc whose bed-surface condition has the traction's i k eta (p_bed - p_coll) with the wrong sign
    (docs/stability.md: s + i k eta p continuous at the displaced surface)."""
    return surface_pressure_term(base, disc, -1.0)
