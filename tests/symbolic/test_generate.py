"""The generated kernels are up to date, drift is detected and named, generation is deterministic, and a module
the models share is written once.

One SymPy build costs ~30 s of CPU, so the suite makes two, as concurrent processes: generations into
folders with different hash seeds (`generations`), compared with each other and with the committed files.
Under `make test`, whose `generate --check` runs under the first seed beside the suite and records that it
passed (`--record`: the hash seed, the source hash and the digest of the texts it built), that run is the
generation under the first seed, where its record is there and matches the current symbolic sources and the
committed files, and the test generates only under the second; run alone (or before the record is written),
it generates under both.
The tests of what `--check` reports (on the committed folder and on edited copies) run its `main` in this
process with `build` answering the texts those generations wrote: the comparison and its messages are the
code under test there, not SymPy again (`make test` also runs `python -m symbolic.generate --check`).
"""

from __future__ import annotations

import json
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
#: the record of make test's `generate --check` (the Makefile's GENERATE_RECORD), if it ran
RECORD = os.environ.get("EKTDAE_GENERATE_RECORD")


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


def _committed() -> dict[str, str]:
    return {f.relative_to(GENERATED).as_posix(): f.read_text() for f in sorted(GENERATED.rglob("*.py"))}


def recorded_seed(committed: dict[str, str], path: str | None = RECORD) -> int | None:
    """The hash seed (one of SEEDS) of a `generate --check --record` run that built exactly the committed texts
    from the current symbolic sources and SymPy (the record's source hash and digest); None where there is no
    such record."""
    if not path or not Path(path).is_file():
        return None
    try:
        rec = json.loads(Path(path).read_text())
    except ValueError:
        return None
    seed = str(rec.get("hash_seed"))
    if not seed.isdigit() or int(seed) not in SEEDS:
        return None
    if rec.get("source_hash") != generate._source_hash() or rec.get("texts") != generate.texts_digest(committed):
        return None
    return int(seed)


@pytest.fixture(scope="module")
def generations(tmp_path_factory) -> dict:
    """A generation per hash seed, run as concurrent processes: their runs and the texts they wrote. A seed
    whose `generate --check` run is on record (`recorded_seed`) has the committed texts, and no run here."""
    base = tmp_path_factory.mktemp("generations")
    committed = _committed()
    recorded = recorded_seed(committed)
    made = [seed for seed in SEEDS if seed != recorded]
    procs = {seed: _start_generate("--out", str(base / f"seed{seed}"), hash_seed=seed) for seed in made}
    runs = {key: _finish(p) for key, p in procs.items()}
    texts = {} if recorded is None else {recorded: committed}
    for seed in made:
        assert runs[seed].returncode == 0, runs[seed].stderr
        out = base / f"seed{seed}"
        texts[seed] = {f.relative_to(out).as_posix(): f.read_text() for f in sorted(out.rglob("*.py"))}
    return {"runs": runs, "texts": texts, "made": made, "committed": committed}


def test_generation_is_deterministic_and_equals_the_committed_kernels(generations):
    """Two generator processes with different hash seeds (set and dict orders differ) write the same text,
    and it is the committed folder's, file for file (one of them may be make test's `generate --check`)."""
    texts = generations["texts"]
    assert generations["made"], "at least one generation in this test"
    for seed in generations["made"]:
        assert "wrote 37 files" in generations["runs"][seed].stdout
    assert sorted(texts) == sorted(SEEDS)
    assert texts[SEEDS[0]] == texts[SEEDS[1]]
    assert texts[SEEDS[0]] == generations["committed"]


def test_a_record_counts_only_for_the_sources_and_kernels_it_was_made_from(generations, tmp_path):
    """`generate --check --record` writes the record the generations fixture accepts; one with another hash
    seed, another source hash or another digest of the texts is not counted."""
    seed = generations["made"][0]
    texts = generations["texts"][seed]
    path = tmp_path / "record.json"
    good = {"hash_seed": str(seed), "source_hash": generate._source_hash(), "texts": generate.texts_digest(texts)}
    path.write_text(json.dumps(good))
    assert recorded_seed(texts, str(path)) == seed
    for key, value in (("hash_seed", "7"), ("hash_seed", None), ("source_hash", "0" * 16), ("texts", "0" * 64)):
        path.write_text(json.dumps({**good, key: value}))
        assert recorded_seed(texts, str(path)) is None, key
    edited = {**texts, "bed.py": texts["bed.py"].replace("5/6", "5/7", 1)}
    path.write_text(json.dumps(good))
    assert recorded_seed(edited, str(path)) is None
    assert recorded_seed(texts, str(tmp_path / "missing.json")) is None
    path.write_text(json.dumps(good)[:40])  # not JSON
    assert recorded_seed(texts, str(path)) is None


@pytest.fixture
def built(generations, monkeypatch):
    """generate.build answering what the generator processes wrote."""
    texts = generations["texts"][generations["made"][0]]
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


def test_check_writes_its_record_only_where_it_passes(check_copy, tmp_path, monkeypatch):
    """`--check --record FILE` writes the process's hash seed, the source hash and the digest of what it built
    where the check passes (the record `recorded_seed` counts), and nothing where it fails."""
    out, _ = check_copy
    path = tmp_path / "record.json"
    monkeypatch.setenv("PYTHONHASHSEED", "0")
    assert generate.main(["--check", "--out", str(out), "--record", str(path)]) == 0
    texts = {f.relative_to(out).as_posix(): f.read_text() for f in sorted(out.rglob("*.py"))}
    assert recorded_seed(texts, str(path)) == 0
    path.unlink()
    (out / "stray.py").write_text("x = 1\n")
    assert generate.main(["--check", "--out", str(out), "--record", str(path)]) == 1
    assert not path.exists()
