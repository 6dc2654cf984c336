"""A stability result (`ektdae.stability`) as tables and side by side: what `ektdae export` and `ektdae compare`
do with stability files (`export` also with the other results of several sets of dimensions, `TABLE_KINDS`).

A stability Dataset holds variables on different sets of dimensions: the modes per wavenumber (k, mode), the
eigenfunctions of the leading modes per k, lead and y, their surface displacement per k and lead, the
convergence check per k (k, check) and whether each k converged; a family's per point as well. Each set is one
table (`tables`): a row per combination of its own dimensions, never a cross product with another set's (which
would pair the growth rate of one mode with the eigenfunction of another).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from ..results.dataset import KIND_ABSOLUTE, KIND_SPATIAL, KIND_STABILITY
from .members import MAX_CASES, case_label, parse_spec, read_result, select_members

#: the table of each set of dimensions (a family's tables have "point" first)
TABLE_NAMES = {
    ("k", "mode"): "modes",
    ("k", "lead", "y"): "eigenfunctions",
    ("k", "lead"): "surface",
    ("k", "check"): "check",
    ("k",): "convergence",
    (): "points",
}
#: the kinds of result exported as one table per set of dimensions
TABLE_KINDS = (KIND_STABILITY, KIND_ABSOLUTE, KIND_SPATIAL)
#: the leading modes (by rank of the growth rate) a comparison shows per k
COMPARED_MODES = 3


def _name(dims: tuple[str, ...]) -> str:
    if not dims:
        return "scalars"
    inner = tuple(d for d in dims if d != "point")
    return TABLE_NAMES.get(inner, "_".join(dims))


def tables(st: xr.Dataset) -> dict[str, pd.DataFrame]:
    """One table per set of dimensions of a stability Dataset: name -> DataFrame with the dimensions'
    coordinates first, then the variables on exactly those dimensions.

    Examples
    --------
    >>> import ektdae
    >>> st = ektdae.stability(ektdae.solve(5.0, p=2.0), k=[0.01, 0.1])
    >>> t = tables(st)
    >>> sorted(t), len(t["modes"]) == st.sizes["k"] * st.sizes["mode"]
    (['check', 'convergence', 'eigenfunctions', 'modes', 'surface'], True)
    """
    groups: dict[tuple[str, ...], list[str]] = {}
    for name, var in st.data_vars.items():
        groups.setdefault(tuple(str(d) for d in var.dims), []).append(str(name))
    out = {}
    for dims, names in groups.items():
        if dims:
            frame = st[names].to_dataframe().reset_index()
            frame = frame[[*dims, *names]]  # not the coordinates of other dimensions
        else:
            frame = pd.DataFrame([{n: st[n].values.item() for n in names}])
        out[_name(dims)] = _real_columns(frame)
    return out


def _real_columns(frame: pd.DataFrame) -> pd.DataFrame:
    """A complex column (a complex k or sigma) as two real ones, NAME_re and NAME_im."""
    for name in [c for c in frame.columns if np.iscomplexobj(frame[c].to_numpy())]:
        values = frame.pop(name).to_numpy()
        frame[f"{name}_re"], frame[f"{name}_im"] = values.real, values.imag
    return frame


def table_paths(out: Path, names: Sequence[str]) -> dict[str, Path]:
    """Where each table goes: OUT with the table's name before its suffix, stab.csv -> stab.modes.csv."""
    return {n: out.with_name(f"{out.stem}.{n}{out.suffix or '.csv'}") for n in names}


@dataclass
class Spectrum:
    """One spectrum of a comparison: the stability of one steady solution (a family's point selected)."""

    label: str
    st: xr.Dataset


