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


#: Axis labels, with the units of `ektdae.stability`'s Dataset.
K_LABEL = r"$k$ (per particle diameter, $1/d$)"
GROWTH_LABEL = r"leading growth rate Re $\sigma$ ($(g/d)^{1/2}$)"
SPEED_LABEL = r"phase speed $-$Im $\sigma / k$ of that mode ($(g d)^{1/2}$)"
#: The phase speeds are drawn on a symlog scale, linear within +-SPEED_LINEAR: an oscillation that does not
#: travel (the high branch's antisymmetric mode, frequency 1.66 at k = 0) has -Im sigma / k ~ 1/k as k -> 0
#: (-1650 at k = 1e-3), which squashed the travelling modes (tens) on a linear scale.
SPEED_LINEAR = 10.0
#: How an unresolved mode (its eigenvalue differs between n and 1.5 n, `stability.verdict`) is marked.
UNRESOLVED_STYLE = {"ls": "none", "marker": "x", "ms": 9, "mew": 1.6, "color": "k"}
UNRESOLVED_LABEL = "unresolved (n against 1.5 n)"


def symlog_k(ax, k: np.ndarray) -> None:
    """A k axis that shows k = 0 and decades of k > 0 (linear below the smallest positive k)."""
    pos = k[k > 0]
    if len(pos):
        lin = float(pos.min())
        ax.set_xscale("symlog", linthresh=lin, linscale=0.5)
        ax.set_xlim(-0.3 * lin if np.any(k == 0) else 0.7 * lin, 1.5 * float(pos.max()))
    ax.set_xlabel(K_LABEL)


def _leading_index(st: xr.Dataset, parity: str | None) -> np.ndarray:
    """Per k (per point and k) the index of the least stable mode (of one parity)."""
    g = st["growth_rate"].values
    if parity is not None:
        g = np.where(st["parity"].values.astype(str) == parity, g, -np.inf)
    return np.argmax(np.where(np.isnan(g), -np.inf, g), axis=-1)


def unresolved(st: xr.Dataset, parity: str | None = None) -> np.ndarray:
    """Where the least stable mode (of one parity) is among the modes compared between n and 1.5 n and differs
    (bool per k, per point and k); all False without the convergence estimate."""
    idx = _leading_index(st, parity)
    if "resolved" in st:
        ok = st["resolved"].values
    elif "resolution_difference" in st:  # files from before the flag
        from .verdict import resolved

        sig = st["growth_rate"].values + 1j * st["frequency"].values
        ok = resolved(st["resolution_difference"].values, sig[..., : st.sizes["check"]])
    else:
        return np.zeros(idx.shape, dtype=bool)
    checked = idx < ok.shape[-1]
    flag = np.take_along_axis(ok, np.minimum(idx, ok.shape[-1] - 1)[..., None], axis=-1)[..., 0]
    return checked & (flag == 0)


def _mark_unresolved(ax, k: np.ndarray, values: np.ndarray, where: np.ndarray) -> None:
    if np.any(where & np.isfinite(values)):
        labels = ax.get_legend_handles_labels()[1]
        ax.plot(k[where], values[where], **UNRESOLVED_STYLE, label=None if UNRESOLVED_LABEL in labels else
                UNRESOLVED_LABEL)  # fmt: skip


def legend(ax, **kw) -> None:
    """The axes' legend with the unresolved marker's entry last."""
    handles, labels = ax.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: labels[i] == UNRESOLVED_LABEL)
    ax.legend([handles[i] for i in order], [labels[i] for i in order], **kw)


#: The growth rates are drawn on a symlog scale, linear within +-GROWTH_LINEAR: they span 1e-3 ... 10 at once.
GROWTH_LINEAR = 1e-4


def draw_growth(ax, st: xr.Dataset, label: str = "", color=None, parities=None) -> None:
    """The leading growth rate against k, one line per parity; unresolved values marked."""
    k = st["k"].values
    for par in parities or PARITY_STYLE:
        c, ls, m = PARITY_STYLE[par]
        g = leading_growth(st, par)
        if np.all(np.isnan(g)):
            continue
        name = f"{label}, {par}" if label else par
        ax.plot(k, g, ls=ls, marker=m, ms=4, color=color or c, label=name)
        _mark_unresolved(ax, k, g, unresolved(st, par))
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_yscale("symlog", linthresh=GROWTH_LINEAR)
    symlog_k(ax, k)
    ax.set_ylabel(GROWTH_LABEL)


def draw_phase_speed(ax, st: xr.Dataset, label: str = "", color=None) -> None:
    """The phase speed of each parity's least stable mode against k (symlog: SPEED_LINEAR); unresolved marked."""
    k = st["k"].values
    for par in PARITY_STYLE:
        c, ls, m = PARITY_STYLE[par]
        v = leading_mode(st, par, "phase_speed")
        if np.all(np.isnan(v)):
            continue
        ax.plot(k, v, ls=ls, marker=m, ms=4, color=color or c, label=f"{label}, {par}" if label else par)
        _mark_unresolved(ax, k, v, unresolved(st, par))
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_yscale("symlog", linthresh=SPEED_LINEAR)
    symlog_k(ax, k)
    ax.set_ylabel(SPEED_LABEL)


