"""`ektdae.trace`: the whole family of steady solutions of one chute, with its fold and bed onset.

The wall pressure parametrises the family (docs/numerics.md): Q(p) rises from the dilute end to
its maximum Q_max (the fold where the dilute and dense branches meet) and falls on the dense branch,
where a bed appears at the onset pressure. The tracer steps in ln p where Q(p) is well behaved and in
ln Q where Q(p) turns steep (the dense branch of the mu = 0.5 material), predicts each point along the
tangent dX/dlnp from the shooting Jacobian, corrects it by Newton, and adapts the step to the effort.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import xarray as xr
from scipy import optimize

from .check import check
from .dataset import (
    KIND_TRACE,
    PROFILES,
    SCALARS,
    VARIABLES,
    annotate,
    base_attrs,
    clean_attrs,
    common_r,
    param_attrs,
    profiles_on_r,
)
from .errors import SolveError
from .guess import initial_unknowns, profile_scales, single_shoot_given_p, state_scales
from .inputs import check_R, check_segments
from .newton import NewtonResult, newton_chord, newton_exact
from .params import Params
from .progress import bar, logger
from .shooting import Condition, Evaluation, ShootingProblem, pressure_tangent, problem
from .solution import N_OUT, build_dataset
from .tolerances import GUESS_TOL, Tolerances

_log = logger(__name__)


@dataclass
class Point:
    """One converged member of the family with the tangent dX/dlnP there."""

    problem: ShootingProblem
    X: np.ndarray
    scales: np.ndarray  # the residual scales it was solved with (its Jacobian's rows are scaled by them)
    nr: NewtonResult
    ev: Evaluation
    lnP: float
    Q: float
    tangent: np.ndarray  # dX/dlnP
    dlnQ_dlnP: float

    @property
    def has_bed(self) -> bool:
        return self.problem.has_bed

    @cached_property
    def own_scales(self) -> np.ndarray:
        """Residual scales from this point's own states, for the next points of the family.

        A family's states change by orders of magnitude (z = q/T from ~1 in dilute flow to ~300 in
        dense flow at R = 20): with the scales of a dilute start, a dense point's continuity residual in
        z was absolute, its integration noise ~3e-9 against root_tol 5e-9, and the corrector stalled.
        """
        return profile_scales(self.ev.segments)

    def jacobian_in(self, scales: np.ndarray) -> np.ndarray:
        """This point's shooting Jacobian with its residual rows divided by other scales."""
        lay = self.problem.unknowns
        return self.ev.J * (lay.residual_divisors(self.scales) / lay.residual_divisors(scales))[:, None]

    @property
    def x0(self) -> float:
        """ln(nu_c - nu(0)) of a fully collisional point."""
        return float(self.X[self.problem.unknowns.index("x0")])

    @property
    def h2(self) -> float:
        return float(self.X[self.problem.unknowns.index("h2")]) if self.has_bed else 0.0


