"""`ektdae stability`, and `ektdae plot` / `info` of a stability file: the table, the file, one-line errors."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
import xarray as xr

import ektdae
from ektdae.cli.app import main
from ektdae.cli.stability import NEUTRAL, family_table, verdict
from ektdae.results.dataset import write_netcdf
from ektdae.stability.plot import family_marks, leading_growth, plot_stability

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def solve_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("stab_cli") / "solve.nc"
    write_netcdf(ektdae.solve(5.0, p=2.0), path)
    return path


@pytest.fixture(scope="module")
def stab_file(solve_file):
    out = solve_file.with_name("stab.nc")
    rc = main(["stability", str(solve_file), "--k", "0,0.01,0.5", "--no-check", "-o", str(out)])
    assert rc == 0
    return out


def _rows(text: str) -> list[list[str]]:
    lines = text.strip().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["k"]) + 1
    return [ln.split() for ln in lines[start:] if ln and not ln.startswith("wrote")]


def test_the_table_is_the_least_stable_mode_of_the_file(stab_file, capsys):
    st = ektdae.open_dataset(stab_file)
    assert st.attrs["ektdae_kind"] == "stability" and list(st["k"].values) == [0.0, 0.01, 0.5]
    assert main(["info", str(stab_file)]) == 0
    rows = _rows(capsys.readouterr().out)
    assert len(rows) == 3
    for row, ik in zip(rows, range(3), strict=True):
        g = float(st["growth_rate"].values[ik, 0])
        assert float(row[0]) == pytest.approx(float(st["k"].values[ik]))
        assert float(row[1]) == pytest.approx(g, rel=1e-5, abs=1e-12)
        assert row[3] == str(st["parity"].values[ik, 0])
        assert row[4] == "-" and row[5] == verdict(g) == str(st["verdict"].values[ik])  # (--no-check: no estimate)
    assert rows[0][2] == "-"  # no phase speed at k = 0


def test_plot_draws_the_growth_rates(stab_file, tmp_path):
    png = tmp_path / "st.png"
    assert main(["plot", str(stab_file), "-o", str(png)]) == 0
    assert png.stat().st_size > 0
    fig = plot_stability(ektdae.open_dataset(stab_file))
    assert "growth rate" in fig.axes[0].get_ylabel() and "phase speed" in fig.axes[1].get_ylabel()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--k", "0,-1"], "must be >= 0"),
        (["--k", "a,b"], "--k 'a,b' is not a comma-separated list"),
        (["--jobs", "0"], "--jobs 0 must be at least 1"),
        (["-o", "/nonexistent-folder/x.nc"], "cannot write"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(solve_file, capsys, args, message):
    assert main(["stability", str(solve_file), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_files_that_are_not_steady_solutions_are_refused(stab_file, tmp_path, capsys):
    assert main(["stability", str(tmp_path / "missing.nc")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["stability", str(stab_file)]) == 2
    assert "is a stability result" in capsys.readouterr().err


def test_verdicts():
    assert verdict(1e-3) == "unstable" and verdict(-1e-3) == "stable"
    assert verdict(0.5 * NEUTRAL) == "neutral" and verdict(-0.5 * NEUTRAL) == "neutral"
    assert verdict(1e-6, uncertainty=1e-5) == "neutral"  # within the convergence estimate
    assert verdict(float("nan")) == "no mode"


def _family() -> xr.Dataset:
    """A synthetic family stability file: growth rates that change sign along p and k."""
    p = np.array([1.0, 2.0, 4.0, 8.0])
    k = np.array([0.0, 0.01, 0.1])
    g = np.stack([np.outer(np.log(p / 3.0), k + 0.01), np.outer(np.log(p / 3.0), k + 0.01) - 1.0], axis=-1)
    par = np.broadcast_to(np.array(["symmetric", "antisymmetric"]), g.shape)
    return xr.Dataset(
        {
            "growth_rate": (("point", "k", "mode"), g),
            "phase_speed": (("point", "k", "mode"), np.ones_like(g)),
            "parity": (("point", "k", "mode"), par),
            "p": ("point", p),
            "Q": ("point", np.array([10.0, 30.0, 20.0, 5.0])),
            "h2": ("point", np.array([0.0, 0.0, 0.5, 1.0])),
            "branch": ("point", np.array(["low", "low", "high", "high"])),
        },
        coords={"k": k, "point": np.arange(4)},
        attrs={"ektdae_kind": "stability", "R": 12.0},
    )


def test_family_table_and_map():
    st = _family()
    lines = family_table(st).splitlines()
    assert len(lines) == 5
    assert lines[1].split()[-1] == "stable" and lines[4].split()[-1] == "unstable"
    assert float(lines[4].split()[-3]) == pytest.approx(np.log(8 / 3) * 0.11, rel=1e-3)
    assert np.allclose(leading_growth(st), st["growth_rate"].values[..., 0])
    assert family_marks(st) == {"fold": 2.0, "bed onset": 4.0}
    fig = plot_stability(st)
    assert "wall pressure" in fig.axes[0].get_ylabel()


def test_the_table_says_which_k_is_unresolved(short_waves):
    """`ektdae stability`'s table: per k the leading mode's difference between n and 1.5 n and its verdict; the
    header names the unresolved k (k = 1e3 on the low branch read "neutral", k = 1 "stable")."""
    from ektdae.cli.stability import summary

    text = summary(short_waves)
    assert "converged: NO at k = 1, 1000 (max |sigma(n) - sigma(1.5 n)| " in text.splitlines()[0]
    rows = _rows(text)
    assert [r[-1] for r in rows] == ["unstable", "unresolved", "unresolved"]
    assert float(rows[1][4]) == pytest.approx(float(short_waves["resolution_difference"].sel(k=1.0)[0]), rel=0.05)


def test_the_help_says_the_librarys_default_degree_and_range(capsys):
    from ektdae.cli import stability as cli_stability
    from ektdae.stability import api

    assert (cli_stability.DEFAULT_N, cli_stability.N_RANGE) == (api.DEFAULT_N, f"{api.N_MIN} to {api.N_MAX}")
    with pytest.raises(SystemExit):
        main(["stability", "--help"])
    assert f"(default {api.DEFAULT_N})" in " ".join(capsys.readouterr().out.split())


def _one_solution(k: np.ndarray, resolved: np.ndarray | None = None) -> xr.Dataset:
    """A synthetic stability file of one solution: two modes per k, the first symmetric."""
    g = np.stack([0.1 - k, -1.0 - k], axis=-1)
    f = np.stack([-50.0 * k, 1.66 + 0 * k], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(k[:, None] > 0, -f / np.where(k[:, None] > 0, k[:, None], 1.0), np.nan)
    par = np.broadcast_to(np.array(["symmetric", "antisymmetric"]), g.shape)
    data = {"growth_rate": (("k", "mode"), g), "frequency": (("k", "mode"), f), "phase_speed": (("k", "mode"), c),
            "parity": (("k", "mode"), par)}  # fmt: skip
    if resolved is not None:
        data["resolved"] = (("k", "check"), resolved)
        data["resolution_difference"] = (("k", "check"), np.where(resolved == 1, 1e-12, 0.3))
    attrs = {"ektdae_kind": "stability", "R": 14.0, "p": 19.7, "Q": 150.0, "h2": 1.81, "branch": "high", "n": 32}
    return xr.Dataset(data, coords={"k": k}, attrs=attrs)


def test_a_plot_says_the_branch_and_units_and_marks_what_is_unresolved():
    from ektdae.stability.plot import UNRESOLVED_LABEL

    k = np.array([0.0, 1e-3, 0.01, 1.0])
    resolved = np.ones((4, 2), dtype=np.int8)
    resolved[3, 0] = 0  # the leading (symmetric) mode at k = 1
    fig = plot_stability(_one_solution(k, resolved))
    title = fig._suptitle.get_text()
    assert "high branch" in title and "h2 = 1.81 d" in title and "R = 14 d" in title
    growth, speed = fig.axes
    assert "(g/d)^{1/2}" in growth.get_ylabel() and "(g d)^{1/2}" in speed.get_ylabel()
    marks = [ln for ln in growth.get_lines() if ln.get_label() == UNRESOLVED_LABEL]
    assert len(marks) == 1 and list(marks[0].get_xdata()) == [1.0]
    # the antisymmetric oscillation's -Im sigma / k ~ 1/k: a symlog scale keeps the travelling modes readable
    assert speed.get_yscale() == "symlog"


def test_a_plot_of_k_0_alone_is_the_spectrum():
    fig = plot_stability(_one_solution(np.array([0.0])))
    assert len(fig.axes) == 1  # no phase-speed panel: there is none at k = 0
    ax = fig.axes[0]
    assert "frequency" in ax.get_xlabel() and "k = 0" in ax.get_title()
    assert [len(ln.get_xdata()) for ln in ax.get_lines() if ln.get_label() in ("symmetric", "antisymmetric")] == [1, 1]


def test_the_map_has_a_legend_and_one_size_of_p_labels():
    fig = plot_stability(_family())
    ax = fig.axes[0]
    assert any("neutral curve" in t.get_text() for t in ax.get_legend().get_texts())
    assert {"fold (p = 2)", "bed onset (p = 4)"} <= {t.get_text() for t in ax.get_legend().get_texts()}
    sizes = {t.get_fontsize() for t in ax.get_yticklabels(which="both") if t.get_text()}
    assert len(sizes) == 1

