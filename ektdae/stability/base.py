"""The steady base state at the collocation nodes, from a solve Dataset, for the linear stability analysis.

The Dataset's attrs keep the shooting unknowns; the steady solution is re-integrated from them (the same
segments, tolerances and closures as the solve) with output at the nodes. Its y-derivatives come from the
steady right-hand sides through the generated kernel `base` (exact), never from differentiating an
interpolant; the material functions and their partial derivatives from the generated `material` and
`dissipation_*` kernels (symbolic/stability.py).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from .. import _generated
from ..engine.compiled import region_extras
from ..engine.integrate import BED, COLLISIONAL, consistent_start, integrate_segment
from ..engine.shooting import ShootingSystem
from ..model.interface import singular_ratio
from ..model.params import Params
from ..model.state import State
from .spectral import Chebyshev
from .steady import Steady, steady_of

#: The stability kernels of each model (generated registry).
_REGISTRY = importlib.import_module(f"{_generated.__name__}.stab_registry").STAB_MODELS
OPERATOR = importlib.import_module(f"{_generated.__name__}.stab_operator")


def stability_kernels(model: str) -> dict[str, object]:
    """kind ('stab_collisional', 'stab_bed', 'stab_wall') -> the generated module of that model."""
    return {kind: importlib.import_module(f"{_generated.__name__}.{name}") for kind, name in _REGISTRY[model].items()}


@dataclass
class RegionBase:
    """The base state on one region's Chebyshev grid: the operator's arguments at every node."""

    region: str  # COLLISIONAL or BED
    grid: Chebyshev
    Y: np.ndarray  # (n + 1, 6) steady state at the nodes
    args: dict[str, np.ndarray] = field(default_factory=dict)  # OPERATOR.ARGS -> values at the nodes
    ell: np.ndarray | None = None  # f0 |u'| / w (collisional), L = max(1, ell)
    #: What the operator computes from the base state alone (k- and parity-independent coefficients, the
    #: operators of each volume-fraction layout), kept for the next wavenumber (`operator._Piece`).
    memo: dict = field(default_factory=dict, repr=False, compare=False)

    def arg_list(self) -> list[np.ndarray]:
        return [self.args[a] for a in OPERATOR.ARGS]


@dataclass
class BaseState:
    """A steady solution prepared for stability: its regions (centreline to wall), parameters and geometry."""

    params: Params
    R: float
    h2: float
    regions: list[RegionBase]
    pressure: float  # the wall pressure p
    Q: float
    nu_bar: float
    steady: Steady
    n: int = 0  # the nominal Chebyshev degree (the largest of the pieces')

    @property
    def has_bed(self) -> bool:
        return self.h2 > 0.0


def states_at(system: ShootingSystem, X: np.ndarray, region: str, y: np.ndarray) -> np.ndarray:
    """The steady state (6 components) of the solution X at the increasing positions y of one region."""
    out = np.full((len(y), 6), np.nan)
    for sg in system.segments(X):
        if sg.region != region:
            continue
        inside = np.nonzero((y >= sg.y_a - 1e-12 * system.problem.R) & (y <= sg.y_b + 1e-12 * system.problem.R))[0]
        inside = inside[np.isnan(out[inside, 0])]
        if len(inside) == 0:
            continue
        pts = np.clip(y[inside], sg.y_a, sg.y_b)
        y_out = np.unique(np.concatenate([[sg.y_a], pts, [sg.y_b]]))
        if len(y_out) == 2:  # IDA given two output times returns its internal steps, not the two ends
            y_out = np.array([sg.y_a, 0.5 * (sg.y_a + sg.y_b), sg.y_b])
        Y0 = consistent_start(sg.region, sg.start, sg.pressure, system.params)
        res = integrate_segment(
            sg.region, Y0, sg.y_a, sg.y_b, sg.pressure, system.params, rtol=system.tol.rtol, atol=system.tol.atol,
            events=False, y_out=y_out,
        )  # fmt: skip
        if not res.success:
            raise ValueError(f"re-integrating the steady solution failed ({res.reason}): not a steady solution")
        out[inside] = res.Y[np.searchsorted(y_out, pts)]
    if np.isnan(out).any():
        raise ValueError("collocation nodes outside the segments of the solution")
    return out


def nodal(value, m: int) -> np.ndarray:
    """A generated kernel's output as an array over m nodes (constants broadcast, stray axes dropped)."""
    a = np.asarray(value, dtype=float)
    return np.full(m, float(a.reshape(-1)[0])) if a.size == 1 else a.reshape(m)


