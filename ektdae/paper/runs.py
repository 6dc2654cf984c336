"""Which solves and traces the paper's figures need, and how one is computed (with the public API)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import xarray as xr

SECTION_51 = ((147.0, 0.608), (105.0, 0.612), (65.0, 0.616))  # (Q, the paper's nu_bar_total)
MU_CASES = ((0.5, 0.5929), (0.32, 0.6003), (0.1105, 0.6211))  # (mu, the paper's nu_c)
MAT_51 = {"mu": 0.5, "e_n": 0.7, "k_n": 1.2e6}  # section 5.1
E_N_CASES = (0.75, 0.85, 0.95)  # figure 9 (the paper does not list its three values)
K_N_CASES = (3e6, 3e8, 3e12)  # figures 12-13
R_FAMILY = (10.0, 12.0, 14.0, 16.0)  # figures 3-5
VARIANTS = ("ekt", "kt", "torquato", "johnson-jackson")  # closure variants compared (docs/model.md)

#: a quick trace (--quick): coarser steps, stopped earlier on the dense branch
QUICK_TRACE = {"step": 0.3, "Q_end_fraction": 0.35, "max_points": 40}


@dataclass(frozen=True)
class Run:
    """A solve (at Q, on a branch) or a trace of one chute, with the material changed from the defaults."""

    kind: str  # "solve" | "trace"
    R: float
    params: tuple = ()  # sorted (name, value) pairs changed from the defaults
    Q: float | None = None
    branch: str = "high"
    quick: bool = False  # traces only: QUICK_TRACE

    @property
    def name(self) -> str:
        """The run's file name stem in <out>/data/ (and its key in the store)."""
        pp = "_".join(f"{k}{v}" if isinstance(v, str) else f"{k}{v:g}" for k, v in self.params)
        q = f"_Q{self.Q:g}_{self.branch}" if self.kind == "solve" else ""
        return f"{self.kind}_R{self.R:g}{q}{'_' + pp if pp else ''}{'_quick' if self.quick else ''}"

    @property
    def model_hash(self) -> str:
        """The hash of the model the run is computed with (its results record it; a stored one of another
        model is not reused, `runner.Job.fingerprint`)."""
        import ektdae

        return ektdae.Params(**dict(self.params)).kernels.model_hash

    def as_quick(self, quick: bool) -> Run:
        """This run as computed by a quick invocation (traces coarser; solves unchanged)."""
        return replace(self, quick=quick) if self.kind == "trace" else self


def solve_run(R: float, Q: float, branch: str = "high", **params: float | str) -> Run:
    return Run("solve", float(R), tuple(sorted(params.items())), float(Q), branch)


def trace_run(R: float, **params: float | str) -> Run:
    return Run("trace", float(R), tuple(sorted(params.items())))


def compute(run: Run) -> xr.Dataset:
    """One run, with ektdae's public API (a job of ektdae.runs.runner: module level, so that it pickles)."""
    import ektdae

    params = ektdae.Params(**dict(run.params))
    if run.kind == "solve":
        return ektdae.solve(run.R, Q=run.Q, params=params, branch=run.branch)
    return ektdae.trace(run.R, params, **(QUICK_TRACE if run.quick else {}))
