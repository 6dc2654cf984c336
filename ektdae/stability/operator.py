"""The discretised linear operator: sigma B x = A x on Chebyshev pieces, algebraic rows eliminated.

The base state comes in pieces from the centreline to the wall (the bed; the collisional flow, split where a
closure switches). Unknowns per piece, in order: nu at its volume-fraction nodes (the n - 1 interior nodes;
the last node too for the bed at the bed surface, the first too for the collisional flow there), then u, v,
T at the n + 1 nodes. Rows per piece: (3.1) at its volume-fraction nodes, (3.2) along x and y and (3.3) at
every node; the rows of the end nodes of the last three are replaced by boundary or join conditions, and at
the bed surface the collisional (3.1) row at the surface by the surface's definition. Those rows carry no
sigma: `reduce` eliminates through them the values they fix (u, v, T at each end of a piece; nu on the
collisional side of the bed surface), which leaves B diagonal and invertible: no infinite eigenvalue.

Joins: inside a region, u, v, T, the shear traction, the normal traction and the normal energy flux are
continuous. The bed surface (nu = nu_c on the bed side, nu_c - eps_i on the collisional side, ERRATA 5)
moves by eta(x, t) = -nu'_bed / N'_bed: at the displaced surface u, T, the tangential traction and the
normal energy flux are continuous, mass crosses it conservatively, and nu = nu_c - eps_i on its collisional
side (docs/stability.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..engine.integrate import BED, COLLISIONAL
from ..model.state import State
from .base import OPERATOR, BaseState, RegionBase, nodal, stability_kernels

FIELDS = OPERATOR.FIELDS  # ("nu", "u", "v", "T")
EQUATIONS = OPERATOR.EQUATIONS  # ("mass", "x_momentum", "y_momentum", "energy")
PARITIES = ("symmetric", "antisymmetric")
#: At the centreline, by parity: for each of (x_momentum, y_momentum, energy) the field and its derivative
#: order that vanishes (symmetric: u, T even and v odd; antisymmetric the other way).
CENTRE = {
    "symmetric": (("u", 1), ("v", 0), ("T", 1)),
    "antisymmetric": (("u", 0), ("v", 1), ("T", 0)),
}


@dataclass(frozen=True)
class PieceLayout:
    """Where one piece's unknowns and rows sit in the global vector and matrix."""

    offset: int  # first unknown (and first row)
    n: int  # Chebyshev degree: n + 1 nodes
    nu_nodes: tuple[int, ...]  # the nodes that carry a volume-fraction unknown (and a (3.1) row)

    @property
    def size(self) -> int:
        return len(self.nu_nodes) + 3 * (self.n + 1)

    def field(self, name: str) -> slice:
        m, k = self.n + 1, len(self.nu_nodes)
        start = {"nu": 0, "u": k, "v": k + m, "T": k + 2 * m}[name]
        return slice(self.offset + start, self.offset + start + (k if name == "nu" else m))

    def index(self, name: str, node: int) -> int:
        """The unknown of a field at a node."""
        if name == "nu":
            return self.offset + self.nu_nodes.index(node)
        return self.field(name).start + node

    def row(self, equation: str, node: int) -> int:
        if equation == "mass":
            return self.offset + self.nu_nodes.index(node)
        m, k = self.n + 1, len(self.nu_nodes)
        return self.offset + k + m * (EQUATIONS.index(equation) - 1) + node


@dataclass
class Discretisation:
    """The generalised eigenproblem sigma B x = A x of one base state, wavenumber and parity.

    A, B : the full (square) matrices; the rows in `algebraic` have B = 0 (boundary, join conditions) and
        fix the unknowns in `eliminated` (`reduce`).
    layouts : per piece (centreline first) where its unknowns are (`PieceLayout.field`, `index`).
    nodes : per piece the node positions y.
    surface : the row that gives the bed surface displacement eta = -nu_bed(h2) / N'_bed from the unknowns,
        or None without a bed.
    """

    A: np.ndarray
    B: np.ndarray
    layouts: list[PieceLayout]
    nodes: list[np.ndarray]
    algebraic: list[int]
    eliminated: list[int]
    surface: np.ndarray | None
    k: float
    parity: str
    #: Where the layer's pieces follow the displaced bed surface (`_follow_surface`): (c, e) with the perturbations
    #: at the nodes x = x_hat + c (e . x_hat), x_hat the unknowns; None elsewhere.
    follow: tuple[np.ndarray, np.ndarray] | None = None

    def physical(self, x: np.ndarray) -> np.ndarray:
        """The perturbations at the nodes from unknowns x (a vector or columns)."""
        if self.follow is None:
            return x
        c, e = self.follow
        return x + np.multiply.outer(c, e @ x)


