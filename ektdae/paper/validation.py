"""`ektdae validate vescovi2014`: EKT plane shear against public DEM profiles (Vescovi et al. 2014).

The case (docs/validation.md): frictionless spheres sheared between bumpy walls a gap H = 18 d apart,
mean volume fraction 0.447, no gravity. ektdae solves it (`ektdae.plane_shear`) at e_n = 0.7 and 0.8 (the
run's e_n is not public), with the DEM's wall values imposed (as SedFoam's test does) and with Richman's
bumpy wall, and compares the three profiles with the DEM points the way SedFoam's test does: the data are
interpolated at the solution's points (np.interp, constant beyond the first and last point), the RMS of the
differences is taken over those points, and the temperature's is divided by the mean measured T. Every
choice below is made beforehand, with its reason in docs/validation.md; nothing is fitted to the profiles.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import xarray as xr

from ..model.params import Params
from ..plane_shear import BUMPY, ImposedWall, full_gap, solve_plane_shear
from ..results.dataset import write_netcdf, write_text
from ..views.plotting import pyplot, save_figure

CASE = "vescovi2014"
#: The gap and the mean volume fraction of the DEM run (the data's README).
GAP = 18.0
NU_MEAN = 0.447
#: Frictionless spheres: mu = 0, with nu_c = 0.636 (random close packing), as in Vescovi et al. (2014).
MU = 0.0
NU_C = 0.636
#: The coefficients of restitution solved: the run's is not public; SedFoam used 0.8 and later 0.7.
E_N_CASES = (0.7, 0.8)
#: Contact stiffness k / (rho_s d U^2): large, the rigid-sphere limit the paper's kinetic theory takes
#: (chi - 1 < 1e-3 everywhere in these solutions); the DEM's stiffness is not public.
K_N = 1e6
#: Bump angle of Richman's wall: sin theta = 1/2, wall spheres of the flow's diameter glued in contact (the
#: DEM walls were glued spheres; their spacing is not public), theta = pi/6.
THETA = math.pi / 6
#: The DEM's wall values, extrapolated to the walls from the profiles (the data's README): u/U = 0.17 and
#: 0.83, T/U^2 = 0.0040 and 0.0047; symmetrised about the centre plane, as ektdae solves the half gap.
WALL_U_OVER_U = (0.17, 0.83)
WALL_T = (0.0040, 0.0047)
IMPOSED = ImposedWall(u=0.5 * (WALL_U_OVER_U[1] - WALL_U_OVER_U[0]), T=0.5 * (WALL_T[0] + WALL_T[1]))
WALLS = {"imposed": IMPOSED, "bumpy": BUMPY}
#: SedFoam's acceptance thresholds for its own solution of this case: RMS differences of the volume
#: fraction, of u/U, and of T relative to the mean measured T.
SEDFOAM_THRESHOLDS = {"nu": 0.025, "u": 0.026, "T": 0.36}
PROFILES = (("nu", "phi_y.dat", r"$\nu$"), ("u", "u_y.dat", r"$u/U$"), ("T", "T_y.dat", r"$T/U^2$"))


def case_params(e_n: float) -> Params:
    """The material of the comparison at restitution e_n (the model: the paper's EKT)."""
    return Params(e_n=e_n, mu=MU, nu_c=NU_C, k_n=K_N, theta=THETA)


def load_data() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The DEM points shipped with the package: name -> (y/H, value), y/H increasing."""
    folder = resources.files("ektdae") / "data" / CASE
    out = {}
    for name, fname, _ in PROFILES:
        value, eta = np.genfromtxt(str(folder / fname), delimiter=";", comments="#", unpack=True)
        order = np.argsort(eta)
        out[name] = (eta[order], value[order])
    return out


def rms_differences(ds: xr.Dataset, data: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, float]:
    """SedFoam's measure: the data interpolated at the solution's points over the gap, RMS of the differences;
    for T divided by the mean of the measured T."""
    sol = full_gap(ds)
    eta = sol["y_over_H"]
    columns = {"nu": "nu", "u": "u_over_U", "T": "T"}
    out = {}
    for name, col in columns.items():
        y_data, v_data = data[name]
        diff = np.interp(eta, y_data, v_data) - sol[col]
        out[name] = float(np.sqrt(np.mean(diff**2)))
    out["T"] /= float(np.mean(data["T"][1]))
    return out


@dataclass(frozen=True)
class Row:
    """One solved case and its RMS differences from the DEM profiles."""

    e_n: float
    wall: str
    rms: dict[str, float]
    nu_centre: float
    u_wall: float
    T_wall: float
    stress_ratio: float

    def within(self, name: str) -> bool:
        return self.rms[name] <= SEDFOAM_THRESHOLDS[name]


def solve_case(e_n: float, wall: str) -> xr.Dataset:
    """The plane-shear solution of the DEM case at e_n with the wall model `wall` ("imposed" or "bumpy")."""
    return solve_plane_shear(GAP, NU_MEAN, case_params(e_n), WALLS[wall])


def compare(ds: xr.Dataset, data=None) -> Row:
    data = load_data() if data is None else data
    return Row(
        float(ds.attrs["param_e_n"]),
        str(ds.attrs["wall"]),
        rms_differences(ds, data),
        float(ds.nu_centre),
        float(ds.u_wall) + 0.5,
        float(ds.T_wall),
        float(ds.stress_ratio),
    )


def draw(solutions: dict[tuple[float, str], xr.Dataset], data):
    """The three profiles across the gap with the DEM points."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.5), sharey=True)
    styles = {"imposed": "-", "bumpy": "--"}
    colors = {e: c for e, c in zip(E_N_CASES, ("tab:blue", "tab:red"), strict=True)}
    cols = {"nu": "nu", "u": "u_over_U", "T": "T"}
    for ax, (name, _, label) in zip(axes, PROFILES, strict=True):
        for (e_n, wall), ds in solutions.items():
            sol = full_gap(ds)
            ax.plot(sol[cols[name]], sol["y_over_H"], styles[wall], color=colors[e_n], label=f"EKT e_n={e_n:g}, {wall}")
        y_data, v_data = data[name]
        ax.plot(v_data, y_data, "ko", ms=4, label="DEM (Vescovi et al. 2014)")
        ax.set_xlabel(label)
    axes[2].set_xscale("log")
    axes[0].set_ylabel("y/H")
    axes[0].set_ylim(0.0, 1.0)
    axes[1].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Plane shear, H = {GAP:g} d, mean volume fraction {NU_MEAN:g}: EKT against DEM")
    fig.tight_layout()
    return fig


def run_validation(out: str | Path) -> list[Row]:
    """Solve the four cases, write <out>/data/vescovi2014_*.nc and vescovi2014.json, draw
    <out>/validation_vescovi2014.png; returns the rows of the table."""
    out = Path(out)
    (out / "data").mkdir(parents=True, exist_ok=True)
    data = load_data()
    solutions = {(e_n, wall): solve_case(e_n, wall) for e_n in E_N_CASES for wall in WALLS}
    rows = [compare(ds, data) for ds in solutions.values()]
    for (e_n, wall), ds in solutions.items():
        write_netcdf(ds, out / "data" / f"{CASE}_e{e_n:g}_{wall}.nc")
    fig = draw(solutions, data)
    save_figure(fig, out / FIGURE)
    pyplot().close(fig)
    write_text(out / "data" / f"{CASE}.json", json.dumps([row.__dict__ for row in rows], indent=1) + "\n")
    return rows


FIGURE = f"validation_{CASE}.png"


def table(rows: list[Row]) -> str:
    """The markdown table of the RMS differences beside SedFoam's thresholds."""
    t = SEDFOAM_THRESHOLDS
    lines = [
        f"| e_n | wall | RMS nu (SedFoam {t['nu']:g}) | RMS u/U (SedFoam {t['u']:g}) | "
        f"RMS T / mean T (SedFoam {t['T']:g}) | nu at the centre (DEM 0.557) | u/U at the wall (DEM 0.83) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cells = [f"{r.rms[k]:.4f} ({'within' if r.within(k) else 'above'})" for k in ("nu", "u", "T")]
        lines.append(f"| {r.e_n:g} | {r.wall} | " + " | ".join(cells) + f" | {r.nu_centre:.3f} | {r.u_wall:.3f} |")
    return "\n".join(lines) + "\n"


def report_section(out: str | Path) -> str:
    """The REPORT.md section of the comparison, from <out>/data/vescovi2014.json (written by run_validation)."""
    path = Path(out) / "data" / f"{CASE}.json"
    head = "\n## Plane shear against DEM (Vescovi et al. 2014): a second geometry\n\n"
    if not path.exists():
        return head + "Not computed in this run (`ektdae validate vescovi2014 --out DIR` computes it).\n"
    rows = [Row(**r) for r in json.loads(path.read_text())]
    return (
        head
        + f"H = {GAP:g} d, mean volume fraction {NU_MEAN:g}, mu = 0, nu_c = {NU_C:g}, k_n = {K_N:g} (units d, rho_s, "
        f"U), bump angle pi/6; imposed wall values u/U = {0.5 - IMPOSED.u:.2f} / {0.5 + IMPOSED.u:.2f}, "
        f"T/U^2 = {IMPOSED.T:g}. RMS differences computed as SedFoam's test computes them (docs/validation.md), "
        f"beside its acceptance thresholds; nothing is fitted. Figure: `{FIGURE}`.\n\n" + table(rows)
    )


def command(case: str, out: Path) -> int:
    """`ektdae validate <case> --out <out>`: run the comparison, print its table."""
    if case != CASE:
        raise ValueError(f"validation case {case!r} is not known; known: {CASE}")
    rows = run_validation(out)
    print(table(rows), end="")
    print(f"figure: {out / FIGURE}")
    return 0
