# %% [markdown]
# # ektdae tutorial: granular flow in a vertical chute
#
# A walk-through of the package, in "percent" cells: run it as a script (`python examples/tutorial.py`,
# it writes its files into the current directory), or open it as a notebook in an editor that reads
# `# %%` cells (VS Code, Spyder, JupyterLab with jupytext).
#
# The model is the extended kinetic theory (EKT) of Islam, Jenkins & Das (2022), "Extended kinetic theory
# for granular flow in a vertical chute", Journal of Fluid Mechanics: steady, fully developed flow of
# soft, frictional, inelastic spheres between two bumpy walls, with an erodible bed near the centreline
# when the flow is dense. Everything is dimensionless (lengths in particle diameters d, velocities in
# sqrt(g d), stresses in rho_s g d); `docs/model.md` gives the equations as implemented.
#
# We will
# 1. solve both branches (dense and dilute) for one flow rate Q,
# 2. trace the family of solutions of one chute,
# 3. sweep the half width R,
# 4. write and open the netCDF files, compare them and plot them,
# 5. compare with the numbers of section 5.1 of the paper.
#
# Solves take seconds to tens of seconds each, a full trace a minute or more. Set the environment
# variable `EKTDAE_TUTORIAL_QUICK=1` for a shorter run (a short trace, fewer sweep members, one of the
# three cases of section 5.1); the test suite does.

# %%
import os
import time
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")  # the tutorial writes PNG files; drop this line to get windows
import matplotlib.pyplot as plt  # noqa: E402

import ektdae  # noqa: E402
from ektdae.views import compare

QUICK = os.environ.get("EKTDAE_TUTORIAL_QUICK", "") not in ("", "0")
OUT = Path.cwd()
started = time.perf_counter()
print(f"ektdae {ektdae.__version__}; quick run: {QUICK}; files go to {OUT}")

# %% [markdown]
# ## 1. Both branches for one flow rate
#
# We take the case of section 5.1 of the paper: friction mu = 0.5, restitution e_n = 0.7, stiffness
# k_n = 1.2e6, a chute of half width R = 20 and a flow rate Q = 147. Below the maximum flow rate a
# chute carries a given Q in two ways: a dense, slow flow at high wall pressure, here with an erodible
# bed (`branch="high"`, the default), and a dilute, fast, fully collisional flow at low pressure
# (`branch="low"`).

# %%
params = ektdae.Params(mu=0.5, e_n=0.7, k_n=1.2e6)
R, Q = 20.0, 147.0
high = ektdae.solve(R=R, Q=Q, params=params, branch="high")
low = ektdae.solve(R=R, Q=Q, params=params, branch="low")
for name, ds in (("high", high), ("low", low)):
    print(
        f"{name:>4}: p = {float(ds.p):8.4g}, nu_bar = {float(ds.nu_bar):.4f}, bed width h2 = {float(ds.h2):.3g}, "
        f"slip velocity = {float(ds.u_slip):.3g}"
    )

# %% [markdown]
# A result is an `xarray.Dataset` on the coordinate `y` (distance from the centreline) with the profiles
# `nu` (volume fraction), `u` (velocity), `w` (fluctuation velocity), `s` (shear stress), `q` (energy
# flux), `T`, `I`, `region`, the 0-d quantities `p`, `Q`, `h1`, `h2`, `nu_bar`, ..., units and long
# names on every variable, and the parameters, the solver diagnostics and the paper (`references`) in
# `attrs`.

# %%
print(high.nu.attrs["long_name"], "/", high.u.attrs["units"])
print(high.attrs["references"])

# %% [markdown]
# ## 2. The family of one chute
#
# `ektdae.trace` follows all steady solutions of one chute from the dilute end (low wall pressure),
# through the fold (the largest flow rate Q_max the chute carries), the onset of the bed, and down the
# dense branch. Here with the paper's default material (`Params()`) and R = 12.

# %%
trace_points = 8 if QUICK else 120
family = ektdae.trace(R=12, max_points=trace_points)
n_bed = int(family.has_bed.sum())
print(f"{family.sizes['point']} points ({n_bed} with a bed); stopped: {family.attrs['stop_reason']}")
if family.is_fold.any():
    print(f"fold: Q_max = {float(family.Q_max):.6g} at p = {float(family.p_fold):.6g}")
else:
    print("the fold was not reached (a longer trace reaches it: raise max_points)")

