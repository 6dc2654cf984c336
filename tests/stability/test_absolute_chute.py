"""Absolute instability of the two steady flows at R = 14, Q = 150 (issue 27, checks 2-4).

The whole search (`ektdae.absolute_instability`, tens of seconds per solution) runs in
benchmarks/bench_absolute.py; here each solution's pinch point is reached by Newton from the start the search
reaches it from (its `mode_origin`), and checked: converged in n, its d sigma/dk a derivative, the response of
its branch by quadrature (tests/stability/impulse.py). The API is checked on the low solution with a short scan.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from impulse import ray_growth_rate, sample  # tests/stability/impulse.py

import ektdae
from ektdae.stability import open_flow
from ektdae.stability import pencil as pencil_module
from ektdae.stability import spectrum as spectrum_module
from ektdae.stability.absolute import SCALE
from ektdae.stability.base import base_state
from ektdae.stability.open_flow import edges, refine_maximum
from ektdae.stability.pencil import Pencil
from ektdae.stability.saddle import Saddle, find_saddle, follow
from ektdae.stability.spectrum import one_blas_thread

N = 32  # the default degree
#: The start from which the search reaches each solution's pinch point (`mode_origin` of absolute_instability:
#: the third symmetric mode at k = 0 on the low branch, the symmetric growth maximum at k ~ 0.5 on the high one).
START = {"low": ("symmetric", 0.0, 2), "high": ("symmetric", 0.5124, 0)}
_CASES: dict = {}


def case(branch: str) -> dict:
    """The solution, its base state and pencils, and the pinch point by Newton from START (once per session)."""
    if branch not in _CASES:
        ds = ektdae.solve(14.0, Q=150.0, branch=branch)
        base = base_state(ds, N)
        with one_blas_thread():
            pencils = {p: Pencil.of_chute(base, p) for p in ("symmetric", "antisymmetric")}
            label, k, rank = START[branch]
            saddle = find_saddle(pencils[label], pencils[label].leading_pairs(k, rank + 1)[rank], SCALE, max_step=0.5)
        _CASES[branch] = {"ds": ds, "base": base, "pencils": pencils, "label": label, "saddle": saddle}
    return _CASES[branch]


@pytest.fixture(scope="module", params=["low", "high"])
def solution(request):
    return case(request.param)


# --- check 3: consistency with the spectrum --------------------------------------------------------------


def _fine_difference(c: dict, at: complex) -> float:
    """|sigma(k) at 1.5 n (the eigenvalue nearest sigma0) - sigma0| at k = at, relative to |sigma0|."""
    fine = base_state(c["ds"], math.ceil(1.5 * N), like=c["base"])
    s0 = c["saddle"].sigma
    with one_blas_thread():
        sig = Pencil.of_chute(fine, c["label"]).eigenvalues(at)
    return float(np.min(np.abs(sig - s0)) / abs(s0))


def test_the_eigenvalue_at_k0_is_converged(solution):
    assert _fine_difference(solution, solution["saddle"].k) < 1e-6


def test_mutant_fine_eigenvalue_away_from_k0_fails_the_convergence_check():
    c = case("low")
    assert _fine_difference(c, c["saddle"].k + 1e-3 * (1 + 1j)) > 1e-6


def _slope_errors(c: dict, h: float = 1e-5) -> list[float]:
    """|d sigma/dk (eigenvectors) - central difference of sigma| / |d sigma/dk|, for the least stable mode of
    each parity at k0 + 0.01 (near the pinch point, off the saddle where d sigma/dk = 0). h: the eigenvalues
    carry ~1e-11 absolute, so the difference over 2e-5 is good to ~1e-6 absolute, truncation ~1e-10."""
    out = []
    with one_blas_thread():
        for p in c["pencils"].values():
            k = c["saddle"].k + 0.01
            pair = p.leading_pairs(k, 1)[0]
            plus = p.eigenpair(k + h, pair.sigma + pair.slope * h, pair.x, pair.u)
            minus = p.eigenpair(k - h, pair.sigma - pair.slope * h, pair.x, pair.u)
            out.append(abs(pair.slope - (plus.sigma - minus.sigma) / (2 * h)) / abs(pair.slope))
    return out


def test_d_sigma_dk_from_eigenvectors_is_a_finite_difference(solution):
    assert max(_slope_errors(solution)) < 1e-6


def test_mutant_right_vector_for_the_left_fails_the_derivative_check(monkeypatch):
    right = pencil_module.Pencil._pair
    monkeypatch.setattr(pencil_module.Pencil, "_pair", lambda self, k, s, x, u: right(self, k, s, x, x))
    assert max(_slope_errors(case("high"))) > 1e-3


def _unrefined(M, spectrum, which):
    """`spectrum.refined` with LAPACK's eigenvalues kept (the vectors as before): the spectrum the pencil sees."""
    return np.asarray(spectrum, dtype=complex)[which], _REFINED(M, spectrum, which)[1]


