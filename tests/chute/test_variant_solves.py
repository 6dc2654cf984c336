"""Every closure variant solves the section 5.1 case and the R = 14, Q = 150 pair of branches, and its
solutions pass the solver's identities (issue 10)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ektdae
from ektdae import Params

MODELS = ("ekt", "kt", "torquato", "johnson-jackson", "kt+torquato")
SECTION_51 = dict(mu=0.5, e_n=0.7, k_n=1.2e6)

_CACHE: dict = {}


def solved(model: str, case: str):
    key = (model, case)
    if key not in _CACHE:
        if case == "s51":
            _CACHE[key] = ektdae.solve(20.0, Q=105.0, params=Params(model=model, **SECTION_51))
        else:
            _CACHE[key] = ektdae.solve(14.0, Q=150.0, branch=case, params=Params(model=model))
    return _CACHE[key]


@pytest.mark.slow
@pytest.mark.parametrize("case", ["s51", "high", "low"])
@pytest.mark.parametrize("model", MODELS)
def test_variant_solves_with_the_solver_identities(model, case):
    ds = solved(model, case)
    # residuals re-integrated, wall conditions, I(R) = Q, s(R) = -R nu_bar, ranges; not the branch label again,
    # which the solve verified on the family as it returned (a walk that costs 4-9 s through Torquato's kink;
    # tests/chute/test_branch_labels.py checks the labels from the outside)
    ektdae.check(ds, verify_branch=False)
    assert ds.attrs["param_model"] == model
    assert ds.attrs["model_hash"] == Params(model=model).kernels.model_hash
    Q = 105.0 if case == "s51" else 150.0
    assert float(ds.Q) == pytest.approx(Q, rel=1e-8)
    R = float(ds.attrs["R"])
    assert -float(ds.s[-1]) == pytest.approx(R * float(ds.nu_bar), rel=1e-6)
    if case != "s51":
        assert ds.attrs["branch"] == case
    if case == "low":
        assert int(ds["has_bed"]) == 0


@pytest.mark.slow
def test_the_variants_differ_where_they_should():
    """kt equals ekt in the dilute flow (L = 1 there) and differs with a bed; the others differ."""
    ekt_low, kt_low = solved("ekt", "low"), solved("kt", "low")
    assert float(kt_low.p) == pytest.approx(float(ekt_low.p), rel=1e-7)
    assert float(ekt_low["L"].max()) == pytest.approx(1.0)  # the max of (2.9) never switches
    dense = {m: solved(m, "s51") for m in MODELS}
    ps = [float(d.p) for d in dense.values()]
    assert len({round(p, 6) for p in ps}) == len(MODELS)


def test_unknown_model_is_refused_in_the_api_and_the_cli(capsys):
    with pytest.raises(ValueError, match="not a known model"):
        ektdae.solve(5.0, p=2.0, params=Params(model="nope"))
    from ektdae.cli.app import main

    assert main(["solve", "--R", "5", "--p", "2", "--model", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a known model" in err[0]


def test_model_is_a_sweep_dimension():
    sw = ektdae.sweep({"R": [5.0], "model": ["ekt", "kt"]}, kind="solve", p=2.0, jobs=1, progress=False)
    assert list(sw["model"].values) == ["ekt", "kt"]
    assert sw["model"].attrs["long_name"].startswith("closure variant")
    single = ektdae.solve(5.0, p=2.0, params=Params(model="kt"))
    assert float(sw["Q"].sel(model="kt").squeeze()) == pytest.approx(float(single.Q), rel=1e-8)
    assert np.all(np.isfinite(sw["Q"].values)) and not math.isnan(float(sw["Q"].sel(model="ekt").squeeze()))