# %% [markdown]
# ## 3. A sweep over the half width
#
# `ektdae.sweep` runs solves (or traces) over a grid of parameters and gathers them into one Dataset with
# the swept parameters as dimensions. Given the wall pressure the solution is unique and quick to find.
# (`jobs=1` runs the members one after the other; in a script of your own, parallel jobs need the usual
# `if __name__ == "__main__":` guard of Python's multiprocessing.)

# %%
widths = [6.0, 8.0] if QUICK else [6.0, 8.0, 10.0, 12.0]
by_width = ektdae.sweep({"R": widths}, kind="solve", p=10.0, jobs=1, progress=False)
for R_i, Q_i, nu_i in zip(widths, by_width.Q.values, by_width.nu_bar.values, strict=True):
    print(f"R = {R_i:4g}: Q = {Q_i:8.4g}, nu_bar = {nu_i:.4f}")

# %% [markdown]
# ## 4. Files: write, open, compare, plot
#
# Results are written as netCDF (`ds.to_netcdf`) and read back with `ektdae.open_dataset`, which loads
# the file and checks that it is an ektdae result. The same files feed the command line:
# `ektdae info high.nc`, `ektdae plot high.nc`, `ektdae compare high.nc low.nc -o cmp.png`,
# `ektdae export family.nc --csv`.

# %%
files = {"high": high, "low": low, "family": family, "by_width": by_width}
for name, ds in files.items():
    ds.to_netcdf(OUT / f"{name}.nc")
reopened = ektdae.open_dataset(OUT / "high.nc")
print("reopened high.nc:", reopened.attrs["ektdae_kind"], float(reopened.Q))

cases = compare.load_cases(str(OUT / "high.nc")) + compare.load_cases(str(OUT / "low.nc"))
table = compare.scalar_table(cases)
print(table.loc[["p", "Q", "h2", "nu_bar", "u_slip"], ["A", "B", "B-A"]].to_string(float_format="{:.5g}".format))
compare.plot_overlay(cases, OUT / "high_vs_low.png")

# %%
fig = ektdae.plot(high)  # profiles of nu, s, u, w against y/R; the bed drawn thicker
fig.savefig(OUT / "high.png", dpi=110)
plt.close(fig)

fig, ax = plt.subplots(figsize=(5, 4), constrained_layout=True)
bed = family.has_bed.values == 1
ax.plot(family.p, family.Q, "-", color="0.6", lw=1)
ax.plot(family.p[~bed], family.Q[~bed], "o", ms=3, label="fully collisional")
ax.plot(family.p[bed], family.Q[bed], "s", ms=3, label="with an erodible bed")
ax.plot(family.p[family.is_fold == 1], family.Q[family.is_fold == 1], "k*", ms=9, label="fold (Q_max)")
ax.set_xscale("log")
ax.xaxis.set_major_locator(matplotlib.ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
ax.legend(fontsize=8)
ax.set_xlabel("wall pressure p")
ax.set_ylabel("flow rate Q")
ax.set_title("the family of R = 12")
fig.savefig(OUT / "family.png", dpi=110)
plt.close(fig)
print("wrote", ", ".join(sorted(p.name for p in OUT.glob("*.png"))))

# %% [markdown]
# ## 5. Against the paper (section 5.1)
#
# For mu = 0.5, e_n = 0.7, k_n = 1.2e6 and R = 20 the paper gives the mean volume fraction over the half
# width nu_bar = 0.608, 0.612 and 0.616 for Q = 147, 105 and 65 (dense branch, with a bed). Our values
# sit a little below the paper's at the default interface offset eps_i = 1e-5 (the paper does not state
# its own; `docs/model.md`, "Results against the paper", shows how nu_bar moves with eps_i).

# %%
PAPER_NU_BAR = {147.0: 0.608, 105.0: 0.612, 65.0: 0.616}  # section 5.1 and the caption of figure 10
cases_51 = [147.0] if QUICK else [147.0, 105.0, 65.0]
print(f"{'Q':>5} {'paper':>7} {'ektdae':>8} {'ektdae - paper':>15} {'h2':>7}")
for Q_i in cases_51:
    ds = high if Q_i == Q else ektdae.solve(R=R, Q=Q_i, params=params)
    nu_bar = float(ds.nu_bar)
    print(f"{Q_i:5g} {PAPER_NU_BAR[Q_i]:7.3f} {nu_bar:8.4f} {nu_bar - PAPER_NU_BAR[Q_i]:+15.4f} {float(ds.h2):7.3g}")

# %%
print(f"tutorial done in {time.perf_counter() - started:.0f} s")
