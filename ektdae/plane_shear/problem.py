"""One plane-shear problem: the wall (Richman's bumpy wall or imposed values), the parameters with the
plane-shear kernels, the case (half gap, mean volume fraction, segments) and its segment tasks."""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, replace
from functools import cache

import numpy as np

from .. import _generated
from ..engine.integrate import COLLISIONAL, SegmentTask, consistent_start
from ..engine.tolerances import Tolerances
from ..model.inputs import positive, real
from ..model.params import Kernels, Params, kernels_of
from ..model.state import N_STATE, State
from ..model.walls import wall_jacobian, wall_residuals

GEOMETRY = "plane-shear"


BUMPY = "bumpy"


#: Shooting segments across the half gap (centre plane to wall): at least three, one per SEGMENT_LENGTH (in d).
#: Longer segments make the shooting ill-conditioned on wide gaps (measured at H = 100: 6 segments, 29 Newton
#: iterations in 49 s; 12, 20 in 7 s; 17, 36 in 15 s).
MIN_SEGMENTS = 3
SEGMENT_LENGTH = 4.5


def default_segments(H: float) -> int:
    """The shooting segments of a gap H: one per SEGMENT_LENGTH of the half gap, at least MIN_SEGMENTS."""
    return max(MIN_SEGMENTS, math.ceil(0.5 * H / SEGMENT_LENGTH - 1e-9))


#: Output points per segment of the returned profiles.
N_OUT = 121


#: Newton iterations allowed, and the smallest step fraction of its line search.
MAX_ITER = 60


MIN_STEP = 1e-4


#: The wall speed in the units of velocity U (the walls move at -U/2 and +U/2).
WALL_SPEED = 0.5


#: Newton starts from homogeneous shear whose velocity at a bumpy wall is one of these fractions of the wall
#: speed, in turn until one converges. Only where Newton starts: the solution does not depend on them.
GUESS_WALL_VELOCITY = (0.7, 0.5, 0.3, 0.9)


#: The components a join between two segments holds (s is uniform: it is one unknown for all segments).
JOIN = (State.X, State.U, State.Z, State.I)


@dataclass(frozen=True)
class ImposedWall:
    """Wall values imposed on the flow: u, its mean velocity at the wall relative to the centre plane (in U,
    0 < u <= 1/2: at most the wall's own speed), and T, its granular temperature at the wall (in U^2)."""

    u: float
    T: float

    def __post_init__(self) -> None:
        u = real("wall.u", self.u)
        if not 0.0 < u <= WALL_SPEED:
            raise ValueError(f"wall.u = {self.u!r} must be in (0, 1/2]: the flow's speed at the wall, in U")
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "T", positive("wall.T", self.T, "the granular temperature at the wall, in U^2"))


class PlaneShearParams(Params):
    """Params whose collisional region is that of plane shear (symbolic/regions.py, no gravity): the same
    fields, closures and wall kernels; `kernels.collisional` is the model's plane_shear module."""

    @property
    def kernels(self) -> Kernels:
        return plane_shear_kernels(self.model)


@cache
def plane_shear_kernels(model: str) -> Kernels:
    """The model's kernels with its plane-shear collisional region (MODELS[model]['modules']['plane_shear'])."""
    name = _generated.MODELS[model]["modules"]["plane_shear"]
    module = importlib.import_module(f"{_generated.__name__}.{name}")
    return replace(kernels_of(model), collisional=module)


def as_plane_shear(params: Params) -> PlaneShearParams:
    """The same parameters, for the plane-shear geometry."""
    if isinstance(params, PlaneShearParams):
        return params
    fields_ = {k: getattr(params, k) for k in params.__dataclass_fields__}
    return PlaneShearParams(**fields_)


@dataclass(frozen=True)
class Case:
    """One plane-shear problem: the half gap, the mean volume fraction, the wall, the segments."""

    half_gap: float
    nu_mean: float
    wall: ImposedWall | str
    params: PlaneShearParams
    bounds: np.ndarray  # segment ends, 0 .. H/2
    tol: Tolerances

    @property
    def m(self) -> int:
        return len(self.bounds) - 1


