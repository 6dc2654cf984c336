"""A spectrum carries only labels its own re-integration verified (stability/steady.py): a solve or trace file whose
stored branch, bed, h2, nu_bar or profiles differ from the re-integration of its shooting unknowns is refused,
naming each (issue 28, item 1)."""

from __future__ import annotations

import numpy as np
import pytest

import ektdae
from ektdae.cli.app import main
from ektdae.results.dataset import write_netcdf
from ektdae.stability.steady import family_labels, steady_of, steady_points


@pytest.fixture(scope="module")
def low():
    """The paper's low-branch solution at R = 14, Q = 150 (its label "low" verified by the solve)."""
    return ektdae.solve(14.0, Q=150.0, branch="low")


@pytest.fixture(scope="module")
def family():
    """A coarse R = 5 family through its fold (18 points, the fold at point 9; no bed)."""
    return ektdae.trace(5.0, step=0.3, max_points=30)


def _edited(ds, **changes):
    out = ds.copy(deep=True)
    for name, edit in changes.items():
        if name in out.attrs and name not in out:
            out.attrs[name] = edit(out.attrs[name])
        else:
            out[name] = edit(out[name])
    return out


def test_an_untouched_file_keeps_its_verified_labels(low, family):
    steady = steady_of(low)
    assert steady.branch == "low" and steady.h2 == 0.0 and not steady.has_bed
    assert steady.nu_bar == float(low["nu_bar"]) and steady.p == float(low["p"])
    points = steady_points(family)
    assert [s.branch for s in points] == [str(b) for b in family["branch"].values]
    assert np.array_equal([s.h2 for s in points], family["h2"].values)


@pytest.mark.parametrize(
    ("changes", "named"),
    [
        ({"branch": lambda b: "high"}, "branch = 'high', but the solution lies on the low side"),
        ({"h2": lambda v: v + 1.0}, "h2 = 1, its re-integration gives 0"),
        ({"nu_bar": lambda v: v * 1.5}, "nu_bar = 0.2964782066, its re-integration gives 0.1976521378"),
        ({"nu": lambda v: v * (1 + 1e-6)}, "the stored profile nu differs"),
        ({"u": lambda v: v + 0.01}, "the stored profile u differs"),
        ({"has_bed": lambda v: np.int8(1)}, "has_bed = 1, the attribute has_bed = 0"),
    ],
    ids=["branch", "h2", "nu_bar", "nu", "u", "has_bed"],
)
def test_an_edited_solve_is_refused_naming_what_was_edited(low, changes, named):
    with pytest.raises(ValueError, match="^ds is not a steady solution as stored: ") as info:
        ektdae.stability(_edited(low, **changes), k=[0.01])
    assert named in str(info.value)


def test_the_edits_of_the_issue_are_all_named_on_the_command_line(low, tmp_path, capsys):
    """A low-branch file edited to branch "high", h2 += 1, nu_bar *= 1.5: one line, exit 2, each named."""
    path = tmp_path / "lo_tampered.nc"
    bad = _edited(low, branch=lambda b: "high", h2=lambda v: v + 1.0, nu_bar=lambda v: v * 1.5)
    write_netcdf(bad, path)
    assert main(["stability", str(path), "--k", "0.01", "--no-check", "-o", str(tmp_path / "st.nc")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and not (tmp_path / "st.nc").exists()
    for name in ("branch = 'high'", "h2 = 1", "nu_bar = 0.29"):
        assert name in err


@pytest.mark.parametrize(
    ("variable", "point", "edit", "named"),
    [
        ("h2", 4, lambda v: v + 1.0, "point 4: h2 = 1, its re-integration gives 0"),
        ("nu_bar", 3, lambda v: v * 1.01, "point 3: nu_bar = "),
        ("nu_profile", 2, lambda v: v + 1e-4, "point 2: the stored profile nu differs"),
        ("u_profile", 12, lambda v: v * 0.99, "point 12: the stored profile u differs"),
        ("branch", 2, lambda v: "high", "point 2: branch = 'high', but it lies before the fold"),
        ("branch", 15, lambda v: "low", "point 15: branch = 'low', but it lies after the fold"),
    ],
    ids=["h2", "nu_bar", "nu", "u", "branch_low", "branch_high"],
)
def test_an_edited_trace_is_refused_naming_the_point(family, variable, point, edit, named):
    bad = family.copy(deep=True)
    values = bad[variable].values.copy()
    values[point] = edit(values[point])
    bad[variable] = (bad[variable].dims, values)
    with pytest.raises(ValueError, match="^the trace is not a steady solution as stored: ") as info:
        ektdae.stability(bad, k=[0.0], check=False)
    assert named in str(info.value)


def test_a_part_of_a_trace_keeps_only_the_labels_it_can_verify(family):
    """With its fold point a part of a trace keeps its labels (verified by the family rule); without it the
    points' side of the fold is not re-derived, and the spectrum says "unknown"."""
    with_fold = [s.branch for s in steady_points(family.isel(point=[7, 8, 9, 10]))]
    assert with_fold == ["low", "low", "fold", "high"]
    assert [s.branch for s in steady_points(family.isel(point=[2, 3, 12]))] == ["unknown"] * 3
    edited = family.isel(point=[7, 8, 9, 10]).copy(deep=True)
    edited["branch"] = ("point", np.array(["low", "high", "fold", "high"]))
    with pytest.raises(ValueError, match="point 1: branch = 'high', but it lies before the fold"):
        steady_points(edited)


def test_the_family_rule_for_branch_labels():
    """The fold carries the largest Q; p and Q rise together before it; 'unknown' everywhere claims nothing."""
    p, Q = np.array([1.0, 2.0, 3.0, 4.0, 5.0]), np.array([1.0, 2.0, 3.0, 2.5, 2.0])
    assert family_labels(["low", "low", "fold", "high", "high"], p, Q) == []
    assert family_labels(["unknown"] * 5, p, Q) == []
    early = ["low", "fold", "high", "high", "high"]
    assert "point 2 has Q = 3, more than the fold point 1" in family_labels(early, p, Q)[0]
    p_falls = np.array([1.0, 3.0, 2.0, 4.0, 5.0])
    labels = ["low", "low", "fold", "high", "high"]
    assert "do not rise together from point 1 to 2" in family_labels(labels, p_falls, Q)[0]
    assert "2 points labelled 'fold'" in family_labels(["low", "fold", "fold", "high", "high"], p, Q)[0]
    assert "'medium'" in family_labels(["low", "medium", "fold", "high", "high"], p, Q)[0]
