"""Drawing a stability result (`ektdae.stability`): growth rates against k, a map over a family, eigenfunctions.

Reads the Dataset only (no solve). `ektdae plot FILE` calls `plot_stability`; the paper's figures
(ektdae/paper/stability_figures.py) use the panels one by one.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

PARITY_STYLE = {"symmetric": ("tab:blue", "-", "o"), "antisymmetric": ("tab:red", "--", "s")}
#: The eigenfunction components drawn, with their labels.
MODE_FIELDS = (("nu", r"$|\nu'|$"), ("u", r"$|u'|$"), ("v", r"$|v'|$"), ("T", r"$|T'|$"))


def _pyplot():
    import matplotlib.pyplot as plt  # when something is drawn, never at import

    return plt


def leading_growth(st: xr.Dataset, parity: str | None = None) -> np.ndarray:
    """The largest growth rate over the modes (of one parity, or of both) per k (and per point: (..., k))."""
    g = st["growth_rate"].values
    if parity is not None:
        g = np.where(st["parity"].values.astype(str) == parity, g, np.nan)
    with np.errstate(all="ignore"):
        all_nan = np.all(np.isnan(g), axis=-1)
        out = np.nanmax(np.where(np.isnan(g), -np.inf, g), axis=-1)
    return np.where(all_nan, np.nan, out)


def leading_mode(st: xr.Dataset, parity: str, variable: str) -> np.ndarray:
    """A variable (phase_speed, frequency, ...) of the least stable mode of one parity, per k."""
    g = np.where(st["parity"].values.astype(str) == parity, st["growth_rate"].values, -np.inf)
    idx = np.argmax(g, axis=-1)
    vals = np.take_along_axis(st[variable].values, idx[..., None], axis=-1)[..., 0]
    return np.where(np.isfinite(np.take_along_axis(g, idx[..., None], axis=-1)[..., 0]), vals, np.nan)


def symlog_k(ax, k: np.ndarray) -> None:
    """A k axis that shows k = 0 and decades of k > 0 (linear below the smallest positive k)."""
    pos = k[k > 0]
    if len(pos):
        lin = float(pos.min())
        ax.set_xscale("symlog", linthresh=lin, linscale=0.5)
        ax.set_xlim(-0.3 * lin if np.any(k == 0) else 0.7 * lin, 1.5 * float(pos.max()))
    ax.set_xlabel(r"$k$ (per particle diameter)")


def draw_growth(ax, st: xr.Dataset, label: str = "", color=None, parities=None) -> None:
    """The leading growth rate against k, one line per parity."""
    k = st["k"].values
    for par in parities or PARITY_STYLE:
        c, ls, m = PARITY_STYLE[par]
        g = leading_growth(st, par)
        if np.all(np.isnan(g)):
            continue
        name = f"{label}, {par}" if label else par
        ax.plot(k, g, ls=ls, marker=m, ms=4, color=color or c, label=name)
    ax.axhline(0.0, color="0.5", lw=0.8)
    symlog_k(ax, k)
    ax.set_ylabel(r"leading growth rate Re $\sigma$")


def draw_phase_speed(ax, st: xr.Dataset, label: str = "", color=None) -> None:
    k = st["k"].values
    for par in PARITY_STYLE:
        c, ls, m = PARITY_STYLE[par]
        v = leading_mode(st, par, "phase_speed")
        if np.all(np.isnan(v)):
            continue
        ax.plot(k, v, ls=ls, marker=m, ms=4, color=color or c, label=f"{label}, {par}" if label else par)
    ax.axhline(0.0, color="0.5", lw=0.8)
    symlog_k(ax, k)
    ax.set_ylabel(r"phase speed $-$Im $\sigma / k$ of that mode")


def family_marks(st: xr.Dataset, y: str = "p") -> dict[str, float]:
    """The fold (largest Q) and the bed onset (first point with a bed) of a family, as values of y."""
    out = {}
    Q = st["Q"].values
    if np.any(np.isfinite(Q)):
        out["fold"] = float(st[y].values[int(np.nanargmax(Q))])
    bed = np.nonzero(st["h2"].values > 0)[0]
    if len(bed):
        out["bed onset"] = float(st[y].values[bed[np.argmin(st["p"].values[bed])]])
    return out


#: Growth rates below this (in modulus) are drawn on a linear scale in the map, larger ones logarithmically.
MAP_LINEAR_BELOW = 1e-3


def draw_map(ax, st: xr.Dataset, y: str = "p", marks: dict[str, float] | None = None):
    """The leading growth rate over (k, y) of a family (y = p: one value per point), the neutral curve
    (growth rate 0, over k > 0: at k = 0 the mass mode is neutral everywhere) drawn, the fold and the bed
    onset marked. Returns the colour mesh."""
    from matplotlib.colors import SymLogNorm
    from matplotlib.ticker import ScalarFormatter

    order = np.argsort(st[y].values)
    yv = st[y].values[order]
    k = st["k"].values
    G = leading_growth(st)[order]  # (point, k)
    top = float(np.nanmax(np.abs(G))) if np.any(np.isfinite(G)) else 1.0
    top = max(top, 10 * MAP_LINEAR_BELOW)
    norm = SymLogNorm(linthresh=MAP_LINEAR_BELOW, vmin=-top, vmax=top, base=10)
    mesh = ax.pcolormesh(k, yv, G, shading="nearest", cmap="RdBu_r", norm=norm)
    pos = k > 0
    Gp = G[:, pos]
    if pos.sum() > 1 and len(yv) > 1 and np.nanmin(Gp) < 0 < np.nanmax(Gp):
        ax.contour(k[pos], yv, Gp, levels=[0.0], colors="k", linewidths=1.4)
    symlog_k(ax, k)
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(ScalarFormatter())
    ax.tick_params(axis="y", which="minor", labelsize=7)
    ax.set_ylabel({"p": "wall pressure $p$", "Q": "flow rate $Q$"}.get(y, y))
    for (name, val), ls in zip((marks or family_marks(st, y)).items(), (":", "-."), strict=False):
        ax.axhline(val, color="k", ls=ls, lw=1.2)
        ax.text(k[pos][0] if pos.any() else k[0], val, f" {name}", va="bottom", ha="left", fontsize=8,
                bbox={"facecolor": "white", "alpha": 0.7, "lw": 0, "pad": 1})  # fmt: skip
    return mesh


def draw_eigenfunction(axes, st: xr.Dataset, k: float, lead: int = 0, label: str = "", color=None, ls="-") -> None:
    """|f'| of a leading mode at wavenumber k on y / R, each component scaled by its own maximum."""
    ik = int(np.argmin(np.abs(st["k"].values - k)))
    y = st["y"].values
    R = float(st.attrs.get("R", y[-1]))
    for ax, (f, name) in zip(axes, MODE_FIELDS, strict=True):
        v = st[f"{f}_mode_re"].values[ik, lead] + 1j * st[f"{f}_mode_im"].values[ik, lead]
        a = np.abs(v)
        scale = np.nanmax(a) if np.any(a > 0) else 1.0
        ax.plot(y / R, a / scale, color=color, ls=ls, label=label)
        ax.set_ylabel(name + " (scaled)")
        ax.set_xlabel("$y/R$")


def plot_stability(st: xr.Dataset):
    """`ektdae plot` of a stability file: growth rate and phase speed against k, or a map for a family."""
    plt = _pyplot()
    if "point" in st.dims:
        fig, ax = plt.subplots(figsize=(6.4, 4.8), layout="constrained")
        mesh = draw_map(ax, st)
        fig.colorbar(mesh, ax=ax, label=r"leading growth rate Re $\sigma$")
        ax.set_title(f"stability of the family at R = {st.attrs.get('R')}")
        return fig
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    draw_growth(a1, st)
    draw_phase_speed(a2, st)
    a1.legend(fontsize=8)
    a = st.attrs
    fig.suptitle(f"R = {a.get('R')}, Q = {float(a.get('Q', np.nan)):.4g}, p = {float(a.get('p', np.nan)):.4g}")
    return fig
