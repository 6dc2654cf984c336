"""Plots of ektdae results: profiles of a solve (like figure 2 of the paper)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files, not windows: the CLI and the main job write PNGs

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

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
    """Draw what an ektdae Dataset holds; returns the matplotlib Figure."""
    kind = ds.attrs.get("ektdae_kind")
    if kind == "solve":
        label = f"R = {ds.attrs['R']:g}, Q = {float(ds.Q):.4g}, p = {float(ds.p):.4g}"
        return plot_profiles([ds], [label])
    raise ValueError(f"cannot plot an ektdae result of kind {kind!r} (yet): only 'solve' results are supported")