class _Piece:
    """One piece's operators and the rows it contributes (a helper of `discretise`)."""

    def __init__(self, rb: RegionBase, lay: PieceLayout, k: float, size: int):
        self.rb, self.lay, self.k, self.size = rb, lay, k, size
        self.name = "collisional" if rb.region == COLLISIONAL else "bed"
        memo = rb.memo  # what depends on the base state alone is computed once per piece, not per k
        if ("ops", lay.nu_nodes) not in memo:
            g = rb.grid
            eye = np.eye(g.n + 1)
            # nu lives on nu_nodes: E extends its values (a polynomial through them) to every node
            from .spectral import barycentric_matrix

            xi = np.cos(np.pi * np.arange(g.n + 1) / g.n)
            E = barycentric_matrix(xi[list(lay.nu_nodes)], xi)
            memo["ops", lay.nu_nodes] = {"nu": [E, g.D @ E, g.D2 @ E], "u": [eye, g.D, g.D2], "v": [eye, g.D, g.D2],
                                         "T": [eye, g.D, g.D2]}  # fmt: skip
        self.ops = memo["ops", lay.nu_nodes]
        if "AB" not in memo:
            m = rb.grid.n + 1
            memo["AB"] = (
                [nodal(c, m) for c in getattr(OPERATOR, f"{self.name}_A")(*rb.arg_list())],
                [nodal(c, m) for c in getattr(OPERATOR, f"{self.name}_B")(*rb.arg_list())],
            )
        self.Af, self.Bf = memo["AB"]

    def _node_kernel(self, kernel, node: int) -> list[float]:
        """A generated kernel of the base state at one node (memoised: it does not depend on k)."""
        key = (kernel.__name__, node)
        if key not in self.rb.memo:
            args = [np.asarray(a).reshape(-1)[node] if np.size(a) > 1 else a for a in self.rb.arg_list()]
            self.rb.memo[key] = [float(np.asarray(c).reshape(-1)[0]) for c in kernel(*args)]
        return self.rb.memo[key]

    def coefficient(self, e: int, f: int, order: int, first_power: int = 0) -> np.ndarray:
        """At every node, the coefficient of the order-th y-derivative of field f in equation e: the generated
        terms times K^p (K = i k), summed from p = first_power."""
        powers = len(OPERATOR.K_POWERS)
        base = (e * len(FIELDS) + f) * 3 * powers + order * powers
        return sum(self.Af[base + p] * (1j * self.k) ** p for p in range(first_power, powers))

    def equation_block(self, e: int) -> tuple[np.ndarray, np.ndarray]:
        """A and B rows of equation e at every node, over the global unknowns."""
        m = self.rb.grid.n + 1
        A = np.zeros((m, self.size), dtype=complex)
        B = np.zeros((m, self.size), dtype=complex)
        for f, fld in enumerate(FIELDS):
            cols = self.lay.field(fld)
            for order in range(3):
                coef = self.coefficient(e, f, order)
                if np.any(coef != 0):
                    A[:, cols] += coef[:, None] * self.ops[fld][order]
            b = self.Bf[e * len(FIELDS) + f]
            if np.any(b != 0):
                B[:, cols] += b[:, None] * self.ops[fld][0]
        return A, B

    def value(self, fld: str, node: int, order: int = 0) -> np.ndarray:
        row = np.zeros(self.size, dtype=complex)
        row[self.lay.field(fld)] = self.ops[fld][order][node]
        return row

    def tractions(self, node: int) -> dict[str, np.ndarray]:
        """Rows giving the perturbations of (s, q, p, normal_stress) at one node."""
        t = self._node_kernel(OPERATOR.tractions, node)
        out, i = {}, 0
        for qname in OPERATOR.TRACTIONS:
            row = np.zeros(self.size, dtype=complex)
            for fld in FIELDS:
                for order in range(2):
                    c = t[i] + t[i + 1] * 1j * self.k
                    i += 2
                    if c != 0:
                        row += c * self.value(fld, node, order)
            out[qname] = row
        return out

    def slopes(self, node: int) -> tuple[float, float]:
        """d/dy of the base (s, q) at a node."""
        return tuple(self._node_kernel(OPERATOR.traction_slopes, node))

    def arg(self, name: str, node: int) -> float:
        return float(self.rb.args[name][node])


