"""The package's layers point one way (docs/architecture.md): no module imports one above it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "ektdae"

#: Layer of every module, lowest first. A module may import only modules of a lower or equal layer
#: (equal: siblings that do not import each other, checked below). Keep docs/architecture.md in step.
LAYERS: list[tuple[str, ...]] = [
    ("_version", "_generated", "state", "errors", "tolerances", "progress", "inputs", "capture", "files", "record"),
    ("params",),
    ("dataset",),
    ("regions",),
    ("aot",),
    ("compiled",),
    ("integrate",),
    ("walls", "interface"),
    ("shooting",),
    ("guess", "newton"),
    ("point",),
    ("scan",),
    ("walk",),
    ("branches",),
    ("solution", "check"),
    ("plane_shear", "chute"),
    ("solver",),
    ("continuation",),
    ("families",),
    ("stability",),
    ("runner",),
    ("sweep_dataset",),
    ("sweep",),
    ("stability_plot",),
    ("plotting",),
    ("compare", "paper"),
    ("cli_stability",),
    ("cli",),
    ("__main__", "__init__"),
]
RANK = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _modules() -> dict[str, Path]:
    """Top-level module name (a subpackage counts as one) -> its files."""
    out: dict[str, list[Path]] = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG)
        out.setdefault(rel.parts[0].removesuffix(".py"), []).append(path)
    return out


def _imports(path: Path, own: str) -> set[str]:
    """ektdae modules imported by a file (relative or absolute, at any depth of the file)."""
    tree = ast.parse(path.read_text())
    rel = path.relative_to(PKG)
    depth = len(rel.parts) - 1  # 0 for ektdae/x.py, 1 for ektdae/paper/x.py
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                parts = (node.module or "").split(".")
                if parts[0] == "ektdae":
                    found.update([parts[1]] if len(parts) > 1 else [a.name for a in node.names])
                continue
            up = node.level - 1 - depth  # levels above ektdae/ itself: < 0 stays inside a subpackage
            if up > 0:
                continue
            if up < 0:
                continue  # an import within the same subpackage
            if node.module:
                found.add(node.module.split(".")[0])
            else:  # `from . import x`: a module, or a name from the package's __init__
                found.update(a.name if a.name in _modules() else "__init__" for a in node.names)
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "ektdae" and len(parts) > 1:
                    found.add(parts[1])
    found.discard(own)
    return found


def test_every_module_has_a_layer():
    missing = sorted(set(_modules()) - set(RANK))
    assert not missing, f"modules without a layer in this test and docs/architecture.md: {missing}"


@pytest.mark.parametrize("module", sorted(_modules()))
def test_no_module_imports_upward(module):
    if module not in RANK:
        pytest.skip("no layer (reported by test_every_module_has_a_layer)")
    bad = []
    for path in _modules()[module]:
        for dep in _imports(path, module):
            if dep in RANK and RANK[dep] > RANK[module]:
                bad.append(f"{path.relative_to(PKG.parent)} imports {dep} (layer {RANK[dep]} > {RANK[module]})")
            if dep in RANK and RANK[dep] == RANK[module] and module not in ("__init__", "__main__"):
                bad.append(f"{path.relative_to(PKG.parent)} imports its sibling {dep} of the same layer")
    assert not bad, "\n".join(bad)


def test_the_checker_sees_upward_imports(tmp_path, monkeypatch):
    """The check itself can fail: relative, absolute and function-level upward imports are all seen."""
    global PKG
    fake = tmp_path / "ektdae"
    (fake / "paper").mkdir(parents=True)
    (fake / "integrate.py").write_text("from .solver import solve\ndef f():\n    import ektdae.families\n")
    (fake / "paper" / "report.py").write_text("from ..cli import main\nfrom . import figures\nfrom .. import solve\n")
    monkeypatch.setattr(__import__("sys").modules[__name__], "PKG", fake)
    assert _imports(fake / "integrate.py", "integrate") == {"solver", "families"}
    assert _imports(fake / "paper" / "report.py", "paper") == {"cli", "__init__"}
