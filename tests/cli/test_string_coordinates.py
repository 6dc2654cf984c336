"""A string coordinate (model) works wherever a number does (issue 16 item 5): sweeps over model (solve and
trace, with --resume and --p), info, compare FILE:model=kt and --select model=kt, plot of R x e_n x model.
The commands run in the test process (tests/cli/conftest.py), the sweeps' workers in their own."""

from __future__ import annotations

from pathlib import Path

import pytest

import ektdae


@pytest.fixture(scope="module")
def folder(tmp_path_factory, cli) -> Path:
    """A solve sweep R x e_n x model and a short trace sweep over model, from the command line."""
    here = tmp_path_factory.mktemp("models")
    proc = cli("sweep", "--R", "5,6", "--e-n", "0.7,0.8", "--p", "2", "--model", "ekt,kt", "--jobs", "2",
               "--quiet", "-o", "v.nc", cwd=here)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    proc = cli("sweep", "--R", "5", "--model", "ekt,kt", "--max-points", "5", "--jobs", "2", "--quiet",
               "-o", "t.nc", cwd=here)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return here


def test_the_sweeps_store_the_model_coordinate(folder):
    v = ektdae.open_dataset(folder / "v.nc")
    assert list(v["model"].values) == ["ekt", "kt"] and v.sizes == {**v.sizes, "R": 2, "e_n": 2, "model": 2}
    t = ektdae.open_dataset(folder / "t.nc")
    assert list(t["model"].values) == ["ekt", "kt"]


@pytest.mark.parametrize("name", ["v.nc", "t.nc"])
def test_info_names_the_models(folder, name, cli):
    proc = cli("info", name, cwd=folder)
    assert proc.returncode == 0, proc.stderr
    assert "model=ekt" in proc.stdout and "model=kt" in proc.stdout


def test_resume_of_a_model_sweep(folder, cli):
    proc = cli("sweep", "--R", "5,6", "--e-n", "0.7,0.8", "--p", "2", "--model", "ekt,kt", "--jobs", "1",
               "--resume", "-o", "v.nc", cwd=folder)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "computed now: 0, reused: 8" in proc.stdout


def test_compare_selects_by_model(folder, cli):
    proc = cli("compare", "v.nc:model=kt,R=5,e_n=0.7", "v.nc:model=ekt,R=5,e_n=0.7", "t.nc:model=kt,point=2",
               cwd=folder)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "model=kt" in proc.stdout and "model=ekt" in proc.stdout
    proc = cli("compare", "--select", "model=kt", "--select", "e_n=0.7", "v.nc:R=5", "v.nc:R=6", cwd=folder)
    assert proc.returncode == 0, proc.stderr
    proc = cli("compare", "v.nc:model=torquato,R=5,e_n=0.7", "v.nc:R=5,e_n=0.7,model=kt", cwd=folder)
    assert proc.returncode == 2 and "model=torquato is not in the file (model: ekt, kt)" in proc.stderr
    proc = cli("compare", "v.nc:model=sideways,R=5,e_n=0.7", "v.nc:R=5,e_n=0.7,model=kt", cwd=folder)
    assert proc.returncode == 2 and "'sideways' is not a known model" in proc.stderr


@pytest.mark.parametrize("name", ["v.nc", "t.nc"])
def test_plot_of_a_model_sweep(folder, name, cli):
    proc = cli("plot", name, "-o", f"{name}.png", cwd=folder)
    assert proc.returncode == 0, proc.stderr
    assert (folder / f"{name}.png").stat().st_size > 1000


def test_a_model_is_selected_by_any_spelling(folder, cli):
    """Found beyond the issue: model=torquato+kt names the same model as kt+torquato (Params' canonical form)."""
    proc = cli("compare", "v.nc:model=KT,R=5,e_n=0.7", "v.nc:model=ekt,R=5,e_n=0.7", cwd=folder)
    assert proc.returncode == 0 and "model kt)" in proc.stdout, proc.stderr
    proc = cli("compare", "v.nc:model=kt+nonsense,R=5,e_n=0.7", "v.nc:R=5,e_n=0.7,model=kt", cwd=folder)
    assert proc.returncode == 2 and "nonsense" in proc.stderr