_REFINED = spectrum_module.refined


def _spectra_differ(c: dict, pencils: dict) -> bool:
    """ektdae.stability refines its kept eigenvalues (`spectrum.refined`); before that they are the ones the
    pencil solves for, which is what is compared here bit for bit."""
    ks = [0.0, 0.01, 0.1]
    for label, p in pencils.items():
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(spectrum_module, "refined", _unrefined)
            st = ektdae.stability(c["ds"], k=ks, parity=label, modes=6, functions=0, check=False)
        for k in ks:
            ours = p.eigenvalues(k)[:6]
            theirs = st.growth_rate.sel(k=k).values + 1j * st.frequency.sel(k=k).values
            if not np.array_equal(ours, theirs):
                return True
    return False


def test_real_k_eigenvalues_are_those_of_ektdae_stability_bit_for_bit():
    """One solution (the same code path for both; the high one's three dense solves per parity take seconds)."""
    c = case("low")
    assert not _spectra_differ(c, c["pencils"])


def test_mutant_perturbed_operator_fails_the_bit_for_bit_check():
    c = case("low")
    p = c["pencils"]["symmetric"]
    wrong = Pencil(p.A0 * (1 + 1e-12), p.A1, p.A2, p.B, p.label)
    assert _spectra_differ(c, {"symmetric": wrong})


# --- check 2: the response by quadrature, independent of the saddle search -----------------------------------


def _line_growth(c: dict, saddle, t: tuple[float, float], half_width: float, step: float) -> float:
    """The growth rate of the branch's response at x/t = 0 from quadrature along the line Im k = Im k0 (the
    response of each parity is entire in k: its real-axis integral equals the one along this line)."""
    p = c["pencils"][c["label"]]
    with one_blas_thread():
        parts = [sample(p, saddle.pair, saddle.k + d, step) for d in (-half_width, half_width)]
    smp = tuple(np.concatenate([a[::-1], b[1:]]) for a, b in zip(*parts, strict=True))
    return ray_growth_rate(smp, 0.0, *t, saddle.k.real, 1.0)


#: Times and the half width of the stretch of the line around k0 (where the integrand is above e^-40 of its
#: peak at both times: |sigma''| ~ 100 on the low branch, ~1e3 on the high one).
LINE = {"low": ((50.0, 100.0), 0.15, 2e-3), "high": ((100.0, 200.0), 0.03, 1e-3)}


@pytest.mark.parametrize("branch", ["low", "high"])
def test_the_response_at_a_fixed_station_grows_at_re_sigma0(branch):
    """On the real axis this quadrature cancels to exp(-(max_k Re sigma - Re sigma0) t) of its integrand (e^-390
    on the low branch at t = 100, e^-2650 on the high one), far below double precision; along the line through
    k0 it does not (docs/stability.md, "Open flows")."""
    c = case(branch)
    t, half, step = LINE[branch]
    assert abs(_line_growth(c, c["saddle"], t, half, step) - c["saddle"].sigma.real) < 1e-2


def test_the_low_branch_packet_grows_at_its_maximum_and_not_at_its_trailing_edge():
    """The mass mode's packet on the real axis (its growth maximum 0.064 at k = 0.046: the quadrature's integrand
    is at most e^13 of the result at t = 200): growth sigma_max along the group velocity, ~0 along the trailing
    edge from the ray saddles (open_flow.edges)."""
    c = case("low")
    p = c["pencils"]["symmetric"]
    with one_blas_thread():
        peak = refine_maximum(p, p.leading_pairs(0.05, 1)[0], SCALE, (0.03, 0.07))
        e = edges(p, peak, SCALE, directions=(-1.0,))
        parts = [sample(p, peak, end, 2e-3) for end in (0.0, 0.35)]
    smp = tuple(np.concatenate([a[::-1], b[1:]]) for a, b in zip(*parts, strict=True))
    assert abs(ray_growth_rate(smp, e.group_velocity, 100.0, 200.0, peak.k.real, 0.05) - peak.sigma.real) < 1e-2
    assert abs(ray_growth_rate(smp, e.trailing, 100.0, 200.0, peak.k.real, 0.05)) < 1e-2


