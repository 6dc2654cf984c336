"""The documentation builds offline without a warning (`make docs` runs the same Sphinx command), and its
API page documents every public name of the package."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import ektdae

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    pytest.importorskip("sphinx", reason="the docs tools (pip install -e '.[docs]') are not installed")
    pytest.importorskip("myst_parser", reason="the docs tools (pip install -e '.[docs]') are not installed")
    out = tmp_path_factory.mktemp("docs") / "html"
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-b", "html", str(ROOT / "docs"), str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr
    assert "warning" not in proc.stderr.lower(), proc.stderr
    return out


def test_the_docs_build_holds_the_notes_and_the_api_page(built):
    for page in ("index", "model", "numerics", "api"):
        assert (built / f"{page}.html").stat().st_size > 0


def test_the_api_page_documents_every_public_name(built):
    html = (built / "api.html").read_text()
    for name in ektdae.__all__:
        assert f'id="ektdae.{name}"' in html, name


def test_the_makefile_builds_the_docs_with_warnings_as_errors():
    makefile = (ROOT / "Makefile").read_text()
    rule = makefile.split("\ndocs:", 1)[1].split("\n\n", 1)[0]
    assert "sphinx -W" in rule and " docs " in rule
