"""A converged solution on the family of one chute (R and material fixed), the one point type of the walks,
the branch labels, the warm start and the trace: its shooting problem and unknowns, the tangent dX/dlnp and
the slope d ln Q / d ln p there, and the predictor of a neighbour along the family.

The tangent is extracted from a Jacobian evaluation in one place (`FamilyPoint.at`, by
`shooting.pressure_tangent`); the predictor (`FamilyPoint.predict`) moves along it, or along the cubic
through the point and the one before it on the family where the caller knows that one (the trace).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..engine.layout import Condition, ShootingProblem
from ..engine.newton import NewtonResult
from ..engine.shooting import Evaluation, pressure_tangent
from ..results.dataset import StoredSolution
from .guess import profile_scales

#: Two points closer than this in ln p are one for the cubic predictor (it divides by their distance).
SAME_POINT_LNP = 1e-12


@dataclass(frozen=True, eq=False)
class FamilyPoint:
    """One converged member of a family with its tangent dX/dlnp and slope d ln Q / d ln p.

    tangent is None (and dlnQ_dlnp NaN) where the Jacobian at the point is singular. nr and ev are how
    it was solved and the Jacobian evaluation at X (None for a point read from a Dataset). plain_calls:
    the residual calls of the costliest integration of a plain evaluation at the point
    (`shooting.ShootingSystem.plain_calls`), the step budget's basis for a neighbour's first Jacobian
    (`walk.step`); None where unknown.
    """

    problem: ShootingProblem
    X: np.ndarray
    scales: np.ndarray  # the residual scales it was solved with (its Jacobian's rows are scaled by them)
    tangent: np.ndarray | None  # dX/dlnp
    dlnQ_dlnp: float
    lnP: float
    Q: float
    nr: NewtonResult | None = None
    ev: Evaluation | None = None
    plain_calls: int | None = None

    @classmethod
    def at(
        cls,
        problem: ShootingProblem,
        X: np.ndarray,
        scales: np.ndarray,
        ev: Evaluation,
        nr: NewtonResult | None = None,
        plain_calls: int | None = None,
    ) -> FamilyPoint:
        """The point at X with the tangent from ev, its Jacobian evaluation there (None, NaN if singular)."""
        try:
            tangent, slope = pressure_tangent(ev)
        except np.linalg.LinAlgError:
            tangent, slope = None, math.nan
        return cls(problem, X, scales, tangent, slope, float(ev.lnP), float(ev.Q), nr, ev, plain_calls)

    @classmethod
    def of(cls, nr: NewtonResult) -> FamilyPoint:
        """A converged result as a point, with the tangent from the driver's Jacobian evaluation at nr.X."""
        if nr.jacobian is None:
            raise ValueError("the Newton result carries no Jacobian evaluation at its solution")
        return cls.at(nr.system.problem, nr.X, nr.system.scales, nr.jacobian, nr, nr.system.plain_calls)

    @classmethod
    def stored(cls, solution: StoredSolution, problem: ShootingProblem) -> FamilyPoint:
        """The solution a Dataset records (`dataset.stored_solution`), as a point of problem's layout."""
        return cls(
            problem,
            solution.unknowns,
            solution.scales,
            solution.tangent,
            solution.dlnQ_dlnp,
            math.log(solution.p),
            solution.Q,
        )

    @property
    def lnQ(self) -> float:
        return math.log(self.Q)

    @property
    def has_bed(self) -> bool:
        return self.problem.has_bed

    @property
    def x0(self) -> float:
        """ln(nu_c - nu(0)) of a fully collisional point."""
        return float(self.X[self.problem.unknowns.index("x0")])

    @property
    def h2(self) -> float:
        return float(self.X[self.problem.unknowns.index("h2")]) if self.has_bed else 0.0

    @property
    def can_predict(self) -> bool:
        """Whether the point has a tangent and a finite slope to predict a neighbour with."""
        return self.tangent is not None and math.isfinite(self.dlnQ_dlnp)

    def dlnp_to_lnQ(self, lnQ: float) -> float:
        """How far in ln p the solution with flow rate exp(lnQ) lies, to first order (0 at a zero slope)."""
        return (lnQ - self.lnQ) / self.dlnQ_dlnp if self.dlnQ_dlnp != 0 else 0.0

    def dlnp_to_x0(self, x0: float) -> float:
        """How far in ln p the fully collisional solution with ln(nu_c - nu(0)) = x0 lies, to first order."""
        i = self.problem.unknowns.index("x0")
        return (x0 - self.x0) / self.tangent[i] if self.tangent[i] != 0 else 0.0

    def dlnp_to(self, condition: Condition) -> float:
        """How far in ln p the solution for condition ("p", "Q" or "x0") lies from this point, to first order."""
        if condition.kind == "p":
            return math.log(condition.value) - self.lnP
        if condition.kind == "Q":
            return self.dlnp_to_lnQ(math.log(condition.value))
        if condition.kind == "x0":
            return self.dlnp_to_x0(condition.value)
        raise ValueError(f"condition {condition.kind!r}: no distance along the family to predict with")

    def predict(self, dlnp: float, previous: FamilyPoint | None = None) -> np.ndarray:
        """The unknowns dlnp further along the family in ln p: along the tangent, or (given the point before
        this one on the family, of the same layout) the cubic through both with their tangents.

        (Hermite extrapolation in ln p.) Its error, ~1e-6 of the scaled residual at steps of 0.05, leaves a
        corrector two quasi-Newton steps (docs/performance.md). Without a tangent, the point's own X.
        """
        if self.tangent is None:
            return self.X
        if previous is None or previous.has_bed != self.has_bed or previous.X.shape != self.X.shape:
            return self.X + dlnp * self.tangent
        h = self.lnP - previous.lnP
        if abs(h) < SAME_POINT_LNP:
            return self.X + dlnp * self.tangent
        t = 1.0 + dlnp / h  # position on the interval [previous, self] = [0, 1]
        h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
        h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
        return h00 * previous.X + h10 * h * previous.tangent + h01 * self.X + h11 * h * self.tangent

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
