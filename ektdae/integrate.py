"""Integrate one region of the chute with SUNDIALS IDA (scikit-sundae).

A region is a semi-explicit index-1 DAE built from the generated kernels (see symbolic/regions.py):

    collisional flow  state (x, s, u, z, lw, I), x = ln(nu_c - nu), lw algebraic: ln p(nu, w) = ln P
    erodible bed      state (nu, s, u, z, lw, I), nu algebraic: p_bed(nu, w) = P_bed

`integrate_segment` integrates from y_a to y_b with named terminal events, optionally together with the
variational equations that give d(end state)/d(start state, pressure) for the shooting Jacobian.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.util
import inspect
import io
import math
import os
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FunctionType, ModuleType

import numpy as np
from sksundae.ida import IDA

from ._generated import bed as _bed
from ._generated import closures as _cl
from ._generated import collisional as _coll
from .params import Params
from .state import N_STATE, State

COLLISIONAL = "collisional"
BED = "bed"


#: Loss-of-physical-state thresholds for the collisional flow.
LW_MIN = math.log(1e-12)  # w -> 0
NU_MIN = 1e-6  # nu -> 0
SINGULAR_RATIO_MIN = 1e-6  # relative denominator of (3.11) -> 0


@dataclass(frozen=True)
class RegionSpec:
    name: str
    kernels: object
    algebraic: int
    differential: tuple[int, ...]
    event_names: tuple[str, ...]


REGIONS = {
    COLLISIONAL: RegionSpec(
        COLLISIONAL,
        _coll,
        _coll.ALGEBRAIC_INDEX,
        tuple(i for i in range(N_STATE) if i != _coll.ALGEBRAIC_INDEX),
        ("w_vanishes", "nu_vanishes", "nu_reaches_nu_c", "singular_line"),
    ),
    BED: RegionSpec(
        BED,
        _bed,
        _bed.ALGEBRAIC_INDEX,
        tuple(i for i in range(N_STATE) if i != _bed.ALGEBRAIC_INDEX),
        ("bed_surface",),
    ),
}


@dataclass
class SegmentResult:
    """One integration: positions, states, derivatives, why it stopped, and optional sensitivities."""

    region: str
    y: np.ndarray  # (n,) positions from the centreline
    Y: np.ndarray  # (n, 6) states
    Yp: np.ndarray  # (n, 6) derivatives
    reason: str  # "end", "event: <name>" or "failure: <message>"
    success: bool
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
    def stopped_by_event(self) -> bool:
        return self.reason.startswith("event:")


class _RoutedStdout:
    """Stand-in for sys.stdout while integrations run: a capturing thread's writes go to its own buffer.

    scikit-sundae reports SUNDIALS errors with print() (its error handler replaces SUNDIALS' own, which
    would write to the C stderr), so capturing sys.stdout per thread keeps them off the terminal without
    redirecting file descriptor 1 (which threads share) or opening a file per integration.
    """

    def __init__(self, target):
        self.target = target

    def write(self, text: str) -> int:
        buf = getattr(_capture, "buffer", None)
        if buf is not None:
            return buf.write(text)
        return self.target.write(text) if self.target is not None else len(text)

    def flush(self) -> None:
        if getattr(_capture, "buffer", None) is None and self.target is not None:
            self.target.flush()

    def __getattr__(self, name):
        return getattr(self.target, name)


_capture = threading.local()
_route_lock = threading.Lock()
_route_users = 0


@contextlib.contextmanager
def captured_stdout() -> Iterator[list[str]]:
    """Capture what this thread prints (SUNDIALS' messages) into the yielded list, for this thread only."""
    global _route_users
    out: list[str] = []
    buf = io.StringIO()
    with _route_lock:
        if not isinstance(sys.stdout, _RoutedStdout):
            sys.stdout = _RoutedStdout(sys.stdout)
        router = sys.stdout
        _route_users += 1
    previous = getattr(_capture, "buffer", None)
    _capture.buffer = buf
    try:
        yield out
    finally:
        _capture.buffer = previous
        out.append(buf.getvalue())
        with _route_lock:
            _route_users -= 1
            if _route_users == 0 and sys.stdout is router:
                sys.stdout = router.target


# --- consistent initial states ------------------------------------------------------------------


def collisional_w(nu: float, P: float, params: Params) -> float:
    """w with p_collisional(nu, w) = P, in closed form: f1 w^2 = P (1 + c w), c = (12/5) G / sqrt(k_n)."""
    f1 = float(_cl.f1(nu, params.e_n, params.nu_c))
    c = 2.4 * float(_cl.G(nu, params.nu_c)) / math.sqrt(params.k_n)
    pc = P * c
    return (pc + math.sqrt(pc * pc + 4.0 * f1 * P)) / (2.0 * f1)


def collisional_w_from_x(x: float, P: float, params: Params) -> float:
    """As collisional_w, with nu = nu_c - exp(x) and G evaluated without cancellation near nu_c."""
    nu = params.nu_c - math.exp(x)
    return collisional_w(nu, P, params)


def bed_nu(w: float, P_bed: float, params: Params) -> float:
    """nu with p_bed(nu, w) = P_bed (2.12): linear in nu."""
    a = 5.0 / 6.0 * (1.0 + params.e_n) * math.sqrt(params.k_n)
    b = 0.0006 * params.k_n
    return (P_bed + b * params.nu_c) / (a * w + b)


def bed_pressure_at_surface(w_i: float, params: Params) -> float:
    """P_bed = p_bed(nu_c, w_i) = (5/6)(1 + e_n) nu_c sqrt(k_n) w_i."""
    return 5.0 / 6.0 * (1.0 + params.e_n) * params.nu_c * math.sqrt(params.k_n) * w_i


def consistent_start(region: str, diff_state: np.ndarray, pressure: float, params: Params) -> np.ndarray:
    """Full 6-state from the five differential components, solving the algebraic pressure equation.

    diff_state is ordered as REGIONS[region].differential; pressure is ln P (collisional) or P_bed.
    """
    spec = REGIONS[region]
    Y = np.empty(N_STATE)
    Y[list(spec.differential)] = diff_state
    if region == COLLISIONAL:
        Y[State.LW] = math.log(collisional_w_from_x(float(Y[State.X]), math.exp(pressure), params))
    else:
        Y[State.NU] = bed_nu(math.exp(float(Y[State.LW])), pressure, params)
    return Y


def derivative(region: str, Y: np.ndarray, pressure: float, params: Params) -> np.ndarray:
    """Consistent y' (the algebraic component from its closed-form rate)."""
    k = REGIONS[region].kernels
    args = (*Y.tolist(), pressure, *params.kernel_args)
    F = np.array(k.rhs(*args), dtype=float)
    ex = dict(zip(k.EXTRAS, k.extras(*args), strict=True))
    if region == COLLISIONAL:
        F[State.LW] = ex["dlw"]
    else:
        F[State.NU] = ex["dnu"]
    return F


# --- the DAE, compiled ---------------------------------------------------------------------------
#
# The residual, Newton matrix and events of a region are numba-compiled from the generated scalar kernels
# (plain `math` code, compiled unchanged): IDA calls them directly, with userdata = (parameters, counters).
# They write into IDA's arrays without allocating and count their own calls. The kernel module's source
# and the wrappers below go into one generated file named by a hash of both (so a changed kernel never
# meets a stale cache), compiled with numba's cache=True beside it.

_CALLBACKS = ("residual", "jacobian", "events")


def _signatures() -> dict:
    """numba signatures of the IDA callbacks; scikit-sundae passes y, yp (and rr) read-only."""
    from numba import types as t

    ro = t.Array(t.float64, 1, "C", readonly=True)
    rw = t.Array(t.float64, 1, "C")
    ud = t.Tuple((rw, t.Array(t.int64, 1, "C")))  # (parameters, call counters)
    return {
        "residual": t.void(t.float64, ro, ro, rw, ud),
        "jacobian": t.void(t.float64, ro, ro, ro, t.float64, t.Array(t.float64, 2, "C"), ud),
        "events": t.void(t.float64, ro, ro, rw, ud),
    }


#: counters[k] of the userdata: residual, Jacobian and events calls
_N_RES, _N_JAC, _N_EV = 0, 1, 2

_EVENT_SOURCE = {
    # x = ln(nu_c - nu), lw = ln w; the singular ratio is the relative denominator of (3.11)
    COLLISIONAL: """
    ev[0] = y[{LW}] - {LW_MIN!r}
    ev[1] = (p[{NUC}] - math.exp(y[{X}])) - {NU_MIN!r}
    ev[2] = y[{X}] - p[{LEH}]
    E = extras({ARGS})
    ev[3] = E[{SR}] - {SR_MIN!r}
""",
    BED: """
    ev[0] = y[{NU}] - p[{NUC}]
""",
}


def _wrapper_source(kernels: ModuleType, region: str) -> str:
    """Source of the compiled residual, Newton matrix and events over the kernel module's functions."""
    n_par = len(inspect.signature(kernels.rhs).parameters) - N_STATE  # pressure + material parameters
    args = ", ".join([f"y[{i}]" for i in range(N_STATE)] + [f"p[{i}]" for i in range(n_par)])
    alg = kernels.ALGEBRAIC_INDEX
    mass = tuple(0.0 if i == alg else 1.0 for i in range(N_STATE))
    n2 = N_STATE * N_STATE
    if hasattr(kernels, "_ell"):
        # L = max(1, ell) (2.9): d rhs/dy = J(L) + d rhs/dL (x) d ell/dy where ell > 1, as kernels.rhs_jac
        sum_ = ", ".join(f"J[{k}] + d[{k // N_STATE}] * g[{k % N_STATE}]" for k in range(n2))
        state_jac = f"""
    ell = _ell({args})
    if ell > 1.0:
        J = _rhs_jac({args}, ell)
        d = _rhs_dL({args}, ell)
        g = _ell_grad({args})
        return ({", ".join(f"float({t})" for t in sum_.split(", "))},)
    J = _rhs_jac({args}, 1.0)
    return ({", ".join(f"float(J[{k}])" for k in range(n2))},)
"""
    else:
        state_jac = f"""
    J = jac({args})
    return ({", ".join(f"float(J[{k}])" for k in range(n2))},)
"""
    unpack_f = "\n".join(f"    f{i} = float(F[{i}])" for i in range(N_STATE))
    finite = " + ".join(f"f{i}" for i in range(N_STATE))
    res_state = "\n".join(
        f"    res[{i}] = yp[{i}] - f{i}" if mass[i] else f"    res[{i}] = -f{i}" for i in range(N_STATE)
    )
    unpack_b = "\n".join(f"        b{i} = float(B[{i}])" for i in range(N_STATE))
    forcing = "\n".join(f"                res[o + {i}] -= b{i}" for i in range(N_STATE))
    events = _EVENT_SOURCE[region].format(
        ARGS=args,
        X=State.X,
        NU=State.NU,
        LW=State.LW,
        NUC=n_par + _P_NU_C,
        LEH=n_par + _P_LOG_EPS_HALF,
        SR=kernels.EXTRAS.index("singular_ratio") if region == COLLISIONAL else -1,
        LW_MIN=LW_MIN,
        NU_MIN=NU_MIN,
        SR_MIN=SINGULAR_RATIO_MIN,
    )
    return f"""

# --- compiled wrappers (ektdae.integrate._wrapper_source, region {region}) ---
_MASS = {mass!r}
_PCOL = {n_par + _P_PRESSURE_COLUMN}


def _state_jac(y, p):
    \"\"\"d rhs / d state, row-major, as {n2} floats.\"\"\"{state_jac}

def residual(t, y, yp, res, ud):
    \"\"\"res = M y' - F(y) for the state and, below it, M S' - A S - b for each sensitivity column.\"\"\"
    p = ud[0]
    ud[1][{_N_RES}] += 1
    F = rhs({args})
{unpack_f}
    if not math.isfinite({finite}):
        raise FloatingPointError("non-finite residual")
{res_state}
    n = y.shape[0]
    if n > {N_STATE}:
        A = _state_jac(y, p)
        B = jac_p({args})
{unpack_b}
        nc = n // {N_STATE} - 1
        for c in range(nc):
            o = {N_STATE} * (c + 1)
            for i in range({N_STATE}):
                acc = 0.0
                for j in range({N_STATE}):
                    acc += A[{N_STATE} * i + j] * y[o + j]
                res[o + i] = _MASS[i] * yp[o + i] - acc
            if p[_PCOL] != 0.0 and c == nc - 1:  # the pressure column: forcing dF/d(pressure)
{forcing}


def jacobian(t, y, yp, rr, cj, JJ, ud):
    \"\"\"Newton matrix dres/dy + cj dres/dy': the same block -A + cj M for the state and each column.\"\"\"
    p = ud[0]
    ud[1][{_N_JAC}] += 1
    A = _state_jac(y, p)
    n = y.shape[0]
    for i in range(n):
        for j in range(n):
            JJ[i, j] = 0.0
    for o in range(0, n, {N_STATE}):
        for i in range({N_STATE}):
            for j in range({N_STATE}):
                JJ[o + i, o + j] = -A[{N_STATE} * i + j]
            JJ[o + i, o + i] += cj * _MASS[i]


def events(t, y, yp, ev, ud):
    \"\"\"The terminal failure events of the region, decreasing through zero.\"\"\"
    p = ud[0]
    ud[1][{_N_EV}] += 1{events}
"""


# extra entries of the parameter array after (pressure, kernel parameters...)
_P_PRESSURE_COLUMN, _P_NU_C, _P_LOG_EPS_HALF = 0, 1, 2


@dataclass(frozen=True)
class CompiledRegion:
    """The compiled residual, Newton matrix and events of one region's kernels (IDA callbacks)."""

    residual: Callable
    jacobian: Callable
    events: Callable
    n_par: int  # pressure + material parameters of the kernels


def kernel_cache_dir() -> Path:
    """Where the generated wrapper files and numba's cache go: EKTDAE_CACHE_DIR, else the user cache, else tmp."""
    env = os.environ.get("EKTDAE_CACHE_DIR")
    candidates = [Path(env)] if env else []
    xdg = os.environ.get("XDG_CACHE_HOME")
    candidates.append((Path(xdg) if xdg else Path.home() / ".cache") / "ektdae")
    candidates.append(Path(tempfile.gettempdir()) / f"ektdae-{os.getuid() if hasattr(os, 'getuid') else 'user'}")
    for d in candidates:
        try:
            d.mkdir(parents=True, exist_ok=True)
            if os.access(d, os.W_OK):
                return d
        except OSError:
            continue
    raise OSError("no writable cache directory for the compiled kernels (set EKTDAE_CACHE_DIR)")


_COMPILED: dict[tuple[str, str], CompiledRegion] = {}
_COMPILE_LOCK = threading.Lock()


def compile_region(kernels: ModuleType, region: str) -> CompiledRegion:
    """Compile (or load from numba's cache) the IDA callbacks of a kernel module; once per process and module."""
    key = (kernels.__name__, region)
    got = _COMPILED.get(key)
    if got is not None:
        return got
    import numba  # here, not at import: `import ektdae` stays fast

    with _COMPILE_LOCK:
        got = _COMPILED.get(key)
        if got is not None:
            return got
        source = Path(inspect.getsourcefile(kernels)).read_text() + _wrapper_source(kernels, region)
        digest = hashlib.sha256((source + numba.__version__).encode()).hexdigest()[:16]
        name = f"ektdae_jit_{kernels.__name__.rsplit('.', 1)[-1]}_{region}_{digest}"
        path = kernel_cache_dir() / f"{name}.py"
        if not path.exists():
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(source)
            os.replace(tmp, path)  # atomic: concurrent processes write the same text
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # numba's cache re-imports the module by name when it loads
        spec.loader.exec_module(module)
        ns = module.__dict__
        for fname, f in list(ns.items()):
            if isinstance(f, FunctionType) and f.__module__ == name and fname not in _CALLBACKS:
                ns[fname] = numba.njit(cache=True)(f)  # compiled lazily, only what the callbacks use
        # eager, for exactly the array kinds IDA passes: loaded from numba's cache after the first run
        sigs = _signatures()
        compiled = {fname: numba.njit(sigs[fname], cache=True)(ns[fname]) for fname in _CALLBACKS}
        n_par = len(inspect.signature(kernels.rhs).parameters) - N_STATE
        got = CompiledRegion(compiled["residual"], compiled["jacobian"], compiled["events"], n_par)
        _COMPILED[key] = got
        return got


def _userdata(region: str, pressure: float, params: Params, pressure_column: bool) -> tuple[np.ndarray, np.ndarray]:
    """(parameters, counters) handed to the compiled callbacks."""
    extra = np.zeros(3)
    extra[_P_PRESSURE_COLUMN] = 1.0 if pressure_column else 0.0
    extra[_P_NU_C] = params.nu_c
    extra[_P_LOG_EPS_HALF] = math.log(params.eps_i / 2.0)
    p = np.concatenate([[pressure], np.asarray(params.kernel_args, dtype=float), extra])
    return p, np.zeros(3, dtype=np.int64)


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
    rtol: float = 1e-9,
    atol: float = 1e-12,
    n_out: int | None = None,
    events: bool = True,
    max_num_steps: int = 20000,
    sens_atol: float = 1e-6,
) -> SegmentResult:
    """Integrate one region from y_a to y_b starting from the consistent state Y0.

    With sensitivities, the columns are d/d(differential start components) and, if pressure_column,
    d/d(pressure parameter); `sens` holds d Y(y_b) / d(those), a (6, k) matrix.
    """
    spec = REGIONS[region]
    Y0 = np.asarray(Y0, dtype=float)
    if not np.all(np.isfinite(Y0)):
        return _failed(region, y_a, Y0, "failure: non-finite start state")
    Yp0 = derivative(region, Y0, pressure, params)
    n_sens = 0
    y0 = Y0
    yp0 = Yp0
    sens_b = None
    if sensitivities:
        args = (*Y0.tolist(), pressure, *params.kernel_args)
        A = np.asarray(spec.kernels.jac(*args)).reshape(N_STATE, N_STATE)
        bp = np.asarray(spec.kernels.jac_p(*args))
        cols = [np.eye(N_STATE)[i] for i in spec.differential]
        forcing = [np.zeros(N_STATE) for _ in cols]
        if pressure_column:
            cols.append(np.zeros(N_STATE))
            forcing.append(bp)
        ia = spec.algebraic
        S0, Sp0 = [], []
        for col, fb in zip(cols, forcing, strict=True):
            col = col.copy()
            # the algebraic component follows from 0 = g_y S + g_p
            col[ia] = -(A[ia] @ col - A[ia, ia] * col[ia] + fb[ia]) / A[ia, ia]
            sp_ = A @ col + fb
            sp_[ia] = 0.0
            S0.append(col)
            Sp0.append(sp_)
        n_sens = len(cols)
        sens_b = np.zeros(n_sens)
        if pressure_column:
            sens_b[-1] = 1.0
        y0 = np.concatenate([Y0, *S0])
        yp0 = np.concatenate([Yp0, *Sp0])
    cb = compile_region(spec.kernels, region)
    userdata = _userdata(region, pressure, params, pressure_column)
    n_tot = N_STATE * (1 + n_sens)
    alg = [spec.algebraic + N_STATE * j for j in range(1 + n_sens)]
    atol_vec = np.full(n_tot, atol)
    # x = ln(nu_c - nu) and lw = ln w are logarithms: an absolute error rtol in them is a relative error
    # rtol in nu_c - nu and w. With atol 1e-13 there, IDA's error test on lw as w passes 1 (lw = 0) sits on
    # round-off and half the integrations took 40x the steps, depending on the last bit of the start state.
    log_components = (State.X, State.LW) if region == COLLISIONAL else (State.LW,)
    atol_vec[list(log_components)] = max(atol, rtol)
    atol_vec[N_STATE:] = max(atol, sens_atol)  # sensitivities need less absolute accuracy
    options = dict(
        userdata=userdata,
        algebraic_idx=alg,
        rtol=rtol,
        atol=atol_vec,
        jacfn=cb.jacobian,
        max_num_steps=max_num_steps,  # SUNDIALS default 500 is per output interval; long regions need more
    )
    if events:
        n_ev = len(spec.event_names)
        # a fresh partial per integration: scikit-sundae reads the event settings from attributes of the
        # events function and keeps its event records there; the partial adds no Python frame per call
        eventsfn = functools.partial(cb.events)
        eventsfn.terminal = [True] * n_ev
        eventsfn.direction = [-1] * n_ev
        options.update(eventsfn=eventsfn, num_events=n_ev)
    # A fresh IDA for every integration: scikit-sundae keeps event records on the events function.
    solver = IDA(cb.residual, **options)
    if n_out is None:
        # three output points, not two: with two scikit-sundae steps in one-step mode, where
        # max_num_steps does not bound the work
        tspan = np.linspace(y_a, y_b, 3)
    else:  # uniform output (the kink of L = max(1, ...) in (2.9) makes clustered grids no better)
        tspan = np.linspace(y_a, y_b, n_out)
    counts = userdata[1]
    with captured_stdout() as printed:
        try:
            sol = solver.solve(tspan, y0, yp0)
        except Exception as exc:  # errors raised from the callbacks (non-finite residual) or invalid input
            failed = _failed(region, y_a, Y0, f"failure: {type(exc).__name__}: {exc}")
            failed.nfev, failed.njev, failed.nevents = (int(c) for c in counts)
            return failed
    captured = "".join(printed)
    t = np.asarray(sol.t, dtype=float)
    Y = np.atleast_2d(np.asarray(sol.y, dtype=float))
    Yp = np.atleast_2d(np.asarray(sol.yp, dtype=float))
    if sol.status == 2 and sol.t_events is not None and len(sol.t_events):
        # a terminal event: the last saved state is the event state
        which = [spec.event_names[i] for i, flag in enumerate(np.asarray(sol.i_events)[-1]) if flag != 0]
        reason = "event: " + ",".join(which)
        ok = True
    elif sol.success:
        reason = "end"
        ok = True
    else:
        reason = f"failure: {sol.message}"
        ok = False
    if not np.all(np.isfinite(Y[-1])):
        ok = False
        reason = "failure: non-finite state"
    sens = None
    if n_sens and ok:
        sens = Y[-1, N_STATE:].reshape(n_sens, N_STATE).T.copy()
    return SegmentResult(
        region=region,
        y=t,
        Y=Y[:, :N_STATE].copy(),
        Yp=Yp[:, :N_STATE].copy(),
        reason=reason,
        success=ok,
        nfev=int(counts[_N_RES]),
        njev=int(counts[_N_JAC]),
        sens=sens,
        captured=captured,
        nevents=int(counts[_N_EV]),
    )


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
    rtol: float = 1e-10,
    atol: float = 1e-13,
    n_out: int | None = None,
) -> list[SegmentResult]:
    """Integrate several independent segments; results in task order.

    A segment that fails or stops on an event says so in its result; the segments after it are not
    integrated and get success=False with reason "failure: not completed (segment k stopped)".
    """
    results: list[SegmentResult] = []
    stopped: int | None = None
    for k, task in enumerate(tasks):
        if stopped is not None:
            results.append(
                _failed(
                    task.region,
                    task.y_a,
                    np.asarray(task.Y0, dtype=float),
                    f"failure: not completed (segment {stopped} stopped)",
                )
            )
            continue
        r = integrate_segment(
            task.region,
            task.Y0,
            task.y_a,
            task.y_b,
            task.pressure,
            params,
            sensitivities=sensitivities,
            pressure_column=True,
            rtol=rtol,
            atol=atol,
            n_out=n_out,
            events=task.events,
        )
        results.append(r)
        if not r.success or r.stopped_by_event:
            stopped = k
    return results


def _failed(region: str, y_a: float, Y0: np.ndarray, reason: str) -> SegmentResult:
    return SegmentResult(
        region=region,
        y=np.array([y_a]),
        Y=np.atleast_2d(Y0[:N_STATE]),
        Yp=np.zeros((1, N_STATE)),
        reason=reason,
        success=False,
        nfev=0,
        njev=0,
    )

