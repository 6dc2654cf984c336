"""Integrate one region of the chute with SUNDIALS IDA (scikit-sundae).

A region is a semi-explicit index-1 DAE built from the generated kernels (see symbolic/regions.py):

    collisional flow  state (x, s, u, z, lw, I), x = ln(nu_c - nu), lw algebraic: ln p(nu, w) = ln P
    erodible bed      state (nu, s, u, z, lw, I), nu algebraic: p_bed(nu, w) = P_bed

`integrate_segment` integrates from y_a to y_b with named terminal events, optionally together with the
variational equations that give d(end state)/d(start state, pressure) for the shooting Jacobian.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
from sksundae.ida import IDA

from ._generated import bed as _bed
from ._generated import collisional as _coll
from .params import Params

COLLISIONAL = "collisional"
BED = "bed"
N_STATE = 6
STATE_INDEX = {"v": 0, "s": 1, "u": 2, "z": 3, "lw": 4, "I": 5}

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
    nfev: int
    njev: int
    sens: np.ndarray | None = None  # (6, k) d Y_end / d (differential start states..., pressure)
    captured: str = ""  # what SUNDIALS printed, kept instead of leaking to the terminal
    stats: dict = field(default_factory=dict)

    @property
    def end(self) -> np.ndarray:
        return self.Y[-1]

    @property
    def end_derivative(self) -> np.ndarray:
        return self.Yp[-1]

    @property
    def stopped_by_event(self) -> bool:
        return self.reason.startswith("event:")


@contextlib.contextmanager
def captured_stdout() -> Iterator[list[str]]:
    """Capture SUNDIALS' messages: scikit-sundae print()s them (sys.stdout), C code writes to fd 1."""
    out: list[str] = []
    buf = io.StringIO()
    try:
        fd = os.dup(1)
    except OSError:  # no usable file descriptor 1
        fd = None
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        try:
            sys.stdout.flush()
        except Exception:
            pass
        if fd is not None:
            os.dup2(tmp.fileno(), 1)
        try:
            with contextlib.redirect_stdout(buf):
                yield out
        finally:
            if fd is not None:
                os.dup2(fd, 1)
                os.close(fd)
            tmp.seek(0)
            out.append(buf.getvalue() + tmp.read().decode(errors="replace"))


# --- consistent initial states ------------------------------------------------------------------


def collisional_w(nu: float, P: float, params: Params) -> float:
    """w with p_collisional(nu, w) = P (2.3), in closed form (generated: symbolic/regions.py)."""
    return _coll.w_of_pressure(nu, P, *params.kernel_args)


def collisional_w_from_x(x: float, P: float, params: Params) -> float:
    """As collisional_w, with nu = nu_c - exp(x) (nu is formed in floating point, then G(nu) as usual)."""
    nu = params.nu_c - math.exp(x)
    return collisional_w(nu, P, params)


def bed_nu(w: float, P_bed: float, params: Params) -> float:
    """nu with p_bed(nu, w) = P_bed (2.12): linear in nu (generated: symbolic/regions.py)."""
    return _bed.nu_of_pressure(w, P_bed, *params.kernel_args)


def bed_pressure_at_surface(w_i: float, params: Params) -> float:
    """P_bed = p_bed(nu_c, w_i) (2.12) (generated: symbolic/regions.py)."""
    return _bed.surface_pressure(w_i, *params.kernel_args)


def consistent_start(region: str, diff_state: np.ndarray, pressure: float, params: Params) -> np.ndarray:
    """Full 6-state from the five differential components, solving the algebraic pressure equation.

    diff_state is ordered as REGIONS[region].differential; pressure is ln P (collisional) or P_bed.
    """
    spec = REGIONS[region]
    Y = np.empty(N_STATE)
    Y[list(spec.differential)] = diff_state
    if region == COLLISIONAL:
        Y[4] = math.log(collisional_w_from_x(float(Y[0]), math.exp(pressure), params))
    else:
        Y[0] = bed_nu(math.exp(float(Y[4])), pressure, params)
    return Y


def derivative(region: str, Y: np.ndarray, pressure: float, params: Params) -> np.ndarray:
    """Consistent y' (the algebraic component from its closed-form rate)."""
    k = REGIONS[region].kernels
    args = (*Y.tolist(), pressure, *params.kernel_args)
    F = np.array(k.rhs(*args), dtype=float)
    ex = dict(zip(k.EXTRAS, k.extras(*args), strict=True))
    if region == COLLISIONAL:
        F[4] = ex["dlw"]
    else:
        F[0] = ex["dnu"]
    return F


# --- the DAE ------------------------------------------------------------------------------------