def load_spectra(spec: str, select: dict[str, str] | None = None, max_cases: int = MAX_CASES) -> list[Spectrum]:
    """The spectra a spec names: FILE (a solve's spectrum, or every point of a small family's) or FILE:point=i
    (also k=..., to compare at one wavenumber); `select` applies to every file that has the dimension."""
    path, own = parse_spec(spec)
    st = read_result(path)
    if st.attrs["ektdae_kind"] != KIND_STABILITY:
        raise ValueError(f"{path} is a {st.attrs['ektdae_kind']} result, not a stability one")
    selection = {k: v for k, v in (select or {}).items() if k in ("point", "k") and k in st.dims}
    selection.update(own)
    wrong = sorted(set(selection) - {"point", "k"})
    if wrong:
        raise ValueError(f"{path}: a spectrum is selected by point and k, not {', '.join(wrong)}")
    st = select_members(st, selection, path)
    if "k" not in st.dims:
        st = st.expand_dims("k")  # one k selected: still a spectrum over k
    if "point" not in st.dims:
        return [Spectrum(case_label(path, selection), st)]
    if st.sizes["point"] > max_cases:
        first = int(st["point"].values[0])
        n = st.sizes["point"]
        raise ValueError(f"{path} holds the spectra of {n} points of a family: choose some, e.g. {path}:point={first}")
    return [
        Spectrum(case_label(path, {**selection, "point": int(i)}), st.sel(point=i)) for i in st["point"].values
    ]


def _letters(n: int) -> list[str]:
    return [chr(ord("A") + i) if i < 26 else f"C{i}" for i in range(n)]


def spectra_table(spectra: Sequence[Spectrum], modes: int = COMPARED_MODES) -> pd.DataFrame:
    """Growth rate and phase speed of the leading modes (by rank) at every k of the first spectrum, per case,
    with the differences from the first (NaN where a case has not that k)."""
    letters = _letters(len(spectra))
    ref = spectra[0].st
    rows = []
    for k in ref["k"].values:
        for m in range(min(modes, ref.sizes["mode"])):
            row: dict[str, float | int | str] = {"k": float(k), "mode": m}
            for letter, sp in zip(letters, spectra, strict=True):
                hit = np.flatnonzero(np.isclose(sp.st["k"].values, k, rtol=1e-9, atol=1e-15))
                ok = hit.size and m < sp.st.sizes["mode"]
                for var in ("growth_rate", "phase_speed"):
                    row[f"{var} {letter}"] = float(sp.st[var].values[hit[0], m]) if ok else math.nan
                row[f"parity {letter}"] = str(sp.st["parity"].values[hit[0], m]) if ok else ""
            for letter in letters[1:]:
                row[f"growth_rate {letter}-A"] = row[f"growth_rate {letter}"] - row["growth_rate A"]
            rows.append(row)
    return pd.DataFrame(rows)


def format_spectra(spectra: Sequence[Spectrum]) -> str:
    """The text `ektdae compare` prints for stability files: the legend and the table of the leading modes."""
    lines = ["cases:"]
    for letter, sp in zip(_letters(len(spectra)), spectra, strict=True):
        a = sp.st.attrs
        base = f"stability of a {a.get('base_kind', '?')}, R = {float(a.get('R', math.nan)):g}"
        lines.append(f"  {letter} = {sp.label} ({base})")
    fmt = {"float_format": lambda v: f"{v:.6g}", "na_rep": "nan", "index": False}
    lines += ["", "leading modes per k (by rank of the growth rate), differences from A:"]
    lines.append(spectra_table(spectra).to_string(**fmt))
    return "\n".join(lines)


def plot_spectra(spectra: Sequence[Spectrum], path: str | Path) -> Path:
    """The leading growth rate and the phase speed of that mode against k, per parity, of every case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..stability.plot import draw_growth, draw_phase_speed
    from .plotting import save_figure

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (letter, sp) in enumerate(zip(_letters(len(spectra)), spectra, strict=True)):
        color = colors[i % len(colors)]
        draw_growth(axes[0], sp.st, label=f"{letter}: {sp.label}", color=color)
        draw_phase_speed(axes[1], sp.st, label=letter, color=color)
    axes[0].legend(fontsize=7)
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)
