"""IDA region integration: named terminal events, captured SUNDIALS output, fresh solvers, sensitivities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ektdae import Params
from ektdae._generated import closures as cl
from ektdae.integrate import BED, COLLISIONAL, REGIONS, consistent_start, integrate_segment
from ektdae.shooting import interface_pressures, interface_w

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
    r = integrate_segment(BED, Y0, 0.0, R, P_bed, PRM)
    assert r.success
    assert r.reason == "event: bed_surface"
    assert 0.0 < r.y[-1] < R
    assert r.end[0] == pytest.approx(PRM.nu_c, abs=1e-9)
    # uniform bed pressure along the way: IDA holds nu to ~rtol (1e-9 by default), and p_bed is steep in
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
    Y0, lnP = ordinary_collisional_start()
    r = integrate_segment(COLLISIONAL, Y0, 0.0, R, lnP, PRM, events=False, max_num_steps=5)
    assert not r.success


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
