"""`ektdae.absolute_instability` and `ektdae.spatial_growth`: absolute or convective instability of a steady
solution, and the spatial growth of a convectively unstable one (docs/stability.md, "Open flows").

The analysis is `open_flow.analyse` on the chute's operator of each parity (`Pencil.of_chute`); this module
turns a solve Dataset into its base state and the result into a labelled Dataset. One steady solution per call
(`_analysed` of one `Steady`): a family is a loop over its points.
"""

from __future__ import annotations

import math
import time

import numpy as np
import xarray as xr

from ..results.dataset import KIND_ABSOLUTE, KIND_SOLVE, KIND_SPATIAL, annotate, base_attrs, clean_attrs, param_attrs
from .api import DEFAULT_N, DISCRETISATION, _parities, _resolution
from .base import BaseState, Steady, base_state, steady_of
from .open_flow import NEUTRAL, PINCH_MARGIN, OpenFlow, analyse
from .pencil import Pencil
from .spatial import spatial_branches
from .spectrum import one_blas_thread

#: Real wavenumbers of the temporal scan (growth maxima, start points, the contour check): 0 and 36 from 1e-4
#: to 3 (beyond k ~ 1 every mode of the R = 14, Q = 150 solutions decays at a rate near its k = 3 value).
K_SCAN = (0.0, *np.logspace(-4.0, math.log10(3.0), 36))
#: The wavenumber scale of the chute (the least |k| that counts as a change of k; the long waves' k ~ 1e-4).
SCALE = 1e-4
#: The longest Newton step of the saddle search.
MAX_STEP = 0.5
#: The least stable modes at k = 0 that start a saddle search.
START_MODES = 3
#: The relative and absolute difference of sigma0 between n and 1.5 n below which it counts as converged
#: (those of ektdae.stability's check).
CONVERGED = (1e-6, 1e-8)

