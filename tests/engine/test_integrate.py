"""IDA region integration: named terminal events, captured SUNDIALS output, fresh solvers, sensitivities."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from ektdae import Params, Tolerances
from ektdae._generated import closures as cl
from ektdae.engine.integrate import (
    BED,
    COLLISIONAL,
    REGIONS,
    SegmentTask,
    compile_region,
    consistent_start,
    integrate_segment,
    integrate_segments,
    kernel_cache_dir,
    region_kernels,
    userdata,
)
from ektdae.model.interface import interface_pressures, interface_w

PRM = Params()
R = 14.0


def dense_collisional_start(P=2.0, nu0=0.6):
    """A collisional flow from a very dense centre at low pressure: nu runs up into nu_c."""
    lnP = math.log(P)
    x0 = math.log(PRM.nu_c - nu0)
    return consistent_start(COLLISIONAL, np.array([x0, 0.0, 0.0, 0.0, 0.0]), lnP, PRM), lnP


def ordinary_collisional_start(P=5.0, nu0=0.3):
    lnP = math.log(P)
    return consistent_start(COLLISIONAL, np.array([math.log(PRM.nu_c - nu0), 0.0, 0.0, 0.0, 0.0]), lnP, PRM), lnP


def bed_start(P=20.0, depth=2.0):
    """A bed from the centreline with w(0) = w_i exp(-depth), under the bed pressure that belongs to P."""
    lw_i = math.log(interface_w(P, PRM))
    _, _, P_bed = interface_pressures(lw_i, PRM)
    return consistent_start(BED, np.array([0.0, 0.0, 0.0, lw_i - depth, 0.0]), P_bed, PRM), P_bed


def test_collisional_event_nu_reaches_nu_c():
    Y0, lnP = dense_collisional_start()
    r = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, PRM)
    assert r.success
    assert r.reason == "event: nu_reaches_nu_c"
    assert r.stopped_by_event
    assert 0.0 < r.y[-1] < R
    # the event fires where nu_c - nu = eps_i / 2
    assert r.end[0] == pytest.approx(math.log(PRM.eps_i / 2), abs=1e-6)


def test_bed_event_bed_surface():
    Y0, P_bed = bed_start()
    assert Y0[0] > PRM.nu_c
    r = integrate_segment(BED, Y0, 0.0, R, P_bed, PRM, rtol=1e-9, atol=1e-12)
    assert r.success
    assert r.reason == "event: bed_surface"
    assert 0.0 < r.y[-1] < R
    assert r.end[0] == pytest.approx(PRM.nu_c, abs=1e-9)
    # uniform bed pressure along the way: IDA holds nu to ~rtol (1e-9 here), and p_bed is steep in
    # nu (relative slope 0.0006 k_n nu / P_bed ~ 40), so the relative pressure error is up to ~rtol * slope
    states = zip(r.Y[:, 0], r.Y[:, 4], strict=True)
    pb = [cl.pressure_bed(nu, math.exp(lw), PRM.e_n, PRM.nu_c, PRM.k_n) for nu, lw in states]
    slope = 0.0006 * PRM.k_n * PRM.nu_c / P_bed
    assert np.max(np.abs(np.array(pb) / P_bed - 1.0)) < 2 * 1e-9 * slope
    assert np.all(np.diff(r.Y[:, 0]) <= 1e-15)


def test_without_events_runs_to_the_end():
    Y0, lnP = ordinary_collisional_start()
    r = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, PRM, events=False, n_out=11)
    assert r.success and r.reason == "end"
    np.testing.assert_allclose(r.y, np.linspace(0.0, R, 11), rtol=0, atol=1e-12)


def test_sundials_output_is_captured(capfd):
    Y0, lnP = ordinary_collisional_start()
    capfd.readouterr()
    r = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, PRM, events=False, n_out=3, max_num_steps=5)
    out, err = capfd.readouterr()
    assert not r.success
    assert r.reason.startswith("failure:")
    assert out == "" and err == ""
    # what SUNDIALS printed is kept on the result instead
    assert "IDASolve" in r.captured


def test_max_num_steps_honoured_on_default_output():
    """Five steps do not reach the wall: the run stops for its budget, after about five residual calls,
    where the default budget integrates the same segment to the end."""
    Y0, lnP = ordinary_collisional_start()
    r = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, PRM, events=False, max_num_steps=5)
    assert not r.success
    assert "max_num_steps" in r.reason
    assert r.y[-1] < R and r.nfev <= 20
    full = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, PRM, events=False)
    assert full.success and full.reason == "end" and full.y[-1] == R and full.nfev > 20


def test_fresh_ida_per_integration():
    Y0, lnP = dense_collisional_start()
    a = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, PRM)
    Yb, P_bed = bed_start()
    bed = integrate_segment(BED, Yb, 0.0, R, P_bed, PRM)
    b = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, PRM)
    bed2 = integrate_segment(BED, Yb, 0.0, R, P_bed, PRM)
    for first, second in ((a, b), (bed, bed2)):
        assert first.reason == second.reason
        assert first.stopped_by_event and second.stopped_by_event
        assert second.y[-1] == first.y[-1]
        np.testing.assert_array_equal(second.end, first.end)


def _fd_sensitivities(region, Y0, y_b, pressure, rel_step=1e-3):
    """Central differences of the end state in the differential start components and the pressure.

    The step is large enough that IDA's step-selection noise (~rtol / step) stays below the O(step^2) error.
    """
    spec = REGIONS[region]
    base = Y0[list(spec.differential)]
    kw = dict(events=False, rtol=1e-12, atol=1e-15)

    def end(diff, pr):
        Ys = consistent_start(region, diff, pr, PRM)
        r = integrate_segment(region, Ys, 0.0, y_b, pr, PRM, **kw)
        assert r.success and r.reason == "end"
        return r.end

    cols = []
    for i in range(len(base)):
        h = rel_step * max(1.0, abs(base[i]))
        up, dn = base.copy(), base.copy()
        up[i] += h
        dn[i] -= h
        cols.append((end(up, pressure) - end(dn, pressure)) / (2 * h))
    h = rel_step * max(1.0, abs(pressure))
    cols.append((end(base, pressure + h) - end(base, pressure - h)) / (2 * h))
    return np.array(cols).T


@pytest.mark.parametrize(
    ("region", "y_b"),
    [(BED, 1.5), (COLLISIONAL, 7.0)],
)
def test_sensitivities_match_finite_differences(region, y_b):
    if region == BED:
        Y0, pressure = bed_start()
    else:
        Y0, pressure = ordinary_collisional_start()
    r = integrate_segment(region, Y0, 0.0, y_b, pressure, PRM, sensitivities=True, events=False, rtol=1e-12, atol=1e-15)
    assert r.success and r.sens.shape == (6, 6)
    fd = _fd_sensitivities(region, Y0, y_b, pressure)
    # compare column by column, relative to the size of each column
    for j in range(6):
        scale = np.max(np.abs(fd[:, j]))
        assert scale > 0.0
        assert np.max(np.abs(r.sens[:, j] - fd[:, j])) <= 1e-5 * scale, (j, r.sens[:, j], fd[:, j])
    # the end state with sensitivities is the end state without them
    plain = integrate_segment(region, Y0, 0.0, y_b, pressure, PRM, events=False, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r.end, plain.end, rtol=1e-9, atol=1e-12)


# --- several segments, compiled callbacks, thread-local capture -------------------------------------


def _python_residual(region, y, yp, pressure, pressure_column=True):
    """The residual of the state and its sensitivity rows straight from the Python kernels."""
    k = region_kernels(region, PRM)
    args = (*y[:6], pressure, *PRM.kernel_args)
    F = np.array(k.rhs(*args), dtype=float)
    A = np.array(k.jac(*args), dtype=float).reshape(6, 6)
    bp = np.array(k.jac_p(*args), dtype=float)
    mass = np.ones(6)
    mass[k.ALGEBRAIC_INDEX] = 0.0
    rows = [mass * yp[:6] - F]
    n_sens = y.size // 6 - 1
    for c in range(n_sens):
        S, Sp = y[6 * (c + 1) : 6 * (c + 2)], yp[6 * (c + 1) : 6 * (c + 2)]
        rows.append(mass * Sp - A @ S - (bp if pressure_column and c == n_sens - 1 else 0.0))
    return np.concatenate(rows), -A + 0.7 * np.diag(mass)


def _readonly(a):
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _states_along(region, Y0, pressure, y_b):
    r = integrate_segment(region, Y0, 0.0, y_b, pressure, PRM, n_out=25)
    assert r.success
    return r.Y


@pytest.mark.parametrize("region", [COLLISIONAL, BED])
def test_compiled_callbacks_equal_the_python_kernels(region):
    if region == BED:
        Y0, pressure = bed_start()
        Ys = _states_along(region, Y0, pressure, 1.5)
    else:
        Y0, pressure = dense_collisional_start()  # runs up into nu_c, where ell > 1
        Ys = _states_along(region, Y0, pressure, R)
    k = region_kernels(region, PRM)
    if region == COLLISIONAL:  # both sides of the kink of L = max(1, ell) (2.9) are visited
        ells = [k._ell(*Y, pressure, *PRM.kernel_args) for Y in Ys]
        assert min(ells) < 1.0 < max(ells)
    cb = compile_region(k, region)
    rng = np.random.default_rng(0)
    for Y in Ys:
        for n_sens in (0, 6):
            y = _readonly(np.concatenate([Y, rng.normal(size=6 * n_sens)]))
            yp = _readonly(rng.normal(size=y.size))
            ud = userdata(region, pressure, PRM, True)
            res = np.zeros(y.size)
            cb.residual(0.0, y, yp, res, ud)
            JJ = np.zeros((y.size, y.size))
            cb.jacobian(0.0, y, yp, yp, 0.7, JJ, ud)
            ref_res, ref_block = _python_residual(region, y, yp, pressure)
            np.testing.assert_allclose(res, ref_res, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref_res)))
            for o in range(0, y.size, 6):
                np.testing.assert_allclose(JJ[o : o + 6, o : o + 6], ref_block, rtol=1e-12, atol=1e-12)
            assert np.count_nonzero(JJ) <= (y.size // 6) * 36  # block diagonal
            assert list(ud[1]) == [1, 1, 0]  # one residual and one Jacobian call counted


def _mixed_tasks():
    Yd, lnPd = dense_collisional_start()
    Yo, lnPo = ordinary_collisional_start()
    Yb, P_bed = bed_start()
    return [
        SegmentTask(COLLISIONAL, Yo, 0.0, 3.0, lnPo),
        SegmentTask(BED, Yb, 0.0, 1.0, P_bed, events=False),
        SegmentTask(COLLISIONAL, Yd, 0.0, R, lnPd),  # stops on nu_reaches_nu_c
        SegmentTask(COLLISIONAL, Yo, 3.0, 6.0, lnPo),
    ]


def test_integrate_segments_one_by_one_in_task_order_and_not_completed_after_a_stop():
    tasks = _mixed_tasks()
    results = integrate_segments(tasks, PRM, rtol=1e-9, atol=1e-12, stacked=False)
    assert [r.region for r in results] == [COLLISIONAL, BED, COLLISIONAL, COLLISIONAL]
    assert results[0].success and results[0].reason == "end"
    assert results[1].success and results[1].reason == "end"
    assert results[2].reason == "event: nu_reaches_nu_c"
    assert not results[3].success
    assert results[3].reason == "failure: not completed (segment 2 stopped)"
    t = tasks[1]
    alone = integrate_segment(BED, t.Y0, t.y_a, t.y_b, t.pressure, PRM, rtol=1e-9, atol=1e-12, events=False)
    np.testing.assert_array_equal(results[1].end, alone.end)


def test_integrate_segments_stacked_stop_leaves_the_others_not_completed():
    tasks = _mixed_tasks()
    results = integrate_segments(tasks, PRM, rtol=1e-9, atol=1e-12)
    assert [r.region for r in results] == [COLLISIONAL, BED, COLLISIONAL, COLLISIONAL]
    # the collisional stack (tasks 0, 2, 3) runs first and stops where task 2 reaches nu_c
    assert results[2].success and results[2].reason == "event: nu_reaches_nu_c"
    assert results[2].end[0] == pytest.approx(math.log(PRM.eps_i / 2), abs=1e-6)
    alone = integrate_segment(COLLISIONAL, tasks[2].Y0, 0.0, R, tasks[2].pressure, PRM, rtol=1e-9, atol=1e-12)
    assert results[2].y[-1] == pytest.approx(alone.y[-1], rel=1e-6)
    for k in (0, 1, 3):
        assert not results[k].success
        assert results[k].reason == "failure: not completed (segment 2 stopped)"


#: The tolerances the stacking tests were written at (integrate_segments' defaults before both entry points
#: took `Tolerances()`'s).
AT_1E10 = Tolerances(rtol=1e-10, atol=1e-13, sens_atol=1e-6)


def test_stacked_segments_agree_with_one_by_one():
    """Stacked (one IDA system, t scaled per segment) and one-by-one integrations agree to tolerance level."""
    tasks = [t for t in _mixed_tasks() if t.y_b < R]  # without the one that stops
    ref = integrate_segments(tasks, PRM, rtol=1e-12, atol=1e-15, stacked=False)
    for sens in (False, True):
        one = integrate_segments(tasks, PRM, sensitivities=sens, stacked=False, tol=AT_1E10)
        stacked = integrate_segments(tasks, PRM, sensitivities=sens, tol=AT_1E10)
        for a, b, r in zip(one, stacked, ref, strict=True):
            assert a.success and b.success and b.reason == "end"
            assert b.y[0] == a.y[0] and b.y[-1] == pytest.approx(a.y[-1], rel=1e-14)
            scale = np.maximum(np.abs(r.end), 1.0)
            # IDA's error at rtol 1e-10 is some 1e-9 of the state; stacking must not make it worse than 10x that
            assert np.max(np.abs(b.end - r.end) / scale) < 1e-8
            assert np.max(np.abs(a.end - r.end) / scale) < 1e-8
            np.testing.assert_allclose(b.end_derivative, a.end_derivative, rtol=1e-6, atol=1e-9)
            if sens:
                assert np.max(np.abs(b.sens - a.sens)) <= 1e-4 * np.max(np.abs(a.sens))
    counted = [r.nfev for r in integrate_segments(tasks, PRM)]
    assert counted[0] > 0  # the calls of a stack are reported on its first segment


def test_integrate_segments_sensitivities_match_single_integrations():
    Yo, lnPo = ordinary_collisional_start()
    Yb, P_bed = bed_start()
    tasks = [SegmentTask(BED, Yb, 0.0, 1.5, P_bed, events=False), SegmentTask(COLLISIONAL, Yo, 0.0, 7.0, lnPo)]
    results = integrate_segments(tasks, PRM, sensitivities=True, stacked=False, tol=AT_1E10)
    for task, r in zip(tasks, results, strict=True):
        alone = integrate_segment(
            task.region,
            task.Y0,
            task.y_a,
            task.y_b,
            task.pressure,
            PRM,
            sensitivities=True,
            tol=AT_1E10,
            events=task.events,
        )
        assert r.success and r.sens.shape == (6, 6)
        np.testing.assert_array_equal(r.sens, alone.sens)
        assert r.nfev > 0 and r.njev > 0


def test_capture_is_per_thread(capfd):
    """Concurrent failing integrations in threads each keep their own SUNDIALS messages; nothing leaks."""
    Y0, lnP = ordinary_collisional_start()
    capfd.readouterr()

    def fail(_):
        return integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, PRM, events=False, n_out=3, max_num_steps=5)

    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(fail, range(8)))
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    for r in results:
        assert not r.success
        assert r.captured.count("IDASolve") == 1
    assert type(sys.stdout).__name__ != "_RoutedStdout"  # the stand-in is gone once no capture is active


def test_kernel_cache_dir_honours_the_environment_and_falls_back(tmp_path, monkeypatch):
    chosen = tmp_path / "cache"
    monkeypatch.setenv("EKTDAE_CACHE_DIR", str(chosen))
    assert kernel_cache_dir() == chosen and chosen.is_dir()
    blocked = tmp_path / "file"
    blocked.write_text("")  # a file where the directory should be: not usable
    monkeypatch.setenv("EKTDAE_CACHE_DIR", str(blocked / "sub"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert kernel_cache_dir() == tmp_path / "xdg" / "ektdae"


_COMPILE_BED = """
import sys
from ektdae.engine import integrate as ig
from ektdae.model.params import Params
cb = ig.compile_region(ig.region_kernels(ig.BED, Params()), ig.BED)
hits = sum(sum(f.stats.cache_hits.values()) for f in (cb.residual, cb.jacobian, cb.events, cb.extras_rows))
print(hits)
"""


def test_processes_compiling_into_one_fresh_cache_compile_once(tmp_path):
    """Two processes that start at once on an empty kernel cache (pytest-xdist workers on a fresh clone), on
    numba's just-in-time path (tests/engine/test_aot.py has the ahead-of-time one): one compiles while the
    other waits on the lock, then loads the four callbacks from numba's cache."""
    env = {**os.environ, "EKTDAE_CACHE_DIR": str(tmp_path), "EKTDAE_AOT": "0"}
    procs = [
        subprocess.Popen([sys.executable, "-c", _COMPILE_BED], env=env, stdout=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    hits = sorted(int(p.communicate(timeout=900)[0]) for p in procs)
    assert [p.returncode for p in procs] == [0, 0]
    assert hits == [0, 4]
    assert len(list(tmp_path.glob("ektdae_jit_bed_bed_*.py"))) == 1
