"""`ektdae absolute FILE` (cli/absolute.py): the summary is the file's, a family's store resumes, one-line errors with
their exit codes."""

from __future__ import annotations

import pytest

import ektdae
from ektdae.cli.app import main
from ektdae.results.dataset import write_netcdf
from ektdae.runs import stability_runs
from ektdae.stability import open_flow

#: A short symmetric scan on small solutions (R = 5): seconds per point.
K = "0,1e-3,0.01,0.03,0.05,0.1,0.3"
SHORT = ["--k", K, "--parity", "symmetric", "--no-check"]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("absolute_cli")
    write_netcdf(ektdae.solve(5.0, p=2.0), d / "solve.nc")
    write_netcdf(ektdae.solve(5.0, p=0.5), d / "dilute.nc")
    write_netcdf(ektdae.trace(5.0, p_start=0.5, max_points=3), d / "trace.nc")
    return d


@pytest.fixture(scope="module")
def no_edges():
    """The packet's edges left out of the one-solution call (their walk is its longest step; tested elsewhere)."""
    mp = pytest.MonkeyPatch()
    mp.setattr(open_flow, "edges", lambda pencil, peak, scale: open_flow.Edges(failure="left out"))
    yield
    mp.undo()


def test_one_solution_prints_its_result_and_writes_it(files, no_edges, capsys):
    out = files / "a.nc"
    assert main(["absolute", str(files / "solve.nc"), *SHORT, "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    a = ektdae.open_dataset(out)
    assert a.attrs["ektdae_kind"] == "absolute-instability"
    assert f"regime: {a['regime'].values}" in printed and f"wrote {out}" in printed
    k0 = complex(a["k0"])
    assert f"k0 = {k0.real:.5g}{k0.imag:+.5g}i" in printed
    assert main(["info", str(out)]) == 0
    assert capsys.readouterr().out.strip() == printed.strip().rsplit("\n", 1)[0].strip()


def test_a_family_runs_as_jobs_and_resumes(files, capsys, monkeypatch):
    out = files / "fam.nc"
    assert main(["absolute", str(files / "trace.nc"), *SHORT, "--points-per-job", "2", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    a = ektdae.open_dataset(out)
    assert a.sizes["point"] == 3 and len(list((files / "fam.nc.parts").glob("*.nc"))) == 2
    rows = [ln.split() for ln in printed.splitlines() if ln[:5].strip().isdigit()]
    assert [int(r[0]) for r in rows] == [0, 1, 2]
    assert [r[5] for r in rows] == [str(v) or "none" for v in a["regime"].values]
    monkeypatch.setattr(stability_runs, "absolute_job", _never)
    assert main(["absolute", str(files / "trace.nc"), *SHORT, "--points-per-job", "2", "-o", str(out), "--resume"]) == 0
    assert capsys.readouterr().out.splitlines()[:5] == printed.splitlines()[:5]


def _never(**kwargs):
    raise AssertionError("a stored job was computed again")


def test_no_pinch_point_is_exit_3(files, no_edges, capsys):
    assert main(["absolute", str(files / "dilute.nc"), *SHORT]) == 3
    assert "no saddle point pinches" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["missing.nc"], "missing.nc"),
        (["{d}/solve.nc", "--k", "a,b"], "--k 'a,b' is not a comma-separated list"),
        (["{d}/solve.nc", "--k", "0,0.1"], "at least 3 increasing"),
        (["{d}/solve.nc", "--jobs", "0"], "--jobs 0 must be at least 1"),
        (["{d}/trace.nc", "--resume"], "--resume reuses a store"),
        (["{d}/solve.nc", "-o", "{d}/no/such/dir/a.nc"], "no such folder"),
        (["{d}/a.nc"], "ektdae absolute takes a solve or trace result"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(files, capsys, args, message):
    if not (files / "a.nc").exists():  # an absolute result as the input (a kind it does not take)
        write_netcdf(ektdae.absolute_instability(ektdae.solve(5.0, p=0.5), parity="symmetric", k=[0.0, 0.1, 0.3],
                                                 check=False), files / "a.nc")  # fmt: skip
    argv = ["absolute", *(a.format(d=files) for a in args)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("ektdae: error: ") and message in err and err.count("\n") == 1
