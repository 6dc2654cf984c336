"""Every file command knows every kind of result: plane-shear files (solved on the command line, then info,
check, plot, export, compare) and stability files (export as one table per set of dimensions, compare of
spectra). Before, `ektdae solve --geometry plane-shear` said "--R is required", `info`, `export` and `compare`
of plane-shear files and `export` and `compare` of stability files stopped with tracebacks (KeyError 'failed',
KeyError 'r'), and `export stab.nc` wrote the cross product k x mode x lead x check."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import ektdae
from ektdae.plane_shear import ImposedWall

#: the DEM case of docs/validation.md on the command line
MATERIAL = ["--mu", "0", "--nu-c", "0.636", "--e-n", "0.8", "--k-n", "1e6", "--theta", f"{math.pi / 6!r}"]
GAP = ["--geometry", "plane-shear", "--H", "18", "--nu-mean", "0.447"]


@pytest.fixture(scope="module")
def files(tmp_path_factory, cli):
    d = tmp_path_factory.mktemp("kinds")
    bumpy, imposed = d / "bumpy.nc", d / "imposed.nc"
    assert cli("solve", *GAP, *MATERIAL, "-o", str(bumpy)).returncode == 0
    run = cli("solve", *GAP, *MATERIAL, "--wall", "imposed:0.33,0.00435", "-o", str(imposed))
    assert run.returncode == 0, run.stderr
    solve = ektdae.solve(5.0, p=2.0)
    st = ektdae.stability(solve, k=[0.01, 0.1])
    family = ektdae.stability(ektdae.trace(5.0, max_points=3), k=[0.01, 0.1])
    paths = {"bumpy": bumpy, "imposed": imposed, "summary": run.stdout}
    for name, ds in (("stab", st), ("family", family), ("solve", solve)):
        paths[name] = d / f"{name}.nc"
        ds.to_netcdf(paths[name])
    return paths


def test_solve_geometry_plane_shear_writes_what_the_library_solves(files):
    """The command's file is the library's solution of the same case (and passed its check)."""
    got = ektdae.open_dataset(files["imposed"])
    params = ektdae.Params(mu=0.0, nu_c=0.636, e_n=0.8, k_n=1e6, theta=math.pi / 6)
    want = ektdae.solve(geometry="plane-shear", H=18.0, nu_mean=0.447, wall=ImposedWall(0.33, 0.00435), params=params)
    np.testing.assert_allclose(got["nu"].values, want["nu"].values, rtol=0, atol=1e-12)
    assert got.attrs["wall"] == "imposed" and got.attrs["wall_u"] == 0.33
    assert "plane shear: H = 18 d" in files["summary"] and "imposed wall u = 0.33 U" in files["summary"]


@pytest.mark.parametrize(
    "args, named",
    [
        (["solve", *GAP, "--R", "5"], "--R"),
        (["solve", "--R", "5", "--p", "2", "--H", "18"], "--H"),
        (["solve", "--geometry", "plane-shear", "--H", "18"], "--nu-mean"),
        (["solve", *GAP, "--wall", "imposed:0.33"], "--wall"),
        (["solve", *GAP, "--wall", "imposed:0.9,0.01"], "wall.u"),
        (["solve", *GAP, "--wall", "smooth"], "--wall"),
        (["solve", "--p", "2"], "--R is required"),
    ],
)
def test_solve_options_of_the_other_geometry_are_refused_in_one_line(cli, args, named):
    run = cli(*args)
    assert run.returncode == 2 and named in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr


@pytest.mark.parametrize("which", ["bumpy", "imposed"])
def test_info_and_check_of_plane_shear_files(files, cli, which):
    info = cli("info", str(files[which]))
    assert info.returncode == 0 and "plane shear: H = 18 d, nu_mean = 0.447" in info.stdout, info.stderr
    check = cli("check", str(files[which]))
    assert check.returncode == 0 and "verified" in check.stdout, check.stderr


def test_plot_of_a_plane_shear_file(files, cli, tmp_path):
    out = tmp_path / "ps.png"
    run = cli("plot", str(files["bumpy"]), "-o", str(out))
    assert run.returncode == 0 and out.stat().st_size > 0, run.stderr


def test_export_of_a_plane_shear_file_has_its_own_columns(files, cli, tmp_path):
    out = tmp_path / "ps.csv"
    assert cli("export", str(files["bumpy"]), "--csv", "-o", str(out)).returncode == 0
    table = pd.read_csv(out)
    ds = ektdae.open_dataset(files["bumpy"])
    assert len(table) == ds.sizes["y"] and "r" not in table and "R" not in table
    np.testing.assert_array_equal(table["p_profile"], ds["p_profile"].values)  # not overwritten by the scalar p
    assert (table["p"] == float(ds["p"])).all() and (table["H"] == 18.0).all()
    scalars = cli("export", str(files["bumpy"]), "--csv", "--scalars", "-o", "-")
    row = pd.read_csv(pd.io.common.StringIO(scalars.stdout))
    assert len(row) == 1 and float(row["slip"][0]) == float(ds["slip"])


def test_compare_of_plane_shear_files(files, cli):
    run = cli("compare", str(files["bumpy"]), str(files["imposed"]))
    assert run.returncode == 0, run.stderr
    assert "2y/H" in run.stdout and "slip" in run.stdout and "nu_centre" in run.stdout
    mixed = cli("compare", str(files["bumpy"]), str(files["solve"]))
    assert mixed.returncode == 2 and "do not compare" in mixed.stderr


def test_export_of_a_stability_file_is_one_table_per_set_of_dimensions(files, cli, tmp_path):
    """Not the cross product k x mode x lead x check: the modes per k, the eigenfunctions per k, lead and y,
    the convergence check per k, each a table of its own dimensions' rows."""
    st = xr.open_dataset(files["stab"])
    out = tmp_path / "stab.csv"
    run = cli("export", str(files["stab"]), "--csv", "-o", str(out))
    assert run.returncode == 0, run.stderr
    modes = pd.read_csv(tmp_path / "stab.modes.csv")
    assert len(modes) == st.sizes["k"] * st.sizes["mode"] and not {"lead", "y", "check"} & set(modes.columns)
    growth = st["growth_rate"].values
    np.testing.assert_array_equal(modes["growth_rate"].to_numpy().reshape(growth.shape), growth)
    functions = pd.read_csv(tmp_path / "stab.eigenfunctions.csv")
    assert len(functions) == st.sizes["k"] * st.sizes["lead"] * st.sizes["y"] and "mode" not in functions
    check = pd.read_csv(tmp_path / "stab.check.csv")
    assert len(check) == st.sizes["k"] * st.sizes["check"] and "resolution_difference" in check
    one = cli("export", str(files["stab"]), "--csv", "--table", "modes", "-o", "-")
    assert one.returncode == 0 and one.stdout.splitlines()[0].startswith("k,mode,growth_rate")
    refused = cli("export", str(files["stab"]), "--csv", "-o", "-")
    assert refused.returncode == 2 and "choose one" in refused.stderr