def _wall_rows(base: BaseState, pc: _Piece) -> tuple[np.ndarray, np.ndarray]:
    """The linearised wall conditions (slip, energy) at the last node of the collisional flow."""
    prm = base.params
    wall = stability_kernels(prm.model)["stab_wall"]
    n = pc.rb.grid.n
    Yw = pc.rb.Y[-1]
    nu, T = pc.arg("N", n), pc.arg("T0", n)
    s, u, q = Yw[State.S], Yw[State.U], Yw[State.Z] * T
    if "wall" not in pc.rb.memo:  # k-independent: once per base state
        grad = [float(np.asarray(v).reshape(-1)[0]) for v in wall.ell_gradient(nu, T, u, s, q, *prm.kernel_args)]
        L = max(1.0, grad[0])
        lin = [float(np.asarray(v).reshape(-1)[0]) for v in wall.linearisation(nu, T, u, s, q, L, *prm.wall_args)]
        pc.rb.memo["wall"] = (grad, lin)
    (ell, *dell), lin = pc.rb.memo["wall"]
    tr = pc.tractions(n)
    pert = [pc.value("nu", n), pc.value("T", n), pc.value("u", n), tr["s"], tr["q"]]
    rows = []
    for r_ in range(2):
        d = np.array(lin[r_ * 5 : (r_ + 1) * 5])
        if ell > 1.0:  # L_b = ell: its dependence on the wall state (2.9)
            d = d + lin[10 + r_] * np.array(dell)
        rows.append(sum(d[i] * pert[i] for i in range(5)))
    return rows[0], rows[1]


def _layouts(base: BaseState, parity: str) -> list[PieceLayout]:
    out, offset = [], 0
    pieces = base.regions
    for i, rb in enumerate(pieces):
        n = rb.grid.n
        nodes = list(range(1, n))
        if rb.region == COLLISIONAL and i > 0 and pieces[i - 1].region == BED:
            nodes.insert(0, 0)  # nu on the collisional side of the surface: fixed by the surface's definition
        if i == 0 and parity == "antisymmetric" and len(nodes) < n:
            nodes.insert(0, 0)  # odd nu: nu(0) = 0 (`discretise`)
        lay = PieceLayout(offset, n, tuple(nodes))
        out.append(lay)
        offset += lay.size
    return out


def discretise(base: BaseState, k: float, parity: str) -> Discretisation:
    """A, B (full, with the algebraic rows) of the base state at wavenumber k and parity.

    The unknowns and rows are laid out per piece as `PieceLayout` says; `reduce` turns the result into a
    standard eigenproblem. Reusable with another discretisation in y: the coefficients come from
    `_Piece.equation_block` (the generated OPERATOR kernels on the base state's nodes).
    """
    if parity not in PARITIES:
        raise ValueError(f"parity {parity!r} must be one of {PARITIES}")
    layouts = _layouts(base, parity)
    size = sum(lay.size for lay in layouts)
    pieces = [_Piece(rb, lay, k, size) for rb, lay in zip(base.regions, layouts, strict=True)]
    A = np.zeros((size, size), dtype=complex)
    B = np.zeros((size, size), dtype=complex)
    mass_rows = {}
    for pc in pieces:
        for e, eq in enumerate(EQUATIONS):
            a, b = pc.equation_block(e)
            nodes = list(pc.lay.nu_nodes) if eq == "mass" else list(range(pc.rb.grid.n + 1))
            rows = [pc.lay.row(eq, j) for j in nodes]
            A[rows], B[rows] = a[nodes], b[nodes]
            if eq == "mass":
                mass_rows[id(pc)] = a  # every node, for the bed surface
    algebraic: list[int] = []
    eliminated: list[int] = []

    def put(row: int, values: np.ndarray, fixes: int) -> None:
        A[row], B[row] = values, 0.0
        algebraic.append(row)
        eliminated.append(fixes)

    first, last = pieces[0], pieces[-1]
    for eq, (fld, order) in zip(EQUATIONS[1:], CENTRE[parity], strict=True):
        put(first.lay.row(eq, 0), first.value(fld, 0, order), first.lay.index(fld, 0))
    if 0 in first.lay.nu_nodes:
        # nu odd: (3.1) at the centreline gives nu(0) = 0 only where sigma + i k U(0) != 0; stated, it also
        # holds at k = 0 (else a density jump at the centreline would pass for a steady mode)
        put(first.lay.row("mass", 0), first.value("nu", 0), first.lay.index("nu", 0))
    n = last.rb.grid.n
    slip, energy = _wall_rows(base, last)
    put(last.lay.row("x_momentum", n), slip, last.lay.index("u", n))
    put(last.lay.row("y_momentum", n), last.value("v", n), last.lay.index("v", n))  # no penetration
    put(last.lay.row("energy", n), energy, last.lay.index("T", n))
    surface = surface_rate = None
    for i in range(len(pieces) - 1):
        lo, hi = pieces[i], pieces[i + 1]
        if lo.rb.region == hi.rb.region:
            _smooth_join(lo, hi, put)
        else:
            surface, surface_rate = _surface_join(lo, hi, mass_rows[id(lo)], mass_rows[id(hi)], k, put)
    follow = None
    if surface is not None and any(pc.rb.grid.origin is not None for pc in pieces):
        follow = _follow_surface(A, B, pieces, surface, surface_rate, algebraic)
    return Discretisation(A, B, layouts, [rb.grid.y for rb in base.regions], algebraic, eliminated, surface, k, parity,
                          follow)  # fmt: skip


