"""The linearised chute flow on a staggered finite-difference grid, as a DAE B x' = A x (checks 4 and 7).

A second discretisation of the model that `ektdae.stability` discretises by Chebyshev collocation, and a
second linearisation: the coefficients of every row are the first-order parts of the independent nonlinear
residual (nonlinear_residual.py, nonlinear_conditions.py; probed with one unit derivative of one field at a
time), at base-state derivatives from the independent steady relations (`nonlinear_residual.base_jets`).
Nothing here uses the generated stab_* kernels or the Chebyshev assembly. What it shares with the core: the
steady state (re-integrated by `ektdae.stability.base.states_at`) and where the pieces end (the core's kinks).

Per piece [a, b] with M cells: u, v and T at the M + 1 nodes (the ends included), nu at the M cell centres
(staggered: the pressure gradient at a node sees the volume fraction of the two cells beside it); above the
bed surface nu at the surface replaces the first centre (else M + 1 values of nu meet M - 1 rows of the y
momentum balance: a spurious pressure mode). Rows: (3.1) at the centres, (3.2) and (3.3) at the interior
nodes, the conditions at the end nodes (B = 0 there). Every derivative is a five-point stencil (Fornberg's
weights). The nodes are y = a + (b - a) g(s) at uniform s, g(s) = s - grading sin(2 pi s) / (2 pi): with
grading > 0 they crowd at the ends of each piece (by 1 - grading), a smooth map that keeps the stencils' order.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import nonlinear_conditions as nc
import nonlinear_residual as nr
import numpy as np
import scipy.sparse as sps
from paper_closures import Closures

FIELDS, EQUATIONS = nr.FIELDS, nr.EQUATIONS
#: Parity about the centreline (symmetric: nu, u, T even and v odd; antisymmetric the other way).
PARITY_SIGN = {
    "symmetric": {"nu": 1.0, "u": 1.0, "v": -1.0, "T": 1.0},
    "antisymmetric": {"nu": -1.0, "u": -1.0, "v": 1.0, "T": -1.0},
}
#: Points of every stencil: 5 gives fourth-order first derivatives inside and third order at the ends.
WIDTH = 5


def fornberg(z: float, x: np.ndarray, m: int) -> np.ndarray:
    """Weights c[d, j]: the d-th derivative at z of the polynomial through values at x (Fornberg 1988)."""
    n = len(x)
    c = np.zeros((m + 1, n))
    c1, c4 = 1.0, x[0] - z
    c[0, 0] = 1.0
    for i in range(1, n):
        mn = min(i, m)
        c2, c5, c4 = 1.0, c4, x[i] - z
        for j in range(i):
            c3 = x[i] - x[j]
            c2 *= c3
            if j == i - 1:
                for k in range(mn, 0, -1):
                    c[k, i] = c1 * (k * c[k - 1, i - 1] - c5 * c[k, i - 1]) / c2
                c[0, i] = -c1 * c5 * c[0, i - 1] / c2
            for k in range(mn, 0, -1):
                c[k, j] = (c4 * c[k, j] - k * c[k - 1, j]) / c3
            c[0, j] = c4 * c[0, j] / c3
        c1 = c2
    return c


def stencils(src: np.ndarray, dst: np.ndarray, order: int, mirror: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(owners, weights), each (len(dst), WIDTH): the order-th derivative at dst of the local polynomial through
    WIDTH src points is sum(weights * values[owners]). mirror = +1 or -1: the field is even or odd about y = 0
    and src starts at or just above 0; the stencils near 0 reach over it to the mirror images (their weights
    carry that sign)."""
    return _stencils(src.tobytes(), dst.tobytes(), order, float(mirror))


