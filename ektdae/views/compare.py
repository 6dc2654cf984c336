"""Results side by side (`ektdae compare`): the scalars and the profiles of cases with their differences from
the first, as a table and as an overlay plot. The cases are those of `members` (FILE[:name=value,...])."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..results.dataset import N_R, PROFILES
from .members import Case, load_cases

#: the comparison's names; `load_cases` (from .members) is how its cases are made from FILE[:SEL] specs
__all__ = ["Case", "format_comparison", "load_cases", "plot_overlay", "profile_differences", "scalar_table"]


def scalar_table(cases: Sequence[Case], names: Sequence[str] | None = None) -> pd.DataFrame:
    """Parameters and scalars of the cases side by side, with differences from the first case.

    Parameters
    ----------
    cases : sequence of Case
        The first is the reference A.
    names : sequence of str, optional
        The rows, in order; default: every parameter and scalar the cases hold.

    Returns
    -------
    pandas.DataFrame
        One row per quantity; columns: one per case (named A, B, C, ... in order), then ``B-A``,
        ``C-A``, ... and the relative differences ``(B-A)/|A|`` in percent (NaN where A is 0).

    Examples
    --------
    >>> import numpy as np
    >>> a = Case("a", "solve", {"R": 5.0}, {"p": 2.0, "Q": 12.0}, np.zeros(0))
    >>> b = Case("b", "solve", {"R": 6.0}, {"p": 2.0, "Q": 15.0}, np.zeros(0))
    >>> scalar_table([a, b])[["A", "B", "B-A", "B-A %"]]
       A     B  B-A  B-A %
    R  5.0   6.0  1.0   20.0
    p  2.0   2.0  0.0    0.0
    Q 12.0  15.0  3.0   25.0
    """
    letters = _letters(len(cases))
    if names is None:
        names = list(dict.fromkeys(k for c in cases for k in (*c.params, *c.scalars)))
    columns = {}
    for letter, c in zip(letters, cases, strict=True):
        columns[letter] = [c.params.get(k, c.scalars.get(k, math.nan)) for k in names]
    table = pd.DataFrame(columns, index=list(names), dtype=float)
    ref = table[letters[0]]
    for letter in letters[1:]:
        table[f"{letter}-{letters[0]}"] = table[letter] - ref
    with np.errstate(divide="ignore", invalid="ignore"):
        for letter in letters[1:]:
            rel = (table[letter] - ref) / ref.abs() * 100.0
            table[f"{letter}-{letters[0]} %"] = rel.where(ref != 0.0)
    return table


def profile_differences(cases: Sequence[Case], n: int = N_R) -> pd.DataFrame:
    """The largest difference of each profile from the first case's, on a common grid of y/R.

    For each other case X, columns ``max|X-A|`` (the largest absolute difference), ``X-A at y/R`` (where
    it occurs) and ``max|X-A| %`` (relative to the largest magnitude of A's profile, in percent).

    Examples
    --------
    >>> import numpy as np
    >>> r = np.linspace(0.0, 1.0, 11)
    >>> a = Case("a", "solve", {}, {}, r, {"u": 1.0 - r**2})
    >>> b = Case("b", "solve", {}, {}, r, {"u": 1.0 - r})
    >>> d = profile_differences([a, b])
    >>> round(float(d.loc["u", "max|B-A|"]), 6), float(d.loc["u", "B-A at y/R"])
    (0.25, 0.5)
    """
    letters = _letters(len(cases))
    grid = np.linspace(0.0, 1.0, n)
    names = [k for k in PROFILES if all(k in c.profiles for c in cases)]
    out = pd.DataFrame(index=names, dtype=float)
    ref = cases[0]
    for letter, c in zip(letters[1:], cases[1:], strict=True):
        big, at, rel = [], [], []
        for k in names:
            a = ref.profile_on(grid, k)
            diff = np.abs(c.profile_on(grid, k) - a)
            if np.all(np.isnan(diff)):  # a failed sweep member
                big.append(math.nan)
                at.append(math.nan)
                rel.append(math.nan)
                continue
            i = int(np.nanargmax(diff))
            scale = float(np.nanmax(np.abs(a)))
            big.append(float(diff[i]))
            at.append(float(grid[i]))
            rel.append(100.0 * float(diff[i]) / scale if scale > 0 else math.nan)
        out[f"max|{letter}-A|"] = big
        out[f"{letter}-A at {ref.coordinate}"] = at
        out[f"max|{letter}-A| %"] = rel
    return out


def _letters(n: int) -> list[str]:
    return [chr(ord("A") + i) if i < 26 else f"C{i}" for i in range(n)]


def format_comparison(cases: Sequence[Case]) -> str:
    """The text `ektdae compare` prints: the legend, the scalar table and the profile differences.

    Examples
    --------
    >>> import numpy as np
    >>> r = np.linspace(0.0, 1.0, 11)
    >>> a = Case("a.nc", "solve", {"R": 5.0}, {"Q": 12.0}, r, {"u": 1.0 - r**2})
    >>> b = Case("b.nc", "solve", {"R": 6.0}, {"Q": 15.0}, r, {"u": 1.0 - r})
    >>> print(format_comparison([a, b]))
    cases:
      A = a.nc (solve)
      B = b.nc (solve)
    <BLANKLINE>
    scalars (differences from A):
       A  B  B-A  B-A %
    R  5  6    1     20
    Q 12 15    3     25
    <BLANKLINE>
    largest profile differences from A on a common grid of 101 points of y/R:
      max|B-A|  B-A at y/R  max|B-A| %
    u     0.25         0.5          25
    """
    letters = _letters(len(cases))
    lines = ["cases:"]
    lines += [
        f"  {letter} = {c.label} ({c.kind}{'' if c.model == 'ekt' else ', model ' + c.model})"
        for letter, c in zip(letters, cases, strict=True)
    ]
    fmt = {"float_format": lambda v: f"{v:.6g}", "na_rep": "nan"}
    lines += ["", "scalars (differences from A):", scalar_table(cases).to_string(**fmt)]
    prof = profile_differences(cases)
    if len(prof.index):
        lines += ["", f"largest profile differences from A on a common grid of {N_R} points of {cases[0].coordinate}:"]
        lines.append(prof.to_string(**fmt))
    return "\n".join(lines)


def plot_overlay(cases: Sequence[Case], path: str | Path) -> Path:
    """Draw the profiles of all cases over each other against y/R (six panels) and save a PNG.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> r = np.linspace(0.0, 1.0, 11)
    >>> prof = {k: 1.0 - r**2 for k in PROFILES}
    >>> out = plot_overlay([Case("a", "solve", {}, {}, r, prof)], os.path.join(tempfile.mkdtemp(), "o.png"))
    >>> out.stat().st_size > 0
    True
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [k for k in PROFILES if all(k in c.profiles for c in cases)]
    fig, axes = plt.subplots(2, 3, figsize=(12, 7), constrained_layout=True)
    letters = _letters(len(cases))
    for ax, name in zip(axes.flat, names, strict=False):  # six panels, up to six profiles
        for letter, c in zip(letters, cases, strict=True):
            ax.plot(c.r, c.profiles[name], lw=1.3, label=f"{letter}: {c.label}")
        ax.set_xlabel(cases[0].coordinate)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(names) :]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    from .plotting import save_figure

    try:
        return save_figure(fig, path)  # exactly path (a PNG unless its suffix names another format)
    finally:
        plt.close(fig)