def _follow_surface(A: np.ndarray, B: np.ndarray, pieces: list[_Piece], eta: np.ndarray, eta_rate: np.ndarray,
                    algebraic: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """The perturbations in the layer's pieces (`base.layer_pieces`) taken relative to the displaced bed surface.

    There the base state F leaves the singular line of (3.11) (sr^2 ~ y - y0, F' ~ 1/sr), and the Eulerian
    perturbation of the displaced layer, -eta F', is as steep as F'. The unknowns there are f_hat = f + eta F'
    instead: f = f_hat + c eta at the nodes, c = -F'. The operator on -eta F' is taken exactly, not by collocation
    (`_translation_column`). sigma eta in B f = B f_hat + (B c) eta is replaced by its (3.1) row `eta_rate`, so
    that B keeps its form: A becomes A + g e^T - (B c) eta_rate^T, B stays. Returns (c, e), e the row of eta."""
    followed = [i for i, pc in enumerate(pieces) if pc.rb.grid.origin is not None]
    c = np.zeros(A.shape[0])
    for i in followed:
        lay, slopes = pieces[i].lay, _base_slopes(pieces[i])[0]
        for fld in FIELDS:
            c[lay.field(fld)] = -(slopes[fld][list(lay.nu_nodes)] if fld == "nu" else slopes[fld])
    e = np.asarray(eta, dtype=complex)
    if np.any(c[np.nonzero(e)[0]] != 0) or np.any(c[np.nonzero(eta_rate)[0]] != 0):
        raise RuntimeError("the surface displacement depends on the unknowns that follow it")
    g = _translation_column(A, pieces, followed, algebraic)
    A += np.multiply.outer(g, e)
    A -= np.multiply.outer(B @ c, eta_rate)
    return c, e


def _base_slopes(piece: _Piece) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """F' and F'' of the base state (N, U, 0, T0) at a piece's nodes, from the base kernels."""
    a, m = piece.rb.args, piece.rb.grid.n + 1
    first = {"nu": a["N_y"], "u": a["U_y"], "v": np.zeros(m), "T": a["T0_y"]}
    second = {"nu": a["N_yy"], "u": a["U_yy"], "v": np.zeros(m), "T": a["T0_yy"]}
    return first, second


def _translation_column(A: np.ndarray, pieces: list[_Piece], followed: list[int], algebraic: list[int]) -> np.ndarray:
    """Every row applied to -F' on the followed pieces, exactly: the steady equations do not depend on y, so the
    operator at k = 0 annihilates F' and (3.1)-(3.3) at a node give -(A(k) - A(0)) F', which needs F' and F''
    alone; a join row is applied to F' at the nodes plus, on each of its pieces, the linear function (zero at the
    join, on which the differentiation matrix is exact) that makes the derivative at the join F''."""
    size = A.shape[0]
    g = np.zeros(size, dtype=complex)
    alg = set(algebraic)
    for i in followed:
        piece, lay = pieces[i], pieces[i].lay
        first, second = _base_slopes(piece)
        for e_i, eq in enumerate(EQUATIONS):
            total = np.zeros(lay.n + 1, dtype=complex)  # (A(k) - A(0)) F' at every node
            for f, fld in enumerate(FIELDS):
                total += piece.coefficient(e_i, f, 0, 1) * first[fld]
                total += piece.coefficient(e_i, f, 1, 1) * second[fld]
                if np.any(piece.coefficient(e_i, f, 2, 1) != 0):
                    raise RuntimeError("a K term on a second derivative: the operator on F' needs F'''")
            for j in list(lay.nu_nodes) if eq == "mass" else range(lay.n + 1):
                if lay.row(eq, j) not in alg:
                    g[lay.row(eq, j)] = -total[j]
    for row, ends in _join_ends(pieces, alg).items():
        ends = [(q, node) for q, node in ends if q in followed]
        if ends:
            g[row] = -sum(A[row] @ _slope_at_join(pieces[q], node, size) for q, node in ends)
    return g


def _join_ends(pieces: list[_Piece], alg: set[int]) -> dict[int, list[tuple[int, int]]]:
    """The (piece, end node) pairs each algebraic row at a piece's end refers to: its own and its neighbour's."""
    out = {}
    for q, pc in enumerate(pieces):
        lay = pc.lay
        for eq in EQUATIONS:
            for j in (0, lay.n):
                if (eq == "mass" and j not in lay.nu_nodes) or lay.row(eq, j) not in alg:
                    continue
                other = (q - 1, pieces[q - 1].lay.n) if j == 0 else (q + 1, 0)
                out[lay.row(eq, j)] = [(q, j)] + ([other] if 0 <= other[0] < len(pieces) else [])
    return out


def _slope_at_join(piece: _Piece, node: int, size: int) -> np.ndarray:
    """F' of a piece at its nodes, corrected by a linear function so that D gives F'' at the join node."""
    first, second = _base_slopes(piece)
    lay, y = piece.lay, piece.rb.grid.y
    x = np.zeros(size, dtype=complex)
    for fld in FIELDS:
        nodes = list(lay.nu_nodes) if fld == "nu" else list(range(lay.n + 1))
        F = first[fld][nodes]
        x[lay.field(fld)] = F + (second[fld][node] - piece.ops[fld][1][node] @ F) * (y[nodes] - y[node])
    return x


#: A jump of a base derivative across a join, relative to its size, above which the join is a moving kink.
KINK_JUMP = 1e-9


def _smooth_join(lo: _Piece, hi: _Piece, put) -> None:
    """Continuity of u, v, T and of the shear traction, normal traction and normal energy flux.

    Where a closure's first derivative jumps (Torquato's g0 at nu = 0.49), so do nu' and T' of the base
    state: the kink moves with nu, by zeta = -nu'/N' (nu keeps its kink value at y + zeta), and T is
    continuous at the displaced kink, T'_lo + zeta T_y,lo = T'_hi + zeta T_y,hi.
    """
    n = lo.rb.grid.n
    for eq, fld in zip(EQUATIONS[1:], ("u", "v", "T"), strict=True):
        row = lo.value(fld, n) - hi.value(fld, 0)
        if fld in ("u", "T"):
            name = "U_y" if fld == "u" else "T0_y"
            jump = lo.arg(name, n) - hi.arg(name, 0)
            if abs(jump) > KINK_JUMP * max(abs(lo.arg(name, n)), 1e-300):
                row = row - jump * lo.value("nu", n) / lo.arg("N_y", n)
        put(lo.lay.row(eq, n), row, lo.lay.index(fld, n))
    t_lo, t_hi = lo.tractions(n), hi.tractions(0)
    for eq, fld, q in zip(EQUATIONS[1:], ("u", "v", "T"), ("s", "normal_stress", "q"), strict=True):
        put(hi.lay.row(eq, 0), t_lo[q] - t_hi[q], hi.lay.index(fld, 0))


def _surface_join(lo: _Piece, hi: _Piece, mass_lo: np.ndarray, mass_hi: np.ndarray, k: float,
                  put) -> tuple[np.ndarray, np.ndarray]:
    """The bed surface, moved by eta = -nu_bed / N'_bed (nu = nu_c at the displaced surface). Returns the rows of
    eta and of sigma eta (through the bed's 3.1) over the unknowns.

    At y = h2 + eta, to first order f(h2) + eta F'(h2) on each side: u and T continuous, the tangential
    traction s + i k eta p continuous, the normal energy flux continuous; mass conserved across the moving
    surface, N_b (v_b - D eta/Dt) = N_c (v_c - D eta/Dt); nu = nu_c - eps_i on the collisional side, and
    that relation's time derivative through (3.1) on both sides.
    """
    n = lo.rb.grid.n
    dN_lo, dN_hi = lo.arg("N_y", n), hi.arg("N_y", 0)
    eta = -lo.value("nu", n) / dN_lo  # the displacement, as a row over the unknowns (nu_bed extrapolated)
    t_lo, t_hi = lo.tractions(n), hi.tractions(0)
    (ds_lo, dq_lo), (ds_hi, dq_hi) = lo.slopes(n), hi.slopes(0)
    u_jump = lo.value("u", n) - hi.value("u", 0) + (lo.arg("U_y", n) - hi.arg("U_y", 0)) * eta
    T_jump = lo.value("T", n) - hi.value("T", 0) + (lo.arg("T0_y", n) - hi.arg("T0_y", 0)) * eta
    p_lo, p_hi = lo.arg("p", n), hi.arg("p", 0)
    s_jump = t_lo["s"] - t_hi["s"] + (ds_lo - ds_hi + 1j * k * (p_lo - p_hi)) * eta
    q_jump = t_lo["q"] - t_hi["q"] + (dq_lo - dq_hi) * eta
    put(lo.lay.row("x_momentum", n), u_jump, lo.lay.index("u", n))
    put(lo.lay.row("y_momentum", n), s_jump, lo.lay.index("v", n))
    put(lo.lay.row("energy", n), T_jump, lo.lay.index("T", n))
    # mass: N_b v_b - N_c v_c = (N_b - N_c) (sigma + i k U) eta, with sigma eta = -(sigma nu_b)/N'_b = -mass_lo/N'_b
    N_lo, N_hi, U = lo.arg("N", n), hi.arg("N", 0), lo.arg("U", n)
    # sigma nu_bed at the surface: the polynomial through sigma nu at the nu nodes, i.e. through (3.1) there
    nodes = list(lo.lay.nu_nodes)
    sigma_eta = -(lo.ops["nu"][0][n] @ mass_lo[nodes]) / dN_lo
    flux = N_lo * lo.value("v", n) - N_hi * hi.value("v", 0) - (N_lo - N_hi) * (sigma_eta + 1j * k * U * eta)
    put(hi.lay.row("x_momentum", 0), flux, hi.lay.index("u", 0))
    put(hi.lay.row("energy", 0), q_jump, hi.lay.index("T", 0))
    # nu_c = N_c + nu_c' + eta N'_c on the collisional side, and its time derivative (sigma nu from 3.1)
    put(hi.lay.row("mass", 0), hi.value("nu", 0) + dN_hi * eta, hi.lay.index("nu", 0))
    put(hi.lay.row("y_momentum", 0), mass_hi[0] + dN_hi * sigma_eta, hi.lay.index("v", 0))
    return eta, sigma_eta


@dataclass
class Reduced:
    """The standard eigenproblem M z = sigma z left after eliminating the algebraic rows; x = P z."""

    M: np.ndarray
    P: np.ndarray


def reduce(disc: Discretisation) -> Reduced:
    """Eliminate the values the algebraic rows fix; B of the rest is diagonal and invertible."""
    A, B = disc.A, disc.B
    size = A.shape[0]
    alg = np.array(disc.algebraic)
    fixed = np.array(disc.eliminated)
    if len(set(disc.eliminated)) != len(fixed):
        raise RuntimeError("two algebraic rows fix the same unknown")
    rows = np.setdiff1d(np.arange(size), alg)
    cols = np.setdiff1d(np.arange(size), fixed)
    G = -np.linalg.solve(A[np.ix_(alg, fixed)], A[np.ix_(alg, cols)])  # the fixed values from the rest
    P = np.zeros((size, len(cols)), dtype=complex)
    P[cols, np.arange(len(cols))] = 1.0
    P[fixed] = G
    P = disc.physical(P)
    # A[rows] @ P without the product with P's identity part: a few columns (the fixed values) times G
    Ar = A[np.ix_(rows, cols)] + A[np.ix_(rows, fixed)] @ G
    Br = B[np.ix_(rows, cols)] + B[np.ix_(rows, fixed)] @ G
    d = np.diag(Br)
    off = Br - np.diag(d)
    if np.any(d == 0) or np.any(np.abs(off) > 1e-12 * np.max(np.abs(d))):
        raise RuntimeError("B is not diagonal after the elimination (a row with sigma was eliminated)")
    return Reduced(Ar / d[:, None], P)


def surface_displacement(disc: Discretisation, x: np.ndarray) -> complex:
    """eta of a full eigenvector x (0 without a bed)."""
    return 0.0j if disc.surface is None else complex(disc.surface @ x)
