"""The package's layers point one way (docs/architecture.md): no folder imports one above it, and inside a folder no
module imports one above it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "ektdae"

#: The stages, lowest first: a folder (or a module at the top of the package) may import only the stages below
#: it. Keep docs/architecture.md in step.
STAGES: list[tuple[str, ...]] = [
    ("_version", "_generated", "errors", "progress"),  # the base: names, reasons, logging
    ("model",),  # what the equations are: parameters, states, regions, walls, the bed surface
    ("engine",),  # IDA on one region, the shooting equations, Newton
    ("results",),  # what a result is: Record, Dataset schema, files
    ("chute", "plane_shear"),  # the geometries: a solve, its check, the families
    ("solver",),  # ektdae.solve: either geometry as a Dataset
    ("stability",),  # the linear stability of a steady solution
    ("runs",),  # many points: the runner, sweeps
    ("views",),  # what only reads results: plots, comparison, export
    ("paper",),  # the paper's figures and report, the DEM validation
    ("cli",),  # the command line
    ("__main__", "__init__"),  # the faces
]

#: Inside a folder, the order of its modules, lowest first (siblings of one tuple do not import each other).
INSIDE: dict[str, list[tuple[str, ...]]] = {
    "model": [("state", "inputs"), ("params",), ("regions",), ("walls", "interface")],
    "engine": [
        ("tolerances", "capture"),
        ("aot",),
        ("compiled",),
        ("integrate",),
        ("layout", "variational"),
        ("shooting",),
        ("newton",),
    ],
    "results": [("files", "record"), ("dataset",)],
    "chute": [
        ("guess",),
        ("point",),
        ("scan",),
        ("walk",),
        ("branches",),
        ("solution", "check"),
        ("solve",),
        ("continuation",),
        ("families",),
    ],
    "plane_shear": [("problem",), ("result", "newton"), ("check",), ("solve",)],
    "stability": [
        ("spectral", "verdict"),
        ("plot", "steady"),
        ("base", "limit"),
        ("operator",),
        ("polynomial",),
        ("spectrum",),
        ("api", "pencil"),
        ("saddle",),
        ("edges",),
        ("open_flow", "spatial"),
        ("along",),
        ("absolute",),
        ("absolute_family",),
    ],
    "runs": [("store",), ("runner",), ("sweep_dataset", "stability_runs"), ("sweep",)],
    "views": [("plotting", "members"), ("spectra",), ("compare", "export")],
    "paper": [("runs",), ("figures",), ("stability_figures", "validation"), ("absolute_figures", "regime"),
              ("report",)],
    "cli": [("common",), ("summaries",), ("stability", "absolute"), ("compute", "files"), ("app",)],
}
STAGE = {name: i for i, layer in enumerate(STAGES) for name in layer}


def _rank_inside(folder: str) -> dict[str, int]:
    ranks = {name: i for i, layer in enumerate(INSIDE.get(folder, [])) for name in layer}
    ranks["__init__"] = len(INSIDE.get(folder, []))  # a folder's __init__ may import any of its modules
    return ranks


def _files() -> dict[str, list[Path]]:
    """Stage name (a folder counts as one) -> its files."""
    out: dict[str, list[Path]] = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG)
        out.setdefault(rel.parts[0].removesuffix(".py"), []).append(path)
    return out


def _targets(path: Path) -> set[tuple[str, ...]]:
    """The ektdae modules a file imports, as paths under ektdae (relative or absolute, at any depth of the file)."""
    tree = ast.parse(path.read_text())
    here = list(path.relative_to(PKG).parts[:-1])  # [] for ektdae/x.py, ["chute"] for ektdae/chute/x.py
    found: set[tuple[str, ...]] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                parts = (node.module or "").split(".")
                if parts[0] != "ektdae":
                    continue
                base = parts[1:]
            else:
                up = node.level - 1
                if up > len(here):
                    continue
                base = here[: len(here) - up] + ((node.module or "").split(".") if node.module else [])
            if node.module is None or (node.level == 0 and len(base) == 0):
                found.update(tuple(base + [a.name]) for a in node.names)  # `from . import x`: x may be a module
            else:
                found.add(tuple(base))
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "ektdae" and len(parts) > 1:
                    found.add(tuple(parts[1:]))
    return found


def _violations(path: Path) -> list[str]:
    rel = path.relative_to(PKG)
    stage = rel.parts[0].removesuffix(".py")
    inside = _rank_inside(stage)
    me = rel.parts[1].removesuffix(".py") if len(rel.parts) > 1 else None
    bad = []
    for target in _targets(path):
        dep = target[0]
        if dep not in STAGE or dep == stage and me is None:
            continue
        where = f"{rel} imports ektdae.{'.'.join(target)}"
        if dep != stage:
            if STAGE[dep] > STAGE[stage]:
                bad.append(f"{where}: stage {dep} lies above {stage}")
            elif STAGE[dep] == STAGE[stage] and stage not in ("__init__", "__main__"):
                bad.append(f"{where}: {dep} and {stage} are siblings of one stage")
            continue
        if len(target) < 2 or me is None or target[1] not in inside or me not in inside:
            continue
        if inside[target[1]] > inside[me]:
            bad.append(f"{where}: {target[1]} lies above {me} in {stage}/")
        elif inside[target[1]] == inside[me] and target[1] != me:
            bad.append(f"{where}: {target[1]} and {me} are siblings in {stage}/")
    return bad


def test_every_stage_and_module_has_a_place():
    missing = sorted(set(_files()) - set(STAGE))
    assert not missing, f"stages without a place in this test and docs/architecture.md: {missing}"
    for stage, files in _files().items():
        if stage in INSIDE:
            known = _rank_inside(stage)
            loose = sorted(f.stem for f in files if f.parent.name == stage and f.stem not in known)
            assert not loose, f"modules of {stage}/ without a place in INSIDE: {loose}"


@pytest.mark.parametrize("stage", sorted(_files()))
def test_no_import_points_upward(stage):
    bad = [v for path in _files()[stage] for v in _violations(path)]
    assert not bad, "\n".join(bad)


def test_the_checker_sees_upward_imports(tmp_path, monkeypatch):
    """The check itself can fail: relative, absolute and function-level upward imports, between stages and inside
    one, are all seen."""
    fake = tmp_path / "ektdae"
    for folder in ("engine", "chute", "paper"):
        (fake / folder).mkdir(parents=True)
    (fake / "engine" / "integrate.py").write_text(
        "from ..solver import solve\nfrom .newton import x\ndef f():\n    import ektdae.chute.families\n"
    )
    (fake / "chute" / "guess.py").write_text("from . import walk\nfrom .point import FamilyPoint\n")
    (fake / "paper" / "report.py").write_text("from ..cli import main\nfrom . import figures\nfrom .. import solve\n")
    monkeypatch.setattr(__import__("sys").modules[__name__], "PKG", fake)
    bad = "\n".join(_violations(fake / "engine" / "integrate.py"))
    assert "stage solver lies above engine" in bad and "newton lies above integrate" in bad
    assert "stage chute lies above engine" in bad
    bad = "\n".join(_violations(fake / "chute" / "guess.py"))
    assert "walk lies above guess" in bad and "point lies above guess" in bad
    bad = "\n".join(_violations(fake / "paper" / "report.py"))
    assert "stage cli lies above paper" in bad and "figures" not in bad
