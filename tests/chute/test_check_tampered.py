"""`ektdae.check` refuses tampered results (issue 16 item 4), and every derived scalar of a solve equals its
own computation from the stored profiles, written here independently of solution.py and check.py."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import ektdae
from ektdae import SolveError
from ektdae.results.dataset import write_netcdf


def _tampered(ds, how):
    bad = ds.copy(deep=True)
    how(bad)
    return bad


def _scale_at_one_point(name, factor):
    def how(d):
        v = d[name].values.copy()
        v[len(v) // 2] *= factor
        d[name].values = v

    return how


def _set(name, value):
    def how(d):
        d[name] = d[name].copy(data=np.asarray(value, dtype=d[name].dtype))

    return how


def _set_attr(key, value):
    def how(d):
        d.attrs[key] = value

    return how


def _del_attr(key):
    def how(d):
        del d.attrs[key]

    return how


def _var_attr(name, key, value):
    def how(d):
        if value is None:
            del d[name].attrs[key]
        else:
            d[name].attrs[key] = value

    return how


TAMPERING = {
    "model_hash changed": _set_attr("model_hash", "0" * 16),
    "model_hash deleted": _del_attr("model_hash"),
    "model_hash of kt": _set_attr("model_hash", ektdae.Params(model="kt").kernels.model_hash),
    "p in Pa": _var_attr("p", "units", "Pa"),
    "y in m": _var_attr("y", "units", "m"),
    "units of nu removed": _var_attr("nu", "units", None),
    "long name of u removed": _var_attr("u", "long_name", None),
    "branch sideways": _set_attr("branch", "sideways"),
    "branch deleted": _del_attr("branch"),
    "has_bed attr deleted": _del_attr("has_bed"),
    "has_bed falsified": lambda d: d.__setitem__("has_bed", 1 - d["has_bed"]),
    "T x 1.5 at one point": _scale_at_one_point("T", 1.5),
    "gamma negated": lambda d: d.__setitem__("gamma", -d["gamma"]),
    "L set to 0": lambda d: d.__setitem__("L", d["L"] * 0),
    "u_slip changed": lambda d: d.__setitem__("u_slip", d["u_slip"] * 1.001),
    "u_centre changed": lambda d: d.__setitem__("u_centre", d["u_centre"] * 1.001),
    "dissipation_bulk changed": lambda d: d.__setitem__("dissipation_bulk", d["dissipation_bulk"] * 1.001),
    "singular_min changed": lambda d: d.__setitem__("singular_min", d["singular_min"] * 0.99),
    "u_bar_coll changed": lambda d: d.__setitem__("u_bar_coll", d["u_bar_coll"] * 1.0001),
    "dlnQ_dlnp +3 on high": _set("dlnQ_dlnp", 3.0),
    "ida_rtol deleted": _del_attr("ida_rtol"),
}


@pytest.mark.parametrize("what", list(TAMPERING))
def test_check_refuses_a_tampered_result(high_14_150, what):
    ds = high_14_150
    assert ds.attrs["branch"] == "high"
    bad = _tampered(ds, TAMPERING[what])
    for name in ds.variables:  # arithmetic drops attrs: keep the schema's except where it is the tampering
        if not what.startswith(("units", "long name", "p in", "y in")) and not bad[name].attrs:
            bad[name].attrs = dict(ds[name].attrs)
    with pytest.raises(SolveError) as err:
        ektdae.check(bad, verify_branch=False)
    assert err.value.reason == "check_failed"
    assert "KeyError" not in str(err.value)


def test_check_cli_exit_codes_are_consistent(high_14_150, tmp_path):
    """A missing attribute is named (exit 3, the verification failed), never a KeyError."""
    for key in ("R", "ida_rtol"):
        bad = high_14_150.copy(deep=True)
        del bad.attrs[key]
        path = write_netcdf(bad, tmp_path / f"no_{key}.nc")
        run = subprocess.run([sys.executable, "-m", "ektdae", "check", str(path)], capture_output=True, text=True)
        assert run.returncode in (2, 3), run.stderr
        assert key in run.stderr and "KeyError" not in run.stderr and "Traceback" not in run.stderr, run.stderr
        codes = {run.returncode}
    assert len(codes) == 1


def _simpson(y, f):
    """Composite Simpson on a grid of pairs of intervals (each segment has an even number of intervals)."""
    h = np.diff(y)
    total = 0.0
    for i in range(0, len(h) - 1, 2):
        h0, h1 = h[i], h[i + 1]
        f0, f1, f2 = f[i], f[i + 1], f[i + 2]
        total += (h0 + h1) / 6 * ((2 - h1 / h0) * f0 + (h0 + h1) ** 2 / (h0 * h1) * f1 + (2 - h0 / h1) * f2)
    return total


@pytest.mark.parametrize("case", ["low_14_150", "high_14_150", "bed_14_p20"])
def test_derived_scalars_from_the_stored_profiles(case, request):
    """Written from the definitions in dataset.VARIABLES, not from solution.py: e.g. u_bar_coll is the mean
    velocity of the collisional flow, the integral of u over (h2, R) divided by h1 = R - h2.

    Both cases here had a bed (Q = 150 on the high branch has one), so the fully collisional branch of each
    assertion never ran, and the bed's dissipation_bulk and nu_bar_coll were not recomputed at all: the low
    branch of Q = 150 is fully collisional, and with a bed the collisional flow starts at the bed surface with
    nu = nu_c - eps_i on its collisional side (ERRATA 5), the rest of its state continuous."""
    ds = request.getfixturevalue(case)
    prm = ektdae.params_of(ds)
    R = float(ds.attrs["R"])
    y, u, nu, w, s = (ds[k].values for k in ("y", "u", "nu", "w", "s"))
    bed = ds["region"].values.astype(str) == "bed"
    assert bed.any() == (case != "low_14_150")
    h2 = float(y[bed][-1]) if bed.any() else 0.0
    coll = y >= h2  # from the bed surface (its point is the bed's last and the collisional flow's first)
    h1 = R - h2
    assert float(ds.h1) == pytest.approx(h1, rel=1e-12)
    assert float(ds.h2) == pytest.approx(h2, abs=1e-12)
    assert float(ds.u_bar_coll) == pytest.approx(_simpson(y[coll], u[coll]) / h1, rel=1e-6)
    assert float(ds.w_bar_coll) == pytest.approx(_simpson(y[coll], w[coll]) / h1, rel=1e-6)
    gamma = ds["gamma"].values.copy()
    nu_coll = nu.copy()
    if bed.any():
        assert float(ds.u_bar) == pytest.approx((_simpson(y[bed], u[bed]) + _simpson(y[coll], u[coll])) / R, rel=1e-6)
        assert float(ds.u_bar_bed) == pytest.approx(_simpson(y[bed], u[bed]) / h2, rel=1e-6)
        # the collisional side of the bed surface: nu = nu_c - eps_i, its shear rate (3.14) and dissipation (2.7)
        i = int(np.flatnonzero(bed)[-1])
        cl, (e_n, eps, k_n, nu_c) = prm.kernels.closures, prm.kernel_args
        nu_i = nu_c - prm.eps_i
        du_i = float(s[i] * cl.contact_factor(nu_i, w[i], nu_c, k_n) / (w[i] * cl.f2(nu_i, e_n, nu_c)))
        gamma_coll = gamma.copy()
        gamma_coll[i] = float(cl.dissipation_collisional(nu_i, w[i], du_i, e_n, eps, nu_c, k_n))
        nu_coll[i] = nu_i
        bulk = _simpson(y[bed], gamma[bed]) + _simpson(y[coll], gamma_coll[coll])
    else:
        assert float(ds.u_bar) == pytest.approx(_simpson(y, u) / R, rel=1e-6)
        assert math.isnan(float(ds.u_bar_bed))
        bulk = _simpson(y, gamma)
    # Simpson's rule on the same points as the package's: equal to rounding. (Forgetting the collisional side
    # of the bed surface is off by 8e-6 in dissipation_bulk and 7e-9 in nu_bar_coll, eps_i = 1e-6.)
    assert float(ds.dissipation_bulk) == pytest.approx(bulk, rel=1e-12)
    assert float(ds.nu_bar_coll) == pytest.approx(_simpson(y[coll], nu_coll[coll]) / h1, rel=1e-12)
    assert float(ds.nu_bar) == pytest.approx(-float(ds.s.values[-1]) / R, rel=1e-6)  # (3.9) integrated
    assert float(ds.u_slip) == u[-1] and float(ds.u_centre) == u[0] and float(ds.nu_centre) == nu[0]
    assert float(ds.w_wall) == w[-1]
    sr = ds["singular_ratio"].values
    assert float(ds.singular_min) <= np.nanmin(sr[~bed]) + 1e-15
    np.testing.assert_allclose(ds["T"].values, w**2, rtol=1e-15)
