"""The generated kernels are up to date, drift is detected and named, generation is deterministic, and a module
the models share is written once.

One SymPy build costs ~45 s of CPU, so the suite makes two, as concurrent processes: generations into
folders with different hash seeds (`generations`), compared with each other and with the committed files.
The tests of what `--check` reports (on the committed folder and on edited copies) run its `main` in this
process with `build` answering the texts those generations wrote: the comparison and its messages are the
code under test there, not SymPy again (`make test` also runs `python -m symbolic.generate --check`).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import symbolic.generate as generate

ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "ektdae" / "_generated"
SEEDS = (0, 12345)


def _start_generate(*args, hash_seed=None) -> subprocess.Popen:
    env = None
    if hash_seed is not None:
        env = {**os.environ, "PYTHONHASHSEED": str(hash_seed)}
    return subprocess.Popen(
        [sys.executable, "-m", "symbolic.generate", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _finish(proc: subprocess.Popen) -> subprocess.CompletedProcess:
    out, err = proc.communicate(timeout=900)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.fixture(scope="module")
def generations(tmp_path_factory) -> dict:
    """A generation per hash seed, run as concurrent processes: their runs and the texts they wrote."""
    base = tmp_path_factory.mktemp("generations")
    procs = {seed: _start_generate("--out", str(base / f"seed{seed}"), hash_seed=seed) for seed in SEEDS}
    runs = {key: _finish(p) for key, p in procs.items()}
    texts = {}
    for seed in SEEDS:
        assert runs[seed].returncode == 0, runs[seed].stderr
        out = base / f"seed{seed}"
        texts[seed] = {f.relative_to(out).as_posix(): f.read_text() for f in sorted(out.rglob("*.py"))}
    return {"runs": runs, "texts": texts}


def test_generation_is_deterministic_and_equals_the_committed_kernels(generations):
    """Two generator processes with different hash seeds (set and dict orders differ) write the same text,
    and it is the committed folder's, file for file."""
    texts = generations["texts"]
    for seed in SEEDS:
        assert "wrote 37 files" in generations["runs"][seed].stdout
    assert texts[SEEDS[0]] == texts[SEEDS[1]]
    committed = {f.relative_to(GENERATED).as_posix(): f.read_text() for f in sorted(GENERATED.rglob("*.py"))}
    assert texts[SEEDS[0]] == committed


@pytest.fixture
def built(generations, monkeypatch):
    """generate.build answering what the generator processes wrote."""
    texts = generations["texts"][SEEDS[0]]
    monkeypatch.setattr(generate, "build", lambda: dict(texts))


def test_committed_kernels_are_up_to_date(built, capsys):
    """--check covers the paper's model and every closure variant (symbolic/variants.py): the registry, then
    1 bed, 4 collisional (johnson-jackson changes only the wall), 6 wall, 8 closures and 4 plane_shear modules;
    for the stability analysis (symbolic/stability.py) its registry, the operator, 1 bed, 4 collisional and 6 wall
    modules."""
    assert generate.main(["--check"]) == 0
    assert "up to date (37 files, 35 kernel modules for 8 models)" in capsys.readouterr().out


@pytest.fixture
def check_copy(built, tmp_path, capsys):
    """A fresh copy of the generated folder and `--check --out <copy>` run on it by `generate.main`;
    returns (copy, run) where run() gives (exit code, stderr)."""
    out = tmp_path / "gen"
    shutil.copytree(GENERATED, out, ignore=shutil.ignore_patterns("__pycache__"))

    def run() -> tuple[int, str]:
        capsys.readouterr()
        code = generate.main(["--check", "--out", str(out)])
        return code, capsys.readouterr().err

    return out, run


def test_check_passes_an_unedited_copy(check_copy):
    """The in-process check agrees with the process that checked the committed folder."""
    _, run = check_copy
    code, err = run()
    assert code == 0 and err == ""


@pytest.mark.parametrize("edited", ["bed.py", "closures.py", "closures_torquato.py"])
def test_check_detects_and_names_an_edited_kernel(check_copy, edited):
    out, run = check_copy
    path = out / edited
    text = path.read_text()
    assert "5/6" in text
    path.write_text(text.replace("5/6", "5/7", 1))  # a plausible hand edit of (2.12)'s coefficient
    code, err = run()
    assert code != 0
    assert str(path) in err
    untouched = [f for f in out.rglob("*.py") if f != path]
    assert untouched and not any(str(f) in err for f in untouched)


def test_check_detects_an_edited_registry(check_copy):
    """Pointing a model at another model's module is a hand edit of the registry like any other."""
    out, run = check_copy
    path = out / "__init__.py"
    text = path.read_text()
    assert "'collisional': 'collisional_kt'" in text
    path.write_text(text.replace("'collisional': 'collisional_kt'", "'collisional': 'collisional'", 1))
    code, err = run()
    assert code != 0
    assert str(path) in err
    assert not any(str(f) in err for f in out.rglob("*.py") if f != path)


def test_check_reports_missing_and_unexpected_files(check_copy):
    """Including a model subpackage of the old layout (one copy of every module per model)."""
    out, run = check_copy
    (out / "wall.py").unlink()
    (out / "wall_kt.py").unlink()
    (out / "stray.py").write_text("x = 1\n")
    (out / "kt").mkdir()
    shutil.copy(out / "bed.py", out / "kt" / "bed.py")
    code, err = run()
    assert code != 0
    for name in ("wall.py", "wall_kt.py", "stray.py", "kt/bed.py"):
        assert str(out / name) in err


def test_check_of_a_stale_folder_returns_1_and_says_what_to_run(check_copy):
    """main's return value is the process's exit code (`sys.exit(main())`)."""
    out, run = check_copy
    (out / "stray.py").write_text("x = 1\n")
    code, err = run()
    assert code == 1 and "run `python -m symbolic.generate` to regenerate" in err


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
