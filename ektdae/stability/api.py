"""`ektdae.stability`: the linear stability of a steady solution (or of every point of a family)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
import xarray as xr

from ..results.dataset import KIND_SOLVE, KIND_TRACE, annotate, base_attrs, clean_attrs, param_attrs
from .base import (
    DEGREE_LADDER,
    MIN_DEGREE,
    SMOOTH_TOL,
    BaseState,
    Steady,
    base_state,
    steady_of,
    steady_points,
)
from .operator import FIELDS, PARITIES
from .polynomial import OperatorPolynomial
from .spectrum import dense_modes, eigenfunctions, mass_content, one_blas_thread, with_vectors

KIND_STABILITY = "stability"
#: Chebyshev degree per piece by default: the 5 least stable eigenvalues at it and at 1.5 times it agree to
#: ~1e-8 on the paper's defaults (docs/stability.md).
DEFAULT_N = 32
#: The discretisation's settings that the results depend on besides the call's arguments (the default degree
#: and the rule that lowers it per piece, `base.piece_degree`): in the attrs, and part of the keys of stored
#: results (`ektdae.paper.stability_figures`), so that a change of them is never mistaken for the old results.
DISCRETISATION = (
    f"chebyshev n={DEFAULT_N}; collisional pieces q n for (q, limit) in {DEGREE_LADDER} where the base state's "
    f"degree above {SMOOTH_TOL:g} is <= limit n, at least {MIN_DEGREE}; the bed n"
)
#: The least stable eigenvalues compared between n and 1.5 n (the convergence estimate).
CHECKED_MODES = 5
#: What the `mode` dimension holds (attrs["modes_found"]): the dense solve is the one method, since a method
#: that can miss the least stable mode cannot order the modes least stable first.
MODES_FOUND = {"dense": "every eigenvalue of the discrete operator, the least stable kept"}
#: Points of the common grid r = y / R on which the eigenfunctions are given.
N_Y = 101

UNITS = {
    "k": ("1/d", "wavenumber along the chute (per particle diameter)"),
    "mode": ("1", "index of the mode, least stable first"),
    "lead": ("1", "index of a leading mode with its eigenfunction (the first modes)"),
    "check": ("1", "index of a least stable mode compared between two resolutions"),
    "growth_rate": ("(g/d)^(1/2)", "growth rate Re sigma of the normal mode exp(i k x + sigma t)"),
    "frequency": ("(g/d)^(1/2)", "frequency Im sigma of the normal mode exp(i k x + sigma t)"),
    "phase_speed": ("(g d)^(1/2)", "phase speed -Im sigma / k along the flow (NaN at k = 0 and at complex k)"),
    "parity": ("1", "parity about the centreline: symmetric (nu, u, T even, v odd) or antisymmetric"),
    "mass_content": ("1", "|integral of the volume-fraction perturbation| / (R max|nu'|): mass moved by the mode"),
    "growth_rate_fine": ("(g/d)^(1/2)", "growth rate of the least stable modes at the finer resolution"),
    "frequency_fine": ("(g/d)^(1/2)", "frequency of the least stable modes at the finer resolution"),
    "resolution_difference": ("(g/d)^(1/2)", "|sigma(n) - sigma(1.5 n)| of the least stable modes"),
    "converged": ("1", "1 if the least stable modes agree between n and 1.5 n (1e-6 relative or 1e-8 absolute)"),
    "nu_mode_re": ("1", "eigenfunction of the volume fraction, real part (normalised, docs/stability.md)"),
    "nu_mode_im": ("1", "eigenfunction of the volume fraction, imaginary part"),
    "u_mode_re": ("(g d)^(1/2)", "eigenfunction of the velocity along the chute, real part"),
    "u_mode_im": ("(g d)^(1/2)", "eigenfunction of the velocity along the chute, imaginary part"),
    "v_mode_re": ("(g d)^(1/2)", "eigenfunction of the velocity across the chute, real part"),
    "v_mode_im": ("(g d)^(1/2)", "eigenfunction of the velocity across the chute, imaginary part"),
    "T_mode_re": ("g d", "eigenfunction of the granular temperature, real part"),
    "T_mode_im": ("g d", "eigenfunction of the granular temperature, imaginary part"),
    "eta_mode_re": ("d", "displacement of the bed surface, real part (0 without a bed)"),
    "eta_mode_im": ("d", "displacement of the bed surface, imaginary part"),
    "y": ("d", "distance from the centreline"),
    "point": ("1", "index of the point along the family"),
}


def _wavenumbers(k) -> np.ndarray:
    """The wavenumbers as a float array, or complex where one has an imaginary part (the spectrum continued in k)."""
    try:
        ks = np.atleast_1d(np.asarray(k, dtype=complex))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"k = {k!r} must be a number or a sequence of numbers") from exc
    if ks.ndim != 1 or ks.size == 0:
        raise ValueError(f"k = {k!r} must be a number or a non-empty sequence of numbers")
    if not np.all(np.isfinite(ks)):
        raise ValueError(f"k = {k!r} must be finite (no NaN or inf)")
    if not np.any(ks.imag):
        if np.any(ks.real < 0):
            raise ValueError(f"k = {k!r} must be >= 0 (the modes exp(i k x) and exp(-i k x) are complex conjugates)")
        return ks.real.copy()
    if np.any(ks.real < 0):
        raise ValueError(
            f"k = {k!r} must have Re k >= 0 (the operator is real: sigma(-conj k) = conj sigma(k), so the modes at "
            "-conj k are the complex conjugates of those at k)"
        )
    return ks


def _resolution(n) -> int:
    if n is None:
        return DEFAULT_N
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 8 <= int(n) <= 200:
        raise ValueError(f"n = {n!r} must be an integer in [8, 200] (Chebyshev degree per piece) or None")
    return int(n)


def _parities(parity) -> tuple[str, ...]:
    if parity == "both":
        return PARITIES
    if parity in PARITIES:
        return (parity,)
    raise ValueError(f"parity = {parity!r} must be 'both', 'symmetric' or 'antisymmetric'")


def _spectra(base: BaseState, k: complex, parities, vectors: int = 0, polys=None):
    """Per parity every eigenvalue (dense). polys: per parity the `OperatorPolynomial` of the base state, else
    each k is assembled."""
    out = []
    for par in parities:
        disc = polys[par].at(k) if polys else None
        out.append((par, dense_modes(base, k, par, vectors=vectors, disc=disc)))
    return out


def _one_k(base: BaseState, fine: BaseState | None, k: complex, parities, modes: int, lead: int, y, polys):
    # the eigenvalues first; eigenvectors only of the kept modes that need one (mass content: symmetric;
    # eigenfunctions: the first `lead`), by inverse iteration (`with_vectors`)
    spectra = _spectra(base, k, parities, vectors=0, polys=polys)
    sig = np.concatenate([m.sigma for _, m in spectra])
    par = np.concatenate([[p] * len(m.sigma) for p, m in spectra])
    order = np.lexsort((sig.imag, -sig.real))[:modes]
    offsets = np.cumsum([0] + [len(m.sigma) for _, m in spectra])
    where = [(int(np.searchsorted(offsets, idx, side="right") - 1), idx) for idx in order]
    chosen = {}  # (parity index, mode index) -> (Modes of the needed ones with vectors, column)
    for s in range(len(spectra)):
        need = [idx - offsets[s] for j, (s_, idx) in enumerate(where)
                if s_ == s and (j < lead or par[idx] == "symmetric")]  # fmt: skip
        sub = with_vectors(spectra[s][1], np.array(need, dtype=int))
        chosen.update({(s, i): (sub, c) for c, i in enumerate(need)})
    mass = np.zeros(len(order))  # antisymmetric modes move no mass (odd nu)
    for j, (s, idx) in enumerate(where):
        if par[idx] == "symmetric":
            sub, c = chosen[s, idx - offsets[s]]
            mass[j] = mass_content(base, sub)[c]
    row = {"sigma": np.full(modes, np.nan + 0j), "parity": np.full(modes, "", dtype=object),
           "mass": np.full(modes, np.nan)}  # fmt: skip
    row["sigma"][: len(order)] = sig[order]
    row["parity"][: len(order)] = par[order]
    row["mass"][: len(order)] = mass
    funcs = {f: np.full((lead, len(y)), np.nan + 0j) for f in FIELDS}
    funcs["eta"] = np.full(lead, np.nan + 0j)
    for j, (s, idx) in enumerate(where[:lead]):
        sub, c = chosen[s, idx - offsets[s]]
        ef = eigenfunctions(base, sub, np.array([c]), y)
        for f in (*FIELDS, "eta"):
            funcs[f][j] = ef[f][0]
    row["functions"] = funcs
    if fine is not None:
        fs = _spectra(fine, k, parities, vectors=0, polys=polys and polys.get("fine"))
        sig_f = np.concatenate([m.sigma for _, m in fs])
        checked = row["sigma"][:CHECKED_MODES]
        nearest = np.array([sig_f[np.argmin(np.abs(sig_f - s_))] for s_ in checked])
        row["fine"] = nearest
    return row


def _analyse(steady: Steady, ks, n, parities, modes, lead, check) -> dict:
    with one_blas_thread():  # every product and solve below is small: one BLAS thread (spectrum.BLAS_THREADS)
        return _analysed(steady, ks, n, parities, modes, lead, check)


def _analysed(steady: Steady, ks, n, parities, modes, lead, check) -> dict:
    t0 = time.perf_counter()
    base = base_state(steady, n)
    fine = base_state(steady, int(math.ceil(1.5 * n)), like=base) if check else None
    y = np.linspace(0.0, steady.R, N_Y)
    # several wavenumbers: the operator assembled once per parity as a polynomial in k (exact; docs/stability.md)
    polys = None
    if len(ks) > 2:
        polys = {par: OperatorPolynomial.of(base, par) for par in parities}
        if fine is not None:
            polys["fine"] = {par: OperatorPolynomial.of(fine, par) for par in parities}
    kind = complex if np.iscomplexobj(ks) else float  # real k: the real path as before, bit for bit
    rows = [_one_k(base, fine, kind(k), parities, modes, lead, y, polys) for k in ks]
    degrees = "/".join(str(rb.grid.n) for rb in base.regions)
    return {"rows": rows, "pieces": len(base.regions), "degrees": degrees, "seconds": time.perf_counter() - t0, "y": y}


def _variables(result: dict, ks: np.ndarray, modes: int, lead: int, check: bool) -> dict:
    rows = result["rows"]
    sig = np.array([r["sigma"] for r in rows])
    real = (ks.imag == 0) & (ks.real > 0)  # the phase speed of a real wavenumber only
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(real[:, None], -sig.imag / np.where(real, ks.real, 1.0)[:, None], np.nan)
    data = {
        "growth_rate": (("k", "mode"), sig.real),
        "frequency": (("k", "mode"), sig.imag),
        "phase_speed": (("k", "mode"), c),
        "parity": (("k", "mode"), np.array([r["parity"] for r in rows]).astype(str)),
        "mass_content": (("k", "mode"), np.array([r["mass"] for r in rows])),
    }
    for f in (*FIELDS, "eta"):
        vals = np.array([r["functions"][f] for r in rows])
        dims = ("k", "lead", "y") if f != "eta" else ("k", "lead")
        data[f"{f}_mode_re"] = (dims, vals.real)
        data[f"{f}_mode_im"] = (dims, vals.imag)
    if check:
        fine = np.array([r["fine"] for r in rows])
        diff = np.abs(fine - sig[:, :CHECKED_MODES])
        ok = (diff <= 1e-6 * np.abs(sig[:, :CHECKED_MODES])) | (diff <= 1e-8)
        data["growth_rate_fine"] = (("k", "check"), fine.real)
        data["frequency_fine"] = (("k", "check"), fine.imag)
        data["resolution_difference"] = (("k", "check"), diff)
        data["converged"] = ("k", np.all(ok, axis=1).astype(np.int8))
    return data


def _annotate(ds: xr.Dataset) -> xr.Dataset:
    for name in ds.variables:
        if name in UNITS:
            u, ln = UNITS[name]
            ds[name].attrs.update(units=u, long_name=ln)
    return annotate(ds)


def stability(
    ds: xr.Dataset,
    k: complex | Sequence[complex] = (0.0, 1e-3, 1e-2, 1e-1, 1.0),
    n: int | None = None,
    parity: str = "both",
    *,
    modes: int = 12,
    functions: int = 3,
    check: bool = True,
    method: str | None = None,
) -> xr.Dataset:
    """The linear stability of a steady solution to normal modes exp(i k x + sigma t) (docs/stability.md).

    Parameters
    ----------
    ds : xarray.Dataset
        A result of `ektdae.solve` (or `ektdae.trace`: every point of the family, on a dimension `point`).
    k : float, complex or a sequence of them
        Wavenumbers along the chute, per particle diameter, Re k >= 0. Complex k continues the temporal spectrum
        in k (`ektdae.absolute_instability`); the Dataset's k is then complex and phase_speed NaN where k is not
        real. Write such a Dataset with ``to_netcdf(path, auto_complex=True)`` (or
        `ektdae.results.dataset.write_netcdf`); `ektdae.open_dataset` reads it back.
    n : int, optional
        Chebyshev degree per piece (default DEFAULT_N).
    parity : {"both", "symmetric", "antisymmetric"}
        The modes about the centreline: symmetric (nu, u, T even, v odd) or antisymmetric.
    modes : int
        How many of the least stable eigenvalues to keep per k (both parities merged).
    functions : int
        How many of those with their eigenfunctions on y.
    check : bool
        Also solve at 1.5 n and compare the 5 least stable eigenvalues (the convergence estimate).
    method : {"dense"}, optional
        The eigenvalue solver: the full spectrum of the reduced matrix (LAPACK), the one method (a solver that
        can miss the least stable mode has no place behind modes ordered least stable first).

    Returns
    -------
    xarray.Dataset
        growth_rate, frequency, phase_speed, parity, mass_content on (k, mode), least stable first; the
        leading eigenfunctions on (k, lead, y); the convergence estimate; the base state's parameters in attrs.

    Examples
    --------
    >>> import ektdae
    >>> st = ektdae.stability(ektdae.solve(5.0, p=2.0), k=[0.0, 0.01])
    >>> bool(abs(st.growth_rate.sel(k=0.0).max()) < 1e-8)  # the mass mode: neutral at k = 0
    True
    """
    ks = _wavenumbers(k)
    n = _resolution(n)
    parities = _parities(parity)
    for name, v, lo in (("modes", modes, 1), ("functions", functions, 0)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
            raise ValueError(f"{name} = {v!r} must be an integer >= {lo}")
    functions = min(functions, modes)
    if not isinstance(ds, xr.Dataset):
        raise ValueError(f"ds must be an xarray.Dataset from ektdae.solve or ektdae.trace, not {type(ds).__name__}")
    kind = ds.attrs.get("ektdae_kind")
    if kind not in (KIND_SOLVE, KIND_TRACE):
        raise ValueError(f"ds is not a steady solution or a family (ektdae_kind = {kind!r})")
    method = method or "dense"
    if method != "dense":
        raise ValueError(f"method = {method!r} must be 'dense' (or None)")
    t0 = time.perf_counter()
    steadies = [steady_of(ds)] if kind == KIND_SOLVE else steady_points(ds)
    args = (ks, n, parities, modes, functions, check)
    results = [_analyse(s_, *args) for s_ in steadies]  # a family on the runner: ektdae.runs.stability_runs
    per_point = [xr.Dataset(_variables(r, ks, modes, functions, check)) for r in results]
    out = per_point[0] if kind == KIND_SOLVE else xr.concat(per_point, dim="point")
    out = out.assign_coords(k=ks, mode=np.arange(modes), lead=np.arange(functions), y=results[0]["y"])
    if check:
        out = out.assign_coords(check=np.arange(min(CHECKED_MODES, modes)))  # modes < 5: the modes there are
    attrs = base_attrs(KIND_STABILITY)
    s0 = steadies[0]
    attrs.update(param_attrs(s0.params))
    attrs.update(
        {
            "base_kind": kind,
            "R": s0.R,
            "n": n,
            "n_fine": int(math.ceil(1.5 * n)) if check else 0,
            "method": method,
            "modes_found": MODES_FOUND[method],
            "parities": ",".join(parities),
            "pieces": ",".join(str(r["pieces"]) for r in results),
            "degrees": ",".join(r["degrees"] for r in results),
            "discretisation": DISCRETISATION,
            "wall_time_s": time.perf_counter() - t0,
        }
    )
    if kind == KIND_SOLVE:
        attrs.update({"p": s0.p, "Q": s0.Q, "nu_bar": s0.nu_bar, "h2": s0.h2, "branch": s0.branch})
    else:
        out = out.assign_coords(point=np.arange(len(steadies)))
        for name in ("p", "Q", "nu_bar", "h2"):
            out[name] = ("point", np.array([getattr(s_, name) for s_ in steadies]))
        out["branch"] = ("point", np.array([s_.branch for s_ in steadies]))
    if check:
        attrs["resolution_difference_max"] = float(np.nanmax(out["resolution_difference"].values))
        attrs["converged"] = int(bool(np.all(out["converged"].values == 1)))
    out.attrs = clean_attrs(attrs)
    return _annotate(out)