def _region_args(rb: RegionBase, params: Params, kernels: dict) -> None:
    """Fill rb.args: the base state, its derivatives and the material functions at the nodes."""
    mod = kernels["stab_collisional" if rb.region == COLLISIONAL else "stab_bed"]
    prm = params.kernel_args  # e_n, eps, k_n, nu_c
    cols = [rb.Y[:, i].copy() for i in range(6)]
    m = len(rb.Y)
    one = np.ones(m)
    nu, dnu, _, du, _, T, _, _ = (nodal(v, m) for v in mod.base(*cols, one, *prm))
    # one branch of every switching closure per piece (the pieces end where they switch): the side of the
    # piece's middle node, also at its end nodes, where rounding could put the state on the other side
    mid = m // 2
    nu_eval = nu.copy()
    for knot in mod.KINKS_NU:
        side = 1.0 if nu[mid] >= knot else -1.0
        wrong = np.sign(nu_eval - knot) != side
        nu_eval[wrong] = knot + side * 1e-13
    if rb.region == COLLISIONAL:
        cols[State.X] = np.log(params.nu_c - nu_eval)
    gd = np.abs(du)
    ell = nodal(mod.ell(nu, T, gd, *prm), m)
    L = np.maximum(1.0, ell)
    nu, dnu, d2nu, du, d2u, T, dT, d2T = (nodal(v, m) for v in mod.base(*cols, L, *prm))
    nu = nodal(mod.base(*[rb.Y[:, i] for i in range(6)], L, *prm)[0], m)  # the state's own nu
    names = ("N", "N_y", "N_yy", "U_y", "U_yy", "T0", "T0_y", "T0_yy")
    args = dict(zip(names, (nu, dnu, d2nu, du, d2u, T, dT, d2T), strict=True))
    args["U"] = rb.Y[:, State.U].copy()
    args["sgn"] = np.sign(du)
    mat = mod.material(nu_eval, T, *prm)
    args.update({name: nodal(v, m) for name, v in zip(mod.MATERIAL, mat, strict=True)})
    use_ell = bool(ell[mid] > 1.0)
    dis = mod.dissipation_ell(nu_eval, T, np.maximum(gd, 1e-300), *prm) if use_ell else mod.dissipation_one(
        nu_eval, T, gd, *prm
    )
    for name, v in zip(("gamma", "gamma_n", "gamma_T", "gamma_g"), dis, strict=True):
        args[name] = nodal(v, m)
    rb.args = args
    rb.ell = ell
    bad = [k for k, v in args.items() if not np.all(np.isfinite(v))]
    if bad:
        raise ValueError(f"the base state gives non-finite {', '.join(bad)} at the collocation nodes")


def _switch_quantities(system: ShootingSystem, X: np.ndarray, region: str, y: np.ndarray, kernels: dict) -> np.ndarray:
    """At positions y, the quantities whose zeros are kinks of the closures: nu - nu_k for each KINKS_NU
    value, and ell - 1 where L = max(1, ell) switches (2.9). Columns; empty for the bed."""
    mod = kernels["stab_collisional" if region == COLLISIONAL else "stab_bed"]
    cols = []
    if mod.KINKS_NU or mod.KINK_ELL:
        Y = states_at(system, X, region, y)
        prm = system.params.kernel_args
        m = len(y)
        nu, _, _, du, _, T, _, _ = (nodal(v, m) for v in mod.base(*[Y[:, i] for i in range(6)], np.ones(m), *prm))
        cols += [nu - knot for knot in mod.KINKS_NU]
        if mod.KINK_ELL:
            cols.append(nodal(mod.ell(nu, T, np.abs(du), *prm), m) - 1.0)
    return np.array(cols).T if cols else np.zeros((len(y), 0))


#: Samples per region to find where a closure switches; breakpoints closer than this fraction of the region
#: to one of its ends are dropped (a sliver of a piece would hold nothing to resolve).
SWITCH_SAMPLES = 400
SLIVER = 1e-6
#: Sub-samples of a bracket of a switch, and how many times a bracket is narrowed so: twice by 64 from the
#: 400 samples leaves ~1e-7 of the region, inside one step of the integrator (whose output between steps is
#: one polynomial; across steps its derivative jumps at the tolerance, which a cubic over wider intervals
#: would see); the root is that of the cubic through four sub-samples on one side of the sign change: where a
#: closure's derivative jumps at the switch (Torquato's g0), nu' jumps at the root, and a cubic across it misses
#: the root by ~ the jump times the spacing (up to 4e-7 of the chute; one side: 4e-10; docs/stability.md).
REFINE = 64
REFINE_LEVELS = 2


