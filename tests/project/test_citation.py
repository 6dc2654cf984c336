"""The package is citable: CITATION.cff for the software and the paper, README's Citing section, and
`references` in every result's attrs."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

import ektdae

ROOT = Path(__file__).resolve().parents[2]
PAPER_TITLE = "Extended kinetic theory for granular flow in a vertical chute"


@pytest.fixture(scope="module")
def cff() -> dict:
    return yaml.safe_load((ROOT / "CITATION.cff").read_text())


def test_citation_cff_describes_the_package(cff):
    assert cff["cff-version"] == "1.2.0"
    assert str(cff["version"]) == ektdae.__version__
    assert cff["license"] == "MIT"
    assert cff["authors"] == [{"name": "the ektdae developers"}]
    assert "ektdae" in cff["title"]


def test_citation_cff_cites_the_paper(cff):
    paper = cff["preferred-citation"]
    assert paper["title"] == PAPER_TITLE
    assert [a["family-names"] for a in paper["authors"]] == ["Islam", "Jenkins", "Das"]
    assert paper["year"] == 2022
    assert paper["journal"] == "Journal of Fluid Mechanics"


def test_readme_has_a_citing_section():
    text = (ROOT / "README.md").read_text()
    section = text.split("## Citing", 1)[1].split("\n## ", 1)[0]
    assert PAPER_TITLE in section and "Islam, Jenkins & Das (2022)" in section


def test_a_solve_names_the_paper_in_its_references(tmp_path):
    ds = ektdae.solve(R=5, p=2)
    for attrs in (ds.attrs, ektdae.open_dataset(_written(ds, tmp_path / "a.nc")).attrs):
        assert PAPER_TITLE in attrs["references"]
        assert "Islam, Jenkins & Das (2022)" in attrs["references"]


def _written(ds, path: Path) -> Path:
    ds.to_netcdf(path)
    return path
