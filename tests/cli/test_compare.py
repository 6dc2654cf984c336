"""`ektdae compare` and `ektdae export`: tables and plots across solves, trace points and sweep members;
one-line refusals of files that are not ektdae results."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import ektdae
from ektdae.cli.app import main
from ektdae.views import compare

ROOT = Path(__file__).resolve().parents[2]
# small, fast cases: given p on narrow chutes (a second or two each)
R_A, P_A = 5.0, 2.0
R_B, P_B = 6.0, 3.0


@pytest.fixture(scope="session")
def results(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("compare")
    tr = ektdae.trace(R=R_A, max_points=4)
    out = {
        "a": ektdae.solve(R=R_A, p=P_A),
        "b": ektdae.solve(R=R_B, p=P_B),
        "trace": tr,
        "at_point_2": ektdae.solve(R=R_A, p=float(tr.p[2])),  # the same state as the trace's point 2
        "sweep": ektdae.sweep({"R": [R_A, R_B]}, kind="solve", p=P_A, jobs=1),
    }
    paths = {}
    for name, ds in out.items():
        paths[name] = d / f"{name}.nc"
        ds.to_netcdf(paths[name])
    return paths


def _solve_file(results: dict[str, Path], R: float, p: float) -> Path:
    path = results["a"].parent / f"solve_R{R:g}_p{p:g}.nc"
    if not path.exists():
        ektdae.solve(R=R, p=p).to_netcdf(path)
    return path


def _table_value(stdout: str, row: str, column: str) -> str:
    """The text of one cell of the scalar table that compare prints."""
    lines = stdout.split("scalars (differences from A):\n", 1)[1].split("\n\n", 1)[0].splitlines()
    header = lines[0].split()
    for line in lines[1:]:
        cells = line.split()
        if cells[0] == row:
            return cells[1 + header.index(column)]
    raise KeyError(row)


def test_compare_two_solves_prints_scalars_and_their_differences(results, capsys):
    assert main(["compare", str(results["a"]), str(results["b"])]) == 0
    out = capsys.readouterr().out
    a, b = ektdae.open_dataset(results["a"]), ektdae.open_dataset(results["b"])
    for name in ("p", "Q", "h1", "h2", "nu_bar", "u_slip"):
        assert _table_value(out, name, "A") == f"{float(a[name]):.6g}"
        assert _table_value(out, name, "B") == f"{float(b[name]):.6g}"
        assert _table_value(out, name, "B-A") == f"{float(b[name]) - float(a[name]):.6g}"
    assert _table_value(out, "R", "B-A") == f"{R_B - R_A:g}"
    assert "largest profile differences" in out


def test_profile_differences_are_taken_on_a_common_y_over_R_grid(results):
    cases = compare.load_cases(str(results["a"])) + compare.load_cases(str(results["b"]))
    table = compare.profile_differences(cases)
    a, b = ektdae.open_dataset(results["a"]), ektdae.open_dataset(results["b"])
    r = np.linspace(0.0, 1.0, compare.N_R)
    for name in ("nu", "u", "w"):
        diff = np.abs(np.interp(r, b.r.values, b[name].values) - np.interp(r, a.r.values, a[name].values))
        assert table.loc[name, "max|B-A|"] == pytest.approx(diff.max(), rel=1e-12)
        assert table.loc[name, "B-A at y/R"] == pytest.approx(r[np.argmax(diff)])


def test_a_trace_point_agrees_with_a_solve_at_its_pressure(results, capsys):
    spec = f"{results['trace']}:point=2"
    cases = compare.load_cases(spec) + compare.load_cases(str(results["at_point_2"]))
    assert [c.label for c in cases] == ["trace.nc:point=2", "at_point_2.nc"]
    table = compare.scalar_table(cases)
    for name in ("p", "Q", "nu_bar", "u_slip", "w_wall"):
        assert abs(table.loc[name, "B-A %"]) < 1e-5, name  # two converged solutions of the same state
    prof = compare.profile_differences(cases)
    assert (prof["max|B-A| %"] < 1e-5).all(), prof
    assert main(["compare", spec, str(results["at_point_2"])]) == 0
    assert "A = trace.nc:point=2 (trace)" in capsys.readouterr().out


def test_a_sweep_member_selected_by_value_agrees_with_its_solve(results):
    cases = compare.load_cases(f"{results['sweep']}:R={R_B:g}")
    assert len(cases) == 1 and cases[0].params["R"] == R_B
    solo = compare.load_cases(str(_solve_file(results, R_B, P_A)))
    table = compare.scalar_table(cases + solo)
    for name in ("Q", "h1", "nu_bar", "u_centre"):
        assert abs(table.loc[name, "B-A %"]) < 1e-5, name
    assert table.loc["p", "A"] == P_A


def test_an_unselected_sweep_or_trace_expands_into_its_members(results, capsys):
    assert main(["compare", str(results["sweep"])]) == 0
    out = capsys.readouterr().out
    assert f"A = sweep.nc:R={R_A:g} (sweep)" in out and f"B = sweep.nc:R={R_B:g} (sweep)" in out
    trace = ektdae.open_dataset(results["trace"])
    assert len(compare.load_cases(str(results["trace"]))) == trace.sizes["point"]
    with pytest.raises(ValueError, match="choose some"):
        compare.load_cases(str(results["trace"]), max_cases=2)


def test_select_applies_to_every_file_that_has_the_dimension(results, capsys):
    assert main(["compare", str(results["a"]), str(results["sweep"]), "--select", f"R={R_B:g}"]) == 0
    out = capsys.readouterr().out
    assert "A = a.nc (solve)" in out and f"B = sweep.nc:R={R_B:g} (sweep)" in out
    assert "C =" not in out


def test_overlay_plot(results, tmp_path, capsys):
    png = tmp_path / "overlay.png"
    assert main(["compare", str(results["a"]), str(results["b"]), f"{results['trace']}:point=1", "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def _foreign(tmp_path: Path) -> Path:
    path = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(path)
    return path


def _text(tmp_path: Path) -> Path:
    path = tmp_path / "notes.nc"
    path.write_text("p, Q\n2, 12.7\n")
    return path


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (_text, "is not a netCDF file"),
        (_foreign, "is not an ektdae result"),
        (lambda tmp: tmp / "missing.nc", "no such file"),
    ],
    ids=["not-netcdf", "netcdf-not-ektdae", "missing"],
)
@pytest.mark.parametrize("command", ["compare", "export"])
def test_bad_files_are_refused_in_one_line(results, tmp_path, bad, message, command, cli):
    path = bad(tmp_path)
    args = ["compare", str(results["a"]), str(path)] if command == "compare" else ["export", str(path), "--csv"]
    proc = cli(*args, cwd=ROOT)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ektdae: error:") and message in lines[0], proc.stderr


@pytest.mark.parametrize(
    ("suffix", "message"),
    [(":point=99", "is not in the file"), (":R=5", "no dimension 'R'"), (":point=fold", "no fold point")],
)
def test_bad_selections_are_refused_in_one_line(results, capsys, suffix, message):
    assert main(["compare", str(results["a"]), f"{results['trace']}{suffix}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_one_case_is_nothing_to_compare(results, capsys):
    assert main(["compare", str(results["a"])]) == 2
    assert "nothing to compare" in capsys.readouterr().err


def test_export_a_solve_to_csv(results, tmp_path):
    out = tmp_path / "a.csv"
    assert main(["export", str(results["a"]), "--csv", "-o", str(out)]) == 0
    table = pd.read_csv(out)
    ds = ektdae.open_dataset(results["a"])
    assert len(table) == ds.sizes["y"]
    np.testing.assert_array_equal(table["y"].to_numpy(), ds.y.values)
    np.testing.assert_allclose(table["nu"].to_numpy(), ds.nu.values, rtol=1e-15)
    assert (table["Q"] == float(ds.Q)).all() and (table["R"] == R_A).all()


def test_export_flattens_a_trace_one_row_per_point_and_grid_point(results, tmp_path):
    assert main(["export", str(results["trace"]), "--csv", "-o", str(tmp_path / "t.csv")]) == 0
    tr = ektdae.open_dataset(results["trace"])
    table = pd.read_csv(tmp_path / "t.csv")
    assert len(table) == tr.sizes["point"] * tr.sizes["r"]
    assert list(table.columns[:3]) == ["point", "y", "r"]
    last = table[table.point == tr.sizes["point"] - 1]
    np.testing.assert_allclose(last["u"].to_numpy(), tr.u_profile.isel(point=-1).values, rtol=1e-15)
    np.testing.assert_allclose(last["y"].to_numpy(), tr.r.values * R_A, rtol=1e-15)
    assert (last["Q"] == float(tr.Q[-1])).all()


def test_export_scalars_one_row_per_member(results, tmp_path, capsys):
    assert main(["export", str(results["sweep"]), "--csv", "--scalars"]) == 0
    written = results["sweep"].with_suffix(".scalars.csv")
    assert f"wrote {written}" in capsys.readouterr().out
    table = pd.read_csv(written)
    sw = ektdae.open_dataset(results["sweep"])
    assert list(table["R"]) == [R_A, R_B]
    np.testing.assert_allclose(table["Q"].to_numpy(), sw.Q.values, rtol=1e-15)
    assert "nu" not in table.columns


def test_export_needs_a_format(results, cli):
    proc = cli("export", str(results["a"]), cwd=ROOT)
    assert proc.returncode == 2 and "--csv" in proc.stderr


def test_help_documents_the_selection_syntax(cli):
    proc = cli("compare", "--help", cwd=ROOT)
    assert proc.returncode == 0
    for text in ("point=3", "point=fold", "R=12", "--select", "-o"):
        assert text in proc.stdout
