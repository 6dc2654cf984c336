"""Integrate one region of the chute with SUNDIALS IDA (scikit-sundae).

`integrate_segment` integrates a region (`regions`) from y_a to y_b with named terminal events,
optionally together with the variational equations that give d(end state)/d(start state, pressure) for
the shooting Jacobian. `integrate_segments` integrates several independent segments, by default the
segments of one region stacked into one IDA system. IDA calls the numba-compiled residual, Newton-matrix
and events functions of `compiled`; what SUNDIALS prints is kept on the result (`capture`).
"""

from __future__ import annotations

import enum
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sksundae.ida import IDA

from ..model.params import Params
from ..model.regions import (
    BED,
    COLLISIONAL,
    LW_MIN,
    NU_MIN,
    REGIONS,
    SINGULAR_RATIO_MIN,
    RegionSpec,
    bed_nu,
    bed_pressure_at_surface,
    collisional_w,
    collisional_w_from_x,
    consistent_start,
    derivative,
    region_kernels,
    start_with_sensitivities,
)
from ..model.state import N_STATE, State
from .capture import captured_stdout
from .compiled import (
    N_JAC,
    N_RES,
    CompiledRegion,
    compile_region,
    kernel_cache_dir,
    load_callbacks,
    userdata,
)
from .tolerances import Tolerances

# the names this module has always offered (its callers and tests import them from here)
__all__ = [
    "BED",
    "COLLISIONAL",
    "LW_MIN",
    "MAX_NUM_STEPS",
    "MAX_SENS_STEPS",
    "NU_MIN",
    "REGIONS",
    "SINGULAR_RATIO_MIN",
    "CompiledRegion",
    "IntegrationOptions",
    "RegionSpec",
    "SegmentResult",
    "Stop",
    "SegmentTask",
    "bed_nu",
    "bed_pressure_at_surface",
    "captured_stdout",
    "collisional_w",
    "collisional_w_from_x",
    "compile_region",
    "consistent_start",
    "derivative",
    "integrate_segment",
    "integrate_segments",
    "kernel_cache_dir",
    "load_callbacks",
    "region_kernels",
]


#: IDA steps allowed per output interval (SUNDIALS' default 500): stiff materials (k_n ~ 1e10) at the
#: default rtol 1e-11 need tens of thousands across one segment; the work is bounded by the segment itself.
MAX_NUM_STEPS = 100_000
#: ... and with the variational columns (torquato's dense flows: 200 000 calls lost per failed Jacobian).
MAX_SENS_STEPS = 20_000


class Stop(enum.Enum):
    """Why an integration stopped: its end, a terminal event, a failure of its own, or another segment of
    the same stacked run or sequence that stopped first."""

    END = "end"
    EVENT = "event"
    FAILURE = "failure"
    NOT_COMPLETED = "not completed"


@dataclass(frozen=True)
class IntegrationOptions:
    """How accurately and where an IDA run integrates: its tolerances (from a `Tolerances`), its output points
    (n_out uniform ones, or the positions y_out; else three) and its step budget per output interval."""

    rtol: float
    atol: float
    sens_atol: float
    n_out: int | None = None
    y_out: np.ndarray | None = None
    max_num_steps: int = MAX_NUM_STEPS

    @classmethod
    def of(
        cls,
        tol: Tolerances | None = None,
        *,
        rtol: float | None = None,
        atol: float | None = None,
        sens_atol: float | None = None,
        **where,
    ) -> IntegrationOptions:
        """The options of tol (default `Tolerances()`), its numbers replaced where rtol, atol or sens_atol are
        given; where: n_out, y_out, max_num_steps."""
        tol = Tolerances() if tol is None else tol
        return cls(
            tol.rtol if rtol is None else rtol,
            tol.atol if atol is None else atol,
            tol.sens_atol if sens_atol is None else sens_atol,
            **where,
        )


