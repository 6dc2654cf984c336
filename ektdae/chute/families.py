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
from dataclasses import dataclass

import numpy as np
import xarray as xr

from ..engine.tolerances import Tolerances
from ..errors import SolveError
from ..model.inputs import check_R, check_segments
from ..model.interface import onset_x0
from ..model.params import Params
from ..progress import bar, logger
from ..results.dataset import (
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
from .check import check
from .continuation import Tracer, fold_past_onset, onset_by_bisection
from .point import FamilyPoint
from .solution import build_record
from .walk import STEEP

_log = logger(__name__)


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

        tr = Tracer(float(R), params, tol, segments, log)
        points, fold, onset, stop_reason = _follow(tr, params, p_start, Q_end_fraction, step, max_points, pb)
    return _trace_dataset(tr, points, fold, onset, stop_reason, time.perf_counter() - t0)


#: The first point of a trace: a dilute flow at p = P_START x R (unless p_start is given).
P_START = 0.1
#: The first step is this fraction of the largest (step): the predictor has no previous point yet.
FIRST_STEP = 0.5
#: Near the bed onset on the dense side of the fold, while ln(nu_c - nu(0)) is more than ONSET_MARGIN above
#: ln eps_i, the trace steps in it by ONSET_STEP (it changes fastest there; p hardly moves) instead of in p.
ONSET_MARGIN = 0.3
ONSET_STEP = 0.5
#: Tries to locate the onset before the trace gives up on it.
MAX_ONSET_FAILURES = 12
#: The branch with a bed starts from cold solves at p_onset (1 + each offset) in turn, the first with a bed
#: (just past the onset the bed is thinner than the integration can resolve).
BED_START_OFFSETS = (1e-3, 1e-2, 3e-2, 1e-1)
#: After this many failed steps in a row a step is a cold solve (slower, robust).
COLD_AFTER_FAILURES = 2
#: A bed wider than this fraction of R ends the trace: the chute is full of bed.
BED_FILLS_CHUTE = 0.98
#: The trace stops where halving the step leaves less than MIN_STEP or after MAX_STEP_FAILURES in a row.
MIN_STEP = 1e-4
MAX_STEP_FAILURES = 8
#: The next step from the effort of the last corrector (its residual evaluations): up to 5 -> x1.5, 8 ->
#: x1.2, 11 -> x1.0, more -> x SHRINK; never above `step`. A predictor-corrector along the family takes 3-5
#: evaluations at a comfortable step (docs/numerics.md).
STEP_GROWTH = ((5, 1.5), (8, 1.2), (11, 1.0))
SHRINK = 0.5


def _next_step(h: float, effort: int, step: float) -> float:
    for most, factor in STEP_GROWTH:
        if effort <= most:
            return min(step, h * factor)
    return min(step, h * SHRINK)


@dataclass
class _Family:
    """What the continuation loop has found so far: the points in family order, the fold and onset, the
    next step, the failures in a row, and why it stopped."""

    points: list[FamilyPoint]
    h: float
    fold: FamilyPoint | None = None
    onset: FamilyPoint | None = None
    failures: int = 0
    stop_reason: str = "max_points"


#: what a step of the loop says: go on with the next point, or stop
_NEXT, _STOP = "next", "stop"


def _follow(tr: Tracer, params: Params, p_start, Q_end_fraction: float, step: float, max_points: int, pb):
    """The continuation loop of `trace`: points in family order, the fold, the onset, why it stopped."""
    fam = _Family([tr.cold(p_start or P_START * tr.R)], step * FIRST_STEP)
    while len(fam.points) < max_points:
        cur = fam.points[-1]
        use_Q = fam.fold is not None and abs(cur.dlnQ_dlnp) > STEEP
        if not cur.has_bed and fam.onset is None:
            said = _towards_onset(tr, params, fam, cur, use_Q)
            if said == _STOP:
                break
            if said == _NEXT:
                continue
        nxt = _step(tr, fam, cur, use_Q)
        if nxt is None or (nxt.has_bed and nxt.h2 > BED_FILLS_CHUTE * tr.R):
            tr.log(f"  step of {fam.h:.3g} failed from p = {math.exp(cur.lnP):.6g} ({'ln Q' if use_Q else 'ln p'})")
            fam.failures += 1
            fam.h /= 2
            if fam.h < MIN_STEP or fam.failures > MAX_STEP_FAILURES:
                fam.stop_reason = "step failure" if nxt is None else "bed fills the chute"
                break
            continue
        if not nxt.has_bed and nxt.x0 < onset_x0(nxt.lnP, params):
            tr.log(f"  stepped past the bed onset from p = {math.exp(cur.lnP):.6g}; halving the step")
            fam.h /= 2  # stepped past the bed onset: retry smaller, the onset check above catches it
            continue
        _accept(tr, fam, cur, nxt, step, pb)
        if fam.fold is not None and nxt.Q < Q_end_fraction * fam.fold.Q:
            fam.stop_reason = "dense end (Q below the end fraction of Q_max)"
            break
    return fam.points, fam.fold, fam.onset, fam.stop_reason


def _padded(v: np.ndarray, width: int) -> np.ndarray:
    out = np.full(width, np.nan)
    out[: len(v)] = v
    return out


def _towards_onset(tr: Tracer, params: Params, fam: _Family, cur: FamilyPoint, use_Q: bool) -> str | None:
    """Before a step from a fully collisional point: locate the bed onset where the step would cross it
    (or steps fail on the dense side of the fold, where the centreline approaching nu_c makes the no-bed
    corrector stiff), then start the branch with a bed. _NEXT or _STOP where it decided the iteration,
    None for an ordinary step."""
    ix0 = cur.problem.unknowns.index("x0")
    dlnP = -fam.h / cur.dlnQ_dlnp if use_Q else fam.h  # the step in ln p either way
    x_pred = cur.x0 + dlnP * cur.tangent[ix0]
    near = fam.fold is not None and fam.failures >= 1 and cur.tangent[ix0] < 0
    x_onset = onset_x0(cur.lnP, params)  # ln eps_i, or the limit's (eps_i = 0), which moves little with p
    if not (x_pred < x_onset or near):
        return None
    fam.onset = tr.onset(cur)
    if fam.onset is not None and fam.onset.lnP < cur.lnP:
        fam.onset = None  # not ahead on the family
    crossing = x_pred < x_onset and cur.tangent[ix0] * dlnP < 0
    if fam.onset is None and (near or crossing) and cur.x0 > x_onset + ONSET_MARGIN:
        # approach the onset in the centreline volume fraction, which changes fastest here (the onset of the
        # limit, eps_i = 0, lies ~3 units of ln(nu_c - nu(0)) beyond eps_i = 1e-5's, too far for one prediction)
        x_t = max(x_onset, cur.x0 - ONSET_STEP)
        stepped = tr.at_x0(cur, x_t)
        if stepped is not None and stepped.lnP > cur.lnP:
            tr.previous[id(stepped)] = cur
            fam.points.append(stepped)
            tr.log(
                f"  point {len(fam.points)}: p = {math.exp(stepped.lnP):.6g}, Q = {stepped.Q:.6g} "
                f"(stepped in ln(nu_c - nu(0)) to {x_t:.3f})"
            )
            fam.failures = 0
            return _NEXT
    if fam.onset is None:
        # fall through to an ordinary step (after repeated failures, a cold solve)
        fam.failures += 1
        if fam.failures > MAX_ONSET_FAILURES:
            fam.stop_reason = "bed onset not located"
            return _STOP
        return None
    _add_onset(tr, fam, cur, fam.onset, f"  bed onset at p = {math.exp(fam.onset.lnP):.8g}, Q = {fam.onset.Q:.8g}")
    return _start_bed_branch(tr, fam)


def _add_onset(tr: Tracer, fam: _Family, cur: FamilyPoint, onset: FamilyPoint, message: str) -> None:
    """Record the onset found from cur, and the fold first where it lies between them."""
    tr.log(message)
    if fam.fold is None and cur.dlnQ_dlnp > 0 >= onset.dlnQ_dlnp:
        fam.fold = tr.fold(cur, onset) or onset
        if fam.fold is not onset:
            fam.points.append(fam.fold)  # the fold lies between cur and the onset
    fam.points.append(onset)


def _start_bed_branch(tr: Tracer, fam: _Family) -> str:
    """The first point with a bed of finite width just beyond the onset (and a fold just past it)."""
    onset = fam.onset
    started = None
    for frac in BED_START_OFFSETS:
        try:
            started = tr.cold(math.exp(onset.lnP) * (1.0 + frac))
        except SolveError:
            continue
        if started.has_bed:
            break
    if started is None or not started.has_bed:
        fam.stop_reason = "could not start the branch with a bed"
        return _STOP
    if fam.fold is None and onset.dlnQ_dlnp > 0 > started.dlnQ_dlnp:
        # the fold lies just past the onset, on the branch with a bed
        fam.fold = fold_past_onset(tr, onset, started)
        if fam.fold is not None:
            tr.log(f"  fold (with a bed): Q_max = {fam.fold.Q:.8g} at p = {math.exp(fam.fold.lnP):.8g}")
            if fam.fold is not onset:
                fam.points.append(fam.fold)  # between the onset and the first point with a bed
    fam.points.append(started)
    fam.failures = 0
    return _NEXT


def _step(tr: Tracer, fam: _Family, cur: FamilyPoint, use_Q: bool) -> FamilyPoint | None:
    """The next point of the family from cur by continuation (a cold solve after repeated failures)."""
    h = fam.h
    if use_Q:
        nxt = tr.at_Q(cur, math.log(cur.Q) - h)
        if nxt is None:  # the same step parametrised by p
            nxt = tr.at_p(cur, cur.lnP - h / cur.dlnQ_dlnp)
    else:
        nxt = tr.at_p(cur, cur.lnP + h)
    if nxt is None and fam.failures >= COLD_AFTER_FAILURES:
        # continuation keeps failing: a cold solve at the pressure of the step (slower, robust)
        lnP_t = cur.lnP + (-h / cur.dlnQ_dlnp if use_Q else h)
        try:
            nxt = tr.cold(math.exp(lnP_t))
        except SolveError:
            nxt = None
        if nxt is not None and nxt.has_bed and not cur.has_bed and fam.onset is None:
            fam.onset = onset_by_bisection(tr, cur, nxt)
            if fam.onset is not None:
                o = fam.onset
                _add_onset(tr, fam, cur, o, f"  bed onset (bisection) at p = {math.exp(o.lnP):.8g}, Q = {o.Q:.8g}")
    return nxt


def _accept(tr: Tracer, fam: _Family, cur: FamilyPoint, nxt: FamilyPoint, step: float, pb) -> None:
    """Add a converged step to the family (the fold first where the slope changed sign) and size the next."""
    fam.failures = 0
    tr.previous[id(nxt)] = cur
    if fam.fold is None and cur.dlnQ_dlnp > 0 and nxt.dlnQ_dlnp <= 0 and cur.has_bed == nxt.has_bed:
        fam.fold = tr.fold(cur, nxt)
        if fam.fold is not None:
            tr.log(f"  fold: Q_max = {fam.fold.Q:.8g} at p = {math.exp(fam.fold.lnP):.8g}")
            fam.points.append(fam.fold)  # between cur and nxt along the family
    fam.points.append(nxt)
    effort = nxt.nr.residual_evaluations  # residual evaluations of the corrector
    fam.h = _next_step(fam.h, effort, step)
    tr.log(
        f"  point {len(fam.points)}: p = {math.exp(nxt.lnP):.6g}, Q = {nxt.Q:.6g}, bed = {nxt.has_bed}, "
        f"corrector evaluations {effort}, next step {fam.h:.3g}"
    )
    pb.update(len(fam.points) - pb.n)
    pb.set_postfix_str(f"p={math.exp(nxt.lnP):.4g} Q={nxt.Q:.4g}")


def _trace_dataset(tr: Tracer, points: list[FamilyPoint], fold, onset, stop_reason: str, wall: float) -> xr.Dataset:
    # continuation order: along the family from the dilute end (neither p nor Q need be monotone)
    allpts = list({id(p): p for p in points}.values())
    p_fold = math.exp(fold.lnP) if fold is not None else math.nan
    r = common_r()
    rows = []
    profiles: dict[str, list] = {k: [] for k in PROFILES}
    regions = []
    for pt in allpts:
        rec = build_record(pt.nr, tr.params, tr.tol, "n/a (trace point)", 0.0, dlnQ_dlnp=pt.dlnQ_dlnp)
        check(rec, reintegrate=False)  # every point is verified like a solve (build_record re-integrated it)
        rows.append({k: float(rec[k]) for k in SCALARS})
        on_r = profiles_on_r(rec, r)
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
    data["dlnQ_dlnp"] = ("point", np.array([pt.dlnQ_dlnp for pt in allpts]))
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
