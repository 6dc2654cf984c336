"""The IDA callbacks built ahead of time (ektdae.engine.aot) are numba's, bit for bit, and load without numba."""

from __future__ import annotations

import logging
import os
import subprocess
import sys

import numpy as np
import pytest
from test_integrate import PRM, R, bed_start, dense_collisional_start

from ektdae.engine import aot
from ektdae.engine.compiled import compile_region, kernel_cache_dir, userdata
from ektdae.engine.integrate import BED, COLLISIONAL, REGIONS, integrate_segment, region_kernels


def _readonly(a):
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _outputs(cb, region, y, yp, pressure, watch):
    """Everything a callback writes or returns at (y, yp): residual, Newton matrix, events, counters, extras."""
    ud = userdata(region, pressure, PRM, True, watch=watch)
    res = np.zeros(y.size)
    cb.residual(0.0, y, yp, res, ud)
    JJ = np.zeros((y.size, y.size))
    cb.jacobian(0.0, y, yp, yp, 0.7, JJ, ud)
    ev = np.empty(len(REGIONS[region].event_names))
    cb.events(0.0, y[:6].copy(), yp[:6].copy(), ev, userdata(region, pressure, PRM, True))
    extras = cb.extras_rows(np.array(y[:6]).reshape(1, 6), np.array([pressure, *PRM.kernel_args]))
    return res, JJ, ev, ud[1], ud[2], extras


@pytest.mark.parametrize("region", [COLLISIONAL, BED])
def test_ahead_of_time_callbacks_equal_numbas_bit_for_bit(region):
    k = region_kernels(region, PRM)
    built, jit = compile_region(k, region, ahead_of_time=True), compile_region(k, region, ahead_of_time=False)
    assert built.ahead_of_time and not jit.ahead_of_time
    if region == BED:
        Y0, pressure = bed_start()
        Ys = integrate_segment(region, Y0, 0.0, 1.5, pressure, PRM, n_out=12).Y
    else:
        Y0, pressure = dense_collisional_start()  # up into nu_c: both sides of the kink of L = max(1, ell)
        Ys = integrate_segment(region, Y0, 0.0, R, pressure, PRM, n_out=12).Y
    rng = np.random.default_rng(3)
    for Y in Ys:
        for n_sens, watch in ((0, False), (6, True)):
            y = _readonly(np.concatenate([Y, rng.normal(size=6 * n_sens)]))
            yp = _readonly(rng.normal(size=y.size))
            got, ref = _outputs(built, region, y, yp, pressure, watch), _outputs(jit, region, y, yp, pressure, watch)
            for a, b in zip(got, ref, strict=True):
                np.testing.assert_array_equal(a, b, strict=True)
    bad = _readonly(np.full(6, np.nan))
    for cb in (built, jit):  # a non-finite residual is an error on both paths, not a silent NaN
        with pytest.raises(FloatingPointError, match="non-finite residual"):
            cb.residual(0.0, bad, bad, np.zeros(6), userdata(region, pressure, PRM, True))


def test_a_failed_build_is_recorded_and_logged(tmp_path, monkeypatch, caplog):
    monkeypatch.setitem(sys.modules, "numba.pycc", None)  # as where numba no longer ships pycc
    with caplog.at_level(logging.WARNING, logger="ektdae"):
        assert aot.build("probe", tmp_path, {}, {}) is None
    assert aot.failed_before("probe", tmp_path)
    assert "ModuleNotFoundError" in (tmp_path / "probe_aot.failed").read_text()
    assert "just-in-time" in caplog.text
    assert aot.load("probe", tmp_path) is None


def test_an_extension_that_does_not_load_is_recorded_and_not_retried(tmp_path, caplog):
    ext = tmp_path / f"probe{aot.SUFFIX}{aot._EXT}"
    ext.write_text("not a shared library")
    with caplog.at_level(logging.WARNING, logger="ektdae"):
        assert aot.load("probe", tmp_path) is None
    assert aot.failed_before("probe", tmp_path) and "ImportError" in (tmp_path / "probe_aot.failed").read_text()
    caplog.clear()
    assert aot.load("probe", tmp_path) is None and not caplog.text  # later: straight to numba, quietly


def test_the_switch_turns_the_ahead_of_time_path_off(monkeypatch):
    monkeypatch.setenv(aot.ENV_SWITCH, "0")
    assert not aot.enabled()
    assert not compile_region(region_kernels(BED, PRM), BED).ahead_of_time
    monkeypatch.delenv(aot.ENV_SWITCH)
    assert aot.enabled()


_COMPILE_BED = """
import shutil, sys, time
from ektdae.engine import aot
from ektdae.engine import integrate as ig
from ektdae.model.params import Params

def build(name, directory, functions, signatures):  # the build, without its ~10 s: the extension built already
    time.sleep(1.0)  # while this process holds the lock
    shutil.copy({built!r}, directory / {ext_name!r})
    return aot.load(name, directory)

aot.build = build
cb = ig.compile_region(ig.region_kernels(ig.BED, Params()), ig.BED)
print(cb.ahead_of_time, "numba" in sys.modules)
"""


def test_processes_on_one_fresh_cache_build_once_and_load_without_numba(tmp_path):
    """Two processes that start at once on an empty kernel cache: one builds the extension (with numba) while
    the other waits on the lock, then imports it without importing numba at all. The build itself is the
    extension this test process built or loaded (its real build is the first solve's on an empty cache)."""
    assert compile_region(region_kernels(BED, PRM), BED, ahead_of_time=True).ahead_of_time
    # the newest: a cache that outlived a change of the kernels also holds the extensions of their earlier digests
    built = max(kernel_cache_dir().glob(f"ektdae_jit_bed_bed_*{aot.SUFFIX}{aot._EXT}"), key=lambda f: f.stat().st_mtime)
    code = _COMPILE_BED.format(built=str(built), ext_name=built.name)
    env = {**os.environ, "EKTDAE_CACHE_DIR": str(tmp_path)}
    env.pop(aot.ENV_SWITCH, None)
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True) for _ in "ab"]
    outs = sorted(p.communicate(timeout=300)[0].split() for p in procs)
    assert [p.returncode for p in procs] == [0, 0]
    assert outs == [["True", "False"], ["True", "True"]]  # both ahead of time; numba imported by one only
    assert [f.name for f in tmp_path.glob(f"*{aot.SUFFIX}*")] == [built.name]  # one extension, no temporary
