"""Sphinx configuration of the ektdae documentation: `make docs` builds it into docs/_build/html, offline."""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # document the checkout, not an installed copy

import ektdae  # noqa: E402

project = "ektdae"
author = "the ektdae developers"
copyright = "2026, the ektdae developers"
release = version = ektdae.__version__

extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax", "myst_parser"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]

# numpydoc-style docstrings, rendered by napoleon (part of Sphinx: no extra package)
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": False}

# Markdown notes (model.md, numerics.md): anchors for their in-page links
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

html_theme = "alabaster"  # bundled with Sphinx: the build needs nothing beyond the `docs` extra
html_static_path: list[str] = []


# Docstrings write absolute values the mathematical way, |x| or max |scaled residual|, which
# reStructuredText would read as substitution references (an error under -W). Escape such bars, except in
# doctest lines and in lines that start a table or line block.
_BARS = re.compile(r"(?<![\\`])\|(?=\S)([^|`\n]*?\S)\|")


def _escape_bars(app, what, name, obj, options, lines: list[str]) -> None:
    for i, line in enumerate(lines):
        s = line.lstrip()
        if "|" in line and not s.startswith((">>>", "...", "|", "+")):
            lines[i] = _BARS.sub(r"\\|\1\\|", line)


def _complete_api(app, docname: str, source: list[str]) -> None:
    """Append to api.rst every name of ektdae.__all__ that it does not document yet."""
    if docname != "api":
        return
    missing = [n for n in ektdae.__all__ if not n.startswith("__") and f":: ektdae.{n}\n" not in source[0]]
    if not missing:
        return
    lines = ["", "Other public names", "------------------", ""]
    for name in missing:
        obj = getattr(ektdae, name)
        if isinstance(obj, type):
            kind = "exception" if issubclass(obj, BaseException) else "class"
        else:
            kind = "function" if callable(obj) else "data"
        lines += [f".. auto{kind}:: ektdae.{name}", ""]
    source[0] += "\n".join(lines)


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _escape_bars)
    app.connect("source-read", _complete_api)
