"""Integrate one region of the chute with SUNDIALS IDA (scikit-sundae).

A region is a semi-explicit index-1 DAE built from the generated kernels (see symbolic/regions.py):

    collisional flow  state (x, s, u, z, lw, I), x = ln(nu_c - nu), lw algebraic: ln p(nu, w) = ln P
    erodible bed      state (nu, s, u, z, lw, I), nu algebraic: p_bed(nu, w) = P_bed

`integrate_segment` integrates from y_a to y_b with named terminal events, optionally together with the
variational equations that give d(end state)/d(start state, pressure) for the shooting Jacobian.
`integrate_segments` integrates several independent segments, by default the segments of one region
stacked into one IDA system. IDA calls numba-compiled residual, Newton-matrix and events functions
built from the generated kernels (`compile_region`); docs/performance.md has the measurements.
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
from ._generated import collisional as _coll
from .params import Params
from .state import N_STATE, State

COLLISIONAL = "collisional"
BED = "bed"


#: IDA steps allowed per output interval (SUNDIALS' default 500): stiff materials (k_n ~ 1e10) at the
#: default rtol 1e-11 need tens of thousands across one segment; the work is bounded by the segment itself.
MAX_NUM_STEPS = 100_000
#: ... and with the variational columns (torquato's dense flows: 200 000 calls lost per failed Jacobian).
MAX_SENS_STEPS = 20_000

#: Loss-of-physical-state thresholds for the collisional flow.
LW_MIN = math.log(1e-12)  # w -> 0
NU_MIN = 1e-6  # nu -> 0
SINGULAR_RATIO_MIN = 1e-6  # relative denominator of (3.11) -> 0


@dataclass(frozen=True)
class RegionSpec:
    """The structure of a region's DAE, the same in every closure variant (its kernels: `region_kernels`)."""

    name: str
    algebraic: int
    differential: tuple[int, ...]
    event_names: tuple[str, ...]


def region_kernels(region: str, params: Params) -> ModuleType:
    """The generated kernel module of a region for the closure variant of params (Params.kernels).

    Models with the same closures in the slots the region depends on share one module (the bed: every model),
    so `compile_region` compiles it once for all of them and numba caches it once.
    """
    return getattr(params.kernels, region)


