"""The linearised chute flow on a staggered finite-difference grid, as a DAE B x' = A x (check 4 of issue 17).

An independent discretisation of the model that `ektdae.stability` discretises by Chebyshev collocation:
the same generated coefficients (ektdae/_generated/stab_operator.py and the per-model material, base and wall
kernels) and the same steady base state, but uniform grids with finite-difference stencils of a fixed width
(Fornberg's weights), and the boundary and join conditions kept as algebraic equations of a DAE that IDA
integrates in time (docs/stability.md, "Check 4"). Nothing here uses the Chebyshev operator assembly.

Per region [a, b] with M cells: u, v and T at the M + 1 nodes (the ends included), nu at the M cell centres
(staggered: the pressure gradient at a node sees the volume fraction of the two cells beside it, so a
saw-tooth nu is not invisible to the momentum balance). Rows: (3.1) at the centres, (3.2) and (3.3) at the
interior nodes, the boundary or join conditions at the end nodes (B = 0 there).
"""

from __future__ import annotations

import functools
import importlib
from dataclasses import dataclass

import numpy as np
import scipy.sparse

from ektdae import _generated
from ektdae.model.state import State

OPERATOR = importlib.import_module(f"{_generated.__name__}.stab_operator")
REGISTRY = importlib.import_module(f"{_generated.__name__}.stab_registry").STAB_MODELS
FIELDS = OPERATOR.FIELDS  # nu, u, v, T
EQUATIONS = OPERATOR.EQUATIONS  # mass, x_momentum, y_momentum, energy
POWERS = len(OPERATOR.K_POWERS)
#: Fraction of a piece by which its end nodes' base state is read inside it.
INSIDE = 1e-10
#: Parity about the centreline (symmetric: nu, u, T even and v odd; antisymmetric the other way).
PARITY_SIGN = {
    "symmetric": {"nu": 1.0, "u": 1.0, "v": -1.0, "T": 1.0},
    "antisymmetric": {"nu": -1.0, "u": -1.0, "v": 1.0, "T": -1.0},
}
#: Points of every stencil: 5 gives fourth-order first derivatives inside and third order at the ends.
WIDTH = 5


def kernels(model: str) -> dict[str, object]:
    return {kind: importlib.import_module(f"{_generated.__name__}.{name}") for kind, name in REGISTRY[model].items()}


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


def stencils(src: np.ndarray, dst: np.ndarray, order: int, mirror: float = 0.0) -> np.ndarray:
    """(len(dst), len(src)): the order-th derivative at dst of the local polynomial through WIDTH src points.

    mirror = +1 or -1: the field is even or odd about y = 0 (the centreline) and src starts at or just above
    0; the stencils near 0 reach over it to the mirror images, whose weights fold back with that sign.
    """
    return _stencils(src.tobytes(), dst.tobytes(), order, float(mirror)).copy()


