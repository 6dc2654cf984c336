"""Absolute or convective instability of one flow, on any set of `Pencil`s (docs/stability.md, "Open
flows").

`analyse` works on labelled pencils (the chute: one per parity; a model dispersion relation: one), so that the
closed-form model problems of the tests go through the same code as the chute:

1. the temporal spectrum on real k (every eigenvalue, `Pencil.eigenvalues`): the largest growth rate over real
   k and modes (refined by Newton on d Re sigma/dk = 0 along real k), and the start points of step 2;
2. saddles of sigma(k) by Newton on d sigma/dk = 0 (`saddle.find_saddle`) from the `count` least stable modes
   at k = 0 (on the mass mode the first step is the long-wave expansion's k0 = i c0 / (2 D)), from the least
   stable mode at each local maximum of the growth rate along real k, and from a grid of complex k if given
   (`ektdae.absolute_instability` gives none: its contour check says whether the saddles found suffice);
3. the pinching test (`saddle.pinch_test`, to Re sigma above the largest temporal growth) of the saddles from
   the highest Re sigma0 down, until one pinches: that one is the absolutely relevant saddle (the pinching one
   with the largest Re sigma0); the lower ones are not tested;
4. the contour check: the largest Re sigma over every mode on a contour deformed from the real axis through the
   saddles found (`contour_maximum`). The response of each pencil at a fixed station is an integral over any
   such contour (it is entire in k), so it grows at most at that rate; where the largest is Re sigma0, reached
   at k0, the pinching saddle is the highest point of the contour and Re sigma0 the absolute growth rate;
5. the regime, and the edge speeds of the wavepacket (`edges`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .edges import NEUTRAL, Edges, edges, union
from .pencil import Eigenpair, Pencil
from .saddle import BranchLost, Pinch, Saddle, curvature, find_saddle, follow, pinch_test

#: Two saddles closer than this (relative to max(|k|, scale) and max(|sigma|, 1)) are one.
SAME = 1e-7
#: The pinching test ends PINCH_MARGIN (relative, at least 1) above the largest temporal growth rate.
PINCH_MARGIN = 0.25
#: The contour check holds where the line's maximum exceeds Re sigma0 by at most this (relative to |sigma0|, 1).
CONTOUR_TOL = 1e-6
REGIMES = ("stable", "convective", "absolute")


@dataclass
class Start:
    """A start point of the saddle search: a mode of one pencil at a wavenumber."""

    label: str
    k: complex
    sigma: complex
    rank: int  # among the least stable of its pencil at k
    origin: str


@dataclass
class Candidate:
    """A start, the saddle Newton reached from it (or why not), and its pinching test."""

    start: Start
    saddle: Saddle | None = None
    failure: str = ""
    pinch: Pinch | None = None
    duplicates: int = 0


@dataclass
class Scan:
    """The temporal spectrum on real k: the `count` least stable eigenvalues of each pencil at each k."""

    k: np.ndarray
    sigma: dict[str, np.ndarray]  # label -> (len(k), count)
    growth_max: float = math.nan  # refined over real k and every mode
    k_max: float = math.nan
    label_max: str = ""
    peaks: list[tuple[str, Eigenpair]] = field(default_factory=list)  # the refined local maxima above NEUTRAL


@dataclass
class OpenFlow:
    """What `analyse` found for one flow."""

    scan: Scan
    candidates: list[Candidate]
    relevant: Candidate | None
    regime: str
    edges: Edges  # of the whole packet: the union over peak_edges
    peak_edges: list[Edges] = field(default_factory=list)  # per temporal maximum (Scan.peaks)
    contour: tuple[float, complex, str] = (math.nan, complex(math.nan), "")  # (max Re sigma, k, label) on Im k0
    seconds: float = 0.0
    phases: dict[str, float] = field(default_factory=dict)  # seconds per step

    @property
    def absolute_growth_rate(self) -> float:
        return self.relevant.saddle.sigma.real if self.relevant is not None else math.nan

    @property
    def contour_holds(self) -> bool:
        s0 = self.relevant.saddle.sigma if self.relevant is not None else complex(math.nan)
        return bool(self.contour[0] <= s0.real + CONTOUR_TOL * max(1.0, abs(s0)))


# --- 1. the temporal spectrum on real k -----------------------------------------------------------------


def temporal_scan(pencils: dict[str, Pencil], k: np.ndarray, count: int, scale: float) -> Scan:
    """Every eigenvalue at each real k (the `count` least stable kept); each local maximum of a pencil's growth
    rate above NEUTRAL refined (`refine_maximum`), and the largest growth rate over them and the grid."""
    sig = {}
    for label, pencil in pencils.items():
        rows = []
        for kk in k:
            s = pencil.eigenvalues(kk)[:count]
            rows.append(np.concatenate([s, np.full(count - len(s), np.nan + 0j)]))
        sig[label] = np.array(rows)
    scan = Scan(np.asarray(k, float), sig)
    for label, pencil in pencils.items():
        for j in local_maxima(scan, label, pencil.real):
            if sig[label][j, 0].real > NEUTRAL:
                pair = pencil.eigenpair(k[j], sig[label][j, 0])
                bracket = (k[max(j - 1, 0)], k[min(j + 1, len(k) - 1)])
                scan.peaks.append((label, refine_maximum(pencil, pair, scale, bracket)))
    label, j = max(((lb, int(np.nanargmax(s[:, 0].real))) for lb, s in sig.items()),
                   key=lambda t: sig[t[0]][t[1], 0].real)  # fmt: skip
    scan.growth_max, scan.k_max, scan.label_max = float(sig[label][j, 0].real), float(k[j]), label
    for label, pair in scan.peaks:
        if pair.sigma.real >= scan.growth_max:
            scan.growth_max, scan.k_max, scan.label_max = pair.sigma.real, pair.k.real, label
    return scan


def refine_maximum(pencil: Pencil, pair: Eigenpair, scale: float, bracket: tuple[float, float]) -> Eigenpair:
    """Newton on d Re sigma/dk = 0 along real k inside the bracket (the grid's neighbours), following the branch;
    the grid point itself where Newton leaves the bracket or fails."""
    cur = pair
    for _ in range(30):
        try:
            c = curvature(pencil, cur, scale).real  # (it follows the branch a step to each side)
        except BranchLost:
            return pair
        if not c < 0:
            return pair
        dk = -cur.slope.real / c
        k_new = cur.k.real + dk
        if not bracket[0] <= k_new <= bracket[1]:
            return pair
        try:
            cur = follow(pencil, cur, k_new)
        except BranchLost:
            return pair
        if abs(dk) <= 1e-10 * max(abs(cur.k), scale):
            break
    return cur if cur.sigma.real >= pair.sigma.real else pair


def local_maxima(scan: Scan, label: str, symmetric: bool = False) -> list[int]:
    """Grid indices where the least stable growth rate of a pencil has a local maximum: interior ones, and the
    first k where it is 0 of a pencil with real coefficients (symmetric about k = 0 in growth rate)."""
    g = scan.sigma[label][:, 0].real
    out = [j for j in range(1, len(g) - 1) if g[j] >= g[j - 1] and g[j] > g[j + 1]]
    if symmetric and scan.k[0] == 0 and len(g) > 1 and g[0] > g[1]:
        out.insert(0, 0)
    return out


# --- 2. start points and saddles --------------------------------------------------------------------------


def starts(scan: Scan, count: int, grid: tuple[complex, ...] = ()) -> list[Start]:
    """The start points: the `count` least stable modes at the scan's k nearest 0, the least stable mode at each
    local maximum of the growth rate, and the least stable mode at each k of `grid` (complex)."""
    out = []
    j0 = int(np.argmin(np.abs(scan.k)))
    for label, sig in scan.sigma.items():
        for r in range(min(count, sig.shape[1])):
            if np.isfinite(sig[j0, r]):
                origin = f"mode {r} at k = {scan.k[j0]:g}"
                out.append(Start(label, complex(scan.k[j0]), complex(sig[j0, r]), r, origin))
        for j in local_maxima(scan, label):  # (k = 0 is a start already)
            origin = f"growth maximum at k = {scan.k[j]:.4g}"
            out.append(Start(label, complex(scan.k[j]), complex(sig[j, 0]), 0, origin))
        for kk in grid:
            out.append(Start(label, complex(kk), complex(math.nan), 0, f"grid point k = {complex(kk):.4g}"))
    return out


def canonical(pencil: Pencil, s: Saddle) -> Saddle:
    """The saddle with Re k0 >= 0: for a pencil with real coefficients sigma(-conj k) = conj sigma(k), so the
    saddle at -conj k0 is the mirror image of the one at k0 (the same growth rate, the opposite frequency)."""
    if not (pencil.real and s.k.real < 0):
        return s
    p = s.pair
    mirrored = Eigenpair(-p.k.conjugate(), p.sigma.conjugate(), p.x.conj(), p.u.conj(), -p.slope.conjugate(),
                         p.residual)  # fmt: skip
    return Saddle(mirrored, s.curvature.conjugate(), s.iterations)


def search(pencils: dict[str, Pencil], points: list[Start], scale: float, max_step: float, say) -> list[Candidate]:
    """Newton from every start; saddles reached twice (to SAME) are kept once."""
    found: list[Candidate] = []
    for st in points:
        pencil = pencils[st.label]
        cand = Candidate(st)
        try:
            if np.isfinite(st.sigma):
                pair = pencil.eigenpair(st.k, st.sigma)
            else:
                pair = pencil.leading_pairs(st.k, 1)[0]
                st.sigma = pair.sigma
            cand.saddle = canonical(pencil, find_saddle(pencil, pair, scale, max_step=max_step))
        except (BranchLost, RuntimeError, np.linalg.LinAlgError) as exc:
            cand.failure = str(exc)
            found.append(cand)
            say(f"{st.label} {st.origin}: {exc}")
            continue
        say(f"{st.label} {st.origin}: saddle k0 = {cand.saddle.k:.6g}, sigma0 = {cand.saddle.sigma:.6g}")
        twin = next((c for c in found if c.saddle is not None and c.start.label == st.label
                     and _same(c.saddle, cand.saddle, scale)), None)  # fmt: skip
        if twin is not None:
            twin.duplicates += 1
        else:
            found.append(cand)
    return found


def _same(a: Saddle, b: Saddle, scale: float) -> bool:
    return abs(a.k - b.k) <= SAME * max(abs(a.k), scale) and abs(a.sigma - b.sigma) <= SAME * max(abs(a.sigma), 1.0)


# --- 3.-5. pinching, the contour check, the regime and the edges -----------------------------------------


def contour_path(saddles: list[Saddle], relevant: Saddle, k_r: np.ndarray) -> np.ndarray:
    """Im k along a contour over k_r: the polyline through the saddles (k0 with Re k0 >= 0) whose Re sigma0 is at
    most the relevant one's, constant beyond the first and the last (the relevant saddle's line if it is alone)."""
    pts: dict[float, float] = {relevant.k.real: relevant.k.imag}
    for s in sorted(saddles, key=lambda s: -s.sigma.real):  # one point per Re k: the relevant, else the highest
        if s.sigma.real <= relevant.sigma.real and not any(abs(s.k.real - x) <= 1e-9 for x in pts):
            pts[s.k.real] = s.k.imag
    xs = sorted(pts)
    return np.interp(k_r, xs, [pts[x] for x in xs])


def contour_maximum(
    pencils: dict[str, Pencil], found: list[Candidate], relevant: Candidate, k_r: np.ndarray
) -> tuple[float, complex, str]:
    """The largest Re sigma over every mode on a deformed contour k = k_r + i c(k_r), per pencil its
    `contour_path` through that pencil's saddles (each pencil's response is entire in k: any contour from the
    real axis's ends will do); k_r >= 0 for a pencil with real coefficients (the other half is the mirror
    image), both signs else. An upper bound on the growth rate of the response at a fixed station."""
    best = (-math.inf, complex(math.nan), "")
    for label, pencil in pencils.items():
        own = [c.saddle for c in found if c.saddle is not None and c.start.label == label]
        grid = np.asarray(k_r, float) if pencil.real else np.concatenate([-np.asarray(k_r, float)[::-1], k_r])
        path = contour_path(own, relevant.saddle, grid)
        for kr, ki in zip(grid, path, strict=True):
            s = pencil.eigenvalues(complex(kr, ki))[0]
            if s.real > best[0]:
                best = (float(s.real), complex(kr, ki), label)
        k0 = relevant.saddle.k  # the relevant saddle itself, which a grid may miss
        if label == relevant.start.label:
            s = pencil.eigenvalues(k0)[0]
            if s.real > best[0]:
                best = (float(s.real), k0, label)
    return best


def regime(growth_max: float, absolute_growth: float) -> str:
    """stable (no temporal growth over real k, to NEUTRAL), convective (temporal growth, the relevant saddle
    decays: Re sigma0 < 0) or absolute (Re sigma0 > 0)."""
    if growth_max <= NEUTRAL:
        return "stable"
    return "absolute" if absolute_growth > 0 else "convective"


def analyse(
    pencils: dict[str, Pencil],
    k_real: np.ndarray,
    scale: float,
    *,
    count: int = 3,
    grid: tuple[complex, ...] = (),
    max_step: float = math.inf,
    line: np.ndarray | None = None,
    log=None,
    scan: Scan | None = None,
    with_edges: bool = True,
) -> OpenFlow:
    """The open-flow analysis of one flow (module doc): k_real the real wavenumbers of the temporal scan (the
    first one 0 for the chute), scale the wavenumber scale, `line` the k_r of the contour check (default k_real);
    log: a callable given a line of progress, or None; scan: the temporal scan on k_real if already done;
    with_edges: False leaves the edges out (NaN, `Edges.failure` says so)."""
    import time

    t0 = time.perf_counter()
    say = log or (lambda line: None)
    clock = [time.perf_counter()]

    def lap(name: str) -> None:
        clock.append(time.perf_counter())
        out.phases[name] = clock[-1] - clock[-2]

    if scan is None:
        scan = temporal_scan(pencils, k_real, count, scale)
    t_scan = time.perf_counter() - t0
    say(f"temporal scan: largest growth rate {scan.growth_max:.6g} at k = {scan.k_max:.6g} ({scan.label_max})")
    found = search(pencils, starts(scan, count, grid), scale, max_step, say)
    relevant = pinch_point(pencils, scan, found, scale, say)
    a = relevant.saddle.sigma.real if relevant is not None else math.nan
    out = OpenFlow(scan, found, relevant, regime(scan.growth_max, a) if relevant is not None else "", Edges())
    out.phases["temporal scan"] = t_scan
    clock[0] = t0 + t_scan
    lap("saddles and pinching")
    if relevant is not None:
        out.contour = contour_maximum(pencils, found, relevant, k_real if line is None else line)
        say(f"contour check: largest Re sigma {out.contour[0]:.8g} at k = {out.contour[1]:.6g} ({out.contour[2]})")
    lap("contour check")
    if scan.growth_max > NEUTRAL and with_edges:
        out.peak_edges = [edges(pencils[label], pair, scale) for label, pair in scan.peaks]
        out.edges = union(out.peak_edges)
        say(f"edge speeds {out.edges.trailing:.6g}, {out.edges.leading:.6g}")
    elif not with_edges:
        out.edges = Edges(failure="not computed", complete=False)
    lap("edges")
    out.seconds = time.perf_counter() - t0
    return out


def pinch_point(pencils: dict[str, Pencil], scan: Scan, found: list[Candidate], scale: float, say) -> Candidate | None:
    """Step 3: the pinching test of the saddles found, from the highest Re sigma0 down, to Re sigma above the
    largest temporal growth and every saddle; the first that pinches is the relevant one (None if none does)."""
    re_end = max(scan.growth_max, *(c.saddle.sigma.real for c in found if c.saddle is not None), 0.0)
    re_end += PINCH_MARGIN * max(1.0, abs(re_end))
    relevant = None
    for cand in sorted((c for c in found if c.saddle is not None), key=lambda c: -c.saddle.sigma.real):
        if relevant is not None:  # below a pinching saddle: not the relevant one, whether it pinches or not
            cand.failure = "pinching not tested: below the relevant saddle"
            continue
        try:
            cand.pinch = pinch_test(pencils[cand.start.label], cand.saddle, re_end, scale)
        except (BranchLost, RuntimeError, np.linalg.LinAlgError) as exc:
            cand.failure = f"pinching test: {exc}"
        say(f"pinching test of k0 = {cand.saddle.k:.6g}: {cand.pinch and cand.pinch.pinches} {cand.failure}")
        if cand.pinch is not None and cand.pinch.pinches:
            relevant = cand
    return relevant
