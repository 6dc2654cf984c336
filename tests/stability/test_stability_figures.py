"""The stability figures and REPORT table of `make run` (paper/stability_figures.py), on synthetic spectra."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
import xarray as xr

from ektdae.paper import FIGURES, MAIN_JOB
from ektdae.paper import stability_figures as sf
from ektdae.paper.figures import Results, RunFailed

matplotlib.use("Agg")
K = np.array(sf.K_LINE)


def _spectrum(p: float, h2: float, shift: float) -> xr.Dataset:
    """A stability Dataset of one solve: growth rates shift - k^2 - mode, alternating parities."""
    modes, y = 4, np.linspace(0.0, 14.0, 11)
    g = shift - K[:, None] ** 2 - np.arange(modes)[None, :]
    f = -50.0 * K[:, None] * np.ones(modes)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(K[:, None] > 0, -f / np.where(K[:, None] > 0, K[:, None], 1.0), np.nan)
    par = np.array([["symmetric", "antisymmetric"][m % 2] for m in range(modes)] * len(K)).reshape(len(K), modes)
    data = {
        "growth_rate": (("k", "mode"), g), "frequency": (("k", "mode"), f), "phase_speed": (("k", "mode"), c),
        "parity": (("k", "mode"), par), "converged": ("k", np.ones(len(K), dtype=np.int8)),
        "resolution_difference": (("k", "check"), np.full((len(K), 2), 1e-10)),
    }  # fmt: skip
    for fld in ("nu", "u", "v", "T"):
        data[f"{fld}_mode_re"] = (("k", "lead", "y"), np.broadcast_to(np.sin(y / 14.0 * 3), (len(K), 2, len(y))))
        data[f"{fld}_mode_im"] = (("k", "lead", "y"), np.zeros((len(K), 2, len(y))))
    attrs = {"ektdae_kind": "stability", "R": 14.0, "p": p, "h2": h2, "Q": 150.0, "base_kind": "solve"}
    return xr.Dataset(data, coords={"k": K, "mode": np.arange(modes), "y": y}, attrs=attrs)


@pytest.fixture
def results():
    res = Results({})
    res.stability = {"low": _spectrum(6.16, 0.0, -0.05), "high": _spectrum(19.7, 1.81, 0.02)}
    return res


def test_the_report_table_holds_the_least_stable_mode(results):
    lines = sf.stability_section(results)
    rows = [ln.split("|")[1:-1] for ln in lines if ln.startswith("| low") or ln.startswith("| high")]
    assert len(rows) == 2 * len(sf.K_TABLE)
    for row in rows:
        branch, k, g, c, par, stable = (x.strip() for x in row[:6])
        st = results.stability[branch.split()[0]]
        ik = int(np.argmin(np.abs(K - float(k))))
        assert float(g) == pytest.approx(float(st.growth_rate[ik, 0]), rel=1e-5)
        assert par == "symmetric"
        assert stable == ("no (grows)" if float(g) > 0 else "yes")
        assert c == "-" if float(k) == 0 else float(c) == pytest.approx(50.0, rel=1e-4)


def test_the_figures_draw_and_name_what_is_missing(results):
    for name in ("stability", "stability-modes"):
        fig = sf.STABILITY_FIGURES[name].draw(results)
        assert fig.axes and fig.axes[0].get_lines()
        sf._pyplot().close(fig)  # as `make run` closes each figure it saved
    with pytest.raises(RunFailed, match="map"):
        sf.STABILITY_FIGURES["stability-map"].draw(results)
    assert sf.stability_section(Results({})) == []


def test_registered_for_make_run_but_not_the_main_job():
    assert set(sf.STABILITY_FIGURES) <= set(FIGURES)
    assert not set(sf.STABILITY_FIGURES) & set(MAIN_JOB)
    assert sf._jobs(["2"], Results({})) == []  # other figures alone compute no spectra


def test_a_stored_map_of_other_settings_is_never_reused(monkeypatch):
    """The map's job keys carry its settings and the family's own point indices, so that `make run`'s
    resume cannot put spectra of other wavenumbers or other points (an older K_MAP or MAP_STRIDE) in the map."""
    family = xr.Dataset({"p": ("point", np.linspace(1.0, 9.0, 9))}, attrs={"model_hash": "0123456789abcdef"})
    res = Results({sf.FAMILY: family})

    def keys() -> list[str]:
        return [j.key for j in sf._jobs(["stability-map"], res)]

    now = keys()
    assert all(k.startswith(f"stability_{sf.FAMILY.name}_") for k in now)
    # and a stored map of another model (the family's hash) is stale on resume (runner.Job.fingerprint)
    assert all(j.fingerprint == {"model_hash": "0123456789abcdef"} for j in sf._jobs(["stability-map"], res))
    assert now[0].endswith("_points0-3") and now[-1].endswith("_points8-8")
    monkeypatch.setattr(sf, "K_MAP", sf.K_MAP[:-1])
    assert set(keys()).isdisjoint(now)
    monkeypatch.setattr(sf, "MAP_STRIDE", 3)
    strided = keys()
    assert len(strided) == 1 and strided[0].endswith("_points0-8")  # points 0, 3, 6, 8: the family's indices
    branch = sf._branch_key(sf.LOW)
    monkeypatch.setattr(sf, "K_LINE", sf.K_LINE[:-1])
    assert sf._branch_key(sf.LOW) != branch


def test_a_stored_spectrum_of_another_discretisation_is_never_reused(monkeypatch):
    """The keys carry the discretisation's settings (the default degree and the rule per piece): results of
    an older rule are other jobs on resume."""
    import importlib

    api = importlib.import_module("ektdae.stability.api")
    family = xr.Dataset({"p": ("point", np.linspace(1.0, 9.0, 9))}, attrs={"model_hash": "0123456789abcdef"})
    res = Results({sf.FAMILY: family})
    before = [j.key for j in sf._jobs(["stability-map"], res)], sf._branch_key(sf.HIGH)
    assert "n=32" in api.DISCRETISATION and str(api.DEGREE_LADDER) in api.DISCRETISATION
    monkeypatch.setattr(api, "DISCRETISATION", api.DISCRETISATION.replace("n=32", "n=24"))
    after = [j.key for j in sf._jobs(["stability-map"], res)], sf._branch_key(sf.HIGH)
    assert set(after[0]).isdisjoint(before[0]) and after[1] != before[1]


def test_the_report_says_unresolved_where_the_spectrum_does(results):
    """The REPORT's 'stable' column is the spectrum's verdict: 'unresolved' where n and 1.5 n disagree (it read
    'yes' from the growth rate's sign alone)."""
    st = results.stability["low"]
    words = np.where(K == 1.0, "unresolved", np.where(st.growth_rate[:, 0] > 0, "unstable", "stable"))
    results.stability["low"] = st.assign(verdict=("k", words))
    rows = [ln.split("|")[1:-1] for ln in sf.stability_section(results) if ln.startswith("| low")]
    stable = {float(r[1]): r[5].strip() for r in rows}
    assert stable[1.0] == "unresolved" and stable[0.01] == "yes"


def test_the_report_shows_the_high_branch_at_the_limit_with_its_estimate(results):
    """The limit's spectrum (an extrapolation: stability/limit.py) gets its own rows with the estimate of its least
    stable mode and whether it is known; its job is keyed on the extrapolation's settings too."""
    assert not any(sf.AT_LIMIT in ln for ln in sf.stability_section(results))
    st = _spectrum(19.7, 1.30, 0.02)
    error = np.where(K[:, None] == 0.1, 0.5, 1e-6) * np.ones(st.sizes["mode"])
    st = st.assign(limit_error=(("k", "mode"), error), limit_known=(("k", "mode"), (error < 1e-3).astype(np.int8)),
                   verdict=("k", np.where(K == 0.1, "unresolved", "unstable")))  # fmt: skip
    st.attrs["limit_offsets"] = "4.2e-07/4.6e-07/5.3e-07"
    results.stability[sf.AT_LIMIT] = st
    lines = sf.stability_section(results)
    rows = {float(r[1]): r for r in (ln.split("|")[1:-1] for ln in lines if ln.startswith(f"| {sf.AT_LIMIT}"))}
    assert sorted(rows) == sorted(sf.K_LIMIT)
    assert "limit est. 0.5 (not known)" in rows[0.1][6] and rows[0.1][5].strip() == "unresolved"
    assert "limit est. 1e-06 (known)" in rows[0.01][6]
    assert any("4.2e-07/4.6e-07/5.3e-07" in ln for ln in lines)
    lim = Results({sf.HIGH_LIMIT: xr.Dataset(attrs={"model_hash": "0123456789abcdef"})})
    assert [j.key for j in sf._jobs(["stability"], lim)] == [sf._limit_key()]


def test_the_limits_job_is_keyed_on_the_layers_pieces(monkeypatch):
    """The limit's states lie next to the singular line, where the layer's pieces (stability/base.py) discretise
    them: a stored limit spectrum of another layer rule is another job."""
    from ektdae.stability import base, limit

    before = sf._limit_key()
    for module, name, value in ((base, "LAYER_REACH", np.inf), (base, "BEYOND_RATIO", 3.0),
                                (limit, "LIMIT_FACTORS", (1.1, 1.3, 1.5))):  # fmt: skip
        with monkeypatch.context() as m:
            m.setattr(module, name, value)
            assert sf._limit_key() != before, name
    assert sf._limit_key() == before