UNITS = {
    "k0": ("1/d", "pinch point: the saddle of sigma(k) that pinches, with the largest Re sigma"),
    "sigma0": ("(g/d)^(1/2)", "sigma(k0): the complex growth rate of the response at a fixed station"),
    "absolute_growth_rate": ("(g/d)^(1/2)", "absolute growth rate Re sigma(k0)"),
    "regime": ("1", "stable, convective (temporally unstable, Re sigma0 < 0) or absolute (Re sigma0 > 0)"),
    "edge_speed_leading": ("(g d)^(1/2)", "speed x/t of the wavepacket's downstream edge (zero growth rate)"),
    "edge_speed_trailing": ("(g d)^(1/2)", "speed x/t of the wavepacket's upstream edge (zero growth rate)"),
    "edges_complete": ("1", "1 if the edges of every temporally growing branch's packet were found"),
    "max_growth_rate": ("(g/d)^(1/2)", "largest temporal growth rate over real k and every mode"),
    "k_max_growth": ("1/d", "real wavenumber of the largest temporal growth rate"),
    "mode_parity": ("1", "parity of the mode branch of the pinch point"),
    "mode_origin": ("1", "where the saddle search of the pinch point started on its branch"),
    "mode_start_k": ("1/d", "wavenumber of that start"),
    "mode_start_sigma": ("(g/d)^(1/2)", "sigma of the branch at that start"),
    "d2sigma_dk2": ("(g/d)^(1/2) d^2", "d2 sigma/dk2 at the pinch point"),
    "pinch_k_start": ("1/d", "the two spatial branches k(sigma) at sigma0 + delta, on either side of k0"),
    "pinch_k_end": ("1/d", "the same branches at sigma = pinch_sigma_end: opposite halves of the k plane"),
    "pinch_sigma_end": ("(g/d)^(1/2)", "sigma at which the pinching test ends (Re above max_growth_rate)"),
    "contour_growth_rate": ("(g/d)^(1/2)", "largest Re sigma of every mode on a contour through the saddles"),
    "contour_k": ("1/d", "where on that contour it is reached"),
    "contour_holds": ("1", "1 if that largest value is Re sigma0: the response at a fixed station grows at it"),
    "sigma0_fine": ("(g/d)^(1/2)", "sigma at k0 of the same branch at 1.5 n"),
    "resolution_difference": ("(g/d)^(1/2)", "|sigma0 - sigma0_fine|"),
    "converged": ("1", "1 if sigma0 agrees between n and 1.5 n (1e-6 relative or 1e-8 absolute)"),
    "saddle": ("1", "index of a saddle point found by the search"),
    "side": ("1", "index of the two spatial branches of the pinching test"),
    "saddle_k0": ("1/d", "a saddle point of sigma(k) found by the search (Re k0 >= 0)"),
    "saddle_sigma0": ("(g/d)^(1/2)", "sigma at that saddle"),
    "saddle_parity": ("1", "parity of its mode branch"),
    "saddle_origin": ("1", "where its search started"),
    "saddle_pinches": ("1", "1 pinches, 0 does not, -1 not tested (below the pinch point) or the test failed"),
    "maximum": ("1", "index of a temporal growth maximum (a branch of the wavepacket)"),
    "maximum_k": ("1/d", "real wavenumber of the temporal growth maximum"),
    "maximum_sigma": ("(g/d)^(1/2)", "sigma at that maximum"),
    "maximum_parity": ("1", "parity of its branch"),
    "maximum_group_velocity": ("(g d)^(1/2)", "group velocity -Im d sigma/dk there: the ray of fastest growth"),
    "maximum_edge_trailing": ("(g d)^(1/2)", "the upstream edge x/t of that branch's packet"),
    "maximum_edge_leading": ("(g d)^(1/2)", "the downstream edge x/t of that branch's packet"),
    "ray": ("1", "index of a ray x/t visited by the edge search"),
    "ray_speed": ("(g d)^(1/2)", "speed x/t of the ray"),
    "ray_growth_rate": ("(g/d)^(1/2)", "growth rate of the wavepacket along the ray: Re[sigma(k*) + i k* x/t]"),
    "ray_k": ("1/d", "the ray's saddle k* (d sigma/dk = -i x/t)"),
    "ray_maximum": ("1", "the temporal maximum whose branch the ray belongs to"),
    "omega": ("(g/d)^(1/2)", "real frequency of the forcing, sigma = -i omega"),
    "branch_index": ("1", "index of a spatial branch (one per temporal growth maximum)"),
    "k_spatial": ("1/d", "the spatial branch k(omega): the response grows like exp(-Im k x)"),
    "spatial_growth_rate": ("1/d", "spatial growth rate -Im k along the flow"),
    "downstream": ("1", "1 if the branch is a downstream one (k+: Im k > 0 for Re sigma above max growth)"),
    "branch_parity": ("1", "parity of the branch"),
    "peak_k": ("1/d", "real wavenumber of the temporal growth maximum the branch starts from"),
    "peak_sigma": ("(g/d)^(1/2)", "sigma at that maximum"),
    "most_amplified_omega": ("(g/d)^(1/2)", "frequency of the largest spatial growth rate of the branch"),
    "most_amplified_growth": ("1/d", "that largest spatial growth rate"),
}


def _pencils(base: BaseState, parities) -> dict[str, Pencil]:
    return {par: Pencil.of_chute(base, par) for par in parities}


def _wavenumbers(k) -> np.ndarray:
    ks = np.asarray(K_SCAN if k is None else k, dtype=float).ravel()
    if ks.size < 3 or not np.all(np.isfinite(ks)) or np.any(ks < 0) or np.any(np.diff(ks) <= 0):
        raise ValueError(f"k = {k!r} must be at least 3 increasing finite real wavenumbers >= 0 (the scan)")
    return ks


def _steady(ds: xr.Dataset) -> Steady:
    if not isinstance(ds, xr.Dataset):
        raise ValueError(f"ds must be an xarray.Dataset from ektdae.solve, not {type(ds).__name__}")
    if ds.attrs.get("ektdae_kind") != KIND_SOLVE:
        raise ValueError(f"ds is not a steady solution of ektdae.solve (ektdae_kind = {ds.attrs.get('ektdae_kind')!r})")
    return steady_of(ds)