class _Problem:
    """Residual, Jacobian and events of one region, optionally with k sensitivity columns."""

    def __init__(self, region: str, pressure: float, params: Params, n_sens: int, sens_b: np.ndarray | None):
        self.spec = REGIONS[region]
        self.k = self.spec.kernels
        self.pressure = pressure
        self.pargs = params.kernel_args
        self.params = params
        self.mass = np.ones(N_STATE)
        self.mass[self.spec.algebraic] = 0.0
        self.n_sens = n_sens
        self.sens_b = sens_b  # (n_sens, 6) constant parameter forcing of each column
        self.log_eps_half = math.log(params.eps_i / 2.0)

    def _args(self, y):
        return (*y[:N_STATE].tolist(), self.pressure, *self.pargs)

    def residual(self, t, y, yp, res):
        args = self._args(y)
        F = self.k.rhs(*args)
        res[:N_STATE] = self.mass * yp[:N_STATE] - np.asarray(F)
        if self.n_sens:
            A = np.asarray(self.k.jac(*args)).reshape(N_STATE, N_STATE)
            bp = np.asarray(self.k.jac_p(*args))
            S = y[N_STATE:].reshape(self.n_sens, N_STATE)
            Sp = yp[N_STATE:].reshape(self.n_sens, N_STATE)
            forcing = self.sens_b[:, None] * bp[None, :]
            res[N_STATE:] = (self.mass * Sp - S @ A.T - forcing).ravel()

    def jacobian(self, t, y, yp, res, cj, JJ):
        A = np.asarray(self.k.jac(*self._args(y))).reshape(N_STATE, N_STATE)
        block = -A + cj * np.diag(self.mass)
        if self.n_sens:
            # Block-diagonal Newton matrix: the coupling d(A S)/dY of the variational rows is left out
            # (the simultaneous-corrector approximation); Newton converges on the exact residual anyway.
            n = N_STATE * (1 + self.n_sens)
            JJ[:, :] = 0.0
            for j in range(0, n, N_STATE):
                JJ[j : j + N_STATE, j : j + N_STATE] = block
        else:
            JJ[:, :] = block

    def events(self, t, y, yp, ev):
        if self.spec.name == COLLISIONAL:
            x, lw = float(y[0]), float(y[4])
            ev[0] = lw - LW_MIN
            ev[1] = (self.params.nu_c - math.exp(x)) - NU_MIN
            ev[2] = x - self.log_eps_half
            ex = self.k.extras(*self._args(y))
            ev[3] = ex[8] - SINGULAR_RATIO_MIN  # singular_ratio
        else:
            ev[0] = float(y[0]) - self.params.nu_c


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
    prob = _Problem(region, pressure, params, n_sens, sens_b)
    n_tot = N_STATE * (1 + n_sens)
    alg = [spec.algebraic + N_STATE * j for j in range(1 + n_sens)]
    atol_vec = np.full(n_tot, atol)
    atol_vec[N_STATE:] = max(atol, 1e-10)  # sensitivities need less absolute accuracy
    options = dict(
        algebraic_idx=alg,
        rtol=rtol,
        atol=atol_vec,
        jacfn=prob.jacobian,
        max_num_steps=max_num_steps,  # SUNDIALS default 500 is per output interval; long regions need more
    )
    if events:

        def eventsfn(t, y, yp, ev):
            prob.events(t, y, yp, ev)

        n_ev = len(spec.event_names)
        eventsfn.terminal = [True] * n_ev
        eventsfn.direction = [-1] * n_ev
        options.update(eventsfn=eventsfn, num_events=n_ev)
    # A fresh IDA for every integration: scikit-sundae keeps event records on the events function.
    solver = IDA(prob.residual, **options)
    if n_out is None:
        # three output points, not two: with two scikit-sundae steps in one-step mode, where
        # max_num_steps does not bound the work
        tspan = np.linspace(y_a, y_b, 3)
    else:  # uniform output (the kink of L = max(1, ...) in (2.9) makes clustered grids no better)
        tspan = np.linspace(y_a, y_b, n_out)
    with captured_stdout() as printed:
        try:
            sol = solver.solve(tspan, y0, yp0)
        except Exception as exc:  # errors raised from user callbacks or invalid input
            return _failed(region, y_a, Y0, f"failure: {type(exc).__name__}: {exc}")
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
    res = SegmentResult(
        region=region,
        y=t,
        Y=Y[:, :N_STATE].copy(),
        Yp=Yp[:, :N_STATE].copy(),
        reason=reason,
        success=ok,
        nfev=int(getattr(sol, "nfev", 0) or 0),
        njev=int(getattr(sol, "njev", 0) or 0),
        sens=sens,
        captured=captured,
        stats={},
    )
    return res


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