def draw_spectrum(ax, st: xr.Dataset, ik: int = 0) -> None:
    """The kept modes at one wavenumber in the complex plane: growth rate against frequency, per parity."""
    g, f = st["growth_rate"].values[ik], st["frequency"].values[ik]
    par = st["parity"].values[ik].astype(str)
    for name, (c, _, m) in PARITY_STYLE.items():
        sel = par == name
        if np.any(sel):
            ax.plot(f[sel], g[sel], ls="none", marker=m, ms=6, color=c, label=name)
    if "resolved" in st:
        n = st.sizes["check"]
        bad = np.zeros(len(g), dtype=bool)
        bad[:n] = st["resolved"].values[ik] == 0
        _mark_unresolved(ax, f, g, bad)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel(r"frequency Im $\sigma$ ($(g/d)^{1/2}$)")
    ax.set_ylabel(r"growth rate Re $\sigma$ ($(g/d)^{1/2}$)")


def describe(st: xr.Dataset) -> str:
    """The steady solution of a stability file in words: branch, bed, R, Q, p (and the degree n)."""
    a = st.attrs
    h2 = float(a.get("h2", 0.0))
    bed = f"a bed of width h2 = {h2:.3g} d" if h2 > 0 else "no bed"
    branch = str(a.get("branch", "?"))
    branch = f"{branch} branch" if branch in ("low", "high") else f"branch {branch}"
    R, Q, p = (float(a.get(name, np.nan)) for name in ("R", "Q", "p"))
    return f"{branch}, {bed}: R = {R:g} d, Q = {Q:.4g} $(g d)^{{1/2}} d$, p = {p:.4g} $\\rho_s g d$; n = {a.get('n')}"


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
    (growth rate 0, over k > 0: at k = 0 the mass mode is neutral everywhere), the fold and the bed onset, and
    the unresolved (point, k) marked, with a legend of them. Returns the colour mesh."""
    from matplotlib.colors import SymLogNorm
    from matplotlib.lines import Line2D
    from matplotlib.ticker import LogFormatter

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
    handles = []
    if pos.sum() > 1 and len(yv) > 1 and np.nanmin(Gp) < 0 < np.nanmax(Gp):
        ax.contour(k[pos], yv, Gp, levels=[0.0], colors="k", linewidths=1.4)
        handles.append(Line2D([], [], color="k", lw=1.4, label=r"neutral curve Re $\sigma$ = 0"))
    bad = unresolved(st)[order]
    if np.any(bad):
        kk, yy = np.meshgrid(k, yv)
        ax.plot(kk[bad], yy[bad], **{**UNRESOLVED_STYLE, "ms": 5, "mew": 1.0})
        handles.append(Line2D([], [], **{**UNRESOLVED_STYLE, "ms": 5, "mew": 1.0}, label=UNRESOLVED_LABEL))
    symlog_k(ax, k)
    ax.set_yscale("log")
    # one font size for every label of p; the minor ticks labelled where few decades leave room
    few = np.nanmax(yv) / np.nanmin(yv) < 1e2 if len(yv) else True
    ax.yaxis.set_major_formatter(LogFormatter(labelOnlyBase=False))
    ax.yaxis.set_minor_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.4)) if few else "")
    ax.tick_params(axis="y", which="both", labelsize=9)
    ax.set_ylabel({"p": r"wall pressure $p$ ($\rho_s g d$)", "Q": r"flow rate $Q$ ($(g d)^{1/2} d$)"}.get(y, y))
    for (name, val), ls in zip((marks or family_marks(st, y)).items(), (":", "-."), strict=False):
        ax.axhline(val, color="k", ls=ls, lw=1.2)
        handles.append(Line2D([], [], color="k", ls=ls, lw=1.2, label=f"{name} ({y} = {val:.4g})"))
    if handles:  # below the map: inside it would hide a corner of it
        ax.legend(handles=handles, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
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
    """`ektdae plot` of a stability file: growth rate and phase speed against k, the spectrum where k = 0 alone
    was asked for, or a map for a family."""
    plt = _pyplot()
    a = st.attrs
    if "point" in st.dims:
        fig, ax = plt.subplots(figsize=(7, 5.6), layout="constrained")
        mesh = draw_map(ax, st)
        fig.colorbar(mesh, ax=ax, label=GROWTH_LABEL + ", both parities")
        R = float(a.get("R", np.nan))
        ax.set_title(f"stability of the family at R = {R:g} d ({st.sizes['point']} points, n = {a.get('n')})",
                     fontsize=10)  # fmt: skip
        return fig
    k = st["k"].values
    if not np.any(k > 0):  # no wavenumber but 0: the kept modes in the complex plane, no k axis, no phase speed
        fig, ax = plt.subplots(figsize=(6.4, 4.6), layout="constrained")
        draw_spectrum(ax, st)
        ax.legend(fontsize=8)
        ax.set_title(f"the least stable modes at k = 0 (no phase speed)\n{describe(st)}", fontsize=9)
        return fig
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    draw_growth(a1, st)
    draw_phase_speed(a2, st)
    legend(a1, fontsize=8)
    fig.suptitle(describe(st), fontsize=10)
    return fig
