"""Steady chute solutions by multiple shooting over IDA-integrated regions.

Layout, from the centreline y = 0 to the wall y = R:

    with a bed:    bed [0, h2] in m_bed segments, then collisional [h2, R] in m_coll segments
    without:       collisional [0, R] in m_coll segments

Unknowns (the vector X):
    no bed:  x0 = ln(nu_c - nu(0)), u0, ln P, then (x, s, u, z, I) at each inner join
    bed:     lw0 = ln w(0), u0, h2, lw_i = ln w at the bed surface, then (s, u, z, lw, I) at each inner
             join of the bed, (s, u, z, I) at the start of the collisional flow, (x, s, u, z, I) at
             each inner join of the collisional flow.
At the centreline s = z = I = 0. The bed surface is where nu = nu_c (lw = lw_i); the collisional flow
starts at nu = nu_c - eps_i (x = ln eps_i) with s, u, q, w, I continuous (ERRATA 5). The pressures follow
from lw_i: P_bed = p_bed(nu_c, w_i), P = p_coll(nu_c - eps_i, w_i).
Equations: continuity at every join, the bed-surface conditions, the wall slip (4.1) and energy (4.3)
conditions, and one parametrising condition: I(R) = Q, ln p = ln P_given, or (no bed) the bed onset
nu(0) = nu_c - eps_i. scipy.optimize.root solves them with the exact
Jacobian from the variational equations integrated beside each segment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from ._generated import closures as _cl
from ._generated import collisional as _coll_kernels
from .integrate import (
    BED,
    COLLISIONAL,
    REGIONS,
    SINGULAR_RATIO_MIN,
    SegmentResult,
    bed_pressure_at_surface,
    collisional_w,
    consistent_start,
    integrate_segment,
)
from .params import Params
from .walls import slip_velocity, wall_jacobian, wall_residuals


class SolveError(RuntimeError):
    """No steady solution was found; the message says why and the best residual reached."""

    def __init__(self, message: str, *, reason: str = "no_convergence", residual: float | None = None):
        super().__init__(message)
        self.reason = reason
        self.residual = residual


@dataclass(frozen=True)
class Layout:
    has_bed: bool
    given: str  # "Q", "p", "onset" (no bed, nu(0) = nu_c - eps_i, p free) or "x0" (no bed, ln(nu_c - nu(0)))
    R: float
    target: float  # Q or P
    m_bed: int
    m_coll: int

    @property
    def n_unknowns(self) -> int:
        if self.has_bed:
            return 4 + 5 * (self.m_bed - 1) + 4 + 5 * (self.m_coll - 1)
        return 3 + 5 * (self.m_coll - 1)


@dataclass
class Tolerances:
    rtol: float = 1e-10  # IDA relative tolerance (SUNDIALS default 1e-5 is far too loose for shooting)
    atol: float = 1e-13  # IDA absolute tolerance (states are O(1e-4..1e3) after the log transforms)
    root_tol: float = 5e-9  # accepted max |scaled residual| (IDA noise floor ~1e-9 at rtol 1e-10)


@dataclass
class Evaluation:
    F: np.ndarray
    J: np.ndarray | None
    segments: list[SegmentResult]
    failure: str | None = None
    Q: float = math.nan  # I(R)
    dQ: np.ndarray | None = None  # dI(R)/dX
    lnP: float = math.nan  # ln of the wall pressure
    dlnP: np.ndarray | None = None  # d lnP / dX


def interface_pressures(lw_i: float, params: Params) -> tuple[float, float, float]:
    """(ln P, dlnP/dlw_i, P_bed) at the bed surface for w_i = exp(lw_i)."""
    w = math.exp(lw_i)
    nu = params.nu_c - params.eps_i
    p = float(_cl.pressure_collisional(nu, w, params.e_n, params.nu_c, params.k_n))
    dpdT = float(_cl.dp_dT(nu, w, params.e_n, params.nu_c, params.k_n))
    return math.log(p), dpdT * 2.0 * w * w / p, bed_pressure_at_surface(w, params)


def interface_w(P: float, params: Params) -> float:
    """w_i with p_coll(nu_c - eps_i, w_i) = P."""
    return collisional_w(params.nu_c - params.eps_i, P, params)


@dataclass
class _Seg:
    region: str
    start: np.ndarray  # 5 differential components
    dstart: np.ndarray  # (5, nX)
    pressure: float
    dpressure: np.ndarray  # (nX,)
    y_a: float
    y_b: float
    dlen: np.ndarray  # d(y_b - y_a)/dX


class Shooter:
    """Residuals and Jacobian of the multiple-shooting equations for one layout."""

    def __init__(self, layout: Layout, params: Params, tol: Tolerances, scales: np.ndarray):
        self.L = layout
        self.p = params
        self.tol = tol
        self.scales = scales  # per state component (6,), for continuity residuals
        self.n = layout.n_unknowns
        self.n_integrations = 0
        self.nfev = 0

    # -- bookkeeping -----------------------------------------------------------------------------
    def _segments(self, X: np.ndarray) -> list[_Seg]:
        L, p, n = self.L, self.p, self.n
        segs: list[_Seg] = []
        eye = np.eye(n)
        if not L.has_bed:
            x0, u0 = X[0], X[1]
            lnP, dlnP, k = X[2], eye[2], 3
            start = np.array([x0, 0.0, u0, 0.0, 0.0])
            dstart = np.zeros((5, n))
            dstart[0, 0] = 1.0
            dstart[2, 1] = 1.0
            ys = [L.R * j / L.m_coll for j in range(L.m_coll + 1)]
            for j in range(L.m_coll):
                if j > 0:
                    start = X[k : k + 5].copy()
                    dstart = eye[k : k + 5]
                    k += 5
                segs.append(_Seg(COLLISIONAL, start, dstart, lnP, dlnP, ys[j], ys[j + 1], np.zeros(n)))
            return segs
        lw0, u0, h2, lw_i = X[0], X[1], X[2], X[3]
        lnP, dlnP_dlwi, P_bed = interface_pressures(lw_i, p)
        dP_bed = P_bed * eye[3]
        dlnP = dlnP_dlwi * eye[3]
        k = 4
        start = np.array([0.0, u0, 0.0, lw0, 0.0])  # bed differential order (s, u, z, lw, I)
        dstart = np.zeros((5, n))
        dstart[1, 1] = 1.0
        dstart[3, 0] = 1.0
        for j in range(L.m_bed):
            if j > 0:
                start = X[k : k + 5].copy()
                dstart = eye[k : k + 5]
                k += 5
            y_a, y_b = h2 * j / L.m_bed, h2 * (j + 1) / L.m_bed
            segs.append(_Seg(BED, start, dstart, P_bed, dP_bed, y_a, y_b, eye[2] / L.m_bed))
        # collisional start: x = ln eps_i fixed, (s, u, z, I) unknown
        start = np.concatenate([[math.log(p.eps_i)], X[k : k + 4]])
        dstart = np.zeros((5, n))
        dstart[1:] = eye[k : k + 4]
        k += 4
        h1 = L.R - h2
        for j in range(L.m_coll):
            if j > 0:
                start = X[k : k + 5].copy()
                dstart = eye[k : k + 5]
                k += 5
            y_a, y_b = h2 + h1 * j / L.m_coll, h2 + h1 * (j + 1) / L.m_coll
            segs.append(_Seg(COLLISIONAL, start, dstart, lnP, dlnP, y_a, y_b, -eye[2] / L.m_coll))
        return segs

    def _fd_segment(self, sg: _Seg, Y0: np.ndarray) -> tuple[SegmentResult, np.ndarray | None]:
        """The segment without sensitivities and d(end)/d(start, pressure) by forward differences."""
        p = self.p

        def run(start, pressure):
            Ys = consistent_start(sg.region, start, pressure, p)
            r = integrate_segment(
                sg.region,
                Ys,
                sg.y_a,
                sg.y_b,
                pressure,
                p,
                rtol=self.tol.rtol,
                atol=self.tol.atol,
                events=sg.region == COLLISIONAL,
            )
            self.n_integrations += 1
            self.nfev += r.nfev
            return r

        base = run(sg.start, sg.pressure)
        if not base.success or base.stopped_by_event:
            return base, None
        S = np.zeros((6, 6))
        for j in range(6):
            start, pressure = sg.start.copy(), sg.pressure
            if j < 5:
                h = 1e-6 * max(1.0, abs(start[j]))
                start[j] += h
            else:
                h = 1e-6 * max(1.0, abs(pressure))
                pressure += h
            r = run(start, pressure)
            if not r.success or r.stopped_by_event:
                return r, None
            S[:, j] = (r.end - base.end) / h
        return base, S

    def evaluate(self, X: np.ndarray, jac: bool = True, n_out: int | None = None) -> Evaluation:
        try:
            return self._evaluate(X, jac, n_out)
        except (ValueError, OverflowError, ZeroDivisionError, np.linalg.LinAlgError) as exc:
            # an iterate outside the physical domain (e.g. overflow of exp(lw)): a failed evaluation
            return Evaluation(np.full(self.n, np.nan), None, [], f"invalid iterate: {exc}")

    def _evaluate(self, X: np.ndarray, jac: bool, n_out: int | None) -> Evaluation:
        L, p, n = self.L, self.p, self.n
        if not np.all(np.isfinite(X)):
            return Evaluation(np.full(n, np.nan), None, [], "non-finite unknowns")
        segs = self._segments(X)
        results: list[SegmentResult] = []
        ends: list[np.ndarray] = []
        dends: list[np.ndarray] = []
        for sg in segs:
            if not sg.y_b > sg.y_a:
                return Evaluation(np.full(n, np.nan), None, results, "non-positive region width")
            Y0 = consistent_start(sg.region, sg.start, sg.pressure, p)
            r = integrate_segment(
                sg.region,
                Y0,
                sg.y_a,
                sg.y_b,
                sg.pressure,
                p,
                sensitivities=jac,
                rtol=self.tol.rtol,
                atol=self.tol.atol,
                n_out=n_out,
                events=sg.region == COLLISIONAL,  # the bed surface is an unknown here, not an event
            )
            self.n_integrations += 1
            self.nfev += r.nfev
            S = r.sens
            if jac and not r.success:
                # the variational equations can make IDA's error test fail where the state alone
                # integrates (e.g. at the kink of L = max(1, ...)): difference quotients instead
                r, S = self._fd_segment(sg, Y0)
            results.append(r)
            if not r.success or r.stopped_by_event:
                return Evaluation(np.full(n, np.nan), None, results, f"{sg.region}: {r.reason}")
            ends.append(r.end)
            if jac:
                # S (6, 6): d end / d (5 differential start components, pressure)
                d = S[:, :5] @ sg.dstart + np.outer(S[:, 5], sg.dpressure) + np.outer(r.end_derivative, sg.dlen)
                dends.append(d)
        F: list[float] = []
        Jrows: list[np.ndarray] = []
        sc = self.scales

        def add(value, drow):
            F.append(value)
            if jac:
                Jrows.append(drow)

        def joins(i0, i1):
            for i in range(i0, i1 - 1):
                a, b = segs[i], segs[i + 1]
                dif = REGIONS[a.region].differential
                for c, comp in enumerate(dif):
                    add(
                        (ends[i][comp] - b.start[c]) / sc[comp],
                        ((dends[i][comp] - b.dstart[c]) / sc[comp]) if jac else None,
                    )

        if L.has_bed:
            nb = L.m_bed
            joins(0, nb)
            # bed surface: nu = nu_c  <=> lw = lw_i;  s, u, z, I continuous
            e, de = ends[nb - 1], (dends[nb - 1] if jac else None)
            eye3 = np.eye(n)[3]
            add(e[4] - X[3], (de[4] - eye3) if jac else None)
            cstart = segs[nb]
            for c, comp in zip((1, 2, 3, 4), (1, 2, 3, 5), strict=True):
                add(
                    (e[comp] - cstart.start[c]) / sc[comp],
                    ((de[comp] - cstart.dstart[c]) / sc[comp]) if jac else None,
                )
            joins(nb, len(segs))
        else:
            joins(0, len(segs))
        # wall
        e = ends[-1]
        slip, energy = wall_residuals(e, p)
        if jac:
            WJ = wall_jacobian(e, p) @ dends[-1]
        add(slip, WJ[0] if jac else None)
        add(energy, WJ[1] if jac else None)
        # the parametrising condition
        eye = np.eye(n)
        if L.has_bed:
            lnP, dlnP_dlwi, _ = interface_pressures(X[3], p)
            dlnP = dlnP_dlwi * eye[3]
        else:
            lnP, dlnP = float(X[2]), eye[2]
        dQ = dends[-1][5] if jac else None
        if L.given == "Q":
            add(e[5] / L.target - 1.0, (dQ / L.target) if jac else None)
        elif L.given == "p":
            add(lnP - math.log(L.target), dlnP)
        elif L.given == "x0":  # the centreline volume fraction: x0 = ln(nu_c - nu(0)) = target
            add(X[0] - L.target, eye[0])
        else:  # onset: nu(0) = nu_c - eps_i
            add(X[0] - math.log(p.eps_i), eye[0])
        Fa = np.asarray(F)
        Ja = np.vstack(Jrows) if jac else None
        return Evaluation(Fa, Ja, results, Q=float(e[5]), dQ=dQ, lnP=lnP, dlnP=dlnP)


# --- initial guesses by single shooting ---------------------------------------------------------


@dataclass
class SingleShot:
    has_bed: bool
    P: float
    energy: float | None
    reason: str
    segments: list[SegmentResult] = field(default_factory=list)
    u0: float = 0.0
    Q: float = float("nan")
    h2: float = 0.0
    lw_i: float = float("nan")


def shoot_collisional(x0: float, P: float, R: float, params: Params, tol: Tolerances) -> SingleShot:
    """Integrate a fully collisional flow from the centreline for nu(0) = nu_c - exp(x0) and pressure P."""
    lnP = math.log(P)
    Y0 = consistent_start(COLLISIONAL, np.array([x0, 0.0, 0.0, 0.0, 0.0]), lnP, params)
    r = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, params, rtol=tol.rtol, atol=tol.atol)
    return _finish_single(False, P, [r], params)


def shoot_bed(lw0: float, lw_i: float, R: float, params: Params, tol: Tolerances) -> SingleShot:
    """Integrate a bed from the centreline (w(0) = exp(lw0)) to its surface, then the collisional flow."""
    lnP, _, P_bed = interface_pressures(lw_i, params)
    Y0 = consistent_start(BED, np.array([0.0, 0.0, 0.0, lw0, 0.0]), P_bed, params)
    rb = integrate_segment(BED, Y0, 0.0, R, P_bed, params, rtol=tol.rtol, atol=tol.atol)
    if not rb.success:
        return SingleShot(True, math.exp(lnP), None, f"bed: {rb.reason}", [rb], lw_i=lw_i)
    if not rb.stopped_by_event:
        return SingleShot(True, math.exp(lnP), None, "bed_reaches_wall", [rb], lw_i=lw_i)
    h2 = float(rb.y[-1])
    eb = rb.end
    start = np.array([math.log(params.eps_i), eb[1], eb[2], eb[3], eb[5]])
    Yc = consistent_start(COLLISIONAL, start, lnP, params)
    rc = integrate_segment(COLLISIONAL, Yc, h2, R, lnP, params, rtol=tol.rtol, atol=tol.atol)
    out = _finish_single(True, math.exp(lnP), [rb, rc], params)
    out.h2 = h2
    out.lw_i = lw_i
    return out


def _finish_single(has_bed: bool, P: float, segs: list[SegmentResult], params: Params) -> SingleShot:
    r = segs[-1]
    if not r.success or r.stopped_by_event:
        return SingleShot(has_bed, P, None, f"{r.region}: {r.reason}", segs)
    e = r.end.copy()
    ub = slip_velocity(e, params)
    shift = ub - e[2]
    e[2] = ub
    _, energy = wall_residuals(e, params)
    # shift u by a constant: u -> u + shift, I -> I + shift * int(nu) = I - shift * s
    Q = float(r.end[5] - shift * r.end[1])
    for sgm in segs:
        sgm.Y[:, 2] += shift
        sgm.Y[:, 5] -= shift * sgm.Y[:, 1]
    return SingleShot(has_bed, P, float(energy), "ok", segs, u0=shift, Q=Q)


def _bracket_root(fun, grid: np.ndarray, edge_steps: int = 10) -> tuple[float, float] | None:
    """First sign change of fun over grid among points where it is defined (None = undefined).

    Where fun turns undefined after a defined point, the edge is bisected: roots often sit just
    before the integration starts to fail (e.g. the flow hitting nu_c).
    """
    prev = None
    for g in grid:
        v = fun(g)
        if v is None and prev is not None:
            a, b = prev[0], g
            for _ in range(edge_steps):
                mid = 0.5 * (a + b)
                vm = fun(mid)
                if vm is None:
                    b = mid
                    continue
                if np.sign(vm) != np.sign(prev[1]):
                    return prev[0], mid
                prev = (mid, vm)
                a = mid
            continue
        if v is None:
            continue
        if prev is not None and np.sign(v) != np.sign(prev[1]):
            return prev[0], g
        prev = (g, v)
    return None


def _local_bracket(fun, center: float, lo: float, hi: float, step: float) -> tuple[float, float] | None:
    """Expand around center (within [lo, hi]) until fun changes sign; None where nothing is found."""
    pts = [min(max(center, lo), hi)]
    d = step
    while d < (hi - lo) * 2:
        cand = sorted({max(lo, center - d), min(hi, center + d), *pts})
        br = _bracket_root(fun, np.array(cand))
        if br is not None:
            return br
        pts = cand
        d *= 2.5
    return None


GUESS_TOL = Tolerances(rtol=1e-7, atol=1e-10)  # single shooting only seeds the multiple shooting


def single_shoot_given_p(
    P: float, R: float, params: Params, tol: Tolerances = GUESS_TOL, hint: tuple[bool, float] | None = None
) -> SingleShot:
    """The single-shooting solution at wall pressure P: fully collisional if possible, else with a bed.

    hint = (has_bed, x0 or lw0 of a nearby solution) narrows the search.
    """
    cache: dict = {}

    def coll(x0):
        key = ("c", x0)
        if key not in cache:
            cache[key] = shoot_collisional(x0, P, R, params, tol)
        return cache[key].energy

    lw_i = math.log(interface_w(P, params))

    def bed(lw0):
        key = ("b", lw0)
        if key not in cache:
            cache[key] = shoot_bed(lw0, lw_i, R, params, tol)
        return cache[key].energy

    x_lo, x_hi = math.log(params.eps_i), math.log(params.nu_c - 1e-3)
    lw_lo, lw_hi = lw_i - 40.0, lw_i - 1e-9

    # the 1-d roots only seed multiple shooting, which polishes them: a loose tolerance is enough
    def polish_coll(a, b):
        x0 = _brentq(lambda x: _nan(coll(x)), a, b)
        return shoot_collisional(x0, P, R, params, tol)

    def polish_bed(a, b):
        lw0 = _brentq(lambda v: _nan(bed(v)), min(a, b), max(a, b))
        return shoot_bed(lw0, lw_i, R, params, tol)

    if hint is not None:
        has_bed, v = hint
        if not has_bed:
            br = _local_bracket(coll, v, x_lo, x_hi, 0.05)
            if br is not None:
                return polish_coll(*br)
        else:
            br = _local_bracket(bed, v, lw_lo, lw_hi, 0.1)
            if br is not None:
                return polish_bed(*br)
    grid = np.concatenate([np.linspace(x_hi, math.log(0.02), 12)[::-1], np.linspace(x_hi, x_lo, 14)[1:]])
    grid = np.sort(grid)[::-1]  # from dilute (large x) to dense (small x)
    br = _bracket_root(coll, grid)
    if br is not None:
        return polish_coll(*br)
    grid = lw_i - np.concatenate([np.geomspace(1e-6, 1.0, 8), np.linspace(1.5, 40.0, 40)])
    br = _bracket_root(bed, grid)
    if br is None:
        ratio = interface_singular_ratio(lw_i, params)
        if ratio <= SINGULAR_RATIO_MIN:
            raise SolveError(
                f"at wall pressure p = {P:.6g} the collisional side of the bed surface (nu = nu_c - eps_i, "
                f"eps_i = {params.eps_i:g}) lies on or past the singular line of (3.11): relative denominator "
                f"{ratio:.3g}; use a larger eps_i",
                reason="singular_line",
            )
        raise SolveError(f"no steady solution found at wall pressure p = {P:.6g} for R = {R:g}", reason="no_solution")
    return polish_bed(*br)


def interface_singular_ratio(lw_i: float, params: Params) -> float:
    """The relative denominator of (3.11) on the collisional side of the bed surface (0: singular)."""
    lnP, _, _ = interface_pressures(lw_i, params)
    args = (math.log(params.eps_i), 0.0, 0.0, 0.0, lw_i, 0.0, lnP, *params.kernel_args)
    ex = dict(zip(_coll_kernels.EXTRAS, _coll_kernels.extras(*args), strict=True))
    return float(ex["singular_ratio"])


def _brentq(f, a: float, b: float, xtol: float = 1e-9) -> float:
    """brentq whose failures (an integration failing inside the bracket: NaN) are a SolveError."""
    try:
        return optimize.brentq(f, a, b, xtol=xtol, rtol=xtol)
    except ValueError as exc:
        raise SolveError(f"single shooting failed inside its bracket ({exc})", reason="no_convergence") from exc


def _nan(v):
    return np.nan if v is None else v


def hint_of(s: SingleShot) -> tuple[bool, float]:
    """The 1-d shooting unknown of a single shot, to seed a neighbouring pressure."""
    return (s.has_bed, float(s.segments[0].Y[0, 4] if s.has_bed else s.segments[0].Y[0, 0]))


# --- multiple shooting --------------------------------------------------------------------------


def state_scales(s: SingleShot) -> np.ndarray:
    """Scales of the six state components for the continuity residuals, from a guess profile."""
    Y = np.vstack([sg.Y for sg in s.segments])
    sc = np.maximum(1.0, np.max(np.abs(Y), axis=0))
    sc[0] = 1.0  # x or nu: order one
    sc[4] = 1.0  # lw: a logarithm
    return sc


def initial_unknowns(layout: Layout, s: SingleShot, params: Params, tol: Tolerances) -> np.ndarray:
    """X from a single-shooting profile: head unknowns from it, joins filled by sequential integration."""
    X = np.zeros(layout.n_unknowns)
    first = s.segments[0]
    if layout.has_bed:
        X[0], X[1], X[2], X[3] = first.Y[0, 4], first.Y[0, 2], s.h2, s.lw_i
    else:
        X[0], X[1], X[2] = first.Y[0, 0], first.Y[0, 2], math.log(s.P)
    sh = Shooter(layout, params, tol, np.ones(6))
    # fill joins one segment at a time: each start = the previous segment's end
    n_fill = 0
    while True:
        segs = sh._segments(X)
        idx = _join_slices(layout)
        if n_fill >= len(idx):
            break
        i_seg, sl, comps_from = idx[n_fill]
        sg = segs[i_seg]
        Y0 = consistent_start(sg.region, sg.start, sg.pressure, params)
        r = integrate_segment(sg.region, Y0, sg.y_a, sg.y_b, sg.pressure, params, rtol=tol.rtol, atol=tol.atol)
        if not r.success:
            raise SolveError(f"initial guess failed: {sg.region}: {r.reason}", reason="guess_failed")
        X[sl] = r.end[list(comps_from)]
        n_fill += 1
    return X


def _join_slices(layout: Layout) -> list[tuple[int, slice, tuple[int, ...]]]:
    """For each block of join unknowns: (segment whose end feeds it, slice of X, state components)."""
    out = []
    if not layout.has_bed:
        k = 3
        for j in range(layout.m_coll - 1):
            out.append((j, slice(k, k + 5), REGIONS[COLLISIONAL].differential))
            k += 5
        return out
    k = 4
    for j in range(layout.m_bed - 1):
        out.append((j, slice(k, k + 5), REGIONS[BED].differential))
        k += 5
    out.append((layout.m_bed - 1, slice(k, k + 4), (1, 2, 3, 5)))
    k += 4
    for j in range(layout.m_coll - 1):
        out.append((layout.m_bed + j, slice(k, k + 5), REGIONS[COLLISIONAL].differential))
        k += 5
    return out


@dataclass
class NewtonResult:
    X: np.ndarray
    residual: float
    iterations: int
    evaluations: int
    message: str
    success: bool
    shooter: Shooter


def newton(layout: Layout, X0: np.ndarray, params: Params, tol: Tolerances, scales: np.ndarray) -> NewtonResult:
    """Solve the shooting equations with scipy.optimize.root (MINPACK hybrj) and the exact Jacobian.

    The residual is evaluated without sensitivities (cheap); the Jacobian, from the variational
    equations, only when MINPACK asks for it.
    """
    sh = Shooter(layout, params, tol, scales)
    count = {"n": 0, "nj": 0, "best": math.inf, "bestX": X0.copy()}
    big = 1e3

    def fun(X):
        count["n"] += 1
        ev = sh.evaluate(X, jac=False)
        if ev.failure is not None:
            return np.full(sh.n, big)
        norm = float(np.max(np.abs(ev.F)))
        if norm < count["best"]:
            count["best"], count["bestX"] = norm, X.copy()
        return ev.F

    def jac(X):
        count["nj"] += 1
        ev = sh.evaluate(X, jac=True)
        if ev.failure is not None:
            return np.eye(sh.n)
        return ev.J

    sol = optimize.root(fun, X0, jac=jac, method="hybr", options={"xtol": 1e-14, "maxfev": 100})
    X, res = count["bestX"], count["best"]
    if res >= tol.root_tol:
        # plain Newton steps from the best point (hybr can stall on its Broyden-updated Jacobian)
        for _ in range(6):
            J = jac(X)
            try:
                X = X + np.linalg.solve(J, -fun(X))
            except np.linalg.LinAlgError:
                break
            if count["best"] < tol.root_tol:
                break
        X, res = count["bestX"], count["best"]
    ok = res < tol.root_tol
    msg = str(sol.message)
    return NewtonResult(X, res, count["nj"], count["n"], msg, ok, sh)


def newton_exact(
    layout: Layout,
    X0: np.ndarray,
    params: Params,
    tol: Tolerances,
    scales: np.ndarray,
    max_iter: int = 12,
) -> tuple[NewtonResult, Evaluation | None]:
    """Damped Newton with the exact Jacobian (used by continuation, where the predictor is close).

    Returns the result and the last Jacobian evaluation at the solution (for the next tangent).
    Falls back to `newton` (scipy.optimize.root) when the plain iteration does not converge.
    """
    sh = Shooter(layout, params, tol, scales)
    X = np.array(X0, dtype=float)
    ev = sh.evaluate(X, jac=True)
    n_jac = 1
    n_fun = 1
    if ev.failure is None:
        norm = float(np.max(np.abs(ev.F)))
        for _ in range(max_iter):
            if norm < tol.root_tol:
                return NewtonResult(X, norm, n_jac, n_fun, "converged (Newton)", True, sh), ev
            try:
                dX = np.linalg.solve(ev.J, -ev.F)
            except np.linalg.LinAlgError:
                break
            lam = 1.0
            accepted = False
            while lam > 1e-3:
                Xn = X + lam * dX
                evn = sh.evaluate(Xn, jac=True)
                n_jac += 1
                n_fun += 1
                if evn.failure is None:
                    nn = float(np.max(np.abs(evn.F)))
                    if nn < norm or nn < tol.root_tol:
                        X, ev, norm, accepted = Xn, evn, nn, True
                        break
                lam *= 0.5
            if not accepted:
                break
        if norm < tol.root_tol:
            return NewtonResult(X, norm, n_jac, n_fun, "converged (Newton)", True, sh), ev
    nr = newton(layout, X0, params, tol, scales)
    ev = nr.shooter.evaluate(nr.X, jac=True) if nr.success else None
    return nr, ev


def newton_chord(
    layout: Layout,
    X0: np.ndarray,
    J0: np.ndarray,
    params: Params,
    tol: Tolerances,
    scales: np.ndarray,
    max_iter: int = 10,
) -> tuple[NewtonResult, Evaluation | None]:
    """Chord iterations with a given Jacobian (a neighbour's), then the exact Jacobian at the solution.

    Each iteration costs one residual evaluation without sensitivities; continuation predictors are
    close enough for this to converge in a few steps. Falls back to `newton_exact`.
    """
    sh = Shooter(layout, params, tol, scales)
    X = np.array(X0, dtype=float)
    try:
        lu = _lu_factor(J0)
    except (np.linalg.LinAlgError, ValueError):
        return newton_exact(layout, X0, params, tol, scales)
    norm_prev = math.inf
    n_fun = 0
    for _ in range(max_iter):
        ev = sh.evaluate(X, jac=False)
        n_fun += 1
        if ev.failure is not None:
            break
        norm = float(np.max(np.abs(ev.F)))
        if norm < tol.root_tol:
            evj = sh.evaluate(X, jac=True)
            if evj.failure is None:
                return NewtonResult(X, norm, 1, n_fun + 1, "converged (chord)", True, sh), evj
            break
        if norm > 0.7 * norm_prev:  # too slow or diverging: use the exact Jacobian
            break
        norm_prev = norm
        X = X - _lu_solve(lu, ev.F)
    return newton_exact(layout, X0, params, tol, scales)


def _lu_factor(J: np.ndarray):
    from scipy.linalg import lu_factor

    if not np.all(np.isfinite(J)):
        raise ValueError("non-finite Jacobian")
    return lu_factor(J)


def _lu_solve(lu, b: np.ndarray) -> np.ndarray:
    from scipy.linalg import lu_solve

    return lu_solve(lu, b)