@dataclass(frozen=True)
class Segment:
    """One shooting segment of an iterate: its differential start components (x, s, u, z, I), ln p, ends."""

    start: np.ndarray
    pressure: float
    y_a: float
    y_b: float
    region: str = COLLISIONAL


def segments(case: Case, X: np.ndarray) -> list[Segment]:
    """The segments the unknowns X define, from the centre plane to the wall."""
    x0, s0, lnP = X[:3]
    starts = [np.array([x0, s0, 0.0, 0.0, 0.0])]  # the centre plane: u = 0 (odd), q = 0 (T even), I = 0
    for k in range(case.m - 1):
        x, u, z, I_ = X[3 + 4 * k : 7 + 4 * k]
        starts.append(np.array([x, s0, u, z, I_]))
    ends = zip(case.bounds[:-1], case.bounds[1:], strict=True)
    return [Segment(d, float(lnP), float(a), float(b)) for d, (a, b) in zip(starts, ends, strict=True)]


def segment_tasks(case: Case, X: np.ndarray) -> list[SegmentTask]:
    return [
        SegmentTask(COLLISIONAL, consistent_start(COLLISIONAL, sg.start, sg.pressure, case.params), sg.y_a, sg.y_b,
                    sg.pressure)  # fmt: skip
        for sg in segments(case, X)
    ]


def seen_from_wall(Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The wall state as the chute's wall kernels take it, and d(it)/dY's diagonal.

    The chute's wall is at rest with the flow beside it moving along -s (ERRATA 6: s < 0). Seen from the
    wall at y = H/2, which moves at U/2, the flow's velocity is u - U/2 < 0, so the slip is U/2 - u, and
    the wall exerts the stress -s: (x, -s, U/2 - u, z, lw) is the chute's wall state for the same conditions.
    """
    W = np.array(Y, dtype=float)
    W[State.S] = -Y[State.S]
    W[State.U] = WALL_SPEED - Y[State.U]
    sign = np.ones(N_STATE)
    sign[[State.S, State.U]] = -1.0
    return W, sign


def wall_conditions(case_wall, Y: np.ndarray, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """The two wall residuals at the wall state Y and their gradient (2, 6) in Y."""
    if isinstance(case_wall, ImposedWall):
        F = np.array([Y[State.U] - case_wall.u, Y[State.LW] - 0.5 * math.log(case_wall.T)])
        J = np.zeros((2, N_STATE))
        J[0, State.U] = J[1, State.LW] = 1.0
        return F, J
    W, sign = seen_from_wall(Y)
    return np.array(wall_residuals(W, params)), wall_jacobian(W, params) * sign


#: A stall within this factor of root_tol is the integrations' noise, not a wrong direction.
NOISE_FACTOR = 100.0
#: ... and a flow within this of nu_c (where g0 diverges) is where that noise grows.
NEARLY_JAMMED = 1e-3


def stall_hint(case: Case, residual: float, closest: float) -> str:
    """What to change where Newton fails on a flow that is nearly jammed (nu within NEARLY_JAMMED of nu_c, where
    g0 diverges); where it stalls at the noise of its integrations (within NOISE_FACTOR of root_tol), that
    too. '' for a flow that is not nearly jammed."""
    if not closest < NEARLY_JAMMED:
        return ""
    noise = residual < NOISE_FACTOR * case.tol.root_tol
    cause = (
        f"the imposed wall temperature T = {case.wall.T:g} U^2 jams the layer at the wall; a larger T"
        if isinstance(case.wall, ImposedWall)
        else f"a smaller nu_mean than {case.nu_mean:g}"
    )
    said = f": the flow comes within {closest:.2g} of nu_c = {case.params.nu_c:g}, where g0 diverges"
    if noise:
        said += f" and the integrations' noise reaches root_tol = {case.tol.root_tol:g}"
        cause += ", or tol=ektdae.Tolerances(root_tol=...) a few times larger,"
    return f"{said}; {cause} converges"
