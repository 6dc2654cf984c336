"""The generated kernels are up to date, drift is detected and named, generation is deterministic, and a module
the models share is written once."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "ektdae" / "_generated"


def run_generate(*args, hash_seed=None):
    env = None
    if hash_seed is not None:
        env = {**os.environ, "PYTHONHASHSEED": str(hash_seed)}
    return subprocess.run(
        [sys.executable, "-m", "symbolic.generate", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )


def test_committed_kernels_are_up_to_date():
    """--check covers the paper's model and every closure variant (symbolic/variants.py): the registry, then
    1 bed, 4 collisional (johnson-jackson changes only the wall), 6 wall and 8 closures modules; for the
    stability analysis (symbolic/stability.py) its registry, the operator, 1 bed, 4 collisional and 6 wall modules."""
    res = run_generate("--check")
    assert res.returncode == 0, res.stderr
    assert "up to date (33 files, 31 kernel modules for 8 models)" in res.stdout


@pytest.fixture(scope="module")
def generated_copy(tmp_path_factory):
    out = tmp_path_factory.mktemp("generated") / "gen"
    shutil.copytree(GENERATED, out, ignore=shutil.ignore_patterns("__pycache__"))
    return out


@pytest.mark.parametrize("edited", ["bed.py", "closures.py", "closures_torquato.py"])
def test_check_detects_and_names_an_edited_kernel(generated_copy, tmp_path, edited):
    out = tmp_path / "gen"
    shutil.copytree(generated_copy, out)
    path = out / edited
    text = path.read_text()
    assert "5/6" in text
    path.write_text(text.replace("5/6", "5/7", 1))  # a plausible hand edit of (2.12)'s coefficient
    res = run_generate("--check", "--out", str(out))
    assert res.returncode != 0
    assert str(path) in res.stderr
    untouched = [f for f in out.rglob("*.py") if f != path]
    assert untouched and not any(str(f) in res.stderr for f in untouched)


def test_check_detects_an_edited_registry(generated_copy, tmp_path):
    """Pointing a model at another model's module is a hand edit of the registry like any other."""
    out = tmp_path / "gen"
    shutil.copytree(generated_copy, out)
    path = out / "__init__.py"
    text = path.read_text()
    assert "'collisional': 'collisional_kt'" in text
    path.write_text(text.replace("'collisional': 'collisional_kt'", "'collisional': 'collisional'", 1))
    res = run_generate("--check", "--out", str(out))
    assert res.returncode != 0
    assert str(path) in res.stderr
    assert not any(str(f) in res.stderr for f in out.rglob("*.py") if f != path)


def test_check_reports_missing_and_unexpected_files(generated_copy, tmp_path):
    """Including a model subpackage of the old layout (one copy of every module per model)."""
    out = tmp_path / "gen"
    shutil.copytree(generated_copy, out)
    (out / "wall.py").unlink()
    (out / "wall_kt.py").unlink()
    (out / "stray.py").write_text("x = 1\n")
    (out / "kt").mkdir()
    shutil.copy(out / "bed.py", out / "kt" / "bed.py")
    res = run_generate("--check", "--out", str(out))
    assert res.returncode != 0
    for name in ("wall.py", "wall_kt.py", "stray.py", "kt/bed.py"):
        assert str(out / name) in res.stderr


def test_regenerating_removes_generated_files_of_an_older_layout(tmp_path):
    """Files with the generated header that build() no longer writes go, with their folders; others stay."""
    from symbolic.generate import MARK, _remove_stale

    (tmp_path / "kt" / "__pycache__").mkdir(parents=True)
    for name in ("kt/bed.py", "kt/__init__.py", "old.py", "kept.py"):
        (tmp_path / name).write_text(MARK + "x = 1\n")
    (tmp_path / "kt" / "__pycache__" / "bed.cpython-311.pyc").write_bytes(b"")
    (tmp_path / "mine.py").write_text("x = 1\n")  # not generated: --check reports it, regenerating keeps it
    removed = _remove_stale(tmp_path, {"kept.py": "x = 1\n"})
    assert sorted(p.relative_to(tmp_path).as_posix() for p in removed) == ["kt/__init__.py", "kt/bed.py", "old.py"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept.py", "mine.py"]


def test_generation_is_deterministic(tmp_path):
    """Two generator processes with different hash seeds (set and dict orders differ) write the same text."""
    texts = []
    for seed in (0, 12345):
        out = tmp_path / f"seed{seed}"
        res = run_generate("--out", str(out), hash_seed=seed)
        assert res.returncode == 0, res.stderr
        texts.append({str(f.relative_to(out)): f.read_text() for f in sorted(out.rglob("*.py"))})
    assert texts[0] == texts[1]
    committed = {str(f.relative_to(GENERATED)): f.read_text() for f in sorted(GENERATED.rglob("*.py"))}
    assert texts[0] == committed