@dataclass
class SegmentResult:
    """One integration: positions, states, derivatives, why it stopped, and optional sensitivities."""

    region: str
    y: np.ndarray  # (n,) positions from the centreline
    Y: np.ndarray  # (n, 6) states
    Yp: np.ndarray  # (n, 6) derivatives
    stop: Stop  # why it stopped
    detail: str  # the events that fired, the failure's message, or the index of the segment that stopped
    nfev: int  # residual calls
    njev: int  # Newton-matrix (Jacobian) calls
    sens: np.ndarray | None = None  # (6, k) d Y_end / d (differential start states..., pressure)
    captured: str = ""  # what SUNDIALS printed, kept instead of leaking to the terminal
    nevents: int = 0  # events-function calls

    @property
    def end(self) -> np.ndarray:
        return self.Y[-1]

    @property
    def end_derivative(self) -> np.ndarray:
        return self.Yp[-1]

    @property
    def success(self) -> bool:
        """It reached its end or stopped at a terminal event (the state there is valid)."""
        return self.stop in (Stop.END, Stop.EVENT)

    @property
    def stopped_by_event(self) -> bool:
        return self.stop is Stop.EVENT

    @property
    def reason(self) -> str:
        """ "end", "event: <names>", "failure: <message>" or "failure: not completed (segment k stopped)"."""
        if self.stop is Stop.END:
            return "end"
        if self.stop is Stop.NOT_COMPLETED:
            return f"failure: not completed (segment {self.detail} stopped)"
        return f"{self.stop.value}: {self.detail}"


def integrate_segment(
    region: str,
    Y0: np.ndarray,
    y_a: float,
    y_b: float,
    pressure: float,
    params: Params,
    *,
    sensitivities: bool = False,
    pressure_column: bool = True,
    tol: Tolerances | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    n_out: int | None = None,
    events: bool = True,
    max_num_steps: int = MAX_NUM_STEPS,
    sens_atol: float | None = None,
    y_out: np.ndarray | None = None,
) -> SegmentResult:
    """Integrate one region from y_a to y_b starting from the consistent state Y0.

    tol: the tolerances (default `Tolerances()`, those of a solve); rtol, atol, sens_atol replace its
    numbers where given (`IntegrationOptions.of`). y_out: the output positions (increasing, from y_a to
    y_b) instead of n_out uniform ones.

    With sensitivities, the columns are d/d(differential start components) and, if pressure_column,
    d/d(pressure parameter); `sens` holds d Y(y_b) / d(those), a (6, k) matrix. sens_atol is the absolute
    tolerance of the sensitivity components in IDA's error test.
    """
    task = SegmentTask(region, np.asarray(Y0, dtype=float), float(y_a), float(y_b), float(pressure), events)
    steps = min(max_num_steps, MAX_SENS_STEPS) if sensitivities else max_num_steps
    options = IntegrationOptions.of(
        tol, rtol=rtol, atol=atol, sens_atol=sens_atol, n_out=n_out, y_out=y_out, max_num_steps=steps
    )
    return _integrate_blocks(
        [task], [0], params, options, sensitivities=sensitivities, pressure_column=pressure_column, stacked=False
    )[0]