def test_export_of_a_family_s_stability_file(files, cli, tmp_path):
    fam = xr.open_dataset(files["family"])
    assert cli("export", str(files["family"]), "--csv", "-o", str(tmp_path / "f.csv")).returncode == 0
    modes = pd.read_csv(tmp_path / "f.modes.csv")
    assert len(modes) == fam.sizes["point"] * fam.sizes["k"] * fam.sizes["mode"]
    points = pd.read_csv(tmp_path / "f.points.csv")
    np.testing.assert_array_equal(points["p"], fam["p"].values)


def test_compare_of_stability_files(files, cli, tmp_path):
    """Two spectra side by side (the leading modes per k) and overlaid; a family's points by its selection,
    and the hint for an unselected family that names it."""
    out = tmp_path / "spectra.png"
    run = cli("compare", str(files["stab"]), f"{files['family']}:point=1", "-o", str(out))
    assert run.returncode == 0, run.stderr
    st = xr.open_dataset(files["stab"])
    assert f"{float(st['growth_rate'].values[0, 0]):.6g}" in run.stdout and out.stat().st_size > 0
    mixed = cli("compare", str(files["stab"]), str(files["solve"]))
    assert mixed.returncode == 2 and "stability files compare with stability files" in mixed.stderr
    family = cli("compare", str(files["family"]))
    assert family.returncode == 0 and "point=2" in family.stdout  # a small family: every point, as for traces


@pytest.fixture(scope="module")
def absolute(tmp_path_factory):
    """A file of the kind ektdae.absolute_instability writes (its required variables, a complex k0 and sigma0,
    the saddles on their own dimension), made here: the file commands only read it."""
    from ektdae.results.dataset import KIND_ABSOLUTE, base_attrs, param_attrs
    from ektdae.results.files import write_netcdf

    ds = xr.Dataset(
        {
            "k0": ((), 0.01 - 0.5j),
            "sigma0": ((), -2.3 + 0.1j),
            "absolute_growth_rate": ((), -2.3),
            "regime": ((), "convective"),
            "saddle_k0": (("saddle",), np.array([0.01 - 0.5j, 1.1 - 0.4j])),
            "saddle_pinches": (("saddle",), np.array([1, -1], dtype=np.int8)),
            "max_growth_rate": ((), -1.2),
            "k_max_growth": ((), 0.3),
            "mode_parity": ((), "symmetric"),
            "mode_origin": ((), "scan"),
            "contour_holds": ((), np.int8(1)),
            "contour_growth_rate": ((), -2.3),
            "edge_speed_trailing": ((), 1.5),
            "edge_speed_leading": ((), 7.5),
            "edges_complete": ((), np.int8(1)),
        },
        coords={"saddle": [0, 1]},
    )
    ds.attrs.update(base_attrs(KIND_ABSOLUTE), R=5.0, base_kind="solve", **param_attrs(ektdae.Params()))
    return write_netcdf(ds, tmp_path_factory.mktemp("absolute") / "abs.nc")


def test_the_other_kinds_are_summarised_exported_and_refused_in_one_line(absolute, cli, tmp_path):
    """A kind that compare, check and plot have no view of (absolute-instability, spatial-growth): info summarises
    it (`ektdae absolute`'s summary), export writes its tables (complex values as _re and _im columns), compare,
    check and plot refuse it in one line. Before, info stopped with KeyError 'failed' and export wrote the cross
    product of its dimensions."""
    info = cli("info", str(absolute))
    assert info.returncode == 0 and "absolute instability at R = 5" in info.stdout, info.stdout + info.stderr
    assert "regime: convective" in info.stdout and "k0 = 0.01-0.5i" in info.stdout
    assert cli("export", str(absolute), "--csv", "-o", str(tmp_path / "abs.csv")).returncode == 0
    saddles = pd.read_csv(tmp_path / "abs.saddle.csv")
    assert len(saddles) == 2 and list(saddles["saddle_k0_im"]) == [-0.5, -0.4]
    scalars = pd.read_csv(tmp_path / "abs.scalars.csv")
    assert len(scalars) == 1 and float(scalars["k0_re"][0]) == 0.01 and scalars["regime"][0] == "convective"
    for args in (("compare", str(absolute), str(absolute)), ("check", str(absolute)), ("plot", str(absolute))):
        run = cli(*args, "-o", str(tmp_path / "x.png")) if args[0] == "plot" else cli(*args)
        assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, (args, run.stderr)
