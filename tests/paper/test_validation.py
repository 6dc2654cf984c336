"""`ektdae validate vescovi2014`: the DEM data shipped with the package, SedFoam's RMS measure, and the
comparison on the imposed-value case (the bulk closures judged apart from the wall model)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ektdae.cli.app import build_parser
from ektdae.paper import validation as v
from ektdae.plane_shear import full_gap


@pytest.fixture(scope="module")
def data():
    return v.load_data()


@pytest.fixture(scope="module")
def imposed_08():
    return v.solve_case(0.8, "imposed")


def test_the_dem_data_ship_with_the_package(data):
    sizes = {name: len(y) for name, (y, _) in data.items()}
    assert sizes == {"nu": 19, "u": 18, "T": 19}
    for y, value in data.values():
        assert np.all(np.diff(y) > 0) and 0 < y[0] and y[-1] < 1 and np.all(value > 0)
    y, nu = data["nu"]
    mean = np.trapezoid(np.r_[nu[0], nu, nu[-1]], np.r_[0.0, y, 1.0])  # constant to the walls, as np.interp
    assert mean == pytest.approx(v.NU_MEAN, abs=0.002)  # the README's mean over the gap


def test_rms_is_sedfoams_measure(imposed_08, data):
    """Data equal to the solution give 0; a constant offset of the data gives that offset (T: relative to the
    mean measured T), with the data interpolated at the solution's points."""
    sol = full_gap(imposed_08)
    same = {
        "nu": (sol["y_over_H"], sol["nu"]),
        "u": (sol["y_over_H"], sol["u_over_U"]),
        "T": (sol["y_over_H"], sol["T"]),
    }
    assert v.rms_differences(imposed_08, same) == pytest.approx({"nu": 0, "u": 0, "T": 0}, abs=1e-15)
    shifted = {k: (y, val + 0.01) for k, (y, val) in same.items()}
    got = v.rms_differences(imposed_08, shifted)
    assert got["nu"] == pytest.approx(0.01) and got["u"] == pytest.approx(0.01)
    assert got["T"] == pytest.approx(0.01 / np.mean(sol["T"] + 0.01))


def _docs_rows() -> list[list[str]]:
    """The cells of the results table of docs/validation.md ("What the comparison shows"), one list per row."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "validation.md").read_text()
    section = text.split("## What the comparison shows", 1)[1].split("\n## ", 1)[0]
    lines = [line for line in section.splitlines() if line.startswith("| 0.")]
    return [[c.strip() for c in line.strip("|").split("|")] for line in lines]


def _printed(cell: str) -> tuple[float, float] | None:
    """A printed number and half a unit of its last digit; None for an imposed input."""
    if "imposed" in cell:
        return None
    number = cell.split()[0]
    decimals = len(number.split(".")[1]) if "." in number else 0
    return float(number), 0.5 * 10.0**-decimals


def test_every_row_of_the_docs_table_is_what_the_solutions_give(data):
    """docs/validation.md's table, pinned at its printed precision: each of the four cases (e_n 0.7 and 0.8, the
    DEM's wall values imposed and Richman's bumpy wall) solved again, its RMS differences from the DEM profiles,
    its centre volume fraction, and its wall velocity and temperature where they are not the imposed inputs.
    Before, one row was tested, and through an input (u/U at the wall of the imposed case, 0.83)."""
    rows = _docs_rows()
    assert [(r[0], r[1]) for r in rows] == [("0.7", "imposed"), ("0.7", "bumpy"), ("0.8", "imposed"), ("0.8", "bumpy")]
    for cells in rows:
        row = v.compare(v.solve_case(float(cells[0]), cells[1]), data)
        got = [row.rms["nu"], row.rms["u"], row.rms["T"], row.nu_centre, row.u_wall, row.T_wall]
        for cell, value in zip(cells[2:], got, strict=True):
            printed = _printed(cell)
            if printed is not None:
                assert value == pytest.approx(printed[0], abs=printed[1] * (1 + 1e-9)), (cells[:2], cell, value)
        if cells[1] == "imposed":
            assert all(row.within(k) for k in ("nu", "u", "T")), row.rms  # SedFoam's thresholds, as the docs say


def test_report_section_reads_the_computed_table(tmp_path, imposed_08, data):
    assert "Not computed" in v.report_section(tmp_path)
    row = v.compare(imposed_08, data)
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "vescovi2014.json").write_text(json.dumps([row.__dict__]))
    text = v.report_section(tmp_path)
    assert f"{row.rms['nu']:.4f}" in text and "SedFoam 0.025" in text and v.FIGURE in text


def test_validate_subcommand_is_wired():
    a = build_parser().parse_args(["validate", "vescovi2014", "--out", "somewhere"])
    assert a.case == "vescovi2014" and a.out == "somewhere" and callable(a.func)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["validate", "unknown-case"])


def test_the_example_of_docs_validation_runs_as_written(capsys):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "validation.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    assert blocks
    for block in blocks:
        exec(compile(block, "docs/validation.md", "exec"), {})
    nu_centre, slip, ratio = map(float, capsys.readouterr().out.split())
    assert 0.5 < nu_centre < 0.636 and 0 < slip < 0.5 and 0 < ratio < 1


def test_the_command_lines_of_docs_validation_run_as_written(tmp_path, monkeypatch, capsys):
    """The shell block of docs/validation.md: the plane-shear solves, their check and their comparison."""
    import shlex

    from ektdae.cli.app import main

    text = (Path(__file__).resolve().parents[2] / "docs" / "validation.md").read_text()
    block = text.split("One case on the command line", 1)[1].split("```\n", 2)[1]
    lines = [line.split("#", 1)[0].strip() for line in block.splitlines() if line.startswith("ektdae ")]
    assert len(lines) == 4
    monkeypatch.chdir(tmp_path)
    for line in lines:
        assert main(shlex.split(line)[1:]) == 0, line
    out = capsys.readouterr().out
    assert "verified" in out and "slip" in out