def _cubic_root(t: np.ndarray, f: np.ndarray, lo: float, hi: float) -> float:
    """The root in [lo, hi] of the polynomial through the points (t, f) (f changing sign in [lo, hi])."""
    from scipy.optimize import brentq

    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    coef = np.polyfit((t - mid) / half, f, len(t) - 1)
    return mid + half * brentq(lambda s: float(np.polyval(coef, s)), -1.0, 1.0, xtol=1e-15, rtol=1e-15)


def breakpoints(system: ShootingSystem, X: np.ndarray, region: str, a: float, b: float, kernels: dict) -> list[float]:
    """The positions in (a, b) where a closure of the base state switches (g0's pieces, the max in 2.9).

    The switch quantities on SWITCH_SAMPLES intervals locate the sign changes; each bracket is narrowed
    REFINE_LEVELS times by sampling it again REFINE times (one more pass of the integrator each, whose
    output does not depend on the output points: the same function as a root finder's one point at a time).
    """
    y = np.linspace(a, b, SWITCH_SAMPLES + 1)
    F = _switch_quantities(system, X, region, y, kernels)
    brackets = [(j, y[i], y[i + 1]) for j in range(F.shape[1])
                for i in np.nonzero(np.sign(F[:-1, j]) * np.sign(F[1:, j]) < 0)[0]]  # fmt: skip
    if not brackets:
        return []
    out = []
    for level in range(REFINE_LEVELS):
        subs = [np.linspace(lo, hi, REFINE + 1) for _, lo, hi in brackets]
        Fs = _switch_quantities(system, X, region, np.concatenate(subs), kernels)
        narrowed = []
        for m, ((j, _, _), t) in enumerate(zip(brackets, subs, strict=True)):
            f = Fs[m * (REFINE + 1) : (m + 1) * (REFINE + 1), j]
            q = int(np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) <= 0)[0][0])
            if level < REFINE_LEVELS - 1:
                narrowed.append((j, t[q], t[q + 1]))
                continue
            pick = np.arange(q - 3, q + 1) if q >= 3 else np.arange(q + 1, q + 5)  # one side of the root
            out.append(_cubic_root(t[pick], f[pick], t[q], t[q + 1]))
        brackets = narrowed
    return sorted(r for r in out if a + SLIVER * (b - a) < r < b - SLIVER * (b - a))


#: Fewer nodes on smooth collisional pieces. The base state (N, U, T0) of a piece has no Chebyshev coefficient
#: above SMOOTH_TOL of its size beyond its `smooth_degree` d (from the values at its n + 1 nodes); the piece
#: gets the least degree q n of DEGREE_LADDER whose limit it meets, d <= limit n (n if none), at least
#: MIN_DEGREE. At n = 32: 12 where d <= 8, 16 where d <= 12, 24 where d <= 16. The long piece of the dense core
#: (d ~ 17-20 on the R = 12 family) keeps n: at 24 the short-wave mode that grows there (k >= 0.3) moves by
#: 1e-5 (at 32: 5e-7 from n = 48). The bed keeps n: its modes need it though its base state is smooth (a
#: cluster of bed modes converges slowest; at 24 their error grows fourfold). Measured on the R = 14 and
#: R = 12 families (docs/stability.md, "Degrees per piece").
SMOOTH_TOL = 1e-10
DEGREE_LADDER = ((0.375, 0.25), (0.5, 0.375), (0.75, 0.5))  # (degree / n, limit of the base state's / n)
MIN_DEGREE = 8


def smooth_degree(rb: RegionBase) -> int:
    """The highest Chebyshev degree of the base state's N, U, T0 on the piece above SMOOTH_TOL of its size."""
    from numpy.polynomial import chebyshev

    xi = np.cos(np.pi * np.arange(rb.grid.n + 1) / rb.grid.n)
    top = 0
    for name in ("N", "U", "T0"):
        v = rb.args[name]
        c = np.abs(chebyshev.chebfit(xi, v, rb.grid.n)) / max(float(np.max(np.abs(v))), 1e-300)
        top = max(top, int(np.max(np.nonzero(c > SMOOTH_TOL)[0], initial=0)))
    return top


def _rung(q: float, n: int) -> int:
    """The degree of DEGREE_LADDER's rung q at the nominal degree n."""
    return min(n, max(MIN_DEGREE, math.ceil(q * n)))


def piece_degree(rb: RegionBase, n: int) -> int:
    """The Chebyshev degree of a piece (rb on n + 1 nodes) by the rule above."""
    if rb.region == BED:
        return n
    d = smooth_degree(rb)
    for q, limit in DEGREE_LADDER:
        if d <= limit * n:
            return _rung(q, n)
    return n