@functools.lru_cache(maxsize=512)
def _stencils(src_b: bytes, dst_b: bytes, order: int, mirror: float) -> tuple[np.ndarray, np.ndarray]:
    src, dst = np.frombuffer(src_b), np.frombuffer(dst_b)
    n = len(src)
    if mirror:
        first = 1 if src[0] == 0.0 else 0  # y = 0 itself is not doubled
        images = np.arange(n - 1, first - 1, -1)
        ext = np.concatenate([-src[images], src])
        fold = np.concatenate([np.full(len(images), mirror), np.ones(n)])
        owner = np.concatenate([images, np.arange(n)])
    else:
        ext, fold, owner = src, np.ones(n), np.arange(n)
    owners, weights = np.zeros((len(dst), WIDTH), dtype=int), np.zeros((len(dst), WIDTH))
    for i, z in enumerate(dst):
        j0 = int(np.clip(np.searchsorted(ext, z) - WIDTH // 2, 0, len(ext) - WIDTH))
        pts = ext[j0 : j0 + WIDTH]
        w = fornberg(z, pts, order)[order]
        if order == 0 and np.any(pts == z):
            w = (pts == z).astype(float)  # exactly the value there (no rounding residue)
        owners[i], weights[i] = owner[j0 : j0 + WIDTH], fold[j0 : j0 + WIDTH] * w
    return owners, weights


def graded(a: float, b: float, M: int, grading: float) -> np.ndarray:
    s = np.linspace(0.0, 1.0, M + 1)
    y = a + (b - a) * (s - grading * np.sin(2.0 * np.pi * s) / (2.0 * np.pi))
    y[[0, -1]] = a, b
    return y


@dataclass
class Region:
    """One piece's grids, its closures' branches, base-state jets and the offsets of its unknowns."""

    side: nr.Side
    nodes: np.ndarray
    centres: np.ndarray
    at_nodes: dict
    at_centres: dict
    offset: int

    @property
    def M(self) -> int:
        return len(self.nodes) - 1

    @property
    def size(self) -> int:
        return len(self.centres) + 3 * len(self.nodes)

    def cols(self, field: str) -> slice:
        k, m = len(self.centres), len(self.nodes)
        start = {"nu": 0, "u": k, "v": k + m, "T": k + 2 * m}[field]
        return slice(self.offset + start, self.offset + start + (k if field == "nu" else m))

    def row(self, equation: str, j: int) -> int:
        if equation == "mass":
            return self.offset + j
        return self.cols(FIELDS[EQUATIONS.index(equation)]).start + j

    def src(self, field: str) -> np.ndarray:
        return self.centres if field == "nu" else self.nodes


def region(side: nr.Side, nodes: np.ndarray, states, offset: int, nu_at_start: bool) -> Region:
    centres = 0.5 * (nodes[1:] + nodes[:-1])
    if nu_at_start:  # the surface instead of the first centre: M values of nu for M - 1 interior rows
        centres = np.concatenate([[nodes[0]], centres[1:]])
    y = np.concatenate([nodes, centres])
    order = np.argsort(y, kind="stable")
    Y = np.empty((len(y), 6))
    Y[order] = states("bed" if side.bed else "collisional", y[order])  # one integration for both
    jets = nr.base_jets(side, Y)
    m = len(nodes)
    return Region(side, nodes, centres, {n: v[:m] for n, v in jets.items()}, {n: v[m:] for n, v in jets.items()},
                  offset)  # fmt: skip


#: The probes: one unit derivative (order 0-2) of one field; the linearisation's coefficient of it.
PROBES = [(fld, order) for fld in FIELDS for order in range(3)]


def probes(n: int, which: list[bool] | None = None) -> dict:
    """Perturbation jets with a leading axis over PROBES: probe p is 1 in its derivative of its field at every
    one of n points (where `which[p]`, else 0)."""
    out = {}
    for fld in FIELDS:
        jet = np.zeros((3, len(PROBES), n))
        for p, (f, order) in enumerate(PROBES):
            if f == fld and (which is None or which[p]):
                jet[order, p] = 1.0
        out[fld] = (jet[0], jet[1], jet[2])
    return out


class Assembly:
    """A and B of the whole chute (centreline to wall) at one wavenumber and parity, sparse."""

    def __init__(self, regions: list[Region], k: float, parity: str):
        self.regions, self.k, self.parity = regions, k, parity
        self.size = sum(rg.size for rg in regions)
        self.entries: dict[str, list] = {"A": [], "B": []}  # (rows, cols, values) of the balances
        self.conditions: dict[int, np.ndarray] = {}  # row -> its dense A row (B = 0)

    def mirror(self, rg: Region, field: str) -> float:
        """+1 (even) or -1 (odd) for the fields of the region at the centreline; 0 elsewhere."""
        return PARITY_SIGN[self.parity][field] if rg is self.regions[0] else 0.0

    def value(self, rg: Region, field: str, y: float, order: int = 0) -> np.ndarray:
        """A dense row over the unknowns: the order-th y-derivative of a field of region rg at y."""
        owners, weights = stencils(rg.src(field), np.array([y]), order, self.mirror(rg, field))
        row = np.zeros(self.size, dtype=complex)
        np.add.at(row, rg.cols(field).start + owners[0], weights[0])
        return row

    def add(self, matrix: str, rows: np.ndarray, rg: Region, field: str, pts: np.ndarray, order: int, coef) -> None:
        """matrix[rows] += coef (per point) times the order-th derivative of field at pts."""
        owners, weights = stencils(rg.src(field), pts, order, self.mirror(rg, field))
        vals = np.asarray(coef)[:, None] * weights
        self.entries[matrix].append((np.repeat(rows, WIDTH), (rg.cols(field).start + owners).ravel(), vals.ravel()))

    def balances(self, rg: Region) -> None:
        """(3.1) at the centres, (3.2)-(3.3) at every node (the end rows are replaced by conditions), with the
        coefficients of the independent residual at each point (all PROBES in one evaluation)."""
        for pts, jets, eqs in ((rg.centres, rg.at_centres, ("mass",)), (rg.nodes, rg.at_nodes, EQUATIONS[1:])):
            lin = nr.linearised(jets, rg.side, probes(len(pts)), self.k)
            for eq in eqs:
                rows = np.array([rg.row(eq, j) for j in range(len(pts))])
                a, b = lin[eq]
                for p, (fld, order) in enumerate(PROBES):
                    if np.any(a[p] != 0):
                        self.add("A", rows, rg, fld, pts, order, a[p])
                    if np.any(b[p] != 0):
                        if order > 0:
                            raise AssertionError(f"a sigma term on a derivative of {fld} in {eq}")
                        self.add("B", rows, rg, fld, pts, 0, b[p])

    def put(self, row: int, values: np.ndarray) -> None:
        self.conditions[row] = values

    def matrices(self) -> tuple[sps.csr_matrix, sps.csr_matrix]:
        """A and B: the balances' entries, their condition rows replaced."""
        out = []
        cond = np.array(sorted(self.conditions), dtype=int)
        for name in ("A", "B"):
            r, c, v = (np.concatenate(x) for x in zip(*self.entries[name], strict=True))
            keep = ~np.isin(r, cond)
            M = sps.coo_matrix((v[keep], (r[keep], c[keep])), shape=(self.size, self.size)).tocsr()
            if name == "A" and len(cond):
                dense = np.array([self.conditions[i] for i in cond])
                rr, cc = np.nonzero(dense)
                M = M + sps.coo_matrix((dense[rr, cc], (cond[rr], cc)), shape=M.shape).tocsr()
            M = M.tocsr()
            M.eliminate_zeros()  # (stencils of a value hold zero weights)
            out.append(M)
        return out[0], out[1]

    @functools.cached_property
    def A(self) -> sps.csr_matrix:
        return self.matrices()[0]

    @functools.cached_property
    def B(self) -> sps.csr_matrix:
        return self.matrices()[1]

    @property
    def algebraic(self) -> list[int]:
        return sorted(self.conditions)

    def positions(self) -> np.ndarray:
        """The position y of every unknown (nu at its centre, u, v, T at their node; ties by field)."""
        out = np.empty(self.size)
        for rg in self.regions:
            for f, fld in enumerate(FIELDS):
                out[rg.cols(fld)] = rg.src(fld) + 1e-9 * f * (rg.nodes[1] - rg.nodes[0])
        return out


def condition_rows(asm: Assembly, ends: list[tuple[Region, int]], condition) -> dict[str, np.ndarray]:
    """Rows over the unknowns of a condition of the fields at region ends (each (region, node index)): its
    first-order part probed by every PROBE at each end (the other ends unperturbed)."""
    jets = [{name: v[[j]] for name, v in rg.at_nodes.items()} for rg, j in ends]
    out: dict[str, np.ndarray] = {}
    for s, (rg, j) in enumerate(ends):
        perts = [probes(1) if i == s else probes(1, [False] * len(PROBES)) for i in range(len(ends))]
        for name, c in nc.amplitudes(condition(nc.at_ends(jets, perts, asm.k)), asm.k).items():
            row = out.setdefault(name, np.zeros(asm.size, dtype=complex))
            for p, (fld, order) in enumerate(PROBES):
                if c[p] != 0:
                    row += c[p] * asm.value(rg, fld, rg.nodes[j], order)
    return out


def assemble(regions: list[Region], k: float, parity: str) -> Assembly:
    asm = Assembly(regions, k, parity)
    for rg in regions:
        asm.balances(rg)
    first, last = regions[0], regions[-1]
    rows = condition_rows(asm, [(first, 0)], lambda F: nc.centreline(F[0], parity))
    for eq, fld in zip(EQUATIONS[1:], ("u", "v", "T"), strict=True):  # an odd field vanishes at the centreline
        if asm.mirror(first, fld) < 0:
            asm.put(first.row(eq, 0), rows[eq])
    wall_long = wall_is_long(last)
    rows = condition_rows(asm, [(last, last.M)], lambda F: nc.wall(F[0], last.side, wall_long))
    for eq, r in rows.items():
        asm.put(last.row(eq, last.M), r)
    for lo, hi in zip(regions[:-1], regions[1:], strict=True):
        join = nc.kink if lo.side.bed == hi.side.bed else nc.bed_surface
        pair = condition_rows(asm, [(lo, lo.M), (hi, 0)], lambda F, lo=lo, hi=hi, join=join: _flat(
            join(F[0], F[1], lo.side, hi.side)))  # fmt: skip
        for name, r in pair.items():
            where, eq = name.split(":")
            asm.put(lo.row(eq, lo.M) if where == "lo" else hi.row(eq, 0), r)
    return asm


def _flat(rows: tuple[dict, dict]) -> dict:
    return {f"{where}:{eq}": v for where, d in zip(("lo", "hi"), rows, strict=True) for eq, v in d.items()}


def wall_is_long(rg: Region) -> bool:
    """L_b = ell > 1 at the wall (2.9) with the base state's wall values."""
    c, j = rg.side.closures, rg.at_nodes
    nu, T, s = j["N"][-1], j["T0"][-1], j["s"][-1]
    return bool(c.ell(nu, T, abs(s) / c.viscosity(nu, T, rg.side.dense), rg.side.dense) > 1.0)


_PIECES: dict = {}


def _pieces(ds) -> list[tuple[str, float, float]]:
    """(region, start, end) of each piece of the base state (where no closure switches), once per Dataset."""
    from ektdae.stability import base as sb

    key = id(ds)
    if key not in _PIECES:
        base = sb.base_state(sb.steady_of(ds), 8)  # only for where its pieces end
        _PIECES[key] = (ds, [(rb.region, rb.grid.a, rb.grid.b) for rb in base.regions])
    return _PIECES[key][1]


def chute(ds, cells: int, k: float, parity: str, grading: float = 0.0) -> Assembly:
    """The DAE of a solve Dataset: each piece of the base state on its own grid, about `cells` cells over the
    half width (at least 2 WIDTH per piece)."""
    from ektdae.stability import base as sb

    steady = sb.steady_of(ds)
    system, X = steady.system(), steady.X
    closures = Closures.of(system.params)

    def states(name, y):
        return sb.states_at(system, X, name, y)

    key = (id(ds), cells, grading)
    if key not in _GRIDS:  # the grids and the base state on them do not depend on k or the parity
        regions, offset = [], 0
        for name, a, b in _pieces(ds):
            M = max(2 * WIDTH, round(cells * (b - a) / steady.R))
            mid = states(name, np.array([0.5 * (a + b)]))
            side = nr.side_of(closures, name, np.repeat(mid, 3, axis=0))
            above_bed = bool(regions) and regions[-1].side.bed and not side.bed
            rg = region(side, graded(a, b, M, grading), states, offset, nu_at_start=above_bed)
            regions.append(rg)
            offset += rg.size
        _GRIDS[key] = (ds, regions)
    return assemble(_GRIDS[key][1], k, parity)


#: (id of the Dataset, cells, grading) -> (the Dataset, kept alive so its id stays its own; its regions).
_GRIDS: dict = {}
