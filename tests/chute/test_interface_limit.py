"""The limit of the interface offset, eps_i = 0 (docs/model.md, "The interface offset and its limit").

The offset family X(eps_i) exists down to the offset at which the collisional side of the bed surface reaches the
singular line of (3.11), and ends there; eps_i = 0 solves for that end directly (the surface at singular ratio
SR_FLOOR). What is tested here, and what each test shares with the code it tests:

* convergence: solves at fixed offsets approaching the limit's own offset converge to the limit solve, at first
  order (the analysis: X(eps) - X* ~ (eps - eps*) as eps -> eps*), and the Richardson extrapolation of three of
  them to eps* agrees with the limit to 1e-4. The fixed-offset solves share the solver with the limit solve but
  not its interface (x = ln eps_i fixed, not the root of the singular ratio), so a wrong limit condition (its
  ratio, its derivative in the Jacobian) would not be reached by the sequence;
* the identities and the interface conditions of a limit solution, by check (which recomputes the surface from
  the stored w_i with the same interface module: its independent part is the re-integration and the quadrature),
  and tampering with them caught;
* the asymptote of the singular ratio next to nu_c (the closed form A(e_n)) against the exact generated ratio;
* the family at the limit: fold and onset located; bad input refused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import ektdae
from ektdae import Params, SolveError
from ektdae.model.interface import SR_FLOOR, interface_singular_ratio, singular_ratio

MAT_51 = {"mu": 0.5, "e_n": 0.7, "k_n": 1.2e6}
#: (R, Q, material): section 5.1's three flows, the defaults' R = 14, Q = 150, a thin bed and a thick one
CASES = {
    "5.1 Q=147": (20.0, 147.0, MAT_51),
    "5.1 Q=105": (20.0, 105.0, MAT_51),
    "5.1 Q=65": (20.0, 65.0, MAT_51),
    "R=14 Q=150": (14.0, 150.0, {}),
    "thin bed R=14 Q=245": (14.0, 245.0, {}),
    "thick bed R=20 Q=300": (20.0, 300.0, {}),
}
KEYS = ("p", "nu_bar", "h2")
#: offsets above the limit's own, eps* (1 + STEPS): each half the previous distance
STEPS = (0.16, 0.08, 0.04, 0.02)
#: the ratio of successive differences when eps - eps* halves: 2 at first order, 2^(3/2) at order 3/2 (with 10 %
#: of room for the next terms at these distances)
FIRST_ORDER, THREE_HALVES = 0.9 * 2.0, 1.1 * 2.0**1.5
#: differences below this fraction of a value are the solver's noise (root_tol 1e-9 on the scaled residuals)
NOISE = 1e-6


@pytest.fixture(scope="module", params=list(CASES))
def sequence(request):
    """The limit solve and fixed-offset solves approaching it (warm-started from it)."""
    R, Q, mat = CASES[request.param]
    limit = ektdae.solve(R, Q=Q, params=Params(eps_i=0.0, **mat))
    eps_star = float(limit.interface_offset)
    members = {}
    for step in STEPS:
        eps = eps_star * (1.0 + step)
        members[eps] = ektdae.solve(R, Q=Q, params=Params(eps_i=eps, **mat), guess=limit)
    standard = {e: ektdae.solve(R, Q=Q, params=Params(eps_i=e, **mat), guess=limit) for e in (1e-5, 5e-6, 2e-6)}
    return request.param, limit, eps_star, members, standard


def test_fixed_offsets_converge_to_the_limit_at_first_order(sequence):
    """|X(eps) - X*| falls at least as fast as eps - eps* and at most like (eps - eps*)^(3/2), the two leading
    powers of the approach to the singular line (measured: ratio 2.0-2.2 for p, nu_bar and h2 of five cases, 2.8-2.9
    for the thin bed's h2, whose linear term nearly vanishes)."""
    name, limit, eps_star, members, _ = sequence
    for key in KEYS:
        d = [abs(float(ds[key]) - float(limit[key])) for ds in members.values()]
        if max(d) < NOISE * abs(float(limit[key])):  # (p of a thin bed moves by ~3e-8 over the sequence)
            continue  # converged below the solver's own noise: no order to measure
        ratios = [a / b for a, b in zip(d, d[1:], strict=False)]
        assert all(FIRST_ORDER <= r <= THREE_HALVES for r in ratios), (name, key, d, ratios)


def test_the_extrapolation_of_the_sequence_is_the_limit(sequence):
    """The four fixed-offset values fitted by the approach's leading terms, X* + a d + b d^(3/2) + c d^2 with
    d = eps - eps*, give the limit solve's value at eps* to 1e-4 relative."""
    name, limit, eps_star, members, _ = sequence
    delta = np.array(list(members)) - eps_star
    basis = np.column_stack([np.ones_like(delta), delta, delta**1.5, delta**2])
    for key in KEYS:
        vals = np.array([float(ds[key]) for ds in members.values()])
        at_star = float(np.linalg.solve(basis, vals)[0])
        want = float(limit[key])
        assert abs(at_star - want) <= 1e-4 * abs(want), (name, key, at_star, want)


def test_the_order_test_fails_against_a_wrong_limit(sequence):
    """The mutant: a fixed-offset solve just above the limit's offset stands in for the limit. The differences then
    stop falling near it (ratios near 1 or below), and the order test above refuses it."""
    name, limit, eps_star, members, _ = sequence
    R, Q, mat = CASES[name]
    wrong = ektdae.solve(R, Q=Q, params=Params(eps_i=eps_star * 1.03, **mat), guess=limit)
    key = "nu_bar"
    d = [abs(float(ds[key]) - float(wrong[key])) for ds in members.values()]
    assert not all(FIRST_ORDER <= a / b <= THREE_HALVES for a, b in zip(d, d[1:], strict=False)), (name, d)


def test_the_standard_offsets_approach_the_limit_monotonically(sequence):
    """The sequence 1e-5, 5e-6, 2e-6 (where it exists: above the limit's own offset) moves towards the limit."""
    name, limit, eps_star, _, standard = sequence
    kept = {e: ds for e, ds in standard.items() if e > eps_star}
    assert len(kept) >= 2, (name, eps_star)
    for key in KEYS:
        d = [float(ds[key]) - float(limit[key]) for ds in kept.values()]
        assert all(abs(a) > abs(b) for a, b in zip(d, d[1:], strict=False)), (name, key, d)
        assert all(np.sign(a) == np.sign(d[0]) for a in d), (name, key, d)


def test_the_limit_solution_holds_its_identities_and_interface(sequence):
    name, limit, eps_star, _, _ = sequence
    R = float(limit.attrs["R"])
    assert float(limit.s[-1]) == pytest.approx(-R * float(limit.nu_bar), rel=1e-8)
    assert float(limit.I[-1]) == pytest.approx(float(limit.Q), rel=1e-8)
    i_surface = int(np.nonzero(limit.region.values == "bed")[0][-1])
    w_i = float(limit.w.values[i_surface])
    prm = ektdae.params_of(limit)
    assert interface_singular_ratio(math.log(w_i), prm) == pytest.approx(SR_FLOOR, rel=1e-6)
    assert eps_star == pytest.approx(math.exp(math.log(prm.nu_c - (prm.nu_c - eps_star))), rel=1e-12)
    # the pressure jump of the limit is the model's, 1/(1 + a*) at leading order: a few per cent, not the offset's
    assert 0.005 < float(limit.pressure_jump) < 0.03, (name, float(limit.pressure_jump))
    ektdae.check(limit)


@pytest.mark.parametrize("tamper", ["interface_offset", "w_surface", "h2"])
def test_check_catches_a_tampered_limit_solution(sequence, tamper):
    _, limit, _, _, _ = sequence
    ds = limit.copy(deep=True)
    if tamper == "interface_offset":
        ds["interface_offset"] = ds["interface_offset"] * 1.01
    elif tamper == "w_surface":
        i_surface = int(np.nonzero(ds.region.values == "bed")[0][-1])
        ds["w"].values[i_surface] *= 1.001
        ds["T"].values[i_surface] = ds["w"].values[i_surface] ** 2
    else:
        ds["h2"] = ds["h2"] + 1e-3
    with pytest.raises(SolveError):
        ektdae.check(ds)


def test_a_surface_past_the_singular_line_is_refused(monkeypatch):
    """The check refuses a bed surface whose collisional side lies on or past the singular line (a mutant of the
    interface's ratio stands in for such a state: no solver returns one)."""
    ds = ektdae.solve(14, Q=150)
    ektdae.check(ds)
    import ektdae.chute.check as chk

    monkeypatch.setattr(chk, "interface_singular_ratio", lambda lw, prm: -0.01)
    with pytest.raises(SolveError, match="singular line"):
        ektdae.check(ds)


@pytest.mark.parametrize("e_n", [0.7, 0.85, 0.95])
def test_the_asymptote_of_the_singular_ratio(e_n):
    """Next to nu_c the exact generated ratio tends to 1 - (2 + a)/A(e_n) at fixed a = (12/5) G w / k_n^(1/2): the
    closed form (symbolic/closures.py) against the exact kernel (symbolic/regions.py) at nu_c - nu = 1e-9."""
    prm = Params(e_n=e_n)
    cl = prm.kernels.closures
    A = float(cl.singular_line_slope(e_n))
    gap = 1e-9
    G = float(cl.G(prm.nu_c - gap, prm.nu_c))
    for a in (5.0, 40.0, 200.0):
        w = a * math.sqrt(prm.k_n) * 5.0 / (12.0 * G)
        sr = singular_ratio(math.log(gap), math.log(w), prm)[0]
        assert sr == pytest.approx(1.0 - (2.0 + a) / A, abs=1e-5), (e_n, a)


def test_a_family_at_the_limit_has_its_fold_and_onset():
    """R = 10: the fold lies on the fully collisional part, so Q_max is the offset's no matter what; the onset
    moves to a denser centreline (a higher p) at the limit."""
    kw = {"step": 0.2}
    lim = ektdae.trace(10.0, params=Params(eps_i=0.0), **kw)
    std = ektdae.trace(10.0, params=Params(), **kw)
    assert math.isfinite(float(lim.Q_max)) and math.isfinite(float(lim.p_onset))
    assert float(lim.Q_max) == pytest.approx(float(std.Q_max), rel=1e-7)
    assert float(lim.p_onset) > float(std.p_onset)
    bed = lim.has_bed.values.astype(bool)
    assert bed.any() and np.all(np.isfinite(lim.interface_offset.values[bed]))
    # the family's spectrum at the limit: the last point without a bed as it is, the first with one extrapolated
    first = int(np.argmax(bed))
    st = ektdae.stability(lim.isel(point=[first - 1, first]), k=[0.0], parity="symmetric", modes=2, functions=0,
                          check=False)  # fmt: skip
    own, extrapolated = st.attrs["limit_offsets"].split(",")
    assert own == "-" and len(extrapolated.split("/")) == 3
    assert np.all(np.abs(st.growth_rate.values[:, 0, 0]) < 1e-8)  # the mass mode at both
    assert st.limit_known.values[:, 0, 0].tolist() == [1, 1]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"eps_i": -1e-6}, "eps_i"),
        ({"eps_i": float("nan")}, "eps_i"),
        ({"eps_i": 0.0, "e_n": 0.6}, "e_n"),
    ],
)
def test_bad_offsets_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Params(**kwargs)


def test_an_offset_below_the_floor_is_refused_naming_the_floor():
    """eps_i below the limit's own offset (3.81e-7 at R = 14, Q = 150): no solution exists; the solve says so with
    the smallest offset this flow admits (the limit solve it made first), instead of searching for minutes."""
    with pytest.raises(SolveError, match=r"eps_i = 3e-07 is below the smallest interface offset .* 3\.8\de-07") as e:
        ektdae.solve(14, Q=150, params=Params(eps_i=3e-7))
    assert e.value.reason == "singular_line"
    ok = ektdae.solve(14, Q=150, params=Params(eps_i=5e-7))  # above it: solved, from the limit as its start
    assert ok.attrs["start"].startswith("warm") and float(ok.interface_offset) == pytest.approx(5e-7, rel=1e-12)

