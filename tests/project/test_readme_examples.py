"""Every example of README.md and docs/*.md runs as written (issue 16 item 6).

README's Python blocks run in order as one reader's session: one script, in a subprocess, in an empty folder
(so that a sweep in a script without a `__main__` guard is caught); then each `ektdae ...` line of its shell
blocks, in order (later lines read earlier outputs), in another empty folder. The Python blocks of
docs/adding-a-closure.md run in the namespace of `symbolic.variants`; its two shell commands are those of
`make generate` and of the `generate --check` step of `make test`, which runs the --check one every time
(run here, the other would rewrite the package under the other tests). The other notes with examples
(docs/stability.md, docs/validation.md) run as README does: their Python blocks as one script, their
`ektdae ...` lines in order, each in an empty folder. This is the slowest test of the suite
(about 3 minutes on 2 cores).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)


def blocks(path: Path, language: str) -> list[str]:
    return [body for lang, body in FENCE.findall(path.read_text()) if lang == language]


def cli_lines(path: Path) -> list[list[str]]:
    """The `ektdae ...` command lines of the shell blocks, without their trailing comments."""
    out = []
    for body in blocks(path, "bash"):
        for line in body.splitlines():
            if line.startswith("ektdae "):
                out.append(shlex.split(line, comments=True))
    return out


def test_the_readme_has_examples():
    assert len(blocks(ROOT / "README.md", "python")) >= 2
    commands = [c[1] for c in cli_lines(ROOT / "README.md")]
    for cmd in ("solve", "info", "check", "plot", "trace", "sweep", "figures", "compare", "export"):
        assert cmd in commands, cmd


@pytest.mark.slow
def test_the_readme_python_blocks_run_as_one_script(tmp_path):
    script = tmp_path / "readme_session.py"
    script.write_text("\n\n".join(blocks(ROOT / "README.md", "python")))
    proc = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path, env=ENV, timeout=900
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    assert (tmp_path / "case.nc").stat().st_size > 0


@pytest.mark.slow
def test_the_readme_command_lines_run_in_order(tmp_path):
    for argv in cli_lines(ROOT / "README.md"):
        proc = subprocess.run(
            [sys.executable, "-m", "ektdae", *argv[1:]],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            env=ENV,
            timeout=900,
        )
        assert proc.returncode == 0, (argv, proc.stdout[-2000:], proc.stderr[-2000:])
    for name in ("out.nc", "out.png", "curve.nc", "sweep.nc", "variants.nc", "cmp.png", "curve.csv"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert (tmp_path / "outputs" / "REPORT.md").stat().st_size > 0


#: The notes whose examples run as a reader's: Python blocks as one script, then the `ektdae` lines in order.
NOTES = ("docs/stability.md", "docs/validation.md")


def _run(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(argv, capture_output=True, text=True, cwd=cwd, env=ENV, timeout=900)


@pytest.mark.slow
@pytest.mark.parametrize("note", NOTES)
def test_a_notes_examples_run_as_written(note, tmp_path):
    doc = ROOT / note
    code, lines = blocks(doc, "python"), cli_lines(doc)
    assert code or lines, f"{note} has no examples"
    if code:
        (tmp_path / "session.py").write_text("\n\n".join(code))
        proc = _run([sys.executable, "session.py"], tmp_path)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    for argv in lines:
        proc = _run([sys.executable, "-m", "ektdae", *argv[1:]], tmp_path)
        assert proc.returncode == 0, (argv, proc.stdout[-2000:], proc.stderr[-2000:])


def test_the_stability_note_has_its_examples():
    """The page's examples: the library calls and the command lines of its section on them."""
    doc = ROOT / "docs" / "stability.md"
    code = "\n".join(blocks(doc, "python"))
    assert "ektdae.stability(" in code and "ektdae.absolute_instability(" in code
    assert [c[1] for c in cli_lines(doc)] == ["solve", "stability", "plot", "info", "absolute"]


def test_the_docs_python_blocks_run():
    import symbolic.variants as variants

    doc = ROOT / "docs" / "adding-a-closure.md"
    namespace = dict(vars(variants))
    for body in blocks(doc, "python"):
        exec(compile(body, str(doc), "exec"), namespace)
    added = namespace["COMPONENTS"]["ma-ahmadi"]
    assert added.slot == "g0" and list(namespace["COMPONENTS"])[:-1] == list(variants.COMPONENTS)
    g0 = namespace["g0_ma_ahmadi"]
    assert float(g0(nu=0, nu_c=0.64)) == 1.0  # no correlation at vanishing volume fraction
    assert "ma-ahmadi" not in variants.COMPONENTS  # the module itself is untouched


def test_the_docs_generate_commands_are_those_make_runs():
    """The doc's two commands are `make generate` and the `--check` step of `make test` (which runs it on
    every `make test`; a second run here would add a minute of SymPy for nothing)."""
    doc = (ROOT / "docs" / "adding-a-closure.md").read_text()
    makefile = (ROOT / "Makefile").read_text()
    for command in ("python -m symbolic.generate --check", "python -m symbolic.generate\n"):
        assert command.strip() in doc.replace("PYTHONPATH=. ", "")
        assert "$(PY) -m " + command.removeprefix("python -m ") in makefile