def _analysed(steady: Steady, n: int, parities, ks: np.ndarray, check: bool, log) -> tuple[OpenFlow, dict]:
    with one_blas_thread():
        t0 = time.perf_counter()
        base = base_state(steady, n)
        pencils = _pencils(base, parities)
        of = analyse(pencils, ks, SCALE, count=START_MODES, max_step=MAX_STEP, log=log)
        extra = {"degrees": "/".join(str(rb.grid.n) for rb in base.regions), "pieces": len(base.regions)}
        if check and of.relevant is not None:
            extra["sigma0_fine"] = _fine_check(steady, n, base, of)
        extra["seconds"] = time.perf_counter() - t0
    return of, extra


def _fine_check(steady: Steady, n: int, base: BaseState, of: OpenFlow) -> complex:
    """The eigenvalue at k0 nearest sigma0 at 1.5 n (every piece's degree scaled by 1.5)."""
    fine = base_state(steady, int(math.ceil(1.5 * n)), like=base)
    p = Pencil.of_chute(fine, of.relevant.start.label)
    sig = p.eigenvalues(of.relevant.saddle.k)
    return complex(sig[np.argmin(np.abs(sig - of.relevant.saddle.sigma))])


def _variables(of: OpenFlow, extra: dict) -> dict:
    rel = of.relevant
    nan_c = complex(math.nan, math.nan)
    s = rel.saddle if rel is not None else None
    pinch = rel.pinch if rel is not None else None
    data = {
        "k0": ((), s.k if s else nan_c),
        "sigma0": ((), s.sigma if s else nan_c),
        "absolute_growth_rate": ((), of.absolute_growth_rate),
        "regime": ((), of.regime),
        "edge_speed_leading": ((), of.edges.leading),
        "edge_speed_trailing": ((), of.edges.trailing),
        "edges_complete": ((), np.int8(of.edges.complete)),
        "max_growth_rate": ((), of.scan.growth_max),
        "k_max_growth": ((), of.scan.k_max),
        "mode_parity": ((), rel.start.label if rel else ""),
        "mode_origin": ((), rel.start.origin if rel else ""),
        "mode_start_k": ((), rel.start.k if rel else nan_c),
        "mode_start_sigma": ((), rel.start.sigma if rel else nan_c),
        "d2sigma_dk2": ((), s.curvature if s else nan_c),
        "pinch_k_start": (("side",), np.array(pinch.start if pinch else (nan_c, nan_c))),
        "pinch_k_end": (("side",), np.array(pinch.end if pinch else (nan_c, nan_c))),
        "pinch_sigma_end": ((), pinch.sigma_end if pinch else nan_c),
        "contour_growth_rate": ((), of.contour[0]),
        "contour_k": ((), of.contour[1]),
        "contour_holds": ((), np.int8(of.contour_holds) if rel else np.int8(0)),
    }
    if "sigma0_fine" in extra:
        fine = extra["sigma0_fine"]
        diff = abs(fine - s.sigma)
        data["sigma0_fine"] = ((), fine)
        data["resolution_difference"] = ((), diff)
        data["converged"] = ((), np.int8(diff <= CONVERGED[0] * abs(s.sigma) or diff <= CONVERGED[1]))
    found = [c for c in of.candidates if c.saddle is not None]
    data["saddle_k0"] = (("saddle",), np.array([c.saddle.k for c in found], dtype=complex))
    data["saddle_sigma0"] = (("saddle",), np.array([c.saddle.sigma for c in found], dtype=complex))
    data["saddle_parity"] = (("saddle",), np.array([c.start.label for c in found], dtype=str))
    data["saddle_origin"] = (("saddle",), np.array([c.start.origin for c in found], dtype=str))
    data["saddle_pinches"] = (("saddle",), np.array([-1 if c.pinch is None else int(c.pinch.pinches) for c in found],
                                                      dtype=np.int8))  # fmt: skip
    data.update(_packet(of))
    return data