def test_mutant_unconverged_saddle_fails_the_quadrature_check():
    """A 'saddle' 0.05 from k0 along its line (a Newton stopped early): Re sigma there is 0.13 below the growth rate
    along the line, which the quadrature measures."""
    c = case("low")
    p = c["pencils"][c["label"]]
    s = c["saddle"]
    with one_blas_thread():
        off = follow(p, s.pair, s.k + 0.05)
    wrong = Saddle(off, s.curvature, 0)
    t, half, step = LINE["low"]
    assert abs(_line_growth(c, wrong, t, half, step) - wrong.sigma.real) > 1e-2


# --- the API and check 4: bad input ---------------------------------------------------------------------


K_SHORT = [0.0, 1e-3, 0.01, 0.03, 0.05, 0.1, 0.3]


@pytest.fixture(scope="module")
def small_absolute():
    """The API on a small solution (R = 5, one Chebyshev piece: the search there takes seconds, where at R = 14 it
    takes tens: benchmarks/bench_absolute.py), symmetric modes, a short scan, the packet's edges left out (their
    search along the rays is the longest step; checked above by quadrature)."""
    mp = pytest.MonkeyPatch()
    mp.setattr(open_flow, "edges", lambda pencil, peak, scale: open_flow.Edges(failure="left out"))
    try:
        yield ektdae.absolute_instability(ektdae.solve(5.0, p=2.0), parity="symmetric", k=K_SHORT)
    finally:
        mp.undo()


def test_the_dataset_says_what_was_found(small_absolute):
    a = small_absolute
    growth, s0 = float(a["max_growth_rate"]), complex(a["sigma0"].values)
    assert str(a["regime"].values) == open_flow.regime(growth, s0.real) and a["absolute_growth_rate"] == s0.real
    ends = a["pinch_k_end"].values
    assert ends[0].imag * ends[1].imag < 0 and a["pinch_sigma_end"].values.real > growth  # the pinching evidence
    assert complex(a["k0"].values) in a["saddle_k0"].values and 1 in a["saddle_pinches"].values
    assert int(a["converged"]) == 1 and str(a["mode_parity"].values) == "symmetric"
    assert np.isnan(a["edge_speed_leading"]) and int(a["edges_complete"]) == 0  # left out (fixture)
    assert a["sigma0"].attrs["units"] == "(g/d)^(1/2)" and a.attrs["ektdae_kind"] == "absolute-instability"
    assert a.attrs["R"] == 5.0 and a.attrs["param_model"] == "ekt" and a.attrs["n"] == N


def test_an_absolute_instability_dataset_round_trips_through_netcdf(small_absolute, tmp_path):
    from ektdae.results.dataset import write_netcdf

    write_netcdf(small_absolute, tmp_path / "a.nc")
    back = ektdae.open_dataset(tmp_path / "a.nc")
    for name in ("k0", "sigma0", "regime", "saddle_k0", "pinch_k_end", "saddle_origin"):
        assert np.array_equal(back[name].values, small_absolute[name].values), name


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [({"k": [0.0, float("nan"), 0.1]}, "k = "), ({"k": [0.0, 0.1]}, "k = "), ({"n": 3}, "n = "),
     ({"parity": "even"}, "parity")],  # fmt: skip
)
def test_bad_arguments_are_named(kwargs, named):
    with pytest.raises(ValueError, match=named):
        ektdae.absolute_instability(case("low")["ds"], **kwargs)


def test_not_a_steady_solution_is_refused():
    ds = case("low")["ds"]
    with pytest.raises(ValueError, match="ds"):
        ektdae.absolute_instability(xr.Dataset())
    with pytest.raises(ValueError, match="ds"):
        ektdae.absolute_instability({"p": 1.0})
    moved = ds.copy()
    moved.attrs = dict(ds.attrs, shooting_unknowns=np.asarray(ds.attrs["shooting_unknowns"]) * 1.01)
    with pytest.raises(ValueError, match="not a steady solution"):
        ektdae.absolute_instability(moved)
    with pytest.raises(ValueError, match="omega"):
        ektdae.spatial_growth(ds, omega=[1.0, float("nan")])