def base_state(steady: Steady | xr.Dataset, n: int, like: BaseState | None = None, adapt: bool = True) -> BaseState:
    """The steady solution on Chebyshev grids, one per piece, of degree n or fewer (`piece_degree`).

    The pieces: the bed [0, h2] (if any) and the collisional flow [h2, R], the latter split where a closure
    switches (g0's pieces, L = max(1, ell)): the base state is analytic inside each piece, so that the
    collocation converges spectrally. One integration per region gives the state at every piece's nodes.
    like: a base state of the same solution whose pieces' degrees are scaled by n / like.n (a finer or
    coarser copy, for the convergence estimate); adapt=False: degree n on every piece.
    """
    if isinstance(steady, xr.Dataset):
        steady = steady_of(steady)
    system, X = steady.system(), steady.X
    params = system.params
    kernels = stability_kernels(params.model)
    R = steady.R
    h2 = steady.h2 if steady.has_bed else 0.0
    spans = [(BED, 0.0, h2)] if h2 > 0 else []
    spans.append((COLLISIONAL, h2, R))
    regions = []
    for region, a, b in spans:
        if like is None:
            cuts = [a, *breakpoints(system, X, region, a, b, kernels), b]
        else:  # the pieces of `like`
            cuts = [like.regions[len(regions)].grid.a] + [rb.grid.b for rb in like.regions if rb.region == region]
        grids = [Chebyshev(n, lo, hi) for lo, hi in zip(cuts[:-1], cuts[1:], strict=True)]
        if like is None and region == COLLISIONAL and h2 > 0:
            grids = layer_pieces(grids[0], n, system, X, h2) + grids[1:]
        if like is not None:  # the pieces of `like` (with their maps), their degrees scaled
            mine = [rb.grid for rb in like.regions if rb.region == region]
            grids = [Chebyshev(math.ceil(m.n * n / like.n), g.a, g.b, getattr(m, "origin", None))
                     for m, g in zip(mine, grids, strict=True)]  # fmt: skip
        if like is None and adapt and region == COLLISIONAL:  # (the bed keeps n: `piece_degree`)
            regions += _adapted_pieces(system, X, region, grids, params, kernels)
        else:
            regions += _pieces(system, X, region, grids, params, kernels)
    return BaseState(params, R, h2, regions, steady.p, steady.Q, steady.nu_bar, steady, n)


#: A bed surface whose collisional side has a singular ratio of (3.11) below NEAR_LINE gets the layer's pieces: a
#: single plain piece there is unresolved at n = 32 from sr = 0.43 and has spurious growing modes at 0.23
#: (docs/stability.md, "Next to the singular line"); the paper's flows at eps_i = 1e-5 have sr = 0.86-0.92.
NEAR_LINE = 0.5
#: Each piece of the layer spans this ratio of distances from its origin y0 (a factor 10 in s).
LAYER_RATIO = 100.0
#: The last piece of the layer spans at least this ratio (else it joins the one before).
LAYER_LAST = 3.0
#: The layer's pieces end LAYER_REACH / sr^2 depths (h2 - y0) from y0, where the square-root law sr^2 ~ y - y0 would
#: put sr at sqrt(LAYER_REACH): the state has left the line well before (sr saturates below 1). Without an end
#: (LAYER_REACH = inf), a collisional piece that reaches far (kt's, the section 5.1 material's: no closure switch
#: near the surface) is one mapped piece over most of the flow, and kt's long waves next to the line are not
#: resolved (docs/stability.md, "Next to the singular line").
LAYER_REACH = 10.0
#: Past the layer's end, plain pieces (each of its own degree) each span this ratio of distances from y0: the
#: state's branch point at y0 then lies 1/9 of a piece's length before it.
BEYOND_RATIO = 10.0


def surface_layer(system: ShootingSystem, X: np.ndarray, h2: float) -> tuple[float, float]:
    """(sr, h2 - y0) on the collisional side of the bed surface: its singular ratio of (3.11), and the depth below
    the surface of the point y0 from which the state leaves the singular line like sr^2 = kappa (y - y0), so that
    h2 - y0 = sr / (2 sr') (sr' from the steady rates at the surface)."""
    params = system.params
    # (two output points: IDA given two output times returns its own steps, `states_at`)
    Y = states_at(system, X, COLLISIONAL, np.array([h2, h2 + 1e-3 * (system.problem.R - h2)]))[:1]
    nu, dnu, dlw = (float(region_extras(Y, COLLISIONAL, params)[name][0]) for name in ("nu", "dnu", "dlw"))
    sr, sr_x, sr_lw = singular_ratio(Y[0, State.X], Y[0, State.LW], params)
    slope = sr_x * (-dnu / (params.nu_c - nu)) + sr_lw * dlw  # x = ln(nu_c - nu)
    return float(sr), float(sr / (2.0 * slope)) if slope > 0 else math.inf


