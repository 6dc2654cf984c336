"""docs/architecture.md draws the layers that tests/architecture/test_import_direction.py enforces: the stages in
their order (lowest at the bottom) and, per folder, its modules' order (`a -> b`: b may import a; `a, b`:
siblings)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "architecture.md"


def _tables():
    path = ROOT / "tests" / "architecture" / "test_import_direction.py"
    spec = importlib.util.spec_from_file_location("_import_direction", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.STAGES, module.INSIDE


def drawing(text: str) -> list[tuple[list[str], str]]:
    """The drawing's stage lines, top to bottom: (the stage names of the line, its chain of modules or '').

    A stage line starts two spaces in: a folder (`name/`) and its chain, or module names before a gap of two
    spaces; a line further in that starts with '->' continues the chain above; others are comments."""
    block = text.split("## The stages", 1)[1].split("```", 2)[1]
    lines: list[tuple[list[str], str]] = []
    for line in block.splitlines():
        body = line.strip()
        if line.startswith("  ") and not line.startswith("   "):
            first, _, rest = body.partition(" ")
            if first.endswith("/"):
                lines.append(([first.removesuffix("/")], rest.strip()))
            else:
                lines.append(([n.removesuffix(".py") for n in body.split("  ")[0].split()], ""))
        elif body.startswith("->") and lines and lines[-1][1]:
            lines[-1] = (lines[-1][0], lines[-1][1] + " " + body)
    return lines


def chain(text: str) -> list[set[str]]:
    """'a, b -> c' as [{a, b}, {c}] (the words before a long gap only: the rest is the line's comment)."""
    return [{n.strip() for n in part.split(",")} for part in text.split("  ")[0].split("->")]


def test_the_drawing_has_every_stage_in_the_order_of_the_import_test():
    stages, _ = _tables()
    rank = {name: i for i, layer in enumerate(stages) for name in layer}
    drawn = drawing(DOC.read_text())
    names = [n for line, _ in drawn for n in line]
    assert sorted(names) == sorted(rank), "the drawing's stages differ from STAGES"
    ranks = [rank[n] for n in names]
    assert ranks == sorted(ranks, reverse=True), f"the drawing's order differs from STAGES: {names}"


def test_each_folder_is_drawn_with_the_order_of_its_modules():
    _, inside = _tables()
    drawn = {line[0]: chain(text) for line, text in drawing(DOC.read_text()) if text and len(line) == 1}
    assert set(drawn) == set(inside)
    for folder, layers in inside.items():
        assert drawn[folder] == [set(layer) for layer in layers], folder


def test_a_wrong_drawing_is_seen():
    text = DOC.read_text()
    stages, inside = _tables()
    swapped = text.replace("  runs/ ", "  RUNS/ ").replace("  views/ ", "  runs/ ").replace("  RUNS/ ", "  views/ ")
    names = [n for line, _ in drawing(swapped) for n in line]
    rank = {name: i for i, layer in enumerate(stages) for name in layer}
    assert [rank[n] for n in names] != sorted((rank[n] for n in names), reverse=True)
    reordered = text.replace("walk -> branches", "branches -> walk")
    chute = next(chain(t) for line, t in drawing(reordered) if line == ["chute"])
    assert chute != [set(layer) for layer in inside["chute"]]
