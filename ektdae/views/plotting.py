"""Plots of ektdae results: profiles of a solve (like figure 2 of the paper)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..results.dataset import value_text


def pyplot():
    """matplotlib.pyplot, imported when something is drawn (never at `import ektdae`); the backend is the user's."""
    import matplotlib.pyplot as plt

    return plt


PROFILE_PANELS = (("nu", r"$\nu$"), ("s", r"$s$"), ("u", r"$u$"), ("w", r"$w$"))


def _draw_profile(ax, ds: xr.Dataset, name: str, color, label: str | None) -> None:
    r = ds["r"].values
    v = ds[name].values
    bed = ds["region"].values == "bed"
    coll = ~bed
    if bed.any():
        # the paper draws the bed thicker; include the surface point in both pieces
        last_bed = np.flatnonzero(bed)[-1]
        coll = coll.copy()
        coll[last_bed] = True
        ax.plot(r[bed], v[bed], color=color, lw=3.0)
    ax.plot(r[coll], v[coll], color=color, lw=1.2, label=label)


def plot_profiles(datasets: list[xr.Dataset], labels: list[str] | None = None, title: str | None = None):
    """Four panels (a)-(d): nu, s, u, w against y/R; the bed portion drawn thicker."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(9, 7), constrained_layout=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, ds in enumerate(datasets):
        lab = labels[i] if labels else None
        for ax, (name, _) in zip(axes.flat, PROFILE_PANELS, strict=True):
            _draw_profile(ax, ds, name, colors[i % len(colors)], lab)
    for ax, (_, sym), letter in zip(axes.flat, PROFILE_PANELS, "abcd", strict=True):
        ax.set_xlabel(r"$y/R$")
        ax.set_ylabel(sym)
        ax.set_title(f"({letter})", loc="left")
        ax.grid(alpha=0.3)
    if labels:
        axes.flat[0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def plot(ds: xr.Dataset):
    """Draw what an ektdae Dataset holds (profiles, a family, or a sweep).

    Parameters
    ----------
    ds : xarray.Dataset
        A solve (either geometry), trace, sweep or stability result.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import ektdae
    >>> fig = ektdae.plot(ektdae.solve(5.0, p=2.0))
    >>> print(*[ax.get_xlabel() for ax in fig.axes])
    $y/R$ $y/R$ $y/R$ $y/R$
    """
    kind = ds.attrs.get("ektdae_kind")
    if kind == "solve":
        label = f"R = {ds.attrs['R']:g}, Q = {float(ds.Q):.4g}, p = {float(ds.p):.4g}"
        return plot_profiles([ds], [label])
    if kind == "plane-shear":
        return plot_plane_shear(ds)
    if kind == "trace":
        return plot_trace(ds)
    if kind == "stability":
        from ..stability.plot import plot_stability  # the drawing of a stability file (its own module)

        return plot_stability(ds)
    if kind == "sweep":
        return plot_sweep(ds)
    raise ValueError(f"cannot plot an ektdae result of kind {kind!r}")


PLANE_SHEAR_PANELS = (("nu", r"$\nu$"), ("u_over_U", r"$u/U$ (lower wall at rest)"), ("T", r"$T/U^2$"))


def plot_plane_shear(ds: xr.Dataset):
    """A plane-shear result across the whole gap: nu, u/U and T/U^2 against y/H (T on a log scale)."""
    from ..plane_shear import full_gap  # here: plotting a chute imports no plane shear

    plt = pyplot()
    sol = full_gap(ds)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4), constrained_layout=True)
    for ax, (name, label), letter in zip(axes, PLANE_SHEAR_PANELS, "abc", strict=True):
        ax.plot(sol["y_over_H"], sol[name], lw=1.3)
        ax.set_xlabel(r"$y/H$")
        ax.set_ylabel(label)
        ax.set_title(f"({letter})", loc="left")
        ax.grid(alpha=0.3)
    axes[2].set_yscale("log")
    a = ds.attrs
    fig.suptitle(f"plane shear, H = {a['H']:g} d, mean volume fraction {a['nu_mean']:g}, {a['wall']} wall "
                 f"(model {a.get('param_model', 'ekt')}, e_n = {a['param_e_n']:g})")  # fmt: skip
    return fig


FAMILY_PANELS = (
    ("p", r"$p$"),
    ("nu_bar_coll", r"$\bar\nu_{coll}$"),
    ("u_bar_coll", r"$\bar u_{coll}$"),
    ("h1", r"$h_1$"),
)


def draw_family(ax, tr: xr.Dataset, y: str, color, label: str | None = None, x: str = "Q", mark_fold: bool = True):
    """One quantity of a trace against Q: thin without a bed, thick with one, the fold marked."""
    # along the family (continuation order, its arclength); neither p nor Q need be monotone on a branch
    order = np.argsort(tr["arclength"].values, kind="stable") if "arclength" in tr else np.argsort(tr["p"].values)
    xs, ys = tr[x].values[order], tr[y].values[order]
    bed = tr["has_bed"].values[order].astype(bool)
    # thin: fully collisional pieces; thick: pieces with a bed (each joined to its neighbour at an onset)
    labelled = False
    edges = np.flatnonzero(np.diff(bed.astype(int))) + 1
    for piece in np.split(np.arange(len(xs)), edges):
        with_bed = bool(bed[piece[0]])
        idx = np.concatenate([[piece[0] - 1], piece]) if with_bed and piece[0] > 0 else piece
        ax.plot(xs[idx], ys[idx], color=color, lw=3.0 if with_bed else 1.2, label=None if labelled else label)
        labelled = True
    if mark_fold and "is_fold" in tr and tr["is_fold"].values.any():
        i = int(np.flatnonzero(tr["is_fold"].values)[0])
        ax.plot(tr[x].values[i], tr[y].values[i], marker="*", color=color, ms=10, ls="none")


def plot_families(traces: list[xr.Dataset], labels: list[str], panels=FAMILY_PANELS, title: str | None = None):
    """Panels of trace quantities against Q, one curve per trace (like figures 3-5, 9, 12)."""
    plt = pyplot()
    n = len(panels)
    ncols = 2
    nrows = (n + 1) // 2
    fig, axes = plt.subplots(nrows, ncols, figsize=(9, 3.4 * nrows), constrained_layout=True, squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (tr, lab) in enumerate(zip(traces, labels, strict=True)):
        for ax, (name, _) in zip(axes.flat, panels, strict=False):
            draw_family(ax, tr, name, colors[i % len(colors)], lab)
    for k, (ax, (_, sym)) in enumerate(zip(axes.flat, panels, strict=False)):
        ax.set_xlabel(r"$Q$")
        ax.set_ylabel(sym)
        ax.set_title(f"({'abcdef'[k]})", loc="left")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def plot_trace(tr: xr.Dataset):
    label = f"R = {tr.attrs['R']:g}"
    fig = plot_families([tr], [label])
    if np.isfinite(float(tr["Q_max"])):
        fig.suptitle(f"{label}: Q_max = {float(tr['Q_max']):.6g} at p = {float(tr['p_fold']):.6g} (star)")
    return fig


def plot_sweep(sw: xr.Dataset):
    """One curve per swept value: traces against Q, or solve scalars against the first swept parameter."""
    dims = [d for d in sw.dims if d not in ("point", "r")]
    if "point" in sw.dims:
        stacked = sw.stack(case=dims) if dims else sw.expand_dims(case=[0])
        traces, labels = [], []
        for i in range(stacked.sizes["case"]):
            tr = stacked.isel(case=i)
            ok = np.isfinite(tr["p"].values)
            if "failed" in tr and int(tr["failed"]):
                continue
            tr = tr.isel(point=np.flatnonzero(ok))
            traces.append(tr)
            labels.append(", ".join(f"{d} = {value_text(tr[d])}" for d in dims))
        if not traces:
            raise ValueError("the sweep holds no successful trace to plot")
        return plot_families(traces, labels)
    if not dims:
        raise ValueError("the sweep has no swept dimension")
    x = dims[0]
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(9, 7), constrained_layout=True)
    others = dims[1:]
    stacked = sw.stack(case=others) if others else sw.expand_dims(case=[0])
    for i in range(stacked.sizes["case"]):
        cs = stacked.isel(case=i)
        lab = ", ".join(f"{d} = {value_text(cs[d])}" for d in others) or None
        for ax, name in zip(axes.flat, ("p", "Q", "nu_bar", "h2"), strict=True):
            var = f"{name}_solution" if f"{name}_solution" in cs else name  # a swept p or Q is a coordinate
            ax.plot(cs[x].values, cs[var].values, marker="o", label=lab)
            ax.set_xlabel(x)
            ax.set_ylabel(name)
            ax.grid(alpha=0.3)
    if others:
        axes.flat[0].legend(fontsize=8)
    return fig


def save_figure(fig, path, dpi: int = 110) -> Path:
    """Save a Figure atomically (temporary file in the same folder, then renamed); its format from the suffix."""
    from ..results.files import atomic_output

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=fmt)
    return path
