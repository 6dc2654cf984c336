"""The steady solution a result file holds, with the labels its own re-integration gives (`steady_of`, `steady_points`).

A spectrum is labelled with what the analysis re-derived from the stored shooting unknowns, not with what the
file says. The unknowns are re-integrated once with the solve's output points (`chute.solution.N_OUT` per
segment); from that integration come p, Q, h2 (a shooting unknown), the bed (the layout of the unknowns),
nu_bar and every stored profile, and a file whose stored values differ from them is refused, naming each one
(per point for a trace). They are the same integration as the one the file was written from, so they agree
to rounding (STORED_RTOL).

The branch label: a solve's "low" or "high" is verified as the solve verified it, on the family
(`chute.branches.side_of_fold` from a fresh Jacobian at the stored unknowns: d ln Q / d ln p < 0 is the high
side; otherwise a short walk towards higher Q, ~0.4 s on the paper's low branch); labels that claim no side
("n/a (p given)", a trace point's) are kept. A trace's labels follow from its points in family order: its
"fold" point must carry the largest re-integrated Q of the points, p and Q must rise together over the points
before it ("low", the part of the family between the dilute end and the first maximum of Q), and the points
after it are "high". A trace whose fold was not found labels every point "unknown", which claims nothing, and so
does the spectrum of a part of a trace without its fold point (`Dataset.isel`, the map's chunks): which side of
the fold such points lie on is not re-derived from them.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace

import numpy as np
import xarray as xr

from ..chute.branches import side_of_fold
from ..chute.check import TRACE_POINT, reintegrated
from ..chute.point import FamilyPoint
from ..chute.solution import N_OUT, dense_profile
from ..engine.layout import Condition, problem
from ..engine.shooting import ShootingSystem
from ..engine.tolerances import Tolerances
from ..errors import SolveError
from ..model.params import Params
from ..progress import bar
from ..results.dataset import PROFILES, common_r, params_of


@dataclass(frozen=True)
class Steady:
    """What the stability analysis needs of one steady solution: the shooting unknowns and their setting, and
    the values their re-integration gives (p, Q, nu_bar, h2) with the verified branch label."""

    params: Params
    R: float
    X: np.ndarray
    has_bed: bool
    segments: tuple[int, int]
    tol: Tolerances
    scales: np.ndarray
    p: float
    Q: float
    nu_bar: float
    h2: float
    tangent: np.ndarray | None  # dX/dlnp along the family (NaN-free), or None
    branch: str

    def system(self) -> ShootingSystem:
        prob = problem(self.R, self.has_bed, Condition("p", self.p), self.segments)
        if len(self.X) != prob.n:
            raise ValueError(f"{len(self.X)} shooting unknowns, the layout needs {prob.n}: not a steady solution")
        return ShootingSystem(prob, self.params, self.tol, self.scales)


#: A stored profile, nu_bar or h2 against the re-integration at the stored unknowns, relative to the largest
#: magnitude of the quantity: the same integration wrote them, so they agree to rounding (measured: exactly).
STORED_RTOL = 1e-9
#: The labels of a solve that claim no side of the fold (kept as they are).
NO_SIDE = ("n/a (p given)", TRACE_POINT)
#: A trace's labels (`chute.families`), and the one of a trace whose fold was not found.
FAMILY_LABELS = ("low", "fold", "high")
UNKNOWN = "unknown"


def _finite(where: str, name: str, value: float) -> float:
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{where}: {name} = {v!r} is not finite: not a steady solution")
    return v


def _differs(stored, value, scale: float | None = None) -> bool:
    stored, value = np.asarray(stored, float), np.asarray(value, float)
    if stored.shape != value.shape:
        return True
    ref = float(np.nanmax(np.abs(value), initial=0.0)) if scale is None else scale
    same_nan = np.isnan(stored) == np.isnan(value)
    gap = np.abs(np.where(np.isnan(value), 0.0, stored - value))
    return not (np.all(same_nan) and np.all(np.nan_to_num(gap, nan=np.inf) <= STORED_RTOL * max(ref, 1e-300)))


def _layout(steady: Steady) -> tuple[ShootingSystem | None, list[str]]:
    """The shooting system of the stored layout, or what is wrong with the layout (has_bed against the unknowns)."""
    try:
        return steady.system(), []
    except ValueError as exc:
        other = problem(steady.R, not steady.has_bed, Condition("p", steady.p), steady.segments)
        if len(steady.X) == other.n:
            kind = "without" if steady.has_bed else "with"
            return None, [f"has_bed = {int(steady.has_bed)}, but its shooting unknowns are a solution {kind} a bed"]
        return None, [str(exc)]


def rederived(steady: Steady) -> tuple[Steady | None, dict[str, np.ndarray], list[str]]:
    """The re-integration at the stored unknowns: the steady solution with its p, Q, nu_bar and h2, the profile
    on y as a solve stores it, and what fails (the integration, the shooting equations, the stored p and Q)."""
    system, failures = _layout(steady)
    if system is None:
        return None, {}, failures
    ev, failures = reintegrated(system, steady.X, steady.Q, steady.p, n_out=N_OUT)
    if failures:  # not a solution with its p and Q: what it holds besides would differ only as a consequence
        return None, {}, failures
    profile, nu_bar = dense_profile(ev, steady.params, steady.R)
    h2 = float(steady.X[system.unknowns.index("h2")]) if steady.has_bed else 0.0
    found = {"p": math.exp(ev.lnP), "Q": float(ev.Q), "nu_bar": nu_bar, "h2": h2}
    for name in ("nu_bar", "h2"):
        if _differs(getattr(steady, name), found[name], scale=max(abs(found[name]), steady.R * STORED_RTOL)):
            failures.append(f"{name} = {getattr(steady, name):.10g}, its re-integration gives {found[name]:.10g}")
    return replace(steady, **found), profile, failures


def _compare_profiles(stored: dict[str, np.ndarray], found: dict[str, np.ndarray], failures: list[str]) -> None:
    for name, values in stored.items():
        if not _differs(values, found[name]):
            continue
        if np.shape(values) == found[name].shape:
            said = f"by up to {np.nanmax(np.abs(np.asarray(values, float) - found[name])):.3g}"
        else:
            said = f"in its points ({np.size(values)} stored, {found[name].size} re-integrated)"
        failures.append(f"the stored profile {name} differs from its re-integration {said}")


def _solve_branch(steady: Steady, claimed: str) -> tuple[str, list[str]]:
    """A solve's branch label, verified on the family as the solve verified it (module docstring)."""
    if claimed in NO_SIDE:
        return claimed, []
    if claimed not in ("low", "high"):
        return claimed, [f"branch = {claimed!r} is not a label a solve records ('low', 'high', {NO_SIDE[0]!r})"]
    system = steady.system()
    ev = system.evaluate(steady.X, jac=True)
    if ev.failure is not None:
        return claimed, [f"branch {claimed!r} cannot be verified: the Jacobian at the stored unknowns failed"]
    point = FamilyPoint.at(system.problem, steady.X, system.scales, ev, plain_calls=system.plain_calls)
    try:
        side = side_of_fold(point, steady.params).branch
    except SolveError as exc:
        return claimed, [f"branch {claimed!r} cannot be verified: {exc}"]
    if side != claimed:
        return claimed, [f"branch = {claimed!r}, but the solution lies on the {side} side of the fold of its family"]
    return side, []