class _Tracer:
    def __init__(self, R: float, params: Params, tol: Tolerances, segments, log: Callable[[str], None]):
        self.R, self.params, self.tol = R, params, tol
        self.m_bed, self.m_coll = segments
        self.log = log
        self.corrections = 0
        self.previous: dict[int, Point] = {}  # id(point) -> the point before it on the family

    def problem(self, has_bed: bool, kind: str, value: float = math.nan) -> ShootingProblem:
        return problem(self.R, has_bed, Condition(kind, value), (self.m_bed, self.m_coll))

    def point(
        self,
        prob: ShootingProblem,
        X0: np.ndarray,
        scales: np.ndarray,
        base: Point | None = None,
        lnP: float | None = None,
    ) -> Point | None:
        """Correct the prediction X0 (at wall pressure ~exp(lnP)) onto the family: quasi-Newton from base."""
        if base is not None and base.has_bed == prob.has_bed:
            # chord iterations on the neighbour's Jacobian, its last row made this problem's condition
            J0, dlnP, dQ = self._jacobian_at(base, lnP, scales)
            kind = prob.condition.kind
            if kind == "p":
                J0[-1] = dlnP
            elif kind == "Q":
                J0[-1] = dQ / prob.condition.value
            else:
                J0[-1] = np.eye(len(J0))[prob.unknowns.index("x0")]
            nr, ev = newton_chord(prob, X0, J0, self.params, self.tol, scales, n_out=N_OUT)
        else:
            nr, ev = newton_exact(prob, X0, self.params, self.tol, scales)
        self.corrections += 1
        if not nr.success or ev is None or ev.failure is not None:
            return None
        t, d = pressure_tangent(ev)
        return Point(prob, nr.X, scales, nr, ev, ev.lnP, ev.Q, t, d)

    def _jacobian_at(
        self, base: Point, lnP: float | None, scales: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The shooting Jacobian (rows scaled by scales; and d lnP/dX, dQ/dX) at lnP, extrapolated from
        base and the point before it.

        Linear extrapolation along the family: the chord then starts from a Jacobian with an error
        O(step^2) instead of O(step), and its iterations contract ~10x faster than on base's own.
        """
        J, dlnP, dQ = base.jacobian_in(scales), base.ev.dlnP.copy(), base.ev.dQ.copy()
        prev = self.previous.get(id(base))
        if (
            lnP is None
            or prev is None
            or prev.has_bed != base.has_bed
            or prev.ev.J.shape != J.shape
            or abs(base.lnP - prev.lnP) < 1e-12
        ):
            return J, dlnP, dQ
        c = (lnP - base.lnP) / (base.lnP - prev.lnP)
        J_prev = prev.jacobian_in(scales)
        return J + c * (J - J_prev), dlnP + c * (dlnP - prev.ev.dlnP), dQ + c * (dQ - prev.ev.dQ)

    def cold(self, P: float, hint=None) -> Point:
        shot = single_shoot_given_p(P, self.R, self.params, GUESS_TOL, hint=hint)
        prob = self.problem(shot.has_bed, "p", P)
        X0 = initial_unknowns(prob, shot, self.params, self.tol)
        pt = self.point(prob, X0, state_scales(shot))
        if pt is None:
            raise SolveError(f"trace: no converged solution at p = {P:.6g} for R = {self.R:g}", reason="no_convergence")
        return pt

    def at_p(self, base: Point, lnP: float) -> Point | None:
        X0 = self._predict(base, lnP)
        return self.point(self.problem(base.has_bed, "p", math.exp(lnP)), X0, base.own_scales, base, lnP)

    def at_Q(self, base: Point, lnQ: float) -> Point | None:
        dlnP = (lnQ - math.log(base.Q)) / base.dlnQ_dlnP
        X0 = self._predict(base, base.lnP + dlnP)
        return self.point(self.problem(base.has_bed, "Q", math.exp(lnQ)), X0, base.own_scales, base, base.lnP + dlnP)

    def _predict(self, base: Point, lnP: float) -> np.ndarray:
        """Third-order predictor: the cubic through base and the point before it with their tangents.

        (Hermite extrapolation in ln p; the tangent alone where there is no previous point of the same
        kind.) Its error, ~1e-6 of the scaled residual at steps of 0.05, leaves the corrector two
        quasi-Newton steps (docs/performance.md).
        """
        d = lnP - base.lnP
        prev = self.previous.get(id(base))
        if prev is None or prev.has_bed != base.has_bed or prev.X.shape != base.X.shape:
            return base.X + d * base.tangent
        h = base.lnP - prev.lnP
        if abs(h) < 1e-12:
            return base.X + d * base.tangent
        t = 1.0 + d / h  # position on the interval [prev, base] = [0, 1]
        h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
        h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
        return h00 * prev.X + h10 * h * prev.tangent + h01 * base.X + h11 * h * base.tangent

    def at_x0(self, base: Point, x0: float) -> Point | None:
        """A fully collisional point with the centreline at x0 = ln(nu_c - nu(0)) (p free)."""
        i = base.problem.unknowns.index("x0")
        dlnP = (x0 - base.x0) / base.tangent[i] if base.tangent[i] != 0 else 0.0
        X0 = self._predict(base, base.lnP + dlnP)
        return self.point(self.problem(False, "x0", x0), X0, base.own_scales, base, base.lnP + dlnP)

    def onset(self, base: Point) -> Point | None:
        """The bed onset from a fully collisional point: nu(0) = nu_c - eps_i with p free."""
        target = math.log(self.params.eps_i)
        i = base.problem.unknowns.index("x0")
        dlnP = (target - base.x0) / base.tangent[i] if base.tangent[i] != 0 else 0.0
        X0 = base.X + dlnP * base.tangent
        return self.point(self.problem(False, "onset"), X0, base.own_scales, base)

    def fold(self, a: Point, b: Point) -> Point | None:
        """dQ/dlnP = 0 between two points where it changes sign (brentq on the exact derivative)."""
        cache: dict[float, Point] = {}

        def g(lnP: float) -> float:
            # predict from the nearest point found so far: the chord corrector then takes few steps
            near = sorted([a, b, *cache.values()], key=lambda q: abs(q.lnP - lnP))
            pt = self.at_p(near[0], lnP)
            if pt is None:
                pt = self.at_p(near[1], lnP)
            if pt is None:
                raise SolveError("fold refinement failed", reason="no_convergence")
            cache[lnP] = pt
            return pt.dlnQ_dlnP

        try:
            # p to 1e-9 relative: Q_max (flat there) is then exact to rounding, p_fold to well below 1e-6
            lnP = optimize.brentq(g, a.lnP, b.lnP, xtol=1e-9, rtol=1e-12)
        except (SolveError, ValueError):
            return None
        return cache.get(lnP) or self.at_p(a, lnP)


def _onset_by_bisection(tr: _Tracer, below: Point, above: Point, rtol: float = 1e-7) -> Point | None:
    """The bed onset between a fully collisional point and one with a bed, by bisection in ln p."""
    lo, hi = below, above
    while hi.lnP - lo.lnP > rtol:
        mid = 0.5 * (lo.lnP + hi.lnP)
        try:
            m = tr.cold(math.exp(mid))
        except SolveError:
            return None
        if m.has_bed:
            hi = m
        else:
            lo = m
    # the last fully collisional point: nu(0) within rounding of nu_c - eps_i; polish it exactly
    return tr.onset(lo) or lo


def _fold_past_onset(tr: _Tracer, onset: Point, started: Point) -> Point | None:
    """The fold between the bed onset and the first point with a bed: refined on the bed branch."""
    for frac in (1e-5, 1e-4):
        P = math.exp(onset.lnP) * (1.0 + frac)
        if P >= math.exp(started.lnP):
            break
        try:
            lo = tr.cold(P)
        except SolveError:
            continue
        if lo.has_bed and lo.dlnQ_dlnP > 0:
            tr.previous[id(started)] = lo
            return tr.fold(lo, started)
    return onset if abs(onset.dlnQ_dlnP) < 1e-6 else None


def trace(
    R: float,
    params: Params | None = None,
    *,
    p_start: float | None = None,
    Q_end_fraction: float = 0.1,
    step: float = 0.045,
    max_points: int = 400,
    segments: tuple[int, int] | None = None,
    tol: Tolerances | None = None,
    progress: bool = False,
) -> xr.Dataset:
    """Follow the family of steady solutions of a chute of half width R from its dilute end.

    The wall pressure parametrises the family; the trace steps in ln p (in ln Q where Q(p) turns steep),
    locates the fold (the maximum flow rate Q_max, where the dilute and dense branches meet) and the bed
    onset, and goes down the dense branch. The points are in the order of the family (``arclength``).

    Parameters
    ----------
    R : float
        Half width of the chute, in particle diameters.
    params : Params, optional
        Material and model (default ``Params()``).
    p_start : float, optional
        Wall pressure of the first point (default 0.1 R, a dilute flow).
    Q_end_fraction : float
        Stop on the dense branch when Q falls below this fraction of Q_max.
    step : float
        The largest step in ln p (or ln Q). The default gives ~100 points along the families of
        section 5 (0.12 gives ~45 in about half the time).
    max_points : int
        The largest number of points.
    segments, tol
        As for `solve`.
    progress : bool
        A progress bar on stderr when it is a terminal.

    Returns
    -------
    xarray.Dataset
        Along ``point``: every scalar of `solve`, ``branch`` (low, fold, high), ``has_bed``,
        ``dlnQ_dlnp``, ``arclength``, profiles on a common y/R grid; 0-d ``Q_max``, ``p_fold``,
        ``p_onset``, ``Q_onset``.

    Examples
    --------
    >>> import ektdae
    >>> tr = ektdae.trace(5.0, max_points=3)
    >>> tr.sizes["point"], bool((tr.arclength.diff("point") > 0).all())
    (3, True)
    """
    params = Params() if params is None else params
    R = check_R(R)
    tol = Tolerances() if tol is None else tol
    segments = check_segments(segments)
    if not isinstance(params, Params):
        raise ValueError(f"params must be an ektdae.Params, got {type(params).__name__}")
    if isinstance(step, bool) or not isinstance(step, int | float) or not 0.0 < step <= 1.0:
        raise ValueError(f"step = {step!r} must be a number in (0, 1]")
    if (
        isinstance(max_points, bool)
        or not isinstance(max_points, int | float)
        or not float(max_points).is_integer()  # 3.0 from a sweep's numeric grid is 3
        or max_points < 1
    ):
        raise ValueError(f"max_points = {max_points!r} must be an integer >= 1")
    max_points = int(max_points)
    if isinstance(Q_end_fraction, bool) or not isinstance(Q_end_fraction, int | float) or not 0 < Q_end_fraction < 1:
        raise ValueError(f"Q_end_fraction = {Q_end_fraction!r} must be a number in (0, 1)")
    t0 = time.perf_counter()

    with bar(total=max_points, desc=f"trace R={R:g}", unit="point", enabled=progress) as pb:

        def log(msg: str) -> None:
            _log.info("trace R=%g:%s", R, msg)

        tr = _Tracer(float(R), params, tol, segments, log)
        points, fold, onset, stop_reason = _follow(tr, params, p_start, Q_end_fraction, step, max_points, pb)
    return _trace_dataset(tr, points, fold, onset, stop_reason, time.perf_counter() - t0)


def _follow(tr: _Tracer, params: Params, p_start, Q_end_fraction: float, step: float, max_points: int, pb):
    """The continuation loop of `trace`: points in family order, the fold, the onset, why it stopped."""
    R, log = tr.R, tr.log
    p0 = p_start or 0.1 * R
    first = tr.cold(p0)
    points: list[Point] = [first]
    fold: Point | None = None
    onset: Point | None = None
    h = step / 2
    failures = 0
    stop_reason = "max_points"
    while len(points) < max_points:
        cur = points[-1]
        use_Q = fold is not None and abs(cur.dlnQ_dlnP) > 2.0
        nxt = None
        if not cur.has_bed and onset is None:
            ix0 = cur.problem.unknowns.index("x0")
            # would the step cross the bed onset (nu(0) -> nu_c - eps_i)?
            dlnP = -h / cur.dlnQ_dlnP if use_Q else h  # the step in ln p either way
            x_pred = cur.x0 + dlnP * cur.tangent[ix0]
            # try the onset when the step would cross it, or when steps fail on the dense side of the
            # fold (the centreline approaching nu_c makes the no-bed corrector stiff)
            near = fold is not None and failures >= 1 and cur.tangent[ix0] < 0
            if x_pred < math.log(params.eps_i) or near:
                onset = tr.onset(cur)
                if onset is not None and onset.lnP < cur.lnP:
                    onset = None  # not ahead on the family
                if onset is None and near and cur.x0 > math.log(params.eps_i) + 0.3:
                    # approach the onset in the centreline volume fraction, which changes fastest here
                    x_t = max(math.log(params.eps_i), cur.x0 - 0.5)
                    stepped = tr.at_x0(cur, x_t)
                    if stepped is not None and stepped.lnP > cur.lnP:
                        tr.previous[id(stepped)] = cur
                        points.append(stepped)
                        log(
                            f"  point {len(points)}: p = {math.exp(stepped.lnP):.6g}, Q = {stepped.Q:.6g} "
                            f"(stepped in ln(nu_c - nu(0)) to {x_t:.3f})"
                        )
                        failures = 0
                        continue
                if onset is None:
                    # fall through to an ordinary step (after repeated failures, a cold solve)
                    failures += 1
                    if failures > 12:
                        stop_reason = "bed onset not located"
                        break
                else:
                    log(f"  bed onset at p = {math.exp(onset.lnP):.8g}, Q = {onset.Q:.8g}")
                    if fold is None and cur.dlnQ_dlnP > 0 >= onset.dlnQ_dlnP:
                        fold = tr.fold(cur, onset) or onset
                        if fold is not onset:
                            points.append(fold)  # the fold lies between cur and the onset
                    points.append(onset)
                    started = None
                    for frac in (1e-3, 1e-2, 3e-2, 1e-1):  # a bed of finite width just beyond the onset
                        try:
                            started = tr.cold(math.exp(onset.lnP) * (1.0 + frac))
                        except SolveError:
                            continue
                        if started.has_bed:
                            break
                    if started is None or not started.has_bed:
                        stop_reason = "could not start the branch with a bed"
                        break
                    if fold is None and onset.dlnQ_dlnP > 0 > started.dlnQ_dlnP:
                        # the fold lies just past the onset, on the branch with a bed
                        fold = _fold_past_onset(tr, onset, started)
                        if fold is not None:
                            log(f"  fold (with a bed): Q_max = {fold.Q:.8g} at p = {math.exp(fold.lnP):.8g}")
                            if fold is not onset:
                                points.append(fold)  # between the onset and the first point with a bed
                    points.append(started)
                    failures = 0
                    continue
        if use_Q:
            nxt = tr.at_Q(cur, math.log(cur.Q) - h)
            if nxt is None:  # the same step parametrised by p
                nxt = tr.at_p(cur, cur.lnP - h / cur.dlnQ_dlnP)
        else:
            nxt = tr.at_p(cur, cur.lnP + h)
        if nxt is None and failures >= 2:
            # continuation keeps failing: a cold solve at the pressure of the step (slower, robust)
            lnP_t = cur.lnP + (-h / cur.dlnQ_dlnP if use_Q else h)
            try:
                nxt = tr.cold(math.exp(lnP_t))
            except SolveError:
                nxt = None
            if nxt is not None and nxt.has_bed and not cur.has_bed and onset is None:
                onset = _onset_by_bisection(tr, cur, nxt)
                if onset is not None:
                    log(f"  bed onset (bisection) at p = {math.exp(onset.lnP):.8g}, Q = {onset.Q:.8g}")
                    if fold is None and cur.dlnQ_dlnP > 0 >= onset.dlnQ_dlnP:
                        fold = tr.fold(cur, onset) or onset
                        if fold is not onset:
                            points.append(fold)
                    points.append(onset)
        if nxt is None or (nxt.has_bed and nxt.h2 > 0.98 * R):
            log(f"  step of {h:.3g} failed from p = {math.exp(cur.lnP):.6g} ({'ln Q' if use_Q else 'ln p'})")
            failures += 1
            h /= 2
            if h < 1e-4 or failures > 8:
                stop_reason = "step failure" if nxt is None else "bed fills the chute"
                break
            continue
        if not nxt.has_bed and nxt.x0 < math.log(params.eps_i):
            log(f"  stepped past the bed onset from p = {math.exp(cur.lnP):.6g}; halving the step")
            h /= 2  # stepped past the bed onset: retry smaller, the onset check above catches it
            continue
        failures = 0
        tr.previous[id(nxt)] = cur
        if fold is None and cur.dlnQ_dlnP > 0 and nxt.dlnQ_dlnP <= 0 and cur.has_bed == nxt.has_bed:
            fold = tr.fold(cur, nxt)
            if fold is not None:
                log(f"  fold: Q_max = {fold.Q:.8g} at p = {math.exp(fold.lnP):.8g}")
                points.append(fold)  # between cur and nxt along the family
        points.append(nxt)
        effort = nxt.nr.residual_evaluations  # residual evaluations of the corrector
        h = min(step, h * (1.5 if effort <= 5 else 1.2 if effort <= 8 else 1.0 if effort <= 11 else 0.5))
        log(
            f"  point {len(points)}: p = {math.exp(nxt.lnP):.6g}, Q = {nxt.Q:.6g}, bed = {nxt.has_bed}, "
            f"corrector evaluations {effort}, next step {h:.3g}"
        )
        pb.update(len(points) - pb.n)
        pb.set_postfix_str(f"p={math.exp(nxt.lnP):.4g} Q={nxt.Q:.4g}")
        if fold is not None and nxt.Q < Q_end_fraction * fold.Q:
            stop_reason = "dense end (Q below the end fraction of Q_max)"
            break
    return points, fold, onset, stop_reason


def _padded(v: np.ndarray, width: int) -> np.ndarray:
    out = np.full(width, np.nan)
    out[: len(v)] = v
    return out


def _trace_dataset(tr: _Tracer, points: list[Point], fold, onset, stop_reason: str, wall: float) -> xr.Dataset:
    # continuation order: along the family from the dilute end (neither p nor Q need be monotone)
    allpts = list({id(p): p for p in points}.values())
    p_fold = math.exp(fold.lnP) if fold is not None else math.nan
    r = common_r()
    rows = []
    profiles: dict[str, list] = {k: [] for k in PROFILES}
    regions = []
    for pt in allpts:
        ds = build_dataset(pt.nr, tr.params, tr.tol, "n/a (trace point)", 0.0, slope=pt.dlnQ_dlnP)
        check(ds, reintegrate=False)  # every point is verified like a solve (build_dataset re-integrated it)
        rows.append({k: float(ds[k]) for k in SCALARS})
        on_r = profiles_on_r(ds, r)
        for k in profiles:
            profiles[k].append(on_r[k])
        regions.append(on_r["region"])
    data = {k: ("point", np.array([row[k] for row in rows])) for k in SCALARS}
    data["has_bed"] = ("point", np.array([int(pt.has_bed) for pt in allpts], dtype=np.int8))
    if fold is not None:
        i_fold = next(i for i, pt in enumerate(allpts) if pt is fold)
        branch = ["low" if i < i_fold else ("fold" if i == i_fold else "high") for i in range(len(allpts))]
    else:
        branch = ["unknown"] * len(allpts)
    data["branch"] = ("point", np.array(branch))
    lnp, lnq = np.log([row["p"] for row in rows]), np.log([row["Q"] for row in rows])
    data["arclength"] = ("point", np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(lnp), np.diff(lnq)))]))
    data["dlnQ_dlnp"] = ("point", np.array([pt.dlnQ_dlnP for pt in allpts]))
    data["is_fold"] = ("point", np.array([int(pt is fold) for pt in allpts], dtype=np.int8))
    data["is_onset"] = ("point", np.array([int(pt is onset) for pt in allpts], dtype=np.int8))
    for k, v in profiles.items():
        data[f"{k}_profile"] = (("point", "r"), np.vstack(v))
    data["region_profile"] = (("point", "r"), np.vstack(regions))
    # each point's shooting unknowns and tangent (NaN-padded: the layouts with and without a bed differ in
    # length) and residual scales: what ektdae.stability re-integrates each point from
    width = max(len(pt.X) for pt in allpts)
    data["shooting_unknowns"] = (("point", "unknown"), np.vstack([_padded(pt.X, width) for pt in allpts]))
    data["shooting_tangent"] = (("point", "unknown"), np.vstack([_padded(pt.tangent, width) for pt in allpts]))
    data["state_scales"] = (("point", "state"), np.vstack([np.asarray(pt.scales, float) for pt in allpts]))
    data["Q_max"] = ((), fold.Q if fold is not None else math.nan)
    data["p_fold"] = ((), p_fold)
    data["p_onset"] = ((), math.exp(onset.lnP) if onset is not None else math.nan)
    data["Q_onset"] = ((), onset.Q if onset is not None else math.nan)
    ds = xr.Dataset(data, coords={"point": np.arange(len(allpts)), "r": r})
    for k in profiles:
        u, ln = VARIABLES[k]
        ds[f"{k}_profile"].attrs.update(units=u, long_name=f"{ln} on the common y/R grid")
    ds["region_profile"].attrs.update(units="1", long_name="flow region on the common y/R grid")
    attrs = base_attrs(KIND_TRACE)
    attrs.update(param_attrs(tr.params))
    attrs.update(
        {
            "R": tr.R,
            "segments": list(map(int, (tr.m_bed, tr.m_coll))),
            "ida_rtol": tr.tol.rtol,
            "ida_atol": tr.tol.atol,
            "root_tol": tr.tol.root_tol,
            "stop_reason": stop_reason,
            "corrections": tr.corrections,
            "wall_time_s": wall,
        }
    )
    ds.attrs = clean_attrs(attrs)
    return annotate(ds)
