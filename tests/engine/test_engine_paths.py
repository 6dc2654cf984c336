"""The engine's shortcuts give the plain paths' results: watched events, compiled extras, sensitivities by pieces."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ektdae
from ektdae import Params
from ektdae.chute import solve as chute
from ektdae.engine import shooting
from ektdae.engine.integrate import (
    COLLISIONAL,
    REGIONS,
    SegmentTask,
    compile_region,
    consistent_start,
    integrate_segments,
    region_kernels,
    userdata,
)

PRM = Params()


def _collisional_task(P: float, nu0: float, y_b: float) -> SegmentTask:
    lnP = math.log(P)
    Y0 = consistent_start(COLLISIONAL, np.array([math.log(PRM.nu_c - nu0), 0.0, 0.0, 0.0, 0.0]), lnP, PRM)
    return SegmentTask(COLLISIONAL, Y0, 0.0, y_b, lnP)


@pytest.mark.parametrize("sensitivities", [False, True])
def test_watched_events_give_the_root_found_results_bit_for_bit(sensitivities):
    # an ordinary flow (no event), a dense one that runs into nu_c (an event), stacked and one by one
    tasks = [_collisional_task(5.0, 0.3, 14.0), _collisional_task(2.0, 0.6, 14.0), _collisional_task(8.0, 0.4, 6.0)]
    for group in (tasks[:1], tasks, [tasks[0], tasks[2]]):
        for stacked in (True, False):
            kw = dict(sensitivities=sensitivities, rtol=1e-11, atol=1e-14, stacked=stacked, n_out=7)
            plain = integrate_segments(group, PRM, watch_events=False, **kw)
            watched = integrate_segments(group, PRM, watch_events=True, **kw)
            for a, b in zip(plain, watched, strict=True):
                assert a.reason == b.reason and a.success == b.success
                np.testing.assert_array_equal(a.y, b.y)
                np.testing.assert_array_equal(a.Y, b.Y)
                if a.sens is not None:
                    np.testing.assert_array_equal(a.sens, b.sens)
    # the dense flow stopped on its event in both modes
    assert integrate_segments(tasks[1:2], PRM, watch_events=True)[0].reason == "event: nu_reaches_nu_c"


def test_a_watched_run_that_fails_fails_as_with_root_finding():
    """A failure with every guard positive (a step budget) is the root-found run's failure, not repeated."""
    task = _collisional_task(5.0, 0.3, 14.0)
    kw = dict(sensitivities=True, sens_max_steps=5, rtol=1e-11, atol=1e-14)
    found = integrate_segments([task], PRM, watch_events=False, **kw)[0]
    watched = integrate_segments([task], PRM, watch_events=True, **kw)[0]
    assert not found.success and "max_num_steps" in found.reason
    assert watched.reason == found.reason and not watched.success
    # the states up to the failure: those of the root-found run, to the last bit but for rounding in the
    # state IDA reports at the failure (1e-16 relative)
    np.testing.assert_array_equal(watched.y, found.y)
    np.testing.assert_allclose(watched.Y, found.Y, rtol=1e-15, atol=0.0)
    assert watched.nfev == found.nfev  # one run, the calls of the root-found one


def test_watched_run_keeps_the_guard_minima_and_skips_root_finding():
    task = _collisional_task(5.0, 0.3, 14.0)
    watched = integrate_segments([task], PRM, watch_events=True)[0]
    assert watched.reason == "end" and watched.nevents == 0  # no events-function calls
    found = integrate_segments([task], PRM, watch_events=False)[0]
    assert found.nevents > 0
    # the residual records the smallest guard values it has seen; without watching, it records nothing
    cb = compile_region(region_kernels(COLLISIONAL, PRM), COLLISIONAL)
    y = task.Y0.copy()
    y.setflags(write=False)
    for watch, size in ((True, len(REGIONS[COLLISIONAL].event_names)), (False, 0)):
        ud = userdata(COLLISIONAL, task.pressure, PRM, True, watch=watch)
        cb.residual(0.0, y, y, np.zeros(6), ud)
        assert ud[2].size == size and np.all(np.isfinite(ud[2]))
        if watch:
            ev = np.empty(size)
            cb.events(0.0, y, y, ev, ud)
            np.testing.assert_array_equal(ud[2], ev)  # the minima of one call are that call's events