REGIONS = {
    COLLISIONAL: RegionSpec(
        COLLISIONAL,
        _coll.ALGEBRAIC_INDEX,
        tuple(i for i in range(N_STATE) if i != _coll.ALGEBRAIC_INDEX),
        ("w_vanishes", "nu_vanishes", "nu_reaches_nu_c", "singular_line"),
    ),
    BED: RegionSpec(
        BED,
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
    """w with p_collisional(nu, w) = P (2.3), in closed form (generated: symbolic/regions.py)."""
    return params.kernels.collisional.w_of_pressure(nu, P, *params.kernel_args)


def collisional_w_from_x(x: float, P: float, params: Params) -> float:
    """As collisional_w, with nu = nu_c - exp(x) (nu is formed in floating point, then G(nu) as usual)."""
    nu = params.nu_c - math.exp(x)
    return collisional_w(nu, P, params)


def bed_nu(w: float, P_bed: float, params: Params) -> float:
    """nu with p_bed(nu, w) = P_bed (2.12): linear in nu (generated: symbolic/regions.py)."""
    return params.kernels.bed.nu_of_pressure(w, P_bed, *params.kernel_args)


def bed_pressure_at_surface(w_i: float, params: Params) -> float:
    """P_bed = p_bed(nu_c, w_i) (2.12) (generated: symbolic/regions.py)."""
    return params.kernels.bed.surface_pressure(w_i, *params.kernel_args)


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
    k = region_kernels(region, params)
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

_CALLBACKS = ("residual", "jacobian", "events", "extras_rows")


def _signatures() -> dict:
    """numba signatures of the IDA callbacks; scikit-sundae passes y, yp (and rr) read-only."""
    from numba import types as t

    ro = t.Array(t.float64, 1, "C", readonly=True)
    rw = t.Array(t.float64, 1, "C")
    # (parameters per block, call counters, watched guard minima: empty unless the events are watched)
    ud = t.Tuple((t.Array(t.float64, 2, "C"), t.Array(t.int64, 1, "C"), t.Array(t.float64, 1, "C")))
    return {
        "residual": t.void(t.float64, ro, ro, rw, ud),
        "jacobian": t.void(t.float64, ro, ro, ro, t.float64, t.Array(t.float64, 2, "C"), ud),
        "events": t.void(t.float64, ro, ro, rw, ud),
        "extras_rows": t.Array(t.float64, 2, "C")(t.Array(t.float64, 2, "C"), rw),
    }


#: counters[k] of the userdata: residual, Jacobian and events calls
_N_RES, _N_JAC, _N_EV = 0, 1, 2

_GUARD_SOURCE = {
    # x = ln(nu_c - nu), lw = ln w; the singular ratio is the relative denominator of (3.11)
    COLLISIONAL: """
    E = extras({ARGS})
    return (
        y[b + {LW}] - {LW_MIN!r},
        (p[{NUC}] - math.exp(y[b + {X}])) - {NU_MIN!r},
        y[b + {X}] - p[{LEH}],
        E[{SR}] - {SR_MIN!r},
    )
""",
    BED: """
    return (y[b + {NU}] - p[{NUC}],)
""",
}


def _wrapper_source(kernels: ModuleType, region: str) -> str:
    """Source of the compiled residual, Newton matrix and events over the kernel module's functions.

    The IDA state holds m blocks, one per segment (m = 1 for a single integration): the 6 states then the
    6-state sensitivity columns. Block k integrates dY/dt = L_k F(Y; p_k), t in [0, 1] scaled by the
    segment's length L_k (L = 1 and t = y for a single integration). Row k of the parameter array holds
    (pressure, kernel parameters..., pressure-column flag, nu_c, ln(eps_i / 2), L_k).
    """
    n_par = len(inspect.signature(kernels.rhs).parameters) - N_STATE  # pressure + material parameters
    args = ", ".join([f"y[b + {i}]" for i in range(N_STATE)] + [f"p[{i}]" for i in range(n_par)])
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
    unpack_f = "\n".join(f"        f{i} = scale * F[{i}]" for i in range(N_STATE))
    finite = " + ".join(f"f{i}" for i in range(N_STATE))
    res_state = "\n".join(
        f"        res[b + {i}] = yp[b + {i}] - f{i}" if mass[i] else f"        res[b + {i}] = -f{i}"
        for i in range(N_STATE)
    )
    unpack_b = "\n".join(f"            b{i} = scale * B[{i}]" for i in range(N_STATE))
    forcing = "\n".join(f"                    res[o + {i}] -= b{i}" for i in range(N_STATE))
    n_ev = 4 if region == COLLISIONAL else 1
    guards = _GUARD_SOURCE[region].format(
        ARGS=args,
        N_EV=n_ev,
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
    n_x = len(kernels.EXTRAS)
    extras_cols = "\n".join(f"        out[r, {i}] = E[{i}]" for i in range(n_x))
    return f"""

# --- compiled wrappers (ektdae.integrate._wrapper_source, region {region}) ---
import numpy as np

_MASS = {mass!r}
_PCOL = {n_par + _P_PRESSURE_COLUMN}
_LEN = {n_par + _P_LENGTH}


def _state_jac(y, b, p):
    \"\"\"d rhs / d state of the block at b, row-major, as {n2} floats.\"\"\"{state_jac}

def residual(t, y, yp, res, ud):
    \"\"\"Per block: M Y' - L F(Y), then M S' - L (A S + b) for each sensitivity column.\"\"\"
    P = ud[0]
    G = ud[2]
    ud[1][{_N_RES}] += 1
    m = P.shape[0]
    n = y.shape[0] // m
    nc = n // {N_STATE} - 1
    for k in range(m):
        p = P[k]
        b = n * k
        scale = p[_LEN]
        F = rhs({args})
{unpack_f}
        if not math.isfinite({finite}):
            raise FloatingPointError("non-finite residual")
{res_state}
        if G.shape[0] > 0:  # watched events: the smallest value of each guard IDA has evaluated
            g = _guards(y, b, p)
            for i in range({n_ev}):
                if g[i] < G[{n_ev} * k + i]:
                    G[{n_ev} * k + i] = g[i]
        if nc > 0:
            A = _state_jac(y, b, p)
            B = jac_p({args})
{unpack_b}
            for c in range(nc):
                o = b + {N_STATE} * (c + 1)
                for i in range({N_STATE}):
                    acc = 0.0
                    for j in range({N_STATE}):
                        acc += A[{N_STATE} * i + j] * y[o + j]
                    res[o + i] = _MASS[i] * yp[o + i] - scale * acc
                if p[_PCOL] != 0.0 and c == nc - 1:  # the pressure column: forcing dF/d(pressure)
{forcing}


def jacobian(t, y, yp, rr, cj, JJ, ud):
    \"\"\"Newton matrix dres/dy + cj dres/dy': per block -L A + cj M for the state and each column.

    Block diagonal; the entries outside the blocks stay at the zeros scikit-sundae allocated.
    \"\"\"
    P = ud[0]
    ud[1][{_N_JAC}] += 1
    m = P.shape[0]
    n = y.shape[0] // m
    for k in range(m):
        p = P[k]
        b = n * k
        scale = p[_LEN]
        A = _state_jac(y, b, p)
        for o in range(b, b + n, {N_STATE}):
            for i in range({N_STATE}):
                for j in range({N_STATE}):
                    JJ[o + i, o + j] = -scale * A[{N_STATE} * i + j]
                JJ[o + i, o + i] += cj * _MASS[i]


def _guards(y, b, p):
    \"\"\"The failure-event quantities of the block at b ({n_ev}), positive while the state is physical.\"\"\"{guards}

def events(t, y, yp, ev, ud):
    \"\"\"The terminal failure events of the region per block ({n_ev} each), decreasing through zero.\"\"\"
    P = ud[0]
    ud[1][{_N_EV}] += 1
    m = P.shape[0]
    n = y.shape[0] // m
    for k in range(m):
        g = _guards(y, n * k, P[k])
        for i in range({n_ev}):
            ev[{n_ev} * k + i] = g[i]


def extras_rows(Y, p):
    \"\"\"The kernels' extras (EXTRAS, {n_x}) at each row of Y (n, 6), p = (pressure, kernel parameters...).\"\"\"
    out = np.empty((Y.shape[0], {n_x}))
    b = 0
    for r in range(Y.shape[0]):
        y = Y[r]
        E = extras({args})
{extras_cols}
    return out
"""


# extra entries of each parameter row after (pressure, kernel parameters...)
_P_PRESSURE_COLUMN, _P_NU_C, _P_LOG_EPS_HALF, _P_LENGTH = 0, 1, 2, 3


@dataclass(frozen=True)
class CompiledRegion:
    """The compiled residual, Newton matrix and events of one region's kernels (IDA callbacks)."""

    residual: Callable
    jacobian: Callable
    events: Callable
    extras_rows: Callable  # (Y (n, 6), (pressure, kernel parameters...)) -> extras (n, len(EXTRAS))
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
        with _between_processes(path.with_suffix(".lock")):
            got = _compile_module(numba, name, path, source, kernels)
        _COMPILED[key] = got
        return got


def load_callbacks(params: Params) -> None:
    """Compile or load the IDA callbacks of every region of params' model (numba's start included, ~0.3 s
    from the cache in a fresh process, once): `ektdae.solver` calls it for the default model when imported,
    so that the first solve of a process costs what a later one does (docs/performance.md, "Start-up")."""
    for region in REGIONS:
        compile_region(region_kernels(region, params), region)


@contextlib.contextmanager
def _between_processes(lock: Path) -> Iterator[None]:
    """Hold an exclusive lock on a file: one process (a pytest-xdist worker, a sweep's pool process)
    compiles a module while the others wait, then load what it cached instead of compiling it again.

    Without the lock the result would be the same (numba writes its cache files to a temporary name and
    renames them, so a reader never sees half a file), only the compilation repeated per process. Where
    there is no fcntl (not POSIX) that is what happens.
    """
    try:
        import fcntl
    except ImportError:
        yield
        return
    with open(lock, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _compile_module(numba, name: str, path: Path, source: str, kernels: ModuleType) -> CompiledRegion:
    """Write the module's source (once), import it, and compile its callbacks (numba's cache beside it)."""
    if not path.exists():  # its name holds the hash of its text
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source)
        os.replace(tmp, path)  # atomic, and under the lock: its time stamp (numba's cache key) stays put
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
    return CompiledRegion(*(compiled[f] for f in _CALLBACKS), n_par)


def _userdata(
    region: str,
    pressure: float | Sequence[float],
    params: Params,
    pressure_column: bool,
    lengths=(1.0,),
    watch: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(parameters, one row per block; call counters; guard minima) handed to the compiled callbacks.

    With watch, the residual keeps the smallest value of each block's failure events it has seen
    (initially +inf); without, the array is empty and the residual skips them.
    """
    lengths = np.asarray(lengths, dtype=float)
    pressures = np.broadcast_to(np.asarray(pressure, dtype=float), lengths.shape)
    kargs = np.asarray(params.kernel_args, dtype=float)
    rows = np.empty((lengths.size, 1 + kargs.size + 4))
    rows[:, 0] = pressures
    rows[:, 1 : 1 + kargs.size] = kargs
    n_par = 1 + kargs.size
    rows[:, n_par + _P_PRESSURE_COLUMN] = 1.0 if pressure_column else 0.0
    rows[:, n_par + _P_NU_C] = params.nu_c
    rows[:, n_par + _P_LOG_EPS_HALF] = math.log(params.eps_i / 2.0)
    rows[:, n_par + _P_LENGTH] = lengths
    n_guards = len(REGIONS[region].event_names) * lengths.size if watch else 0
    return rows, np.zeros(3, dtype=np.int64), np.full(n_guards, math.inf)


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
    max_num_steps: int = MAX_NUM_STEPS,
    sens_atol: float = 1e-6,
) -> SegmentResult:
    """Integrate one region from y_a to y_b starting from the consistent state Y0.

    With sensitivities, the columns are d/d(differential start components) and, if pressure_column,
    d/d(pressure parameter); `sens` holds d Y(y_b) / d(those), a (6, k) matrix. sens_atol is the absolute
    tolerance of the sensitivity components in IDA's error test.
    """
    task = SegmentTask(region, np.asarray(Y0, dtype=float), float(y_a), float(y_b), float(pressure), events)
    steps = min(max_num_steps, MAX_SENS_STEPS) if sensitivities else max_num_steps
    return _integrate_blocks(
        [task], [0], params, sensitivities, pressure_column, rtol, atol, n_out, steps, sens_atol, False
    )[0]


def _start_with_sensitivities(
    region: str, Y0: np.ndarray, pressure: float, params: Params, sensitivities: bool, pressure_column: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The consistent IDA start (y, y') of one segment: the state, then its sensitivity columns."""
    spec = REGIONS[region]
    Yp0 = derivative(region, Y0, pressure, params)
    if not sensitivities:
        return Y0, Yp0
    args = (*Y0.tolist(), pressure, *params.kernel_args)
    kernels = region_kernels(region, params)
    A = np.asarray(kernels.jac(*args)).reshape(N_STATE, N_STATE)
    bp = np.asarray(kernels.jac_p(*args))
    eye = np.eye(N_STATE)
    cols = [eye[i] for i in spec.differential]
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
    return np.concatenate([Y0, *S0]), np.concatenate([Yp0, *Sp0])


def _integrate_blocks(
    tasks: Sequence[SegmentTask],
    task_ids: Sequence[int],
    params: Params,
    sensitivities: bool,
    pressure_column: bool,
    rtol: float,
    atol: float,
    n_out: int | None,
    max_num_steps: int,
    sens_atol: float,
    stacked: bool,
    watch: bool = False,
) -> list[SegmentResult]:
    """One IDA run over tasks of one region and one events setting (one task unless stacked).

    Stacked, each task is a block integrated over t in [0, 1] scaled by its length, so that one callback
    advances them all; the calls of the whole run are reported on the first task's result.

    watch (for tasks with events): instead of IDA's root finding, the residual keeps the smallest value of
    each event quantity at the states IDA evaluates, and the outputs are checked too. If none reached
    zero, no event can have fired, and the result (an end, or a failure such as a step budget) is that
    of a run with root finding (root finding does not change IDA's steps). Else, or when a callback
    raised, the run is repeated with root finding, to stop at the event as before. Root finding called
    the events function after every step, ~0.8 calls per residual call at the floor cost of a callback
    (docs/performance.md).
    """
    region, events = tasks[0].region, tasks[0].events
    watch = watch and events
    spec = REGIONS[region]
    m = len(tasks)
    starts = []
    for task in tasks:
        Y0 = np.asarray(task.Y0, dtype=float)
        if not np.all(np.isfinite(Y0)):
            return [_failed(t.region, t.y_a, np.asarray(t.Y0, float), "failure: non-finite start state") for t in tasks]
        starts.append(_start_with_sensitivities(region, Y0, task.pressure, params, sensitivities, pressure_column))
    n_blk = starts[0][0].size  # 6 states and 6 per sensitivity column
    n_sens = n_blk // N_STATE - 1
    lengths = np.array([t.y_b - t.y_a for t in tasks]) if stacked else np.ones(1)
    y0 = np.concatenate([y for y, _ in starts])
    yp0 = np.concatenate([yp * ell for (_, yp), ell in zip(starts, lengths, strict=True)])  # d/dt = L d/dy
    cb = compile_region(region_kernels(region, params), region)
    userdata = _userdata(region, [t.pressure for t in tasks], params, pressure_column, lengths, watch)
    alg = [spec.algebraic + N_STATE * j for j in range(m * (1 + n_sens))]
    # IDA's error test is a root mean square over all components: over m blocks one block's error could be
    # sqrt(m) times that of its own integration; tightening both tolerances by sqrt(m) keeps each
    # block's error test as strict as alone
    tighten = math.sqrt(m) if stacked else 1.0
    asked = rtol, atol
    rtol, atol = rtol / tighten, atol / tighten
    atol_blk = np.full(n_blk, atol)
    # x = ln(nu_c - nu) and lw = ln w are logarithms: an absolute error rtol in them is a relative error
    # rtol in nu_c - nu and w. With atol 1e-13 there, IDA's error test on lw as w passes 1 (lw = 0) sits on
    # round-off and half the integrations took 40x the steps, depending on the last bit of the start state.
    log_components = (State.X, State.LW) if region == COLLISIONAL else (State.LW,)
    atol_blk[list(log_components)] = max(atol, rtol)
    # the sensitivity columns need ~1e-6 relative accuracy for Newton; a tight atol (1e-10) on them put
    # their round-off into the error test and multiplied the steps up to 10x (docs/performance.md)
    atol_blk[N_STATE:] = max(atol, sens_atol)
    options = dict(
        userdata=userdata,  # (parameters per block, call counters) for the compiled callbacks
        algebraic_idx=alg,  # marks the algebraic rows (IDASetId); the start state is already consistent
        rtol=rtol,  # SUNDIALS default 1e-5 is far too loose for shooting (Tolerances in shooting.py)
        atol=np.tile(atol_blk, m),  # per component, see above
        jacfn=cb.jacobian,  # exact Newton matrix from the generated d rhs / d state, not difference quotients
        # SUNDIALS default 500 is per output interval; long regions need more. With the variational
        # columns the budget is smaller: where they need more, difference quotients are cheaper
        max_num_steps=max_num_steps,  # callers bound it (MAX_SENS_STEPS with the variational columns)
    )
    if m > 1:
        # the Newton matrix is block diagonal (6 x 6 blocks): a band LU with half-bandwidths 5 is exact for
        # it and linear in the number of blocks (dense LU is cubic)
        options.update(linsolver="band", lband=N_STATE - 1, uband=N_STATE - 1)
    n_ev = len(spec.event_names)
    if events and not watch:
        # a fresh partial per integration: scikit-sundae reads the event settings from attributes of the
        # events function and keeps its event records there; the partial adds no Python frame per call
        eventsfn = functools.partial(cb.events)
        eventsfn.terminal = [True] * (n_ev * m)
        eventsfn.direction = [-1] * (n_ev * m)  # the event quantities decrease through zero on failure
        options.update(eventsfn=eventsfn, num_events=n_ev * m)
    # A fresh IDA for every integration: scikit-sundae keeps event records on the events function.
    solver = IDA(cb.residual, **options)
    t_a, t_b = (0.0, 1.0) if stacked else (tasks[0].y_a, tasks[0].y_b)
    # three output points, not two: with two, scikit-sundae steps in one-step mode, where max_num_steps
    # does not bound the work; else uniform output (the kink of L = max(1, ...) in (2.9) makes clustered
    # grids no better)
    tspan = np.linspace(t_a, t_b, 3 if n_out is None else n_out)
    counts = userdata[1]
    with captured_stdout() as printed:
        try:
            sol = solver.solve(tspan, y0, yp0)
        except Exception as exc:  # errors raised from the callbacks (non-finite residual) or invalid input
            sol = None
            message = f"failure: {type(exc).__name__}: {exc}"
    captured = "".join(printed)
    if watch and (sol is None or _guard_reached(cb, sol, userdata)):
        # a guard reached zero (or a callback raised): again with root finding, to stop where the event
        # fires. A run that failed otherwise (a step budget) with every guard positive is the failure the
        # run with root finding would have had, step for step (its last state equal to rounding): it is
        # not repeated
        out = _integrate_blocks(
            tasks, task_ids, params, sensitivities, pressure_column, *asked,
            n_out, max_num_steps, sens_atol, stacked, watch=False,
        )  # fmt: skip
        out[0].nfev += int(counts[_N_RES])  # both runs' calls
        out[0].njev += int(counts[_N_JAC])
        return out
    if sol is None:
        out = [_failed(t.region, t.y_a, np.asarray(t.Y0, float), message) for t in tasks]
    else:
        out = _block_results(tasks, task_ids, sol, lengths, stacked, n_blk, n_sens)
    out[0].nfev, out[0].njev, out[0].nevents = (int(c) for c in counts)
    out[0].captured = captured
    return out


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
            reason, ok = "event: " + ",".join(stopped[k]), True
        elif stopped:
            reason, ok = f"failure: not completed (segment {first_stop} stopped)", False
        elif sol.success:
            reason, ok = "end", True
        else:
            reason, ok = f"failure: {sol.message}", False
        if not np.all(np.isfinite(Y[-1])):
            reason, ok = "failure: non-finite state", False
        sens = None
        if n_sens and ok:
            sens = Yall[-1, b + N_STATE : b + n_blk].reshape(n_sens, N_STATE).T.copy()
        results.append(SegmentResult(task.region, y, Y, Yp, reason, ok, 0, 0, sens))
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
    rtol: float = 1e-10,
    atol: float = 1e-13,
    n_out: int | None = None,
    stacked: bool = True,
    sens_atol: float = 1e-6,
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
    step budget per output interval with sensitivities (at most MAX_SENS_STEPS).
    """
    steps = min(sens_max_steps, MAX_SENS_STEPS) if sensitivities else MAX_NUM_STEPS
    n = len(tasks)
    results: list[SegmentResult | None] = [None] * n
    if stacked:
        groups: dict[tuple[str, bool], list[int]] = {}
        for k, task in enumerate(tasks):
            groups.setdefault((task.region, task.events), []).append(k)
        runs = list(groups.values())
    else:
        runs = [[k] for k in range(n)]
    stopped: int | None = None
    for ids in runs:
        if stopped is not None:
            break
        group = [tasks[k] for k in ids]
        out = _integrate_blocks(
            group, ids, params, sensitivities, True, rtol, atol, n_out, steps, sens_atol, len(ids) > 1,
            watch=watch_events,
        )  # fmt: skip
        if len(ids) > 1 and not any(r.stopped_by_event for r in out) and not all(r.success for r in out):
            out = [
                integrate_segment(
                    t.region,
                    t.Y0,
                    t.y_a,
                    t.y_b,
                    t.pressure,
                    params,
                    sensitivities=sensitivities,
                    rtol=rtol,
                    atol=atol,
                    n_out=n_out,
                    events=t.events,
                    max_num_steps=steps,
                    sens_atol=sens_atol,
                )
                for t in group
            ]
        for k, r in zip(ids, out, strict=True):
            results[k] = r
            if (
                (not r.success or r.stopped_by_event)
                and stopped is None
                and not r.reason.startswith("failure: not completed")
            ):
                stopped = k
    for k, task in enumerate(tasks):
        if results[k] is None:
            results[k] = _failed(
                task.region,
                task.y_a,
                np.asarray(task.Y0, dtype=float),
                f"failure: not completed (segment {stopped} stopped)",
            )
    return results  # type: ignore[return-value]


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