def _packet(of: OpenFlow) -> dict:
    """The wavepacket per temporal maximum (on `maximum`) and the rays its edge search visited (on `ray`): the
    growth rate along x/t from the maximum's group velocity (its growth rate there) out to its edges."""
    peaks = [(lb, pk, e) for (lb, pk), e in zip(of.scan.peaks, of.peak_edges, strict=False)]
    rays = [(i, pk.sigma.real, e.group_velocity, pk.k) for i, (_, pk, e) in enumerate(peaks)]  # the walks' start
    rays += [(i, lam, v, k) for i, (_, _, e) in enumerate(peaks) for v, k, lam in e.rays]
    rays.sort(key=lambda r: (r[0], r[2]))
    return {
        "maximum_k": (("maximum",), np.array([pk.k.real for _, pk, _ in peaks], dtype=float)),
        "maximum_sigma": (("maximum",), np.array([pk.sigma for _, pk, _ in peaks], dtype=complex)),
        "maximum_parity": (("maximum",), np.array([lb for lb, _, _ in peaks], dtype=str)),
        "maximum_group_velocity": (("maximum",), np.array([e.group_velocity for *_, e in peaks], dtype=float)),
        "maximum_edge_trailing": (("maximum",), np.array([e.trailing for *_, e in peaks], dtype=float)),
        "maximum_edge_leading": (("maximum",), np.array([e.leading for *_, e in peaks], dtype=float)),
        "ray_speed": (("ray",), np.array([r[2] for r in rays], dtype=float)),
        "ray_growth_rate": (("ray",), np.array([r[1] for r in rays], dtype=float)),
        "ray_k": (("ray",), np.array([r[3] for r in rays], dtype=complex)),
        "ray_maximum": (("ray",), np.array([r[0] for r in rays], dtype=np.int32)),
    }


def _attrs(kind: str, steady: Steady, n: int, parities, check: bool) -> dict:
    attrs = base_attrs(kind)
    attrs.update(param_attrs(steady.params))
    attrs.update({"base_kind": KIND_SOLVE, "R": steady.R, "p": steady.p, "Q": steady.Q, "nu_bar": steady.nu_bar,
                  "h2": steady.h2, "branch": steady.branch, "n": n, "n_fine": int(math.ceil(1.5 * n)) if check else 0,
                  "parities": ",".join(parities), "discretisation": DISCRETISATION})  # fmt: skip
    return attrs


def _annotate(ds: xr.Dataset) -> xr.Dataset:
    for name in ds.variables:
        if name in UNITS:
            u, ln = UNITS[name]
            ds[name].attrs.update(units=u, long_name=ln)
    return annotate(ds)


def absolute_instability(
    ds: xr.Dataset,
    n: int | None = None,
    parity: str = "both",
    *,
    k=None,
    check: bool = True,
    log=None,
) -> xr.Dataset:
    """Absolute or convective instability of a steady solution (docs/stability.md, "Open flows"; a family:
    `ektdae.absolute_instability`).

    Parameters
    ----------
    ds : xarray.Dataset
        A result of `ektdae.solve`.
    n : int, optional
        Chebyshev degree per piece (default that of `ektdae.stability`).
    parity : {"both", "symmetric", "antisymmetric"}
        The modes searched.
    k : sequence of float, optional
        The real wavenumbers of the temporal scan (default K_SCAN: 0 and 36 from 1e-4 to 3).
    check : bool
        Also the eigenvalue at k0 at 1.5 n (sigma0_fine, converged).
    log : callable, optional
        Given a line of progress at each step.

    Returns
    -------
    xarray.Dataset
        k0, sigma0, absolute_growth_rate, regime, the edge speeds, the mode branch of k0, the pinching evidence,
        the contour check and every saddle found (on `saddle`); the base state's parameters in attrs.
    """
    steady = _steady(ds)
    n = _resolution(n)
    parities = _parities(parity)
    ks = _wavenumbers(k)
    of, extra = _analysed(steady, n, parities, ks, check, log)
    out = xr.Dataset(_variables(of, extra))
    out = out.assign_coords(saddle=np.arange(out.sizes.get("saddle", 0)), side=np.arange(2),
                            maximum=np.arange(out.sizes.get("maximum", 0)), ray=np.arange(out.sizes.get("ray", 0)))
    attrs = _attrs(KIND_ABSOLUTE, steady, n, parities, check)
    attrs.update({"degrees": extra["degrees"], "pieces": extra["pieces"], "wall_time_s": extra["seconds"],
                  "k_scan": f"{len(ks)} real k from {ks[0]:g} to {ks[-1]:g}", "neutral_growth": NEUTRAL,
                  "pinch_margin": PINCH_MARGIN, "phases_s": "; ".join(f"{a} {b:.3g}" for a, b in of.phases.items()),
                  "edge_failures": of.edges.failure})  # fmt: skip
    out.attrs = clean_attrs(attrs)
    return _annotate(out)


