"""The wheel of a fresh checkout: built without deprecation warnings, holding the kernels, py.typed and the
license, and installable into an empty virtual environment whose `ektdae solve` runs."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

import ektdae

ROOT = Path(__file__).resolve().parents[2]
#: what a fresh clone does not hold (the venv, caches, results, build leftovers)
NOT_IN_A_CLONE = shutil.ignore_patterns(
    ".git", ".venv", "outputs", "build", "dist", "*.egg-info", "__pycache__", ".*_cache", ".hypothesis", "_build"
)


def _build_wheel(src: Path, out: Path) -> subprocess.CompletedProcess:
    """Build the wheel of the checkout `src` into `out` with the current interpreter, offline."""
    if importlib.util.find_spec("build") is not None:
        cmd = [sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(out), str(src)]
    else:
        cmd = [sys.executable, "-m", "pip", "wheel", "-v", "--no-deps", "--no-build-isolation", "-w", str(out)]
        cmd.append(str(src))
    return subprocess.run(cmd, capture_output=True, text=True, cwd=src)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> tuple[Path, str]:
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "ektdae"
    shutil.copytree(ROOT, src, ignore=NOT_IN_A_CLONE)
    proc = _build_wheel(src, tmp / "dist")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (whl,) = (tmp / "dist").glob("ektdae-*.whl")
    return whl, proc.stdout + proc.stderr


def test_the_build_prints_no_deprecation_warning(wheel):
    _, log = wheel
    assert "Successfully built" in log or "Created wheel" in log
    for line in log.splitlines():
        assert "deprecat" not in line.lower(), line


def test_the_wheel_holds_the_kernels_py_typed_and_the_license(wheel):
    whl, _ = wheel
    names = zipfile.ZipFile(whl).namelist()
    kernels = sorted(p.name for p in (ROOT / "ektdae" / "_generated").glob("*.py"))
    assert kernels, "no generated kernels in the checkout"
    for name in kernels:
        assert f"ektdae/_generated/{name}" in names
    assert "ektdae/py.typed" in names
    for name in ("phi_y.dat", "u_y.dat", "T_y.dat", "README.md"):  # the DEM data of `ektdae validate vescovi2014`
        assert f"ektdae/data/vescovi2014/{name}" in names
    licenses = [n for n in names if n.endswith("/licenses/LICENSE")]
    assert licenses, names
    text = zipfile.ZipFile(whl).read(licenses[0]).decode()
    assert "MIT License" in text and "the ektdae developers" in text


def test_the_metadata_states_an_spdx_license(wheel):
    whl, _ = wheel
    zf = zipfile.ZipFile(whl)
    (meta,) = [n for n in zf.namelist() if n.endswith(".dist-info/METADATA")]
    lines = zf.read(meta).decode().splitlines()
    assert f"Version: {ektdae.__version__}" in lines  # pyproject's version is the package's
    assert "License-Expression: MIT" in lines
    assert "License-File: LICENSE" in lines
    assert "Classifier: Typing :: Typed" in lines


@pytest.mark.slow
def test_the_wheel_installs_into_an_empty_venv_and_solves(wheel, tmp_path):
    """pip installs the wheel and its dependencies from the registry; then a small solve (given p) runs.

    Without pip's byte-compilation of every installed module (`--no-compile`: 36 -> 14 s of CPU, most of it
    SymPy's and SciPy's sources, none of it ektdae's wheel); the modules the solve imports compile as it
    imports them."""
    whl, _ = wheel
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True, clear=True)
    py = env_dir / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    inst = subprocess.run(
        [str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--no-compile", str(whl)],
        capture_output=True,
        text=True,
        env=env,
    )
    assert inst.returncode == 0, inst.stdout + inst.stderr
    out = tmp_path / "x.nc"
    run = subprocess.run(
        [str(env_dir / "bin" / "ektdae"), "solve", "--R", "5", "--p", "2", "-o", str(out)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "flow rate Q" in run.stdout
    assert out.stat().st_size > 0
    where = subprocess.run(
        [str(py), "-c", "import ektdae; print(ektdae.__file__)"], capture_output=True, text=True, cwd=tmp_path, env=env
    )
    assert str(env_dir) in where.stdout, where.stdout  # the installed copy, not the checkout
