"""IDA's callbacks compiled by numba from the generated kernels: the source template, the cache, the compilation.

The residual, Newton matrix and events of a region (`regions.REGIONS`) are written as Python source over
the kernel module's scalar functions (`_wrapper_source`), put into one file named by a hash of the kernel
source, the wrappers and numba's and numpy's versions (in `kernel_cache_dir()`), and compiled once per process
and module (`compile_region`): ahead of time into an extension module beside it, which later processes import
without numba (`aot`), or, where that cannot be built or ``EKTDAE_AOT=0``, with numba's cache beside it. Across
processes one compiles while the others wait and load (`_between_processes`). docs/performance.md has the
measurements.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import inspect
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

from ..model.interface import SEARCH_END
from ..model.params import Params
from ..model.regions import (
    BED,
    COLLISIONAL,
    LW_MIN,
    NU_MIN,
    REGIONS,
    SINGULAR_RATIO_MIN,
    region_kernels,
)
from ..model.state import N_STATE, State
from . import aot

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
N_RES, N_JAC, N_EV = 0, 1, 2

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
    n_ev = len(REGIONS[region].event_names)
    guards = _GUARD_SOURCE[region].format(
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
    n_x = len(kernels.EXTRAS)
    extras_cols = "\n".join(f"        out[r, {i}] = E[{i}]" for i in range(n_x))
    return f"""

# --- compiled wrappers (ektdae.engine.compiled._wrapper_source, region {region}) ---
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
    ud[1][{N_RES}] += 1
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
    ud[1][{N_JAC}] += 1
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
    ud[1][{N_EV}] += 1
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
    ahead_of_time: bool = False  # an extension module built by numba.pycc (`aot`), else numba's dispatchers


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


_COMPILED: dict[tuple[str, str, bool], CompiledRegion] = {}
_COMPILE_LOCK = threading.Lock()


def compile_region(kernels: ModuleType, region: str, *, ahead_of_time: bool | None = None) -> CompiledRegion:
    """Load (or compile) the IDA callbacks of a kernel module; once per process and module.

    Ahead of time by default (`aot`: an extension module built once, imported without numba), else, with
    ``ahead_of_time=False``, ``EKTDAE_AOT=0`` or where that build failed, numba's dispatchers (numba's cache).
    """
    aot_wanted = aot.enabled() if ahead_of_time is None else ahead_of_time
    key = (kernels.__name__, region, aot_wanted)
    got = _COMPILED.get(key)
    if got is not None:
        return got
    with _COMPILE_LOCK:
        got = _COMPILED.get(key)
        if got is not None:
            return got
        source = Path(inspect.getsourcefile(kernels)).read_text() + _wrapper_source(kernels, region)
        digest = hashlib.sha256((source + _numba_release() + np.__version__).encode()).hexdigest()[:16]
        name = f"ektdae_jit_{kernels.__name__.rsplit('.', 1)[-1]}_{region}_{digest}"
        path = kernel_cache_dir() / f"{name}.py"
        n_par = len(inspect.signature(kernels.rhs).parameters) - N_STATE
        got = _ahead_of_time(name, path, source, n_par) if aot_wanted else None
        if got is None:
            import numba  # here, not at import: `import ektdae` stays fast

            with _between_processes(path.with_suffix(".lock")):
                got = _compile_module(numba, name, path, source, n_par)
        _COMPILED[key] = got
        return got


def region_extras(Y: np.ndarray, region: str, params: Params) -> dict[str, np.ndarray]:
    """The region's `extras` kernel (nu, w, p, the rates, the singular ratio, ...) at the states Y (rows), by
    name. The pressure argument enters only the algebraic residual, not these physical values."""
    k = region_kernels(region, params)
    pressure = 0.0 if region == COLLISIONAL else 1.0
    rows = compile_region(k, region).extras_rows(np.ascontiguousarray(Y, dtype=float),
                                                 np.array([pressure, *params.kernel_args], dtype=float))  # fmt: skip
    return {name: rows[:, j] for j, name in enumerate(k.EXTRAS)}


def _numba_release() -> str:
    """numba's version file (its text), found without importing numba: part of every module's name (with
    numpy's version, whose C interface an extension module links), so that another numba never loads code
    compiled by this one."""
    spec = importlib.util.find_spec("numba")
    version_file = Path(spec.origin).with_name("_version.py") if spec and spec.origin else None
    if version_file is None or not version_file.is_file():
        import numba

        return numba.__version__
    return version_file.read_text()


def _ahead_of_time(name: str, path: Path, source: str, n_par: int) -> CompiledRegion | None:
    """The callbacks from the module's extension (`aot`), built first if absent; None where it cannot be."""
    callbacks = aot.load(name, path.parent)
    if callbacks is None and not aot.failed_before(name, path.parent):
        with _between_processes(path.with_suffix(".lock")):
            callbacks = aot.load(name, path.parent)  # another process may have built it while this one waited
            if callbacks is None and not aot.failed_before(name, path.parent):
                import numba

                ns = _wrapper_namespace(numba, name, path, source, cache=False)
                callbacks = aot.build(name, path.parent, {f: ns[f] for f in _CALLBACKS}, _signatures())
    return None if callbacks is None else CompiledRegion(*callbacks, n_par, ahead_of_time=True)


def load_callbacks(params: Params) -> None:
    """Compile or load the IDA callbacks of every region of params' model (a few ms from their extension
    modules; numba's start and its cache, ~0.5 s, where they are not built ahead of time), once per process:
    `ektdae.solver` calls it for the default model when imported, so that the first solve of a process costs
    what a later one does (docs/performance.md, "Start-up")."""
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


def _wrapper_namespace(numba, name: str, path: Path, source: str, cache: bool) -> dict:
    """Write the module's source (once), import it, and make its helper functions numba functions (compiled
    lazily, only what the callbacks use); its namespace."""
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
            ns[fname] = numba.njit(cache=cache)(f)
    return ns


def _compile_module(numba, name: str, path: Path, source: str, n_par: int) -> CompiledRegion:
    """The module's callbacks as numba dispatchers (numba's cache beside the module)."""
    ns = _wrapper_namespace(numba, name, path, source, cache=True)
    # eager, for exactly the array kinds IDA passes: loaded from numba's cache after the first run
    sigs = _signatures()
    compiled = {fname: numba.njit(sigs[fname], cache=True)(ns[fname]) for fname in _CALLBACKS}
    return CompiledRegion(*(compiled[f] for f in _CALLBACKS), n_par)


def userdata(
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
    # the nu_reaches_nu_c event: half the offset (the limit, eps_i = 0: past its floor the singular line stops first)
    rows[:, n_par + _P_LOG_EPS_HALF] = math.log((params.eps_i or SEARCH_END) / 2.0)
    rows[:, n_par + _P_LENGTH] = lengths
    n_guards = len(REGIONS[region].event_names) * lengths.size if watch else 0
    return rows, np.zeros(3, dtype=np.int64), np.full(n_guards, math.inf)