def _refuse(where: str, failures: list[str]) -> None:
    if failures:
        raise ValueError(f"{where} is not a steady solution as stored: {'; '.join(failures)}")


def bed_at_limit(steady: Steady) -> bool:
    """A bed solved at the offset's limit (eps_i = 0): `ektdae.stability` extrapolates its spectrum
    (stability/limit.py); other analyses refuse it (`refuse_the_limit`)."""
    return bool(steady.has_bed and steady.params.eps_i == 0)


def refuse_the_limit(steady: Steady, where: str) -> None:
    """A bed at the offset's limit (eps_i = 0): ValueError for an analysis that needs the state itself. Its
    collocation is not resolved next to the singular line of (3.11) (docs/stability.md); `ektdae.stability`
    extrapolates the spectrum from fixed offsets instead (stability/limit.py)."""
    if bed_at_limit(steady):
        raise ValueError(
            f"{where} has a bed at the limit of the interface offset (eps_i = 0): this analysis needs a fixed offset "
            "(Params(eps_i=...)); ektdae.stability extrapolates a bed's spectrum to the limit (docs/stability.md)"
        )


def _model_hash(params: Params, model_hash: object, where: str) -> None:
    today = params.kernels.model_hash
    if str(model_hash) != today:
        raise ValueError(
            f"{where} was computed with model hash {model_hash!r}, not today's {today!r} of model "
            f"{params.model!r}: solve it again"
        )