@functools.lru_cache(maxsize=512)
def _stencils(src_b: bytes, dst_b: bytes, order: int, mirror: float) -> np.ndarray:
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
    out = np.zeros((len(dst), n))
    for i, z in enumerate(dst):
        j0 = int(np.clip(np.searchsorted(ext, z) - WIDTH // 2, 0, len(ext) - WIDTH))
        w = fornberg(z, ext[j0 : j0 + WIDTH], order)[order]
        if order == 0 and np.any(ext[j0 : j0 + WIDTH] == z):
            w = (ext[j0 : j0 + WIDTH] == z).astype(float)  # exactly the value there (no rounding residue)
        np.add.at(out[i], owner[j0 : j0 + WIDTH], fold[j0 : j0 + WIDTH] * w)
    return out


def operator_args(region: str, Y: np.ndarray, params) -> dict[str, np.ndarray]:
    """OPERATOR.ARGS at points of a region from the steady state Y (6 columns), per point (no pieces needed:
    each point evaluates its own side of every switching closure)."""
    mod = kernels(params.model)["stab_collisional" if region == "collisional" else "stab_bed"]
    prm = params.kernel_args
    m = len(Y)
    cols = [Y[:, i] for i in range(6)]

    def arr(v):
        a = np.asarray(v, dtype=float)
        return np.full(m, float(a.reshape(-1)[0])) if a.size == 1 else a.reshape(m)

    nu, _, _, du, _, T, _, _ = (arr(v) for v in mod.base(*cols, np.ones(m), *prm))
    gd = np.abs(du)
    ell = arr(mod.ell(nu, T, gd, *prm))
    L = np.maximum(1.0, ell)
    names = ("N", "N_y", "N_yy", "U_y", "U_yy", "T0", "T0_y", "T0_yy")
    args = {k: arr(v) for k, v in zip(names, mod.base(*cols, L, *prm), strict=True)}
    args["U"] = Y[:, State.U].copy()
    args["sgn"] = np.sign(args["U_y"])
    nu, T = args["N"], args["T0"]
    args.update({k: arr(v) for k, v in zip(mod.MATERIAL, mod.material(nu, T, *prm), strict=True)})
    one = [arr(v) for v in mod.dissipation_one(nu, T, gd, *prm)]
    with np.errstate(all="ignore"):
        two = [arr(v) for v in mod.dissipation_ell(nu, T, np.maximum(gd, 1e-300), *prm)]
    for name, a, b in zip(("gamma", "gamma_n", "gamma_T", "gamma_g"), one, two, strict=True):
        args[name] = np.where(ell > 1.0, b, a)
    args["_ell"] = ell
    args["_Y"] = Y
    return args


def arg_list(args: dict, i=slice(None)) -> list:
    return [args[a][i] for a in OPERATOR.ARGS]


@dataclass
class Region:
    """One piece's grids, base state and the offsets of its unknowns.

    `centres` are the points of nu: the cell centres; for the collisional flow above a bed the bed surface
    itself (nu there is fixed by the surface's definition) in place of the first cell's centre. With both,
    the M + 1 values of nu would meet only M - 1 rows of the y momentum balance: a second null direction of
    the discrete pressure gradient, a pressure jump between the surface and the first interior node, which
    was an exactly neutral spurious mode of every parity at k = 0 (docs/stability-checks.md).
    """

    name: str
    nodes: np.ndarray
    centres: np.ndarray
    at_nodes: dict
    at_centres: dict
    offset: int

    @property
    def M(self) -> int:
        """The number of cells."""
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
        return self.cols(("nu", "u", "v", "T")[EQUATIONS.index(equation)]).start + j

    def src(self, field: str) -> np.ndarray:
        return self.centres if field == "nu" else self.nodes


def region(name: str, a: float, b: float, M: int, states, params, offset: int, nu_at_start: bool = False) -> Region:
    nodes = np.linspace(a, b, M + 1)
    centres = 0.5 * (nodes[1:] + nodes[:-1])
    if nu_at_start:  # the surface instead of the first centre: M values of nu for M - 1 interior rows
        centres = np.concatenate([[a], centres[1:]])
    # the end points take the closures of their own piece: their state is read just inside it (a piece ends
    # where a closure switches, and the tractions there hold partial derivatives that jump)
    inside = nodes.copy()
    inside[[0, -1]] += np.array([1.0, -1.0]) * INSIDE * (b - a)
    inside_c = centres.copy()
    if nu_at_start:
        inside_c[0] = inside[0]
    return Region(
        name, nodes, centres, operator_args(name, states(name, inside), params),
        operator_args(name, states(name, inside_c), params), offset,
    )  # fmt: skip


class Assembly:
    """A and B of the whole chute (centreline to wall) at one wavenumber and parity."""

    def __init__(self, regions: list[Region], k: float, parity: str, size: int):
        self.regions, self.k, self.parity, self.size = regions, k, parity, size
        self.A = np.zeros((size, size), dtype=complex)
        self.B = np.zeros((size, size), dtype=complex)
        self.algebraic: list[int] = []

    def mirror(self, rg: Region, field: str) -> float:
        """+1 (even) or -1 (odd) for the fields of the region at the centreline; 0 elsewhere."""
        return PARITY_SIGN[self.parity][field] if rg is self.regions[0] else 0.0

    def stencils(self, rg: Region, field: str, pts: np.ndarray, order: int) -> np.ndarray:
        return stencils(rg.src(field), pts, order, self.mirror(rg, field))

    def value(self, rg: Region, field: str, y: float, order: int = 0) -> np.ndarray:
        """A row over the unknowns: the order-th y-derivative of a field of region rg at y."""
        row = np.zeros(self.size, dtype=complex)
        row[rg.cols(field)] = self.stencils(rg, field, np.array([y]), order)[0]
        return row

    def balances(self, rg: Region) -> None:
        """(3.1) at the centres, (3.2)-(3.3) at every node (the end rows are overwritten by conditions)."""
        ik = 1j * self.k
        for e, eq in enumerate(EQUATIONS):
            at = rg.at_centres if eq == "mass" else rg.at_nodes
            pts = rg.centres if eq == "mass" else rg.nodes
            Af = [np.broadcast_to(c, pts.shape) for c in getattr(OPERATOR, f"{rg.name}_A")(*arg_list(at))]
            Bf = [np.broadcast_to(c, pts.shape) for c in getattr(OPERATOR, f"{rg.name}_B")(*arg_list(at))]
            rows = [rg.row(eq, j) for j in range(len(pts))]
            for f, fld in enumerate(FIELDS):
                for order in range(3):
                    base = (e * len(FIELDS) + f) * 3 * POWERS + order * POWERS
                    coef = sum(Af[base + p] * ik**p for p in range(POWERS))
                    if np.any(coef != 0):
                        self.A[rows, rg.cols(fld)] += coef[:, None] * self.stencils(rg, fld, pts, order)
                b = Bf[e * len(FIELDS) + f]
                if np.any(b != 0):
                    self.B[rows, rg.cols(fld)] += b[:, None] * self.stencils(rg, fld, pts, 0)

    def positions(self) -> np.ndarray:
        """The position y of every unknown (nu at its centre, u, v, T at their node; ties by field)."""
        out = np.empty(self.size)
        for rg in self.regions:
            for f, fld in enumerate(FIELDS):
                out[rg.cols(fld)] = rg.src(fld) + 1e-9 * f * (rg.nodes[1] - rg.nodes[0])
        return out

    def put(self, row: int, values: np.ndarray) -> None:
        self.A[row], self.B[row] = values, 0.0
        self.algebraic.append(row)

    def args_at(self, rg: Region, end: int) -> list[float]:
        return [float(v) for v in arg_list(rg.at_nodes, end)]

    def tractions(self, rg: Region, end: int) -> dict[str, np.ndarray]:
        """Rows of the perturbations of (s, q, p, normal_stress) at node `end` (0 or -1) of rg."""
        t = [float(np.asarray(c).reshape(-1)[0]) for c in OPERATOR.tractions(*self.args_at(rg, end))]
        y = rg.nodes[end]
        out, i = {}, 0
        for name in OPERATOR.TRACTIONS:
            row = np.zeros(self.size, dtype=complex)
            for fld in FIELDS:
                for order in range(2):
                    c = t[i] + t[i + 1] * 1j * self.k
                    i += 2
                    if c != 0:
                        row += c * self.value(rg, fld, y, order)
            out[name] = row
        return out


def centre_rows(asm: Assembly, rg: Region) -> None:
    """An odd field vanishes at the centreline (its balance row there becomes that condition); an even
    field keeps its balance there, with the stencils reaching over to the mirror images."""
    for eq, fld in zip(EQUATIONS[1:], ("u", "v", "T"), strict=True):
        if asm.mirror(rg, fld) < 0:
            asm.put(rg.row(eq, 0), asm.value(rg, fld, 0.0))


def _scalar(v) -> float:
    return float(np.asarray(v).reshape(-1)[0])


def wall_rows(asm: Assembly, rg: Region, params) -> None:
    """(4.1)-(4.4) linearised at the wall (slip, energy) and no penetration, at the last node."""
    wall = kernels(params.model)["stab_wall"]
    at = rg.at_nodes
    Yw = at["_Y"][-1]
    nu, T = float(at["N"][-1]), float(at["T0"][-1])
    s, u, q = Yw[State.S], Yw[State.U], Yw[State.Z] * T
    ell, *dell = (_scalar(v) for v in wall.ell_gradient(nu, T, u, s, q, *params.kernel_args))
    lin = [_scalar(v) for v in wall.linearisation(nu, T, u, s, q, max(1.0, ell), *params.wall_args)]
    y = rg.nodes[-1]
    tr = asm.tractions(rg, -1)
    pert = [asm.value(rg, "nu", y), asm.value(rg, "T", y), asm.value(rg, "u", y), tr["s"], tr["q"]]
    rows = []
    for r in range(2):
        d = np.array(lin[5 * r : 5 * r + 5])
        if ell > 1.0:  # the wall's L = ell (2.9) moves with the wall state
            d = d + lin[10 + r] * np.array(dell)
        rows.append(sum(d[i] * pert[i] for i in range(5)))
    last = rg.M
    asm.put(rg.row("x_momentum", last), rows[0])
    asm.put(rg.row("y_momentum", last), asm.value(rg, "v", y))
    asm.put(rg.row("energy", last), rows[1])


def assemble(regions: list[Region], params, k: float, parity: str) -> Assembly:
    size = sum(rg.size for rg in regions)
    asm = Assembly(regions, k, parity, size)
    for rg in regions:
        asm.balances(rg)
    centre_rows(asm, regions[0])
    wall_rows(asm, regions[-1], params)
    for lo, hi in zip(regions[:-1], regions[1:], strict=True):
        (smooth_join if lo.name == hi.name else surface_rows)(asm, lo, hi)
    return asm


def smooth_join(asm: Assembly, lo: Region, hi: Region) -> None:
    """Where a closure switches inside a region: u, v, T and the tractions (s, normal stress, q) continuous."""
    y = lo.nodes[-1]
    for eq, fld in zip(EQUATIONS[1:], ("u", "v", "T"), strict=True):
        asm.put(lo.row(eq, lo.M), asm.value(lo, fld, y) - asm.value(hi, fld, y))
    t_lo, t_hi = asm.tractions(lo, -1), asm.tractions(hi, 0)
    for eq, q in zip(EQUATIONS[1:], ("s", "normal_stress", "q"), strict=True):
        asm.put(hi.row(eq, 0), t_lo[q] - t_hi[q])


_PIECES: dict = {}


def _pieces(ds) -> list[tuple[str, float, float]]:
    """(region, start, end) of each piece of the base state (where no closure switches), once per Dataset."""
    from ektdae.stability import base as sb

    key = id(ds)
    if key not in _PIECES:
        base = sb.base_state(sb.steady_of(ds), 8)  # only for where its pieces end
        _PIECES[key] = (ds, [(rb.region, rb.grid.a, rb.grid.b) for rb in base.regions])
    return _PIECES[key][1]


def chute(ds, cells: int, k: float, parity: str) -> Assembly:
    """The DAE of a solve Dataset: each piece of the base state (where no closure switches) on its own grid,
    about `cells` cells over the half width."""
    from ektdae.stability import base as sb

    steady = sb.steady_of(ds)
    system, X = steady.system(), steady.X
    params = system.params

    def states(region, y):
        return sb.states_at(system, X, region, y)

    regions, offset = [], 0
    for name, a, b in _pieces(ds):
        M = max(2 * WIDTH, round(cells * (b - a) / steady.R))
        above_bed = bool(regions) and regions[-1].name != name
        rg = region(name, a, b, M, states, params, offset, nu_at_start=above_bed)
        regions.append(rg)
        offset += rg.size
    return assemble(regions, params, k, parity)


def mass_row(asm: Assembly, rg: Region, end: int) -> np.ndarray:
    """The right-hand side of (3.1) (sigma nu = row . x) at node `end` (0 or -1) of rg, as a row."""
    at, y, ik = rg.at_nodes, rg.nodes[end], 1j * asm.k
    Af = [float(np.broadcast_to(c, rg.nodes.shape)[end]) for c in getattr(OPERATOR, f"{rg.name}_A")(*arg_list(at))]
    row = np.zeros(asm.size, dtype=complex)
    for f, fld in enumerate(FIELDS):
        for order in range(3):
            base = f * 3 * POWERS + order * POWERS  # equation 0: mass
            coef = sum(Af[base + p] * ik**p for p in range(POWERS))
            if coef != 0:
                row += coef * asm.value(rg, fld, y, order)
    return row


def surface_rows(asm: Assembly, bed: Region, coll: Region) -> None:
    """The bed surface y = h2 + eta, eta = -nu_bed(h2) / N'_bed (nu = nu_c on its bed side), as the Chebyshev
    core states it (docs/stability.md): at the displaced surface u, T, the tangential traction s + i k eta p
    and the normal energy flux are continuous; mass crosses it conservatively, N_b (v_b - D eta/Dt) =
    N_c (v_c - D eta/Dt); nu = nu_c - eps_i on its collisional side, and that relation's time derivative."""
    y, ik = bed.nodes[-1], 1j * asm.k
    lo, hi = bed.at_nodes, coll.at_nodes

    def arg(at, name, end):
        return float(np.broadcast_to(at[name], at["_ell"].shape)[end])

    dN_lo, dN_hi = arg(lo, "N_y", -1), arg(hi, "N_y", 0)
    eta = -asm.value(bed, "nu", y) / dN_lo
    # d eta / dt: the time derivative of its definition, nu_bed(h2) extrapolated from sigma nu at the centres (3.1)
    weights = asm.stencils(bed, "nu", np.array([y]), 0)[0]
    sigma_eta = -(weights @ asm.A[bed.cols("nu")]) / dN_lo
    t_lo, t_hi = asm.tractions(bed, -1), asm.tractions(coll, 0)
    slopes = [[float(np.asarray(c).reshape(-1)[0]) for c in OPERATOR.traction_slopes(*asm.args_at(rg, end))]
              for rg, end in ((bed, -1), (coll, 0))]  # fmt: skip
    (ds_lo, dq_lo), (ds_hi, dq_hi) = slopes

    def jump(field, slope):
        return asm.value(bed, field, y) - asm.value(coll, field, y) + (arg(lo, slope, -1) - arg(hi, slope, 0)) * eta

    s_jump = t_lo["s"] - t_hi["s"] + (ds_lo - ds_hi + ik * (arg(lo, "p", -1) - arg(hi, "p", 0))) * eta
    q_jump = t_lo["q"] - t_hi["q"] + (dq_lo - dq_hi) * eta
    N_lo, N_hi, U = arg(lo, "N", -1), arg(hi, "N", 0), arg(lo, "U", -1)
    flux = N_lo * asm.value(bed, "v", y) - N_hi * asm.value(coll, "v", y) - (N_lo - N_hi) * (sigma_eta + ik * U * eta)
    mass_hi = mass_row(asm, coll, 0)
    asm.put(bed.row("x_momentum", bed.M), jump("u", "U_y"))
    asm.put(bed.row("y_momentum", bed.M), s_jump)
    asm.put(bed.row("energy", bed.M), jump("T", "T0_y"))
    asm.put(coll.row("x_momentum", 0), flux)
    asm.put(coll.row("energy", 0), q_jump)
    asm.put(coll.row("mass", 0), asm.value(coll, "nu", y) + dN_hi * eta)  # nu = nu_c - eps_i at y = h2 + eta
    asm.put(coll.row("y_momentum", 0), mass_hi + dN_hi * sigma_eta)  # and its time derivative


def integrate(asm: Assembly, x0: np.ndarray, times: np.ndarray, rtol: float = 1e-8) -> np.ndarray:
    """x(t) of B x' = A x from x0 (its algebraic part made consistent first) by IDA, complex split in two.

    The rows in asm.algebraic are the algebraic equations of the DAE (IDA's algebraic_idx marks the unknowns
    they fix: the end values of u, v, T); IDA's BDF handles them, nothing is eliminated by hand.
    """
    from sksundae.ida import IDA

    n = asm.size
    A, B = asm.A, asm.B
    alg = np.array(sorted(asm.algebraic))
    fixed = np.nonzero(~np.any(B != 0, axis=0))[0]  # unknowns that no time derivative reaches
    if len(fixed) != len(alg):
        raise RuntimeError(f"{len(alg)} algebraic rows for {len(fixed)} unknowns without a time derivative")
    free = np.setdiff1d(np.arange(n), fixed)
    x = np.asarray(x0, dtype=complex).copy()
    x[fixed] = -np.linalg.solve(A[np.ix_(alg, fixed)], A[np.ix_(alg, free)] @ x[free])  # consistent start
    diff_rows = np.setdiff1d(np.arange(n), alg)
    xp = np.zeros(n, dtype=complex)
    xp[free] = np.linalg.solve(B[np.ix_(diff_rows, free)], (A @ x)[diff_rows])
    # real and imaginary parts side by side, unknowns and rows in the order of their positions y: banded
    order = np.argsort(asm.positions(), kind="stable")
    re_im = np.empty(2 * n, dtype=int)
    re_im[0::2], re_im[1::2] = order, order + n
    Ar = np.block([[A.real, -A.imag], [A.imag, A.real]])[np.ix_(re_im, re_im)]
    Br = np.block([[B.real, -B.imag], [B.imag, B.real]])[np.ix_(re_im, re_im)]
    pattern = scipy.sparse.csc_matrix((Ar != 0) | (Br != 0))
    pattern.sort_indices()
    rows, cols = pattern.indices, np.repeat(np.arange(2 * n), np.diff(pattern.indptr))  # CSC order
    A_data, B_data = Ar[rows, cols], Br[rows, cols]
    band = int(np.max(np.abs(rows - cols)))
    As, Bs = scipy.sparse.csr_matrix(Ar), scipy.sparse.csr_matrix(Br)

    def residual(t, y, yp, res):
        res[:] = Bs @ yp - As @ y

    def jacobian(t, y, yp, res, cj, JJ):  # only the pattern: the rest of the template stays zero
        JJ[rows, cols] = cj * B_data - A_data

    where = np.argsort(re_im)  # position of each unknown (re parts, then im parts) in the banded order
    algebraic = np.sort(where[np.concatenate([fixed, fixed + n])])
    solver = IDA(
        residual, jacfn=jacobian, rtol=rtol, atol=rtol * 1e-3 * float(np.max(np.abs(x))), linsolver="band",
        lband=band, uband=band, algebraic_idx=algebraic, max_num_steps=100000,
    )  # fmt: skip
    y0 = np.concatenate([x.real, x.imag])[re_im]
    yp0 = np.concatenate([xp.real, xp.imag])[re_im]
    sol = solver.solve(np.concatenate([[0.0], times]), y0, yp0)
    if not sol.success:
        raise RuntimeError(f"IDA failed: {sol.message}")
    Y = np.empty_like(sol.y[1:])
    Y[:, re_im] = sol.y[1:]
    return Y[:, :n] + 1j * Y[:, n:]


def eigenvalues(asm: Assembly) -> np.ndarray:
    """The eigenvalues of the DAE B x' = A x (least stable first): the unknowns that no time derivative
    reaches eliminated through the algebraic rows; what is left, B_free z' = A_r z, has B_free diagonal
    (the coefficients of sigma at the points themselves), a standard eigenproblem on one BLAS thread."""
    from threadpoolctl import threadpool_limits

    n = asm.size
    A, B = asm.A, asm.B
    alg = np.array(sorted(asm.algebraic))
    fixed = np.nonzero(~np.any(B != 0, axis=0))[0]
    free = np.setdiff1d(np.arange(n), fixed)
    rows = np.setdiff1d(np.arange(n), alg)
    P = np.zeros((n, len(free)), dtype=complex)
    P[free, np.arange(len(free))] = 1.0
    P[fixed] = -np.linalg.solve(A[np.ix_(alg, fixed)], A[np.ix_(alg, free)])
    with threadpool_limits(limits=1, user_api="blas"):
        sigma = np.linalg.eigvals(np.linalg.solve(B[np.ix_(rows, free)], A[rows] @ P))
    return sigma[np.argsort(-sigma.real)]


def dmd_rates(snapshots: np.ndarray, dt: float, rank: int) -> np.ndarray:
    """The exponents sigma of the `rank` modes that make up evenly spaced snapshots (rows), by dynamic mode
    decomposition: the propagator over dt restricted to the snapshots' span, and its eigenvalues exp(sigma dt)."""
    X0, X1 = snapshots[:-1].T, snapshots[1:].T
    U, s, Vh = np.linalg.svd(X0, full_matrices=False)
    U, s, Vh = U[:, :rank], s[:rank], Vh[:rank]
    Atilde = U.conj().T @ X1 @ Vh.conj().T / s
    mu = np.linalg.eigvals(Atilde)
    sig = np.log(mu) / dt
    return sig[np.argsort(-sig.real)]