def layer_pieces(first: Chebyshev, n: int, system: ShootingSystem, X: np.ndarray, h2: float) -> list[Chebyshev]:
    """The collisional piece at the bed surface, or, where the surface lies close to the singular line of (3.11)
    (sr < NEAR_LINE), that piece cut at y0 + (h2 - y0) LAYER_RATIO^j up to the layer's end (LAYER_REACH), each
    mapped to s ~ (y - y0)^(1/2), in which the layer's base state is regular, and plain pieces beyond; the
    perturbations in the layer's pieces follow the displaced surface (`operator._follow_surface`)."""
    sr, depth = surface_layer(system, X, h2)
    if not sr < NEAR_LINE or not math.isfinite(depth):
        return [first]
    origin = h2 - depth
    end = origin + depth * max(LAYER_RATIO, LAYER_REACH / sr**2)
    if (first.b - origin) / (end - origin) <= LAYER_LAST:
        end = first.b
    cuts = [first.a]
    c = origin + depth * LAYER_RATIO
    while c < end and (end - origin) / (c - origin) > LAYER_LAST:
        cuts.append(c)
        c = origin + (c - origin) * LAYER_RATIO
    cuts.append(end)
    layer = [Chebyshev(n, lo, hi, origin=origin) for lo, hi in zip(cuts[:-1], cuts[1:], strict=True)]
    beyond = [end]
    while (first.b - origin) / (beyond[-1] - origin) > BEYOND_RATIO:
        beyond.append(origin + (beyond[-1] - origin) * BEYOND_RATIO)
    beyond.append(first.b)
    return layer + [Chebyshev(n, lo, hi) for lo, hi in zip(beyond[:-1], beyond[1:], strict=True) if hi > lo]


def piece_kinds(base: BaseState) -> str:
    """The pieces from the centreline out, a letter each: b the bed, l the layer's (mapped, following the displaced
    bed surface: `layer_pieces`), c a plain collisional piece; e.g. "b/l/l/c/c"."""
    return "/".join("b" if rb.region == BED else "l" if rb.grid.origin is not None else "c" for rb in base.regions)


def _adapted_pieces(system, X, region: str, grids: list[Chebyshev], params: Params, kernels: dict) -> list[RegionBase]:
    """The pieces (grids of degree n) at their `piece_degree`, from one integration with output at the nodes of
    degree n (to measure the base state's smoothness) and of every degree the rule can give (the integrator's
    output does not depend on the output points: the states are those of an integration at the chosen nodes)."""
    n = grids[0].n
    options = sorted({n, *(_rung(q, n) for q, _ in DEGREE_LADDER)})
    flat = [Chebyshev(d, g.a, g.b, g.origin) for g in grids for d in options]
    at = {(g.a, g.n): Y for g, Y in zip(flat, _states_on(system, X, region, flat), strict=True)}
    out = []
    for g in grids:
        rb = RegionBase(region, g, at[g.a, n])
        _region_args(rb, params, kernels)
        d = n if g.origin is not None else piece_degree(rb, n)  # the layer's pieces keep n (as the bed)
        if d != n:
            rb = RegionBase(region, Chebyshev(d, g.a, g.b), at[g.a, d])
            _region_args(rb, params, kernels)
        out.append(rb)
    return out


def _pieces(system, X, region: str, grids: list[Chebyshev], params: Params, kernels: dict) -> list[RegionBase]:
    """The base state on the grids of one region's pieces (one integration for all their nodes)."""
    out = []
    for grid, Y in zip(grids, _states_on(system, X, region, grids), strict=True):
        rb = RegionBase(region, grid, Y)
        _region_args(rb, params, kernels)
        out.append(rb)
    return out


def _states_on(system, X, region: str, grids: list[Chebyshev]) -> list[np.ndarray]:
    """The state at each grid's nodes, from one integration of the region with output at all of them."""
    Y = states_at(system, X, region, np.concatenate([g.y for g in grids]))
    ends = np.cumsum([0] + [g.n + 1 for g in grids])
    return [Y[ends[i] : ends[i + 1]] for i in range(len(grids))]


def base_at(steady: Steady, X: np.ndarray, region: str, y: np.ndarray) -> np.ndarray:
    """The steady state of shooting unknowns X (in the layout of `steady`) at positions y of a region."""
    return states_at(steady.system(), np.asarray(X, float), region, np.asarray(y, float))
