"""Over the physical ranges, every solve(p=...) is a verified answer or a clear no (issue 12), a cold solve for
the flow rate it found finds the same solution on one of its two branches, and most of them are answers
(MIN_SOLVED): before, a solver that refused every case passed."""

from __future__ import annotations

import math
import os
from collections import Counter

import pytest
from hypothesis import HealthCheck, Phase, event, given, settings
from hypothesis import strategies as st

import ektdae
from ektdae import Params, SolveError

N_EXAMPLES = int(os.environ.get("EKTDAE_PROPERTY_EXAMPLES", "50"))  # at least 50 in the suite

cases = st.fixed_dictionaries(
    {
        "e_n": st.floats(0.6, 1.0),
        "mu": st.floats(0.0, 0.8),
        "log10_k_n": st.floats(5.0, 12.0),
        "R": st.floats(5.0, 40.0),
        "log10_p": st.floats(-1.0, 2.0),
    }
)


def _params(c) -> Params | None:
    try:
        return Params(e_n=c["e_n"], mu=c["mu"], k_n=10.0 ** c["log10_k_n"])
    except ValueError:
        return None  # outside what the model accepts (e.g. nu_c(mu) >= 0.64): refused clearly


#: what the examples came to: solved (and found again), refused by the solver, refused by Params
OUTCOMES: Counter[str] = Counter()


@settings(
    max_examples=N_EXAMPLES,
    deadline=None,
    derandomize=True,  # the same examples on every run: CI is reproducible
    phases=(Phase.explicit, Phase.generate),  # no shrinking: each example costs seconds (a shrink took 5 min)
    suppress_health_check=[HealthCheck.too_slow],
)
@given(cases)
def _verified_or_refused(c):
    prm = _params(c)
    if prm is None:
        event("parameters refused by Params")
        OUTCOMES["params"] += 1
        return
    R, p = c["R"], 10.0 ** c["log10_p"]
    try:
        ds = ektdae.solve(R, p=p, params=prm)
    except (SolveError, ValueError) as exc:
        assert str(exc)  # a clear no: a message, never a bare arithmetic error
        event(f"solve(p) refused: {getattr(exc, 'reason', 'ValueError')}")
        OUTCOMES["refused"] += 1
        return
    event(f"solve(p) returned ({'bed' if int(ds['has_bed']) else 'no bed'})")
    ektdae.check(ds)  # solve checked it too; this is the same check from the outside
    assert float(ds.p) == pytest.approx(p, rel=1e-9)
    Q = float(ds.Q)
    first = "low" if float(ds["dlnQ_dlnp"]) > 0 else "high"
    found = []
    for branch in (first, "high" if first == "low" else "low"):
        try:
            other = ektdae.solve(R, Q=Q, params=prm, branch=branch)
        except SolveError as exc:
            found.append(f"{branch}: {exc.reason}: {exc}")
            continue
        found.append(f"{branch}: p = {float(other.p):.10g}")
        if math.isclose(float(other.p), p, rel_tol=1e-6):
            event(f"found again on the {branch} branch")
            assert math.isclose(float(other.nu_bar), float(ds.nu_bar), rel_tol=1e-6)
            OUTCOMES["solved"] += 1
            return
        if int(other["has_bed"]) != int(ds["has_bed"]) and math.isclose(float(other.Q), Q, rel_tol=1e-6):
            # A second steady state at the same Q and on the same side of the fold: one with a bed, one without
            # (the bed and no-bed families overlap near the onset where the offset's pressure jump is large, e.g.
            # e_n = 0.60, k_n = 1e12, R = 22.4, Q = 185.2: no bed at p = 3.995, a bed at p = 3.976). Both are
            # verified; the cold solve's answer is the other one, so the flow rate does not name one state here.
            ektdae.check(other)
            event("two steady states at this Q on one branch: with and without a bed")
            OUTCOMES["two states"] += 1
            return
    pytest.fail(f"no cold solve(Q={Q:.10g}) found p = {p:.10g}: " + "; ".join(found))


#: The smallest fraction of the examples that Params accepts which must solve. Every refusal is a clear no, but a
#: solver that refused everything passed that alone. Measured on the 50 derandomised examples: 10 refused by
#: Params, 38 of the other 40 solved and found again (0.95), 2 refused by the solver.
MIN_SOLVED = 0.9


@pytest.mark.slow
def test_solve_given_p_is_verified_or_refused():
    OUTCOMES.clear()
    _verified_or_refused()
    accepted = OUTCOMES["solved"] + OUTCOMES["two states"] + OUTCOMES["refused"]
    assert accepted and OUTCOMES["solved"] + OUTCOMES["two states"] >= MIN_SOLVED * accepted, dict(OUTCOMES)
    assert OUTCOMES["two states"] <= 0.1 * accepted, dict(OUTCOMES)  # the exception, not the rule

