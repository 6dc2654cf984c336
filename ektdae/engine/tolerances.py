"""`Tolerances`: the accuracy of the integrations and of the shooting equations."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    """Accuracy of one solve.

    Parameters
    ----------
    rtol, atol : float
        IDA's relative and absolute tolerances. SUNDIALS' default rtol 1e-5 is far too loose for
        shooting: the matching equations need integration noise well below their own tolerance.
        The states are O(1e-4 .. 1e3) after the log transforms, hence atol = rtol / 1000. Measured
        (docs/numerics.md): the shooting residuals at a fixed X move by up to ~1e-8 when rtol = 1e-10
        is changed by 10-50 %, by ~1e-9 around rtol = 1e-11 (for ~1.2x the residual calls).
    root_tol : float
        The largest max |scaled residual| of the shooting equations that is accepted as converged:
        a few times the integration noise at the default rtol.
    sens_atol : float
        IDA's absolute tolerance on the variational (sensitivity) columns that give the exact shooting
        Jacobian. Tight values (1e-10) put their round-off into the error test and multiply the steps;
        the tangent of a family (d ln Q / d ln p at the fold) needs them to ~1e-8 (docs/performance.md).

    Examples
    --------
    >>> import ektdae
    >>> tight = ektdae.Tolerances(rtol=1e-12, atol=1e-15)
    >>> ds = ektdae.solve(5.0, p=2.0, tol=tight)
    >>> ds.attrs["ida_rtol"]
    1e-12
    """

    rtol: float = 1e-11
    atol: float = 1e-14
    root_tol: float = 5e-9
    sens_atol: float = 1e-8

    def __post_init__(self) -> None:
        for name in ("rtol", "atol", "root_tol", "sens_atol"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0.0 < float(v) < 1.0:
                raise ValueError(f"Tolerances.{name} = {v!r} must be a number in (0, 1)")
            object.__setattr__(self, name, float(v))


#: Single shooting only seeds the multiple shooting, which polishes it: a looser tolerance suffices.
GUESS_TOL = Tolerances(rtol=1e-7, atol=1e-10)
