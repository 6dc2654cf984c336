"""`ektdae.stability`: the linear stability of a steady solution (or of every point of a family)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
import xarray as xr

from ..progress import bar
from ..results.dataset import KIND_SOLVE, KIND_TRACE, annotate, base_attrs, clean_attrs, param_attrs
from . import limit
from .base import DEGREE_LADDER, MIN_DEGREE, SMOOTH_TOL, BaseState, base_state, piece_kinds
from .operator import FIELDS, PARITIES
from .polynomial import OperatorPolynomial
from .spectrum import INVERSE_ITERATIONS, dense_modes, eigenfunctions, mass_content, one_blas_thread, with_vectors
from .steady import Steady, bed_at_limit, steady_of, steady_points
from .verdict import resolved, verdict_at_k

KIND_STABILITY = "stability"
#: Chebyshev degree per piece by default: the 5 least stable eigenvalues at it and at 1.5 times it agree to
#: ~1e-8 on the paper's defaults (docs/stability.md).
DEFAULT_N = 32
#: The degrees allowed (docs/stability.md, "Resolution"): up to N_MAX (and its check at 1.5 N_MAX) a finer n was
#: measured never less accurate.
N_MIN, N_MAX = 8, 96
#: The discretisation's settings that the results depend on besides the call's arguments (the default degree
#: and the rule that lowers it per piece, `base.piece_degree`): in the attrs, and part of the keys of stored
#: results (`ektdae.paper.stability_figures`), so that a change of them is never mistaken for the old results.
DISCRETISATION = (
    f"chebyshev n={DEFAULT_N}; collisional pieces q n for (q, limit) in {DEGREE_LADDER} where the base state's "
    f"degree above {SMOOTH_TOL:g} is <= limit n, at least {MIN_DEGREE}; the bed n; the kept eigenvalues refined "
    f"by {INVERSE_ITERATIONS} two-sided inverse iterations (spectrum.refined)"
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
    "resolved": ("1", "1 where that least stable mode agrees between n and 1.5 n (1e-6 relative or 1e-8 absolute)"),
    "converged": ("1", "1 if the least stable modes agree between n and 1.5 n (1e-6 relative or 1e-8 absolute)"),
    "verdict": ("1", "unstable, neutral, stable, or unresolved where n and 1.5 n disagree (stability/verdict.py)"),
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
    "limit_offset": ("1", "offset of a state of the limit's extrapolation, in units of the limit surface's offset"),
    "growth_rate_offsets": ("(g/d)^(1/2)", "growth rate of the mode at the fixed offsets of the extrapolation"),
    "frequency_offsets": ("(g/d)^(1/2)", "frequency of the mode at the fixed offsets of the extrapolation"),
    "limit_error": ("(g/d)^(1/2)", "error estimate of the extrapolated sigma (stability/limit.py)"),
    "limit_known": ("1", f"1 where the error estimate is at most {limit.LIMIT_RTOL:g} of |sigma| "
                         "(stability/limit.py)"),
}


def _wavenumbers(k) -> np.ndarray:
    """The wavenumbers as a float array sorted by value, or complex (in the order given) where one has an
    imaginary part (the spectrum continued in k); a repeated wavenumber is refused."""
    if k is None:
        raise ValueError("k = None: k must be a wavenumber >= 0 per particle diameter, or a sequence of them")
    try:
        ks = np.atleast_1d(np.asarray(k, dtype=complex))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"k = {k!r} must be a number or a sequence of numbers") from exc
    if ks.ndim != 1 or ks.size == 0:
        raise ValueError(f"k = {k!r} must be a number or a non-empty sequence of numbers")
    if not np.all(np.isfinite(ks)):
        raise ValueError(f"k = {k!r} must be finite (no NaN or inf)")
    values, counts = np.unique(ks, return_counts=True)
    if np.any(counts > 1):
        twice = ", ".join(f"{v.real:g}" if v.imag == 0 else f"{v:g}" for v in values[counts > 1])
        raise ValueError(f"k = {k!r} repeats {twice}: give each wavenumber once")
    if not np.any(ks.imag):
        if np.any(ks.real < 0):
            raise ValueError(f"k = {k!r} must be >= 0 (the modes exp(i k x) and exp(-i k x) are complex conjugates)")
        return np.sort(ks.real)
    if np.any(ks.real < 0):
        raise ValueError(
            f"k = {k!r} must have Re k >= 0 (the operator is real: sigma(-conj k) = conj sigma(k), so the modes at "
            "-conj k are the complex conjugates of those at k)"
        )
    return ks


def _resolution(n) -> int:
    if n is None:
        return DEFAULT_N
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or not N_MIN <= int(n) <= N_MAX:
        raise ValueError(
            f"n = {n!r} must be an integer in [{N_MIN}, {N_MAX}] (Chebyshev degree per piece; docs/stability.md, "
            "'Resolution', says why no finer) or None"
        )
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


def _kept(spectra, modes: int) -> list[tuple[int, int]]:
    """(parity index, index in its spectrum) of the `modes` least stable eigenvalues of both parities merged."""
    sig = np.concatenate([m.sigma for _, m in spectra])
    offsets = np.cumsum([0] + [len(m.sigma) for _, m in spectra])
    order = np.lexsort((sig.imag, -sig.real))[:modes]
    return [(int(s), int(i - offsets[s])) for i in order for s in [np.searchsorted(offsets, i, side="right") - 1]]


def _refined_kept(spectra, modes: int) -> list[tuple[complex, str, object, int]]:
    """The kept modes, each refined with its eigenvector (`spectrum.with_vectors`), least stable first by the
    refined eigenvalues: (sigma, parity, the Modes holding its vector, its column there)."""
    kept = _kept(spectra, modes)
    out = []
    for s, (par, m) in enumerate(spectra):
        sub = with_vectors(m, np.array([i for s_, i in kept if s_ == s], dtype=int))
        out += [(complex(sub.sigma[c]), par, sub, c) for c in range(len(sub.sigma))]
    return sorted(out, key=lambda e: (-e[0].real, e[0].imag))


def _fine_match(fine: BaseState, k: complex, parities, polys, checked) -> np.ndarray:
    """Per checked mode (sigma, parity, ...) the nearest eigenvalue of the same parity at the finer resolution,
    refined as the coarse one was."""
    fs = dict(_spectra(fine, k, parities, vectors=0, polys=polys))
    out = np.full(len(checked), np.nan + 0j)
    for par, m in fs.items():
        mine = [j for j, e in enumerate(checked) if e[1] == par]
        nearest = [int(np.argmin(np.abs(m.sigma - checked[j][0]))) for j in mine]
        if mine:
            out[mine] = with_vectors(m, np.array(nearest, dtype=int)).sigma
    return out


def _one_k(base: BaseState, fine: BaseState | None, k: complex, parities, modes: int, lead: int, y, polys, others=()):
    # the eigenvalues first; then the kept modes refined, with their eigenvectors (mass content, eigenfunctions)
    kept = _refined_kept(_spectra(base, k, parities, vectors=0, polys=polys), modes)
    row = {"sigma": np.full(modes, np.nan + 0j), "parity": np.full(modes, "", dtype=object),
           "mass": np.full(modes, np.nan)}  # fmt: skip
    masses = {}  # id of a Modes -> the mass content of its columns
    for j, (sig, par, sub, c) in enumerate(kept):
        row["sigma"][j], row["parity"][j] = sig, par
        if par == "symmetric":  # antisymmetric modes move no mass (odd nu)
            row["mass"][j] = masses.setdefault(id(sub), mass_content(base, sub))[c]
        else:
            row["mass"][j] = 0.0
    funcs = {f: np.full((lead, len(y)), np.nan + 0j) for f in FIELDS}
    funcs["eta"] = np.full(lead, np.nan + 0j)
    for j, (_, _, sub, c) in enumerate(kept[:lead]):
        ef = eigenfunctions(base, sub, np.array([c]), y)
        for f in (*FIELDS, "eta"):
            funcs[f][j] = ef[f][0]
    row["functions"] = funcs
    if fine is not None:
        row["fine"] = _fine_match(fine, k, parities, polys and polys.get("fine"), kept[:CHECKED_MODES])
    if others:  # a bed at the offset's limit: every kept mode at the other offsets (`limit`)
        row["others"] = [_fine_match(o, k, parities, polys and polys.get(j), kept) for j, o in enumerate(others)]
    return row


def _analyse(steady: Steady, ks, n, parities, modes, lead, check) -> dict:
    with one_blas_thread():  # every product and solve below is small: one BLAS thread (spectrum.BLAS_THREADS)
        return _analysed(steady, ks, n, parities, modes, lead, check)


def _analysed(steady: Steady, ks, n, parities, modes, lead, check) -> dict:
    t0 = time.perf_counter()
    others, offsets = [], None
    if bed_at_limit(steady):  # a bed at the offset's limit: fixed offsets, extrapolated (stability/limit.py)
        steady, *farther = limit.near_states(steady)
        offsets = [s_.params.eps_i for s_ in (steady, *farther)]
        others = [base_state(o, n) for o in farther]
    base = base_state(steady, n)
    fine = base_state(steady, int(math.ceil(1.5 * n)), like=base) if check else None
    y = np.linspace(0.0, steady.R, N_Y)
    # several wavenumbers: the operator assembled once per parity as a polynomial in k (exact; docs/stability.md)
    polys = None
    if len(ks) > 2:
        polys = {par: OperatorPolynomial.of(base, par) for par in parities}
        for name, other in (("fine", fine), *enumerate(others)):
            if other is not None:
                polys[name] = {par: OperatorPolynomial.of(other, par) for par in parities}
    kind = complex if np.iscomplexobj(ks) else float  # real k: the real path as before, bit for bit
    rows = [_one_k(base, fine, kind(k), parities, modes, lead, y, polys, others) for k in ks]
    degrees = "/".join(str(rb.grid.n) for rb in base.regions)
    out = {"rows": rows, "pieces": len(base.regions), "degrees": degrees, "kinds": piece_kinds(base),
           "seconds": time.perf_counter() - t0, "y": y}  # fmt: skip
    if offsets is not None:
        out["limit_offsets"] = offsets
    return out


def _variables(result: dict, ks: np.ndarray, modes: int, lead: int, check: bool) -> dict:
    rows = result["rows"]
    sig = at_state = np.array([r["sigma"] for r in rows])  # at_state: of the state the rows were computed for
    limit_ok = None
    if "others" in rows[0]:  # a bed at the offset's limit: extrapolated from fixed offsets (stability/limit.py)
        both = np.stack([at_state, *np.array([r["others"] for r in rows]).transpose(1, 0, 2)], axis=-1)
        sig, error = limit.extrapolated(both)
        limit_ok = limit.known(error, sig)
        limit_data = {
            "growth_rate_offsets": (("k", "mode", "limit_offset"), both.real),
            "frequency_offsets": (("k", "mode", "limit_offset"), both.imag),
            "limit_error": (("k", "mode"), error),
            "limit_known": (("k", "mode"), limit_ok.astype(np.int8)),
        }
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
        diff = np.abs(fine - at_state[:, :CHECKED_MODES])
        ok = resolved(diff, at_state[:, :CHECKED_MODES])
        data["growth_rate_fine"] = (("k", "check"), fine.real)
        data["frequency_fine"] = (("k", "check"), fine.imag)
        data["resolution_difference"] = (("k", "check"), diff)
        data["resolved"] = (("k", "check"), ok.astype(np.int8))
        data["converged"] = ("k", np.all(ok, axis=1).astype(np.int8))
    if limit_ok is None:
        words = [verdict_at_k(sig[i].real, diff[i] if check else None, sig[i, :CHECKED_MODES]) for i in range(len(sig))]
    else:  # a checked mode is settled where it is resolved at the nearest offset and known at the limit
        data.update(limit_data)
        m = min(CHECKED_MODES, modes)
        ok = limit_ok[:, :m] & (ok if check else True)  # ok: resolved at the nearest offset (above)
        spread = np.fmax(error[:, :m], diff) if check else error[:, :m]
        words = [verdict_at_k(sig[i].real, spread[i], sig[i, :m], ok=ok[i]) for i in range(len(rows))]
    data["verdict"] = ("k", np.array(words))
    return data


#: attrs["limit_spectrum"] of a spectrum with a bed at the offset's limit (eps_i = 0).
LIMIT_SPECTRUM = (
    f"extrapolated linearly in the offset to its limit from the states at the limit's p with offsets "
    f"{limit.LIMIT_FACTORS} times the limit surface's (attrs limit_offsets; stability/limit.py): growth_rate and "
    f"frequency at the limit, limit_error its estimate, limit_known where that is at most {limit.LIMIT_RTOL:g} "
    "relative; eigenfunctions, mass content, the convergence estimate and the mode order are those of the nearest state"
)


#: The limit's variables on a point of a family at the limit without a bed, whose spectrum is the limit's own.
_OWN_LIMIT = {"growth_rate_offsets": np.nan, "frequency_offsets": np.nan, "limit_error": 0.0, "limit_known": 1}


def _steadies(ds: xr.Dataset, kind: str, progress: bool) -> list[Steady]:
    """The verified steady solutions of a solve or a trace (a bed at the offset's limit kept: its spectrum is
    extrapolated, stability/limit.py)."""
    if kind == KIND_SOLVE:
        return [steady_of(ds, extrapolates_the_limit=True)]
    return steady_points(ds, progress=progress, extrapolates_the_limit=True)


def _limit_labels(out: xr.Dataset, attrs: dict, results: list[dict]) -> xr.Dataset:
    """A spectrum with a bed at the offset's limit: the offsets' coordinate, and in attrs what was done and the
    offsets of each point ("-" where a point is its own limit)."""
    attrs["limit_spectrum"] = LIMIT_SPECTRUM
    attrs["limit_offsets"] = ",".join(
        "/".join(f"{e:.6g}" for e in r["limit_offsets"]) if "limit_offsets" in r else "-" for r in results
    )
    return out.assign_coords(limit_offset=np.array(limit.LIMIT_FACTORS))


def _with_limit_variables(per_point: list[xr.Dataset]) -> list[xr.Dataset]:
    """The limit's variables on the points of a family that have none (fully collisional points: no offsets, an
    error of 0), where another point has them (a bed at the limit)."""
    having = [d for d in per_point if "limit_error" in d]
    if not having or len(having) == len(per_point):
        return per_point
    like = having[0]
    return [d if "limit_error" in d else d.assign({v: xr.full_like(like[v], x) for v, x in _OWN_LIMIT.items()})
            for d in per_point]  # fmt: skip


def _annotate(ds: xr.Dataset) -> xr.Dataset:
    for name in ds.variables:
        if name in UNITS:
            u, ln = UNITS[name]
            ds[name].attrs.update(units=u, long_name=ln)
    return annotate(ds)


def _kind(ds) -> str:
    if not isinstance(ds, xr.Dataset):
        raise ValueError(f"ds must be an xarray.Dataset from ektdae.solve or ektdae.trace, not {type(ds).__name__}")
    kind = ds.attrs.get("ektdae_kind")
    if kind not in (KIND_SOLVE, KIND_TRACE):
        raise ValueError(f"ds is not a steady solution or a family (ektdae_kind = {kind!r})")
    return kind


def _counts_and_switches(**given) -> None:
    """modes >= 1, functions >= 0 (and jobs >= 1 where given) integers; check and progress True or False
    (ValueError naming it)."""
    for name, lo in (("modes", 1), ("functions", 0), ("jobs", 1)):
        if name not in given:
            continue
        v = given[name]
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
            raise ValueError(f"{name} = {v!r} must be an integer >= {lo}")
    for name in ("check", "progress"):
        if not isinstance(given[name], bool | np.bool_):
            raise ValueError(f"{name} = {given[name]!r} must be True or False")


def _run(steadies: list[Steady], args: tuple, shown: bool) -> list[dict]:
    """`_analyse` of every steady solution in this process (a family over processes or a scheduler:
    `ektdae.runs.stability_runs`), with a bar per point where shown."""
    results = []
    with bar(len(steadies), desc=f"stability R={steadies[0].R:g}", unit="point", enabled=shown) as pb:
        for s_ in steadies:
            results.append(_analyse(s_, *args))
            pb.update(1)
    return results


def _attrs(kind: str, s0: Steady, n: int, check: bool, method: str, parities, results, seconds: float) -> dict:
    attrs = base_attrs(KIND_STABILITY)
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
            "piece_kinds": ",".join(r["kinds"] for r in results),
            "discretisation": DISCRETISATION,
            "wall_time_s": seconds,
        }
    )
    return attrs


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
    progress: bool = False,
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
    progress : bool
        Progress bars on stderr when it is a terminal (a trace: its points verified, then their spectra). A
        family on worker processes or a scheduler: `ektdae.stability` (`ektdae.runs.stability_runs`).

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
    ks, n, parities, kind = _wavenumbers(k), _resolution(n), _parities(parity), _kind(ds)
    _counts_and_switches(modes=modes, functions=functions, check=check, progress=progress)
    check, functions = bool(check), min(functions, modes)
    method = method or "dense"
    if method != "dense":
        raise ValueError(f"method = {method!r} must be 'dense' (or None)")
    t0 = time.perf_counter()
    steadies = _steadies(ds, kind, progress)
    results = _run(steadies, (ks, n, parities, modes, functions, check), progress and kind == KIND_TRACE)
    per_point = _with_limit_variables([xr.Dataset(_variables(r, ks, modes, functions, check)) for r in results])
    out = per_point[0] if kind == KIND_SOLVE else xr.concat(per_point, dim="point")
    out = out.assign_coords(k=ks, mode=np.arange(modes), lead=np.arange(functions), y=results[0]["y"])
    if check:
        out = out.assign_coords(check=np.arange(min(CHECKED_MODES, modes)))  # modes < 5: the modes there are
    attrs = _attrs(kind, steadies[0], n, check, method, parities, results, time.perf_counter() - t0)
    s0 = steadies[0]
    if kind == KIND_SOLVE:
        attrs.update({"p": s0.p, "Q": s0.Q, "nu_bar": s0.nu_bar, "h2": s0.h2, "branch": s0.branch})
    else:
        out = out.assign_coords(point=np.arange(len(steadies)))
        for name in ("p", "Q", "nu_bar", "h2"):
            out[name] = ("point", np.array([getattr(s_, name) for s_ in steadies]))
        out["branch"] = ("point", np.array([s_.branch for s_ in steadies]))
    if "limit_error" in out:
        out = _limit_labels(out, attrs, results)
    if check:
        attrs["resolution_difference_max"] = float(np.nanmax(out["resolution_difference"].values))
        attrs["converged"] = int(bool(np.all(out["converged"].values == 1)))
    out.attrs = clean_attrs(attrs)
    return _annotate(out)
