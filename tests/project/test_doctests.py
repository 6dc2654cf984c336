"""Every example in the package's docstrings runs (doctest), so the API reference cannot rot.

The examples are collected from every module of the package (the generated kernels excepted), which
covers each public name of `ektdae.__all__` where it is defined.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import matplotlib
import pytest

import ektdae

matplotlib.use("Agg")

OPTIONS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _modules() -> list[str]:
    names = ["ektdae"]
    for info in pkgutil.walk_packages(ektdae.__path__, prefix="ektdae."):
        if not info.name.startswith("ektdae._generated") and info.name != "ektdae.__main__":
            names.append(info.name)
    return sorted(names)


def _doctests() -> list:
    finder = doctest.DocTestFinder(exclude_empty=True)
    found = {}
    for name in _modules():
        for test in finder.find(importlib.import_module(name)):
            if test.examples:
                found.setdefault(test.name, test)
    for public in ektdae.__all__:  # a public name defined elsewhere than its home module
        obj = getattr(ektdae, public)
        if callable(obj):
            for test in finder.find(obj, name=f"ektdae.{public}"):
                if test.examples and not any(t.docstring == test.docstring for t in found.values()):
                    found.setdefault(test.name, test)
    return [found[k] for k in sorted(found)]


TESTS = _doctests()


def test_the_examples_were_found():
    names = {t.name for t in TESTS}
    assert "ektdae.views.members.parse_spec" in names and "ektdae.views.export.to_table" in names


@pytest.mark.parametrize("test", TESTS, ids=[t.name for t in TESTS])
def test_docstring_examples_run(test, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # an example that writes a file writes it here
    runner = doctest.DocTestRunner(optionflags=OPTIONS)
    out: list[str] = []
    result = runner.run(test, out=out.append, clear_globs=True)
    assert result.failed == 0, "".join(out)