@pytest.mark.parametrize("region", ["collisional", "bed"])
def test_compiled_extras_rows_equal_the_python_kernels(region):
    k = region_kernels(region, PRM)
    cb = compile_region(k, region)
    pressure = 0.0 if region == COLLISIONAL else 1.0
    rng = np.random.default_rng(1)
    if region == COLLISIONAL:
        Y = np.column_stack([rng.uniform(-6, 1, 20), rng.normal(size=20), rng.normal(size=20), rng.normal(size=20),
                             rng.uniform(-3, 2, 20), rng.normal(size=20)])  # fmt: skip
    else:
        Y = np.column_stack([rng.uniform(0.59, 0.6, 20), *(rng.normal(size=20) for _ in range(3)),
                             rng.uniform(-3, 2, 20), rng.normal(size=20)])  # fmt: skip
    got = cb.extras_rows(np.ascontiguousarray(Y), np.array([pressure, *PRM.kernel_args]))
    ref = np.array([k.extras(*y.tolist(), pressure, *PRM.kernel_args) for y in Y], dtype=float)
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-300)


def _converged(R: float, **solve_kwargs):
    """The shooting system and unknowns of a converged `ektdae.solve` (what its Dataset is built from)."""
    got = {}
    build = chute.build_record

    def capture(nr, *a, **k):
        got["nr"] = nr
        return build(nr, *a, **k)

    chute.build_record = capture
    try:
        ektdae.solve(R, **solve_kwargs)
    finally:
        chute.build_record = build
    return got["nr"].system, got["nr"].X


def test_sensitivities_by_pieces_across_a_stall_agree_with_difference_quotients(monkeypatch):
    system, X = _converged(14.0, Q=150.0, params=Params(model="torquato"))  # torquato's dense flow
    pieces = []
    original = shooting.ShootingSystem._pieces

    def spy(self, sg, stalled):
        S = original(self, sg, stalled)
        pieces.append((sg, stalled, S))
        return S

    monkeypatch.setattr(shooting.ShootingSystem, "_pieces", spy)
    ev = system.evaluate(X, jac=True)
    assert ev.failure is None
    # the variational integration of the wall segment stalls at torquato's kink (nu = 0.49) ...
    assert pieces, "no integration with the variational equations stalled"
    sg, stalled, S = pieces[0]
    assert not stalled.success and "max_num_steps" in stalled.reason
    assert S is not None and S.shape == (6, len(sg.start) + 1)
    # ... and its sensitivities by pieces are those of difference quotients of the whole segment
    _, S_dq = system._quotients(sg.region, sg.start, sg.pressure, sg.y_a, sg.y_b)  # of the whole segment
    for j in range(S.shape[1]):
        scale = np.max(np.abs(S_dq[:, j]))
        assert np.max(np.abs(S[:, j] - S_dq[:, j])) <= 1e-3 * scale, j
    # the Jacobian then agrees with central differences of the residuals (their noise ~1e-9 / 1e-4)
    h = 1e-4
    J_fd = np.empty_like(ev.J)
    for j in range(len(X)):
        e = np.zeros(len(X))
        e[j] = h * max(1.0, abs(X[j]))
        J_fd[:, j] = (system.evaluate(X + e, jac=False).F - system.evaluate(X - e, jac=False).F) / (2 * e[j])
    assert np.max(np.abs(ev.J - J_fd)) <= 1e-3 * np.max(np.abs(J_fd))


def test_residual_divisors_rescale_a_jacobian_to_other_scales():
    system, X = _converged(14.0, p=20.0)  # with a bed: surface, bed and collisional rows
    lay = system.unknowns
    other = system.scales * np.array([1.0, 3.0, 0.5, 7.0, 1.0, 2.0])
    J_a = system.evaluate(X, jac=True).J
    J_b = shooting.ShootingSystem(system.problem, system.params, system.tol, other).evaluate(X, jac=True).J
    rescaled = J_a * (lay.residual_divisors(system.scales) / lay.residual_divisors(other))[:, None]
    np.testing.assert_allclose(rescaled, J_b, rtol=1e-12, atol=1e-14 * np.max(np.abs(J_b)))
    assert lay.residual_divisors(other).shape == (lay.n,)
