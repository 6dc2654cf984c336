"""`ektdae.solve`: one steady, fully developed chute flow for a given flow rate Q or wall pressure p, as a
labelled Dataset; and `ektdae.check`, its verification.

The solve itself is `chute.solve_chute` (inputs, warm or cold start, Newton, the branch, the verified Record);
this module makes its Dataset and dispatches the other geometry (`plane_shear`); `check` dispatches by the
kind of the result (`chute.check.check`, `plane_shear.check_plane_shear`).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .chute.check import check as check_chute
from .chute.solve import solve_chute
from .engine.integrate import load_callbacks
from .engine.tolerances import Tolerances
from .model.params import Params
from .results.dataset import KIND_PLANE_SHEAR

# the default model's compiled callbacks (a few ms from their extension modules, `aot`; numba's start where they
# are not built ahead of time) and xarray's first Variable (which imports its duck-array modules, dask.array where
# dask is installed and not hidden, ~0.2 s) belong to the import of the solver, not to the first solve: a process
# that imports it solves (`import ektdae` and `ektdae --help` do not import it; `ektdae solve` imports `chute`,
# not this module, and makes no Dataset unless it writes one)
load_callbacks(Params())
xr.Variable("y", np.zeros(1))


def solve(
    R: float | None = None,
    Q: float | None = None,
    p: float | None = None,
    params: Params | None = None,
    branch: str = "high",
    *,
    guess: xr.Dataset | None = None,
    segments: tuple[int, int] | int | None = None,
    tol: Tolerances | None = None,
    geometry: str = "chute",
    **geometry_args,
) -> xr.Dataset:
    """Steady, fully developed chute flow of half width R for a flow rate Q or a wall pressure p.

    With ``geometry="plane-shear"``, steady plane shear without gravity instead:
    ``solve(geometry="plane-shear", H=..., nu_mean=..., params=..., wall=..., segments=..., tol=...)``,
    see `ektdae.plane_shear.solve_plane_shear` (R, Q, p, branch and guess belong to the chute).

    Parameters
    ----------
    R : float
        Half width of the chute (centreline to wall), in particle diameters.
    Q, p : float, optional
        Exactly one: the total volume flow rate over the half width, or the wall pressure.
    params : Params, optional
        Material, wall, interface offset and closure variant (default: the paper's, ``Params()``).
    branch : {"high", "low"}
        For a given Q, the dense high-pressure or the dilute low-pressure solution (with p given the
        solution is unique). The returned ``attrs["branch"]`` is the branch the solution was verified to
        be on.
    guess : xarray.Dataset, optional
        A previous result to warm-start from (predicted along its tangent); used only if it converges on
        the branch asked for, else the solve starts cold.
    segments : (int, int), optional
        Shooting segments (m_bed, m_coll); default (3, 4).
    tol : Tolerances, optional
        Integration and convergence tolerances.

    Returns
    -------
    xarray.Dataset
        Profiles on ``y`` (nu, s, u, q, w, T, I, region, ...), the scalars (p, Q, h1, h2, nu_bar, ...),
        units and long names, parameters and diagnostics in attrs. It has passed `ektdae.check`.

    Raises
    ------
    SolveError
        No verified steady solution (``reason`` is one of ``ektdae.errors.REASONS``).
    ValueError
        Bad input, naming the argument and what was expected.

    Examples
    --------
    >>> import ektdae
    >>> ds = ektdae.solve(5.0, p=2.0)
    >>> round(float(ds.p), 9), int(ds.has_bed), ds.attrs["branch"]
    (2.0, 0, 'n/a (p given)')
    >>> ds2 = ektdae.solve(5.0, Q=float(ds.Q), branch="low", guess=ds)
    >>> abs(float(ds2.p) / 2.0 - 1) < 1e-7
    True
    """
    if geometry != "chute" or geometry_args:
        chute_args = {"R": R, "Q": Q, "p": p, "guess": guess, "branch": None if branch == "high" else branch}
        return _other_geometry(geometry, params, segments, tol, geometry_args, chute_args)
    return solve_chute(R, Q, p, params, branch, guess=guess, segments=segments, tol=tol).to_dataset()


def _other_geometry(geometry, params, segments, tol, geometry_args, chute_args) -> xr.Dataset:
    """ektdae.solve for a geometry other than the chute: plane shear (ektdae.plane_shear)."""
    from .plane_shear import GEOMETRY as PLANE_SHEAR  # here: a chute solve does not import it
    from .plane_shear import solve_plane_shear

    if geometry == "chute":
        raise ValueError(
            f"{', '.join(geometry_args)}: not arguments of the chute (H, nu_mean and wall are those of "
            f"geometry={PLANE_SHEAR!r})"
        )
    if geometry != PLANE_SHEAR:
        raise ValueError(f"geometry = {geometry!r} must be 'chute' or {PLANE_SHEAR!r}")
    given = [k for k, v in chute_args.items() if v is not None]
    if given:
        raise ValueError(f"{', '.join(given)}: arguments of the chute, not of geometry={PLANE_SHEAR!r}")
    unknown = sorted(set(geometry_args) - {"H", "nu_mean", "wall"})
    if unknown or not {"H", "nu_mean"} <= set(geometry_args):
        raise ValueError(f"geometry={PLANE_SHEAR!r} takes H, nu_mean and optionally wall; got {sorted(geometry_args)}")
    more = {} if segments is None else {"segments": segments}
    return solve_plane_shear(params=params, tol=tol, **geometry_args, **more)


def check(ds, *, reintegrate: bool = True, verify_branch: bool | None = None) -> None:
    """Raise SolveError(reason="check_failed") naming every check a result fails: a chute solve
    (`ektdae.chute.check.check`) or a plane-shear solve (`ektdae.plane_shear.check_plane_shear`), by its kind.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of `ektdae.solve` (either geometry, or `ektdae.open_dataset` of one), or the `record.Record` a
        chute solve is made from.
    reintegrate : bool
        Also re-integrate the shooting equations at the stored unknowns (a few integrations).
    verify_branch : bool, optional
        A chute solve's branch label verified on its family (a short walk from the solution; default: with
        reintegrate). `ektdae.solve` has just established it and skips it. Plane shear has no branch.

    Raises
    ------
    SolveError
        With ``reason="check_failed"`` and every failed check in its message.

    Examples
    --------
    >>> import ektdae
    >>> ds = ektdae.solve(5.0, p=2.0)
    >>> ektdae.check(ds)  # passes silently
    >>> bad = ds.copy(deep=True)
    >>> bad["Q"] = bad["Q"] * 1.01
    >>> try:
    ...     ektdae.check(bad)
    ... except ektdae.SolveError as exc:
    ...     print(exc.reason, "I(R) != Q" in str(exc))
    check_failed True
    """
    if getattr(ds, "attrs", {}).get("ektdae_kind") == KIND_PLANE_SHEAR:
        from .plane_shear import check_plane_shear  # here: a chute check does not import it

        if verify_branch:
            raise ValueError("verify_branch: a plane-shear result has no branch to verify")
        check_plane_shear(ds, reintegrate=reintegrate)
        return
    check_chute(ds, reintegrate=reintegrate, verify_branch=verify_branch)
