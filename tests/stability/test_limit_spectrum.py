"""The spectrum at the offset's limit, eps_i = 0 (docs/stability.md, "At the offset's limit"; stability/limit.py).

A bed's spectrum at the limit is extrapolated from three fixed offsets at the limit's p; a fully collisional flow
at the limit is analysed as any other. The checks:

* the mass mode is neutral at k = 0 and the kinematic wave travels at dQ/dM of the limit's family, on both
  branches. dQ/dM comes from two limit solves at p (1 +- 1e-4): the limit's own interface conditions, not the
  fixed-offset states the spectrum is extrapolated from, and not the operator;
* the long waves' eigenvalues follow the offset linearly to leading order (the extrapolation's premise), and the
  eigenvalue at a fourth, nearer offset (1.02 times the limit's, solved and analysed on its own at n = 48) lies
  within the estimate;
* the short-wave mode of the high branch, which moves ever faster towards the limit, is not known there, and the
  verdict at its k says "unresolved"; the mutant (every extrapolation taken as known) calls it unstable;
* closure variants: the mass mode and the kinematic wave hold at the limit, and with kt they fail on the mutant
  whose layer pieces have no end (base.LAYER_REACH).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import ektdae
from ektdae import Params
from ektdae.stability import base, limit

R, Q = 14.0, 150.0
KS = [0.0, 1e-6, 1e-3, 1e-2, 0.1]


def _dQ_dM(ds, prm: Params | None = None) -> float:
    """dQ/dM (M = -s(R) = R nu_bar, the mass per unit length) from two limit solves at p (1 +- 1e-4)."""
    p, prm = float(ds.p), prm or Params(eps_i=0.0)
    a, b = (ektdae.solve(R, p=p * (1 + h), params=prm, guess=ds) for h in (1e-4, -1e-4))
    return (float(a.Q) - float(b.Q)) / (float(b.s[-1]) - float(a.s[-1]))


@pytest.fixture(scope="module")
def at_limit():
    out = {}
    for branch in ("high", "low"):
        ds = ektdae.solve(R, Q=Q, branch=branch, params=Params(eps_i=0.0))
        st = ektdae.stability(ds, k=KS, parity="symmetric", modes=5, functions=0, check=True)
        out[branch] = (ds, st)
    return out


@pytest.mark.parametrize("branch", ["high", "low"])
def test_the_mass_mode_and_the_kinematic_wave_hold_at_the_limit(at_limit, branch):
    ds, st = at_limit[branch]
    assert st.attrs["param_eps_i"] == 0.0
    assert bool(int(ds.has_bed)) == (branch == "high")
    assert ("limit_spectrum" in st.attrs) == (branch == "high")  # only a bed is extrapolated
    at0 = st.sel(k=0.0)
    assert abs(float(at0.growth_rate[0])) < 1e-8 and abs(float(at0.frequency[0])) < 1e-8
    assert int(at0.resolved[0]) == 1
    # (the high branch's verdict at k = 0 is "unresolved" at every offset, the default's too: its bed's cluster
    # of modes near -1.7 differs between n and 1.5 n by ~1e-6 relative)
    assert str(at0.verdict.values) == ("neutral" if branch == "low" else "unresolved")
    k = 1e-6
    c = st.phase_speed.sel(k=k).values
    dq_dm = _dQ_dM(ds)
    wave = int(np.nanargmin(np.abs(c - dq_dm)))
    assert c[wave] == pytest.approx(dq_dm, rel=1e-4)
    if branch == "high":
        assert int(st.limit_known.sel(k=k)[wave]) == 1 and int(st.limit_known.sel(k=0.0)[0]) == 1
        assert math.isclose(float(ds.interface_offset) * limit.LIMIT_FACTORS[0],
                            float(st.attrs["limit_offsets"].split("/")[0]), rel_tol=1e-5)  # fmt: skip


def test_the_long_waves_follow_the_offset_linearly_and_a_nearer_offset_agrees(at_limit):
    ds, st = at_limit["high"]
    f = np.array(limit.LIMIT_FACTORS)
    for k in (1e-3, 1e-2):
        g = st.growth_rate_offsets.sel(k=k).values[0]  # the least stable mode at the three offsets
        slope = (g[1] - g[0]) / (f[1] - f[0])
        correction, off_line = abs((f[0] - 1.0) * slope), abs(g[2] - g[0] - (f[2] - f[0]) * slope)
        assert off_line < correction, (k, g)  # the linear term dominates (measured: 0.3 and 0.1 of it)
        assert int(st.limit_known.sel(k=k)[0]) == 1
    nearer = ektdae.solve(R, p=float(ds.p), params=Params(eps_i=1.02 * float(ds.interface_offset)), guess=ds)
    own = ektdae.stability(nearer, k=[1e-3, 1e-2], n=48, parity="symmetric", modes=1, functions=0, check=False)
    for k in (1e-3, 1e-2):
        g_lim, err = float(st.growth_rate.sel(k=k)[0]), float(st.limit_error.sel(k=k)[0])
        g_near, g_own = float(st.growth_rate_offsets.sel(k=k)[0, 0]), float(own.growth_rate.sel(k=k)[0])
        # within the estimate; not always nearer the limit than the nearest state: at k = 1e-3 the growth rate
        # turns back by 1e-6 between 1.05 and 1.02 times the offset (docs/stability.md)
        assert abs(g_own - g_lim) <= err, (k, g_own, g_lim, err, g_near)


def test_the_offset_dependent_short_wave_is_not_known_at_the_limit(at_limit, monkeypatch):
    ds, st = at_limit["high"]
    top = st.sel(k=0.1)
    g = top.growth_rate_offsets.values[0]
    assert g[0] < g[1] < g[2] and g[0] > 0  # growing at each offset, less so towards the limit
    assert int(top.limit_known[0]) == 0 and str(top.verdict.values) == "unresolved"
    # the mutant: every extrapolated eigenvalue known; the verdict then calls the mode unstable at the limit
    monkeypatch.setattr(limit, "LIMIT_RTOL", math.inf)
    mutant = ektdae.stability(ds, k=[0.1], parity="symmetric", modes=5, functions=0, check=False)
    assert str(mutant.verdict.sel(k=0.1).values) == "unstable"


def test_the_command_line_says_it_is_the_limit_and_its_estimate(at_limit):
    from ektdae.cli.stability import summary

    text = summary(at_limit["high"][1])
    assert "at the offset's limit: extrapolated from the offsets" in text and "limit est." in text
    assert "limit est." not in summary(at_limit["low"][1])


def test_other_analyses_refuse_a_bed_at_the_limit(at_limit):
    ds, _ = at_limit["high"]
    with pytest.raises(ValueError, match="limit of the interface offset"):
        ektdae.absolute_instability(ds, k=[0.0, 0.1])


def test_the_estimate_covers_a_sequence_that_curves():
    """The estimate on made-up sequences: exact on a line (its correction), and at least the true error where the
    eigenvalue curves (then the third state's distance from the line), where the correction alone is not."""
    d = np.array(limit.LIMIT_FACTORS) - 1.0
    value, error = limit.extrapolated(0.2 + 0.01 * d)
    assert value == pytest.approx(0.2, abs=1e-15) and error == pytest.approx(0.01 * d[0])
    curved = 0.2 + 0.15 * d - 0.5 * d**2  # flat between the first two states, so the line's correction is ~0
    value, error = limit.extrapolated(curved)
    correction = abs(value - curved[0])
    assert error >= abs(value - 0.2) > correction


def test_a_state_of_the_extrapolation_that_does_not_solve_is_a_clear_error(at_limit, monkeypatch):
    """Below the limit's own offset there is no steady state (docs/model.md): the spectrum says which state failed."""
    ds, _ = at_limit["high"]
    monkeypatch.setattr(limit, "LIMIT_FACTORS", (0.5, 1.2, 1.4))
    with pytest.raises(ektdae.SolveError, match="0.5 times the limit's offset"):
        ektdae.stability(ds, k=[0.0], parity="symmetric", modes=2, functions=0, check=False)


def _variant_holds(model: str, flow_rate: float = Q) -> tuple[dict[float, bool], dict[float, str]]:
    """Whether the mass mode (to 1e-8) and the kinematic wave (to 1e-4 of dQ/dM) hold at the limit with a closure
    variant (R = 14, the high branch), and the verdicts at their k."""
    prm = Params(eps_i=0.0, model=model)
    ds = ektdae.solve(R, Q=flow_rate, branch="high", params=prm)
    assert int(ds.has_bed) == 1
    st = ektdae.stability(ds, k=[0.0, 1e-6], parity="symmetric", modes=3, functions=0, check=True)
    assert "limit_spectrum" in st.attrs
    dq_dm = _dQ_dM(ds, prm)
    c = st.phase_speed.sel(k=1e-6).values
    wave = int(np.nanargmin(np.abs(c - dq_dm)))
    holds = {0.0: abs(float(st.growth_rate.sel(k=0.0)[0])) < 1e-8, 1e-6: abs(c[wave] / dq_dm - 1.0) < 1e-4}
    holds[1e-6] &= int(st.limit_known.sel(k=1e-6)[wave]) == 1 and int(st.resolved.sel(k=1e-6)[wave]) == 1
    said = {k: str(st.verdict.sel(k=k).values) for k in holds}
    said["pieces"] = st.attrs["piece_kinds"]
    return holds, said


@pytest.mark.parametrize(("model", "flow_rate"), [("kt", Q), ("johnson-jackson", 60.0)])
def test_closure_variants_hold_at_the_limit(model, flow_rate):
    """Closure variants with a bed (johnson-jackson's flow has none at Q = 150): the mass mode and the kinematic wave
    at the limit, known and resolved (the wave 3.5e-5 and 1.9e-5 off dQ/dM). torquato and kt+torquato hold too
    (3.3e-6 and 3.6e-5; 30-40 s each, not in the suite: `python docs/tools/limit_variants.py`)."""
    holds, said = _variant_holds(model, flow_rate)
    assert all(holds.values()), (holds, said)
    assert said[1e-6] == "unstable"  # the wave grows like k^2 on the high branch
    if model == "kt":  # no closure switch near the surface: the layer ends inside the first collisional piece
        assert said["pieces"].startswith("b/l/l/c"), said


def test_kt_at_the_limit_without_the_layers_end_is_not_resolved(monkeypatch):
    """The mutant: the layer's pieces to the end of kt's collisional piece at the surface (the whole flow, no closure
    switch near the surface; base.LAYER_REACH = inf, as before the layer had an end). Then the states next to the
    line are not resolved (the wave 8e-4 off dQ/dM at 1.1 times the offset), and the check fails."""
    monkeypatch.setattr(base, "LAYER_REACH", math.inf)
    holds, said = _variant_holds("kt")
    assert not all(holds.values()), (holds, said)