def _segments(a) -> tuple[int, int]:
    segments = json.loads(a["segments"]) if isinstance(a["segments"], str) else list(a["segments"])
    return int(segments[0]), int(segments[1])


def steady_of(ds: xr.Dataset, extrapolates_the_limit: bool = False) -> Steady:
    """The steady solution held by a solve Dataset, with the labels its re-integration gives; ValueError if it is
    not one or if a stored value (p, Q, nu_bar, h2, has_bed, a profile, the branch) differs from them, or if it is
    a bed at the offset's limit and the caller does not extrapolate the limit (`refuse_the_limit`)."""
    if not isinstance(ds, xr.Dataset):
        raise ValueError(f"ds must be an xarray.Dataset from ektdae.solve or ektdae.trace, not {type(ds).__name__}")
    a = ds.attrs
    if a.get("ektdae_kind") != "solve":
        raise ValueError(f"ds is not a steady solution (ektdae_kind = {a.get('ektdae_kind')!r})")
    for key in ("shooting_unknowns", "segments", "state_scales", "ida_rtol", "ida_atol", "root_tol", "R"):
        if key not in a:
            raise ValueError(f"ds lacks the attribute {key!r}: not a steady solution of ektdae.solve")
    X = np.atleast_1d(np.asarray(a["shooting_unknowns"], dtype=float))
    if not np.all(np.isfinite(X)):
        raise ValueError("ds: its shooting unknowns are not finite: not a steady solution")
    tangent = np.asarray(a["shooting_tangent"], dtype=float) if "shooting_tangent" in a else None
    has_bed = bool(int(a["has_bed"]))
    stored = Steady(
        params_of(ds), _finite("ds", "R", a["R"]), X, has_bed, _segments(a),
        Tolerances(rtol=float(a["ida_rtol"]), atol=float(a["ida_atol"]), root_tol=float(a["root_tol"])),
        np.asarray(a["state_scales"], dtype=float), _finite("ds", "p", ds["p"]), _finite("ds", "Q", ds["Q"]),
        _finite("ds", "nu_bar", ds["nu_bar"]), _finite("ds", "h2", ds["h2"]), tangent, str(a.get("branch", "")),
    )  # fmt: skip
    _model_hash(stored.params, a.get("model_hash"), "ds")
    failures, branch = [], stored.branch
    if "has_bed" in ds and bool(int(ds["has_bed"])) != has_bed:
        failures.append(f"has_bed = {int(ds['has_bed'])}, the attribute has_bed = {int(has_bed)}")
    steady, profile, found = rederived(stored)
    failures += found
    if steady is not None:
        names = [k for k in ("y", "nu", "s", "u", "q", "w", "T", "I", "gamma", "L", "singular_ratio") if k in ds]
        _compare_profiles({k: ds[k].values for k in names}, profile, failures)
        branch, found = _solve_branch(steady, stored.branch)
        failures += found
    _refuse("ds", failures)
    if not extrapolates_the_limit:
        refuse_the_limit(steady, "ds")
    return replace(steady, branch=branch)


