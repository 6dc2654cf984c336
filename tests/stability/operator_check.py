"""The generated Chebyshev operator against the independent linearisation, row by row (check 6).

Both act on the same perturbation functions f(y): per piece and field a random polynomial (degree 4 in the
piece's own coordinate, represented exactly by the operator's node values), one field at a time. The
operator's rows A x and B x (ektdae.stability.discretise, with every algebraic row) are compared with the
first-order parts of `nonlinear_residual` (balances: A f and B f at the nodes) and `nonlinear_conditions`
(the rows of the centreline, the wall, the kinks and the bed surface), real and imaginary parts apart (the
parts even and odd in k, for real f): per row, the largest error of a part over the perturbations against the
largest value of that part of the operator's row.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import nonlinear_conditions as nc
import nonlinear_residual as nr
import numpy as np
from numpy.polynomial import polynomial as P
from paper_closures import Closures

from ektdae.stability import discretise

#: The criterion, per row, part and matrix: max|mine - operator| <= TOLERANCE max|operator| over the perturbations
#: (at least FLOOR of the row's largest part: where a part vanishes, as the imaginary part at k = 0).
TOLERANCE = 1e-6
FLOOR = 1e-6
DEGREE = 4


@dataclass
class Comparison:
    """The largest normalised error (error / scale; the check asks <= TOLERANCE) per kind of row."""

    worst: dict[str, float] = field(default_factory=dict)
    where: dict[str, str] = field(default_factory=dict)

    def add(self, kind: str, error: float, where: str) -> None:
        if error > self.worst.get(kind, -1.0):
            self.worst[kind], self.where[kind] = error, where

    @property
    def passed(self) -> bool:
        return all(v <= TOLERANCE for v in self.worst.values())


def piece_kind(side: nr.Side) -> str:
    if side.bed:
        return "bed"
    return f"collisional, g0 {'above' if side.dense else 'below'} its switch, L = {'ell' if side.long else '1'}"


def _perturbations(base, disc, fld: str, rng) -> tuple[np.ndarray, list[dict]]:
    """x (the operator's unknowns) and the jets (f, f', f'') per piece of one random polynomial per piece."""
    x = np.zeros(disc.A.shape[0], dtype=complex)
    perts = []
    for rb, lay in zip(base.regions, disc.layouts, strict=True):
        c = rng.standard_normal(DEGREE + 1)
        length = rb.grid.b - rb.grid.a
        t = (rb.grid.y - rb.grid.a) / length
        f = [P.polyval(t, P.polyder(c, m)) / length**m for m in range(3)]
        perts.append({fld: tuple(f)})
        x[lay.field(fld)] = f[0][list(lay.nu_nodes)] if fld == "nu" else f[0]
    return x, perts


def _condition_rows(base, disc, sides, jets, perts, k: float, wall_long: bool) -> dict[int, tuple[str, complex]]:
    """Row -> (kind, first-order value) of every condition of the independent model."""
    F = nc.at_ends(jets, perts, k)
    lays, out = disc.layouts, {}

    def put(i: int, j: int, kind: str, rows: dict) -> None:
        for eq, v in nc.responses(rows, k).items():
            out[lays[i].row(eq, j)] = (kind, v)

    put(0, 0, "centreline", nc.centreline(nc.node(F[0], 0), disc.parity))
    n = base.regions[-1].grid.n
    put(len(lays) - 1, n, "wall", nc.wall(nc.node(F[-1], n), sides[-1], wall_long))
    for i in range(len(lays) - 1):
        n = base.regions[i].grid.n
        lo, hi = nc.node(F[i], n), nc.node(F[i + 1], 0)
        if sides[i].bed == sides[i + 1].bed:
            a, b = nc.kink(lo, hi, sides[i], sides[i + 1])
            put(i, n, "kink join", a)
            put(i + 1, 0, "kink join", b)
        else:
            a, b = nc.bed_surface(lo, hi, sides[i], sides[i + 1])
            put(i, n, "bed surface", a)
            put(i + 1, 0, "bed surface", b)
    return out


def wall_is_long(closures: Closures, side: nr.Side, Y: np.ndarray) -> bool:
    """Whether L_b = ell > 1 at the base state's wall (2.9, ERRATA 7)."""
    st = nr.state_fields(side, Y[-1:])
    nu, T, s = st["nu"][0], st["T"][0], st["s"][0]
    return bool(closures.ell(nu, T, abs(s) / closures.viscosity(nu, T, side.dense), side.dense) > 1.0)


def compare(base, k: float, parity: str, disc=None, seed: int = 0) -> Comparison:
    """The operator of `base` (or `disc`, a discretisation of it, e.g. a mutant) against the independent one."""
    disc = discretise(base, k, parity) if disc is None else disc
    closures = Closures.of(base.params)
    sides = [nr.side_of(closures, rb.region, rb.Y) for rb in base.regions]
    jets = [nr.base_jets(s, nr.on_its_side(s, rb.Y)) for s, rb in zip(sides, base.regions, strict=True)]
    wall_long = wall_is_long(closures, sides[-1], base.regions[-1].Y)
    rng = np.random.default_rng(seed)
    mine: dict[int, list] = {}  # row -> (kind, group), then (mine A, op A, mine B, op B) per perturbation
    for fld in nr.FIELDS:
        x, perts = _perturbations(base, disc, fld, rng)
        Ax, Bx = disc.A @ x, disc.B @ x
        for r, (kind, v) in _condition_rows(base, disc, sides, jets, perts, k, wall_long).items():
            mine.setdefault(r, [(kind, f"row {r}")]).append((v, Ax[r], 0.0, Bx[r]))
        for i, (rb, lay) in enumerate(zip(base.regions, disc.layouts, strict=True)):
            lin = nr.linearised(jets[i], sides[i], perts[i], k)
            for eq in nr.EQUATIONS:
                nodes = lay.nu_nodes if eq == "mass" else range(rb.grid.n + 1)
                for j in nodes:
                    r = lay.row(eq, j)
                    if r not in disc.algebraic:
                        key = (piece_kind(sides[i]), f"piece {i} {eq}")
                        mine.setdefault(r, [key]).append((lin[eq][0][j], Ax[r], lin[eq][1][j], Bx[r]))
    missing = set(range(disc.A.shape[0])) - set(mine)
    if missing:
        raise AssertionError(f"rows without an independent counterpart: {sorted(missing)[:10]}")
    return _errors(mine, f"k = {k}, {parity}")


def _errors(mine: dict, label: str) -> Comparison:
    """Per row, part (real, imaginary) and matrix (A, B): the largest error over the perturbations relative to
    the largest value of that part of the operator's row (at least FLOOR of the row's largest part)."""
    out = Comparison()
    for r, ((kind, group), *vals) in mine.items():
        v = np.array(vals)  # (perturbation, [mine A, op A, mine B, op B])
        top = np.max(np.abs(v[:, [1, 3]]))
        for part in (np.real, np.imag):
            for m, o, name in ((0, 1, "A"), (2, 3, "B")):
                err = np.max(np.abs(part(v[:, m]) - part(v[:, o])))
                scale = max(float(np.max(np.abs(part(v[:, o])))), FLOOR * top)
                out.add(kind, err / scale if err else 0.0, f"{label}, row {r} ({group}), {name} {part.__name__}")
    return out