def _omegas(of_scan, label: str, peak_sigma: complex, count: int = 41) -> np.ndarray:
    """Real frequencies about a branch's unstable band: -Im sigma of its pencil's least stable mode where that
    grows on the scan, widened by a quarter on each side (count points)."""
    sig = of_scan.sigma[label][:, 0]
    w = -sig.imag[sig.real > 0]
    w = np.concatenate([w, [-peak_sigma.imag]])
    lo, hi = float(np.min(w)), float(np.max(w))
    pad = 0.25 * max(hi - lo, 1e-3 * max(1.0, abs(hi)))
    return np.linspace(lo - pad, hi + pad, count)


def spatial_growth(
    ds: xr.Dataset,
    omega=None,
    n: int | None = None,
    parity: str = "both",
    *,
    k=None,
) -> xr.Dataset:
    """The spatial branches k(omega) at real frequencies of a steady solution (docs/stability.md, "Open
    flows"): per temporal growth maximum, whether its spatial branch is a downstream one (k+), and along real
    omega its k and spatial growth rate -Im k, with the most amplified frequency. Meaningful for a convectively
    unstable flow (the response to a forcing at one station); attrs["regime"] is not computed here
    (`absolute_instability`).

    omega: the real frequencies (increasing), the same for every branch; default per branch about its band.
    """
    from .open_flow import temporal_scan

    steady = _steady(ds)
    n = _resolution(n)
    parities = _parities(parity)
    ks = _wavenumbers(k)
    if omega is not None:
        omega = np.asarray(omega, dtype=float).ravel()
        if omega.size < 1 or not np.all(np.isfinite(omega)) or np.any(np.diff(omega) <= 0):
            raise ValueError(f"omega = {omega!r} must be increasing finite real frequencies")
    t0 = time.perf_counter()
    with one_blas_thread():
        pencils = _pencils(base_state(steady, n), parities)
        scan = temporal_scan(pencils, ks, START_MODES, SCALE)
        re_end = scan.growth_max + PINCH_MARGIN * max(1.0, abs(scan.growth_max))
        grids = [omega if omega is not None else _omegas(scan, lb, pk.sigma) for lb, pk in scan.peaks]
        branches = []
        for (label, peak), w in zip(scan.peaks, grids, strict=True):
            branches += spatial_branches(pencils, [(label, peak)], re_end, w)
    m = max([len(w) for w in grids], default=0)
    pad = np.full((len(branches), m), np.nan)
    w_all, k_all = pad.copy(), pad.astype(complex)
    for i, br in enumerate(branches):
        w_all[i, : len(br.omega)], k_all[i, : len(br.k)] = br.omega, br.k
    amp = [br.most_amplified() for br in branches]
    out = xr.Dataset({
        "omega": (("branch_index", "omega_index"), w_all),
        "k_spatial": (("branch_index", "omega_index"), k_all),
        "spatial_growth_rate": (("branch_index", "omega_index"), -k_all.imag),
        "downstream": (("branch_index",), np.array([int(b.downstream) for b in branches], dtype=np.int8)),
        "branch_parity": (("branch_index",), np.array([b.label for b in branches], dtype=str)),
        "peak_k": (("branch_index",), np.array([b.peak.k.real for b in branches])),
        "peak_sigma": (("branch_index",), np.array([b.peak.sigma for b in branches], dtype=complex)),
        "most_amplified_omega": (("branch_index",), np.array([a[0] for a in amp])),
        "most_amplified_growth": (("branch_index",), np.array([a[1] for a in amp])),
    })  # fmt: skip
    out = out.assign_coords(branch_index=np.arange(len(branches)))
    attrs = _attrs(KIND_SPATIAL, steady, n, parities, False)
    attrs.update({"max_growth_rate": scan.growth_max, "wall_time_s": time.perf_counter() - t0,
                  "failures": "; ".join(b.failure for b in branches if b.failure)})  # fmt: skip
    out.attrs = clean_attrs(attrs)
    return _annotate(out)


__all__ = ["DEFAULT_N", "absolute_instability", "spatial_growth"]
