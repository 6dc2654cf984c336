"""Every plane-shear solve ends in bounded time with a result or a SolveError: Torquato's g0, whose kink at
nu = 0.49 stalled the variational integrations (400 s inside IDA before), wide gaps (H = 100 ran 250 s and H = 200
failed after 468 s), a budget of IDA calls for everything a solve tries, and a stall near nu_c that says what
to change (ImposedWall(u=0.33, T=1e-8) failed with "wall_condition_2 = 3.49e-08" and nothing to act on)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ektdae
from ektdae import Params, SolveError, Tolerances
from ektdae.plane_shear import ImposedWall, check_plane_shear, solve_plane_shear
from ektdae.plane_shear import newton as ps_newton
from ektdae.plane_shear.problem import Case, as_plane_shear, default_segments, stall_hint

FRICTIONLESS = dict(mu=0.0, nu_c=0.636, e_n=0.8, k_n=1e6, theta=math.pi / 6)
#: IDA residual calls these cases take (measured: 4.6e4 for Torquato at H = 18, 1.1e5 for H = 200); before, one
#: Torquato Jacobian alone spent the step budget of 40 000 steps per segment, again at every trial step
CALLS = 2e5


@pytest.mark.parametrize("wall", ["bumpy", ImposedWall(0.33, 0.00435)], ids=["bumpy", "imposed"])
def test_torquato_plane_shear_solves_within_its_budget(wall):
    ds = solve_plane_shear(18.0, 0.447, Params(**FRICTIONLESS, model="torquato"), wall)
    assert ds.attrs["ida_residual_calls"] < CALLS
    assert float(ds["nu_centre"]) > 0.49  # the kink lies inside the gap: the integrations cross it
    check_plane_shear(ds)


@pytest.mark.parametrize("H", [100.0, 200.0])
def test_wide_gaps_solve_by_continuation_in_the_gap(H):
    """The gaps DEM comparisons use: one shooting segment per 4.5 d, reached from H / 2 (in turn from H = 25)."""
    ds = solve_plane_shear(H, 0.447, Params(**FRICTIONLESS))
    assert ds.attrs["segments"] == default_segments(H) >= H / 9
    assert "continuation" in ds.attrs["start"] and ds.attrs["ida_residual_calls"] < CALLS
    assert float(ds["nu_centre"]) > 0.447 > float(ds["nu"].values[-1])  # a dense core, dilute walls
    check_plane_shear(ds)


def test_a_spent_budget_is_a_solve_error(monkeypatch):
    monkeypatch.setattr(ps_newton, "MAX_RESIDUAL_CALLS", 2000)
    with pytest.raises(SolveError, match="budget of 2000 IDA residual calls") as err:
        solve_plane_shear(18.0, 0.447, Params(**FRICTIONLESS, model="torquato"))
    assert err.value.reason == "no_convergence"


def test_a_nearly_jammed_wall_says_what_to_change_and_the_advice_works():
    """T = 1e-8 at the wall of a narrow gap (H = 8, e_n = 0.7) puts the flow there within 5e-6 of nu_c and Newton
    fails: the message names the cause and what to change, and a larger T converges."""
    params = Params(**{**FRICTIONLESS, "e_n": 0.7})
    with pytest.raises(SolveError) as err:
        solve_plane_shear(8.0, 0.447, params, ImposedWall(u=0.33, T=1e-8))
    said = str(err.value)
    assert "of nu_c = 0.636, where g0 diverges" in said and "T = 1e-08 U^2 jams" in said and "a larger T" in said
    ektdae.check(solve_plane_shear(8.0, 0.447, params, ImposedWall(u=0.33, T=1e-6)))


def test_a_stall_at_the_noise_of_the_integrations_says_so():
    """At H = 18 the same wall (e_n = 0.7) stalls at max |F| = 5.18e-9, just above root_tol = 5e-9, with the flow
    within 1.8e-5 of nu_c (measured; 12 s, not repeated here): the message then names the noise and the looser
    root_tol too, which converges (Tolerances(root_tol=2e-8): 49 iterations, 11 s); far from the noise, or from
    jamming, it does not."""
    case = Case(9.0, 0.447, ImposedWall(u=0.33, T=1e-8), as_plane_shear(Params(**FRICTIONLESS)), np.zeros(4),
                Tolerances())  # fmt: skip
    said = stall_hint(case, 5.18e-9, 1.8e-5)
    assert "noise reaches root_tol = 5e-09" in said and "Tolerances(root_tol=...)" in said and "a larger T" in said
    assert "noise" not in stall_hint(case, 0.08, 1.8e-5) and stall_hint(case, 5.18e-9, 0.05) == ""


def test_the_case_of_the_issue_now_solves():
    ds = solve_plane_shear(18.0, 0.447, Params(**FRICTIONLESS), ImposedWall(u=0.33, T=1e-8))
    assert float(ds["T_wall"]) == pytest.approx(1e-8, rel=1e-8)
