"""ektdae.runs.runner used directly, as a user's study would: jobs, the store, failures, resume, refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest

import ektdae
from ektdae.runs.runner import run
from ektdae.runs.store import Job, Store


def test_a_study_of_ones_own_runs_stores_and_resumes(tmp_path):
    store = tmp_path / "study"
    jobs = [Job(f"R{R:g}", ektdae.solve, {"R": R, "p": 2.0}, label=f"R = {R:g}") for R in (5.0, 6.0)]
    bad = Job("too_much", ektdae.solve, {"R": 5.0, "Q": 1e6}, record={"why": "above Q_max"})
    out = run([*jobs, bad], store, workers=2, progress=False)
    assert list(out) == ["R5", "R6", "too_much"]
    for job in jobs:
        o = out[job.key]
        assert o.ok and not o.reused and o.wall_time_s > 0
        single = ektdae.solve(job.kwargs["R"], p=2.0)
        np.testing.assert_allclose(float(o.ds.Q), float(single.Q), rtol=1e-12)
        assert float(ektdae.open_dataset(store / f"{job.key}.nc").Q) == float(o.ds.Q)
    failed = out["too_much"]
    assert not failed.ok and failed.reason and failed.message
    rec = json.loads((store / "too_much.failed.json").read_text())
    assert rec["reason"] == failed.reason and rec["why"] == "above Q_max" and rec["key"] == "too_much"

    with pytest.raises(ValueError, match="resume"):
        run(jobs, store, progress=False)
    again = run([*jobs, bad], store, resume=True, workers=1, progress=False)
    assert all(o.reused for o in again.values())
    assert again["too_much"].reason == failed.reason
    assert float(again["R6"].ds.Q) == float(out["R6"].ds.Q)
    assert Store(store).status("too_much", retry_failed=True) is None


def test_duplicate_jobs_run_once_and_bad_arguments_are_refused(tmp_path):
    job = Job("R5", ektdae.solve, {"R": 5.0, "p": 2.0})
    out = run([job, job], tmp_path / "s", workers=1, progress=False)
    assert list(out) == ["R5"]
    for key in ("", ".hidden", "a/b"):
        with pytest.raises(ValueError, match="job key"):
            Job(key, ektdae.solve)
    with pytest.raises(ValueError, match="workers"):
        run([job], tmp_path / "t", workers=0)
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match="not a directory"):
        run([job], tmp_path / "file")



def test_a_stored_result_of_another_model_is_computed_again(tmp_path, caplog):
    """Resume reuses a result only where it holds the job's fingerprint (the model's hash): one computed before
    a change of the model is stale, computed again and logged, never passed off as the current model's."""
    store = tmp_path / "s"
    now = ektdae.Params().kernels.model_hash

    def jobs(model_hash: str) -> list[Job]:
        fp = {"model_hash": model_hash}
        return [Job("a", ektdae.solve, {"R": 5.0, "p": 2.0}, fingerprint=fp),
                Job("b", ektdae.solve, {"R": 5.0, "Q": 1e6}, fingerprint=fp)]  # fmt: skip

    first = run(jobs(now), store, workers=1, progress=False)
    assert first["a"].ok and first["a"].ds.attrs["model_hash"] == now and not first["b"].ok
    assert json.loads((store / "b.failed.json").read_text())["model_hash"] == now
    same = run(jobs(now), store, resume=True, workers=1, progress=False)
    assert same["a"].reused and same["b"].reused

    with caplog.at_level("INFO", logger="ektdae"):
        again = run(jobs("another"), store, resume=True, workers=1, progress=False)
    assert not again["a"].reused and again["a"].ok and not again["b"].reused
    assert f"model_hash {now!r} (now 'another')" in caplog.text
    assert json.loads((store / "b.failed.json").read_text())["model_hash"] == "another"