def family_labels(labels: list[str], p: np.ndarray, Q: np.ndarray) -> list[str]:
    """What is wrong with a trace's branch labels given its points' re-integrated p and Q in family order
    (module docstring); nothing if they are right."""
    if all(lab == UNKNOWN for lab in labels):
        return []
    bad = sorted({lab for lab in labels if lab not in FAMILY_LABELS})
    if bad:
        return [f"branch labels {', '.join(map(repr, bad))} are not those of a trace ({', '.join(FAMILY_LABELS)})"]
    folds = [i for i, lab in enumerate(labels) if lab == "fold"]
    if len(folds) != 1:
        return [f"{len(folds)} points labelled 'fold': a trace has one (or labels every point {UNKNOWN!r})"]
    f = folds[0]
    out = []
    top = int(np.argmax(Q))
    if Q[top] > Q[f] * (1 + STORED_RTOL):
        out.append(f"point {top} has Q = {Q[top]:.8g}, more than the fold point {f} (Q = {Q[f]:.8g})")
    rising = np.nonzero((np.diff(p[: f + 1]) <= 0) | (np.diff(Q[: f + 1]) <= 0))[0]
    if len(rising):
        out.append(f"p and Q do not rise together from point {rising[0]} to {rising[0] + 1}, before the fold")
    want = ["low"] * f + ["fold"] + ["high"] * (len(labels) - f - 1)
    wrong = [i for i, (lab, w) in enumerate(zip(labels, want, strict=True)) if lab != w]
    out += [f"point {i}: branch = {labels[i]!r}, but it lies {'before' if i < f else 'after'} the fold" for i in wrong]
    return out


def _point(pt: xr.Dataset, i: int, prm: Params, R: float, segments, tol: Tolerances, problems: list[str]) -> Steady:
    """One point of a trace, re-derived; what fails is added to problems."""
    X = np.asarray(pt["shooting_unknowns"].values, dtype=float)
    X = X[np.isfinite(X)]
    tangent = np.asarray(pt["shooting_tangent"].values, dtype=float)[: len(X)]
    stored = Steady(
        prm, R, X, bool(int(pt["has_bed"])), segments, tol, np.asarray(pt["state_scales"].values, dtype=float),
        float(pt["p"]), float(pt["Q"]), float(pt["nu_bar"]), float(pt["h2"]), tangent, str(pt["branch"].values),
    )  # fmt: skip
    steady, profile, failures = rederived(stored)
    if steady is not None:
        on_r = {k: np.interp(common_r(), profile["y"] / R, profile[k]) for k in PROFILES}
        _compare_profiles({k: pt[f"{k}_profile"].values for k in PROFILES if f"{k}_profile" in pt}, on_r, failures)
    problems += [f"point {i}: {f}" for f in failures]
    return steady or stored


#: Failures named per point before the message says how many more there are.
NAMED_POINTS = 6


def steady_points(tr: xr.Dataset, progress: bool = False, extrapolates_the_limit: bool = False) -> list[Steady]:
    """The steady solutions of a trace Dataset, point by point (it keeps each point's shooting unknowns), each
    with what its re-integration gives; ValueError naming every point whose stored p, Q, nu_bar, h2, has_bed,
    profiles or branch label differ from it. progress: a bar on stderr when it is a terminal."""
    a = tr.attrs
    if "shooting_unknowns" not in tr:
        raise ValueError("the trace Dataset keeps no shooting unknowns (made by an older ektdae): re-run the trace")
    prm = params_of(tr)
    _model_hash(prm, a.get("model_hash"), "the trace")
    tol = Tolerances(rtol=float(a["ida_rtol"]), atol=float(a.get("ida_atol", a["ida_rtol"] / 1000)),
                     root_tol=float(a["root_tol"]))  # fmt: skip
    R = _finite("the trace", "R", a["R"])
    out, problems = [], []
    with bar(tr.sizes["point"], desc="stability: verifying the points", unit="point", enabled=progress) as pb:
        for i in range(tr.sizes["point"]):
            out.append(_point(tr.isel(point=i), i, prm, R, _segments(a), tol, problems))
            pb.update(1)
    labels = [s.branch for s in out]
    if not problems and "fold" not in labels:  # a part of a trace without its fold: no side re-derived from it
        out = [replace(s, branch=UNKNOWN) for s in out]
    elif not problems:
        problems = family_labels(labels, np.array([s.p for s in out]), np.array([s.Q for s in out]))
    if len(problems) > NAMED_POINTS:
        problems = [*problems[:NAMED_POINTS], f"and {len(problems) - NAMED_POINTS} more"]
    _refuse("the trace", problems)
    for i, steady in enumerate(out):
        if not extrapolates_the_limit:
            refuse_the_limit(steady, f"the trace's point {i}")
    return out
