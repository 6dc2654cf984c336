"""`import ektdae` has no side effects: no pyplot, no dask, the user's matplotlib backend kept (issue 8)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib

ROOT = Path(__file__).resolve().parents[2]

PROBE = """
import sys
import matplotlib
before = matplotlib.rcParams._get("backend")
import ektdae
after = matplotlib.rcParams._get("backend")
heavy = sorted(m for m in sys.modules if m in ("matplotlib.pyplot", "dask") or m.startswith(("dask.", "distributed")))
print(repr((before, after, heavy)))
"""


@pytest.mark.parametrize("backend", ["pdf", "svg"])
def test_import_ektdae_imports_no_pyplot_nor_dask_and_keeps_the_backend(backend):
    env = {**os.environ, "MPLBACKEND": backend, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    before, after, heavy = eval(proc.stdout.strip().splitlines()[-1])
    assert before == backend
    assert after == backend
    assert heavy == []


def test_the_package_imports_from_the_worktree():
    proc = subprocess.run(
        [sys.executable, "-c", "import ektdae; print(ektdae.__file__)"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=120,
    )
    assert Path(proc.stdout.strip()).resolve().parent == (ROOT / "ektdae").resolve()


def test_version_agrees_with_pyproject():
    import ektdae
    from ektdae._version import __version__
    from ektdae.results import dataset

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    project = meta["project"]
    if "version" in project:
        assert project["version"] == __version__
    else:  # dynamic: read from ektdae._version
        assert "version" in project.get("dynamic", [])
        attr = meta["tool"]["setuptools"]["dynamic"]["version"]["attr"]
        assert attr == "ektdae._version.__version__"
    assert ektdae.__version__ == __version__
    assert dataset.base_attrs("solve")["ektdae_version"] == __version__
