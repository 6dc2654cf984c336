"""`SolveError` and the one table of reasons a solve, a trace or a check can fail for."""

from __future__ import annotations

#: reason -> what it means. Every SolveError carries one of these keys in `reason`.
REASONS: dict[str, str] = {
    "no_solution": "no steady solution was found for the given wall pressure or flow rate",
    "above_max_flow_rate": "the flow rate asked for exceeds the maximum steady flow rate Q_max of the chute",
    "no_convergence": "the shooting equations did not converge to their tolerance",
    "guess_failed": "the initial guess could not be integrated across the chute",
    "singular_line": "the state reaches the singular line of (3.11) (see docs/numerics.md; try another eps_i)",
    "numeric_failure": "a numeric failure (overflow, division by zero) inside the model for these parameters",
    "wrong_branch": "the solution found is not on the branch asked for",
    "check_failed": "a returned solution failed its verification (residuals, conservation, ranges)",
    "run_failed": "a run of a study (figure, sweep point) failed",
}


class SolveError(RuntimeError):
    """No verified steady solution was found.

    Parameters
    ----------
    message : str
        What failed and why, with the best residual reached where there is one.
    reason : str
        One of the keys of `ektdae.errors.REASONS`.
    residual : float, optional
        The best max scaled residual of the shooting equations, where Newton ran.

    Examples
    --------
    >>> import ektdae
    >>> try:
    ...     ektdae.solve(5.0, Q=1000.0)
    ... except ektdae.SolveError as exc:
    ...     print(exc.reason)
    above_max_flow_rate
    """

    def __init__(self, message: str, *, reason: str = "no_convergence", residual: float | None = None):
        if reason not in REASONS:
            raise ValueError(f"unknown SolveError reason {reason!r}; known: {', '.join(REASONS)}")
        super().__init__(message)
        self.reason = reason
        self.residual = residual


class Busy(RuntimeError):
    """A store or an output is in use by another ektdae process (ektdae.runs.runner's lock)."""


def one_line(exc: BaseException, limit: int | None = None) -> str:
    """An exception's message on one line (its whitespace collapsed), at most limit characters."""
    text = " ".join(str(exc).split())
    return text if limit is None else text[:limit]