def _integrate_blocks(
    tasks: Sequence[SegmentTask],
    task_ids: Sequence[int],
    params: Params,
    options: IntegrationOptions,
    *,
    sensitivities: bool,
    pressure_column: bool,
    stacked: bool,
    watch: bool = False,
) -> list[SegmentResult]:
    """One IDA run over tasks of one region and one events setting (one task unless stacked).

    Stacked, each task is a block integrated over t in [0, 1] scaled by its length, so that one callback
    advances them all; the calls of the whole run are reported on the first task's result.

    watch (tasks with events): the residual keeps the smallest value of each event quantity IDA evaluates
    instead of IDA's root finding (~0.8 events calls per residual call, docs/performance.md), and the
    outputs are checked too. If none reached zero, no event fired and the result is that of a run with
    root finding (which does not change IDA's steps); else, or where a callback raised, the run is
    repeated with root finding, to stop at the event.
    """
    region, events = tasks[0].region, tasks[0].events
    watch = watch and events
    Y0s = [np.asarray(t.Y0, dtype=float) for t in tasks]
    if not all(np.all(np.isfinite(Y0)) for Y0 in Y0s):
        bad = "non-finite start state"
        return [_failed(t.region, t.y_a, Y0, Stop.FAILURE, bad) for t, Y0 in zip(tasks, Y0s, strict=True)]
    starts = [
        start_with_sensitivities(region, Y0, t.pressure, params, sensitivities, pressure_column)
        for t, Y0 in zip(tasks, Y0s, strict=True)
    ]
    n_blk = starts[0][0].size  # 6 states and 6 per sensitivity column
    lengths = np.array([t.y_b - t.y_a for t in tasks]) if stacked else np.ones(1)
    y0 = np.concatenate([y for y, _ in starts])
    yp0 = np.concatenate([yp * ell for (_, yp), ell in zip(starts, lengths, strict=True)])  # d/dt = L d/dy
    cb = compile_region(region_kernels(region, params), region)
    ud = userdata(region, [t.pressure for t in tasks], params, pressure_column, lengths, watch)
    ida = _ida_options(region, len(tasks), n_blk, stacked, options, cb, ud, events and not watch)
    sol, message, captured = _run(IDA(cb.residual, **ida), _tspan(tasks, stacked, options), y0, yp0)
    counts = ud[1]
    if watch and (sol is None or _guard_reached(cb, sol, ud)):
        # a guard reached zero (or a callback raised): again with root finding, to stop where the event
        # fires. A run that failed otherwise (a step budget) with every guard positive is the failure the
        # run with root finding would have had, step for step (its last state equal to rounding): it is
        # not repeated
        out = _integrate_blocks(
            tasks, task_ids, params, options, sensitivities=sensitivities, pressure_column=pressure_column,
            stacked=stacked, watch=False,
        )  # fmt: skip
        out[0].nfev += int(counts[N_RES])  # both runs' calls
        out[0].njev += int(counts[N_JAC])
        return out
    if sol is None:
        out = [_failed(t.region, t.y_a, np.asarray(t.Y0, float), Stop.FAILURE, message) for t in tasks]
    else:
        out = _block_results(tasks, task_ids, sol, lengths, stacked, n_blk, n_blk // N_STATE - 1)
    out[0].nfev, out[0].njev, out[0].nevents = (int(c) for c in counts)
    out[0].captured = captured
    return out


def _tspan(tasks: Sequence[SegmentTask], stacked: bool, options: IntegrationOptions) -> np.ndarray:
    """The output points of a run: in t in [0, 1] stacked, else in y.

    Three output points, not two: with two, scikit-sundae steps in one-step mode, where max_num_steps does
    not bound the work; else uniform output (the kink of L = max(1, ...) in (2.9) makes clustered grids no
    better)."""
    if options.y_out is not None:
        return np.asarray(options.y_out, float)
    t_a, t_b = (0.0, 1.0) if stacked else (tasks[0].y_a, tasks[0].y_b)
    return np.linspace(t_a, t_b, 3 if options.n_out is None else options.n_out)


def _run(solver: IDA, tspan: np.ndarray, y0: np.ndarray, yp0: np.ndarray):
    """(IDA's solution or None, why it raised, what SUNDIALS printed). A fresh IDA for every integration:
    scikit-sundae keeps event records on the events function."""
    message = ""
    with captured_stdout() as printed:
        try:
            sol = solver.solve(tspan, y0, yp0)
        except Exception as exc:  # errors raised from the callbacks (non-finite residual) or invalid input
            sol = None
            message = f"{type(exc).__name__}: {exc}"
    return sol, message, "".join(printed)


def _ida_options(
    region: str,
    m: int,
    n_blk: int,
    stacked: bool,
    options: IntegrationOptions,
    cb: CompiledRegion,
    ud: tuple,
    root_find: bool,
) -> dict:
    """IDA's options for m blocks of n_blk components of a region: tolerances per component, the compiled
    Newton matrix, the band solver for stacked blocks, and (root_find) the terminal failure events."""
    spec = REGIONS[region]
    n_sens = n_blk // N_STATE - 1
    alg = [spec.algebraic + N_STATE * j for j in range(m * (1 + n_sens))]
    # IDA's error test is a root mean square over all components: over m blocks one block's error could be
    # sqrt(m) times that of its own integration; tightening both tolerances by sqrt(m) keeps each
    # block's error test as strict as alone
    tighten = math.sqrt(m) if stacked else 1.0
    rtol, atol = options.rtol / tighten, options.atol / tighten
    atol_blk = np.full(n_blk, atol)
    # x = ln(nu_c - nu) and lw = ln w are logarithms: an absolute error rtol in them is a relative error
    # rtol in nu_c - nu and w. With atol 1e-13 there, IDA's error test on lw as w passes 1 (lw = 0) sits on
    # round-off and half the integrations took 40x the steps, depending on the last bit of the start state.
    log_components = (State.X, State.LW) if region == COLLISIONAL else (State.LW,)
    atol_blk[list(log_components)] = max(atol, rtol)
    # the sensitivity columns need ~1e-6 relative accuracy for Newton; a tight atol (1e-10) on them put
    # their round-off into the error test and multiplied the steps up to 10x (docs/performance.md)
    atol_blk[N_STATE:] = max(atol, options.sens_atol)
    ida = dict(
        userdata=ud,  # (parameters per block, call counters, guard minima) for the compiled callbacks
        algebraic_idx=alg,  # marks the algebraic rows (IDASetId); the start state is already consistent
        rtol=rtol,  # SUNDIALS default 1e-5 is far too loose for shooting (Tolerances in shooting.py)
        atol=np.tile(atol_blk, m),  # per component, see above
        jacfn=cb.jacobian,  # exact Newton matrix from the generated d rhs / d state, not difference quotients
        # SUNDIALS default 500 is per output interval; long regions need more. With the variational
        # columns the budget is smaller: where they need more, difference quotients are cheaper
        max_num_steps=options.max_num_steps,  # callers bound it (MAX_SENS_STEPS with the variational columns)
    )
    if m > 1:
        # the Newton matrix is block diagonal (6 x 6 blocks): a band LU with half-bandwidths 5 is exact for
        # it and linear in the number of blocks (dense LU is cubic)
        ida.update(linsolver="band", lband=N_STATE - 1, uband=N_STATE - 1)
    n_ev = len(spec.event_names)
    if root_find:
        # a fresh partial per integration: scikit-sundae reads the event settings from attributes of the
        # events function and keeps its event records there; the partial adds no Python frame per call
        eventsfn = functools.partial(cb.events)
        eventsfn.terminal = [True] * (n_ev * m)
        eventsfn.direction = [-1] * (n_ev * m)  # the event quantities decrease through zero on failure
        ida.update(eventsfn=eventsfn, num_events=n_ev * m)
    return ida


def _guard_reached(cb: CompiledRegion, sol, userdata) -> bool:
    """Whether a watched run came to an event: a guard minimum or an output state's guard at or below zero."""
    minima = userdata[2]
    if not np.all(minima > 0.0):  # also NaN
        return True
    scratch = (userdata[0], np.zeros(3, dtype=np.int64), np.empty(0))
    ev = np.empty_like(minima)
    for t, y, yp in zip(np.atleast_1d(sol.t), np.atleast_2d(sol.y), np.atleast_2d(sol.yp), strict=True):
        y, yp = np.ascontiguousarray(y), np.ascontiguousarray(yp)
        y.flags.writeable = yp.flags.writeable = False  # the compiled signature takes IDA's read-only arrays
        cb.events(float(t), y, yp, ev, scratch)
        if not np.all(ev > 0.0):
            return True
    return False


def _block_results(tasks, task_ids, sol, lengths, stacked, n_blk, n_sens) -> list[SegmentResult]:
    """SegmentResults of the blocks of one IDA run: positions in y, derivatives d/dy, the stopping event."""
    spec = REGIONS[tasks[0].region]
    n_ev = len(spec.event_names)
    t = np.asarray(sol.t, dtype=float)
    Yall = np.atleast_2d(np.asarray(sol.y, dtype=float))
    Ypall = np.atleast_2d(np.asarray(sol.yp, dtype=float))
    stopped: dict[int, list[str]] = {}
    if sol.status == 2 and sol.t_events is not None and len(sol.t_events):
        # a terminal event: the last saved state is the event state
        for i, flag in enumerate(np.asarray(sol.i_events)[-1]):
            if flag != 0:
                stopped.setdefault(i // n_ev, []).append(spec.event_names[i % n_ev])
    first_stop = task_ids[min(stopped)] if stopped else None
    results = []
    for k, task in enumerate(tasks):
        b = k * n_blk
        Y = Yall[:, b : b + N_STATE].copy()
        Yp = Ypall[:, b : b + N_STATE] / lengths[k]
        y = task.y_a + t * lengths[k] if stacked else t
        if k in stopped:
            stop, detail = Stop.EVENT, ",".join(stopped[k])
        elif stopped:
            stop, detail = Stop.NOT_COMPLETED, str(first_stop)
        elif sol.success:
            stop, detail = Stop.END, ""
        else:
            stop, detail = Stop.FAILURE, str(sol.message)
        if not np.all(np.isfinite(Y[-1])):
            stop, detail = Stop.FAILURE, "non-finite state"
        sens = None
        if n_sens and stop in (Stop.END, Stop.EVENT):
            sens = Yall[-1, b + N_STATE : b + n_blk].reshape(n_sens, N_STATE).T.copy()
        results.append(SegmentResult(task.region, y, Y, Yp, stop, detail, 0, 0, sens))
    return results


@dataclass(frozen=True)
class SegmentTask:
    """One segment to integrate: a region from a consistent start state Y0 at y_a to y_b."""

    region: str  # COLLISIONAL or BED
    Y0: np.ndarray  # consistent full 6-state at y_a (from consistent_start)
    y_a: float
    y_b: float
    pressure: float  # ln P (collisional) or P_bed (bed)
    events: bool = True  # terminal failure events (collisional); bed segments in multiple shooting use False


def integrate_segments(
    tasks: Sequence[SegmentTask],
    params: Params,
    *,
    sensitivities: bool = False,
    tol: Tolerances | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    n_out: int | None = None,
    stacked: bool = True,
    sens_atol: float | None = None,
    watch_events: bool = False,
    sens_max_steps: int = MAX_SENS_STEPS,
) -> list[SegmentResult]:
    """Integrate several independent segments; results in task order.

    A segment that fails or stops on an event says so in its result; segments not completed because of
    it get success=False and reason "failure: not completed (segment k stopped)", k its task index.
    stacked: the segments of one region (and events setting) form one IDA system, one callback for all,
    in the order the groups first appear in tasks; the calls of a stack are reported on its first
    segment. A stack that fails (not an event) is integrated again segment by segment, to tell which
    one failed. stacked=False integrates them one after the other. watch_events: the events of the
    tasks that have them are watched by the residual instead of root-found by IDA, and root-found
    only in a run where one fires (`_integrate_blocks`); the results are the same. sens_max_steps: IDA's
    step budget per output interval with sensitivities (at most MAX_SENS_STEPS). tol, rtol, atol,
    sens_atol: as for `integrate_segment`.
    """
    steps = min(sens_max_steps, MAX_SENS_STEPS) if sensitivities else MAX_NUM_STEPS
    options = IntegrationOptions.of(tol, rtol=rtol, atol=atol, sens_atol=sens_atol, n_out=n_out, max_num_steps=steps)
    results: list[SegmentResult | None] = [None] * len(tasks)
    stopped: int | None = None
    for ids in _runs(tasks, stacked):
        if stopped is not None:
            break
        group = [tasks[k] for k in ids]
        out = _integrate_blocks(
            group, ids, params, options, sensitivities=sensitivities, pressure_column=True, stacked=len(ids) > 1,
            watch=watch_events,
        )  # fmt: skip
        if len(ids) > 1 and not any(r.stopped_by_event for r in out) and not all(r.success for r in out):
            out = [_alone(t, params, options, sensitivities) for t in group]  # to tell which one failed
        for k, r in zip(ids, out, strict=True):
            results[k] = r
            if (not r.success or r.stopped_by_event) and stopped is None and r.stop is not Stop.NOT_COMPLETED:
                stopped = k
    for k, task in enumerate(tasks):
        if results[k] is None:
            Y0 = np.asarray(task.Y0, dtype=float)
            results[k] = _failed(task.region, task.y_a, Y0, Stop.NOT_COMPLETED, str(stopped))
    return results  # type: ignore[return-value]


def _runs(tasks: Sequence[SegmentTask], stacked: bool) -> list[list[int]]:
    """The task indices of each IDA run: stacked, one run per region and events setting (in the order the
    groups first appear), else one per task."""
    if not stacked:
        return [[k] for k in range(len(tasks))]
    groups: dict[tuple[str, bool], list[int]] = {}
    for k, task in enumerate(tasks):
        groups.setdefault((task.region, task.events), []).append(k)
    return list(groups.values())


def _alone(task: SegmentTask, params: Params, options: IntegrationOptions, sensitivities: bool) -> SegmentResult:
    """One task of a failed stack integrated by itself (`integrate_segment` with the stack's options)."""
    return _integrate_blocks(
        [task], [0], params, options, sensitivities=sensitivities, pressure_column=True, stacked=False
    )[0]


def _failed(region: str, y_a: float, Y0: np.ndarray, stop: Stop, detail: str) -> SegmentResult:
    """The result of a segment that did not start (or was not completed): its start state, no calls."""
    Y = np.atleast_2d(Y0[:N_STATE])
    return SegmentResult(region, np.array([y_a]), Y, np.zeros((1, N_STATE)), stop, detail, 0, 0)
