"""ektdae.stability: resolution, the mass mode at k = 0, kinematic waves, bad input (issue 17, checks 1-3, 5)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import ektdae
from ektdae.stability import base_state, discretise, reduce
from ektdae.stability.base import base_at, steady_of
from ektdae.stability.spectrum import dense_modes

N = 32  # Chebyshev degree per piece in these tests (the default; at 24 the k = 0 mass mode sits at 1e-7)
N_RESOLVED = 32  # the default: the five least stable modes agree with 1.5 N to 1e-6 (at N = 24 to ~1e-5)


def _mass_mode(st: xr.Dataset, k: float) -> int:
    """The symmetric mode that carries mass (the family's tangent at k = 0): the largest mass_content."""
    row = st.sel(k=k)
    content = np.where(row["parity"].values == "symmetric", row["mass_content"].values, -1.0)
    return int(np.nanargmax(content))


@pytest.mark.parametrize(("case", "count"), [("low_no_bed", 5), ("high_bed", 3)])
def test_least_stable_converge_with_resolution(case, count, request):
    """With a bed, the 4th and 5th symmetric modes at k = 0.01 belong to a near-degenerate cluster of bed modes
    (sigma ~ -1.507 - 0.170i, split by 6e-5) that agree only to ~4e-5 between 32 and 48 (docs/stability.md)."""
    ds = request.getfixturevalue(case)
    coarse, fine = base_state(ds, N_RESOLVED), base_state(ds, int(1.5 * N_RESOLVED))
    for parity in ("symmetric", "antisymmetric"):
        a = dense_modes(coarse, 0.01, parity, vectors=0).sigma[:count]
        b = dense_modes(fine, 0.01, parity, vectors=0).sigma
        matched = np.array([b[np.argmin(np.abs(b - s))] for s in a])
        diff = np.abs(matched - a)
        assert np.all((diff <= 1e-6 * np.abs(a)) | (diff <= 1e-8)), (parity, a, diff)


def test_the_convergence_estimate_flags_an_unresolved_spectrum(low_no_bed):
    st = ektdae.stability(low_no_bed, k=[0.01], n=8, parity="symmetric", modes=5, functions=1)
    assert int(st["converged"].sel(k=0.01)) == 0 and st.attrs["converged"] == 0


def _tangent_profiles(ds, nodes):
    """d(nu, u, T)/dln p of the steady family at y = nodes, by central differences of re-integrations
    along the stored shooting tangent dX/dlnp."""
    steady = steady_of(ds)
    h = 1e-5
    out = []
    for sign in (1.0, -1.0):
        Y = base_at(steady, steady.X + sign * h * steady.tangent, "collisional", nodes)
        nu = steady.params.nu_c - np.exp(Y[:, 0])
        out.append(np.stack([nu, Y[:, 2], np.exp(2 * Y[:, 4])]))
    return (out[0] - out[1]) / (2 * h)


def test_the_base_state_at_a_segment_end_alone_is_that_end(low_no_bed):
    """A segment asked for its end point only (IDA given two output times returns its internal steps)."""
    steady = steady_of(low_no_bed)
    R = steady.R
    join = R * 3 / 4  # the start of the last collisional segment (4 of them, no bed)
    dense = base_at(steady, steady.X, "collisional", np.linspace(0.0, R, 57))  # joins among the points
    alone = [base_at(steady, steady.X, "collisional", np.array(y)) for y in ([R], [join], [R / 2, R])]
    assert np.allclose(alone[0][0], dense[-1], rtol=1e-9) and np.isclose(alone[0][0][5], float(low_no_bed["Q"]))
    assert np.allclose(alone[1][0], dense[42], rtol=1e-9)
    assert np.allclose(alone[2], dense[[28, -1]], rtol=1e-9)


def test_mass_mode_at_k0_is_the_family_tangent(low_no_bed):
    base = base_state(low_no_bed, N)
    modes = dense_modes(base, 0.0, "symmetric", vectors=1)
    assert abs(modes.sigma[0]) < 1e-8
    assert abs(modes.sigma[1]) > 1e-3  # a simple eigenvalue
    disc = modes.disc
    x = modes.vectors[:, 0]
    eig, tan = [], []
    for rb, lay in zip(base.regions, disc.layouts, strict=True):
        nodes = rb.grid.y[list(lay.nu_nodes)]
        t = _tangent_profiles(low_no_bed, nodes)
        idx = list(lay.nu_nodes)
        eig.append(np.stack([x[lay.field("nu")], x[lay.field("u")][idx], x[lay.field("T")][idx]]))
        tan.append(t)
        assert np.max(np.abs(x[lay.field("v")])) < 1e-8 * np.max(np.abs(x))  # no transverse motion
    eig, tan = np.concatenate(eig, axis=1), np.concatenate(tan, axis=1)
    scale = np.max(np.abs(tan), axis=1, keepdims=True)  # each field on its own scale
    e, t = (eig / scale).ravel(), (tan / scale).ravel()
    c = np.vdot(e, t) / np.vdot(e, e)  # the eigenvector's amplitude and phase that fit the tangent
    assert np.max(np.abs(c * e - t)) / np.max(np.abs(t)) < 1e-5


@pytest.mark.parametrize("case", ["low_no_bed", "high_bed"])
def test_mass_mode_is_neutral_at_k0_and_carries_mass(case, request):
    st = ektdae.stability(request.getfixturevalue(case), k=[0.0], n=N, modes=6, functions=1, check=False)
    i = _mass_mode(st, 0.0)
    assert abs(complex(st.growth_rate.sel(k=0.0)[i], st.frequency.sel(k=0.0)[i])) < 1e-8
    others = np.delete(st["mass_content"].sel(k=0.0).values, i)
    assert float(st["mass_content"].sel(k=0.0)[i]) > 1e-2 and np.all(others[np.isfinite(others)] < 1e-6)


@pytest.mark.parametrize(("case", "k"), [("low_no_bed", 1e-5), ("high_bed", 1e-6)])
def test_long_waves_travel_at_the_kinematic_wave_speed(case, k, request, dQ_dM):
    """c = dQ/dM (M = R nu_bar) as k -> 0, to 1e-4, and c - dQ/dM = O(k^2) as the long-wave expansion
    sigma = -i k c0 + k^2 D + i k^3 E says: 100 times larger at 10 k (an error of first order would give 10).
    The k^2 term is why k = 1e-3 is too large for 1e-4 (docs/stability.md, check 3)."""
    ds = request.getfixturevalue(case)
    c = dQ_dM(ds)
    st = ektdae.stability(ds, k=[k, 10 * k], n=N, parity="symmetric", modes=4, functions=0, check=False)
    speeds = []
    for kk in (k, 10 * k):
        i = int(np.argmin(np.abs(st.frequency.sel(k=kk).values + kk * c)))
        assert i == _mass_mode(st, kk)
        speeds.append(float(st.phase_speed.sel(k=kk)[i]))
    assert abs(speeds[0] / c - 1.0) < 1e-4
    assert (speeds[1] - c) / (speeds[0] - c) == pytest.approx(100.0, rel=0.05)
    assert (c > 0) == (float(ds["dlnQ_dlnp"]) > 0)  # downstream before the fold, upstream after it


def test_dataset_layout_units_and_attrs(low_no_bed):
    st = ektdae.stability(low_no_bed, k=[0.0, 0.1], n=16, modes=5, functions=2)
    assert st.growth_rate.dims == ("k", "mode") and st.sizes["mode"] == 5
    assert np.all(np.diff(st.growth_rate.values, axis=1) <= 0)  # least stable first
    assert np.isnan(st.phase_speed.sel(k=0.0)).all()
    assert np.allclose(st.phase_speed.sel(k=0.1), -st.frequency.sel(k=0.1) / 0.1)
    assert set(np.unique(st.parity.values)) <= {"symmetric", "antisymmetric"}
    assert st.u_mode_re.dims == ("k", "lead", "y") and st.sizes["lead"] == 2
    for name, var in st.variables.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
    assert st.attrs["ektdae_kind"] == "stability" and st.attrs["n"] == 16 and st.attrs["n_fine"] == 24
    assert st.attrs["p"] == float(low_no_bed["p"]) and "param_mu" in st.attrs


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"k": -0.1}, "k = "),
        ({"k": [0.0, float("nan")]}, "k = "),
        ({"k": "one"}, "k = "),
        ({"parity": "even"}, "parity"),
        ({"n": 3}, "n = "),
        ({"modes": 0}, "modes"),
        ({"method": "qr"}, "method"),
        ({"k": None}, "k = None: k must be a wavenumber >= 0 per particle diameter, or a sequence of them"),
        ({"k": [0.01, 0.1, 0.01]}, "repeats 0.01: give each wavenumber once"),
        ({"check": "no"}, "check = 'no' must be True or False"),
        ({"check": 1}, "check = 1 must be True or False"),
        ({"method": "shift-invert"}, "method"),  # the dense solve is the one method
    ],
)
def test_bad_arguments_are_named(low_no_bed, kwargs, named):
    with pytest.raises(ValueError, match=named):
        ektdae.stability(low_no_bed, **kwargs)


def test_not_a_steady_solution_is_refused(low_no_bed):
    with pytest.raises(ValueError, match="ds"):
        ektdae.stability(xr.Dataset(), k=0.1)
    with pytest.raises(ValueError, match="ds"):
        ektdae.stability({"p": 1.0}, k=0.1)
    broken = low_no_bed.copy()
    broken.attrs = {k: v for k, v in low_no_bed.attrs.items() if k != "shooting_unknowns"}
    with pytest.raises(ValueError, match="shooting_unknowns"):
        ektdae.stability(broken, k=0.1)
    nan = low_no_bed.copy()
    nan.attrs = dict(low_no_bed.attrs, shooting_unknowns=np.full(3, np.nan))
    with pytest.raises(ValueError, match="not finite"):
        ektdae.stability(nan, k=0.1)


def test_unknowns_that_do_not_solve_todays_model_are_refused(low_no_bed):
    """A spectrum is only about a steady solution of today's model: unknowns moved off the solution (a file
    edited by hand, or of another version) and a result of another model hash are refused, naming why."""
    moved = low_no_bed.copy()
    X = np.array(low_no_bed.attrs["shooting_unknowns"], dtype=float)
    X[0] *= 1.01
    moved.attrs = dict(low_no_bed.attrs, shooting_unknowns=X)
    with pytest.raises(ValueError, match="ds is not a steady solution as stored: shooting residual"):
        ektdae.stability(moved, k=0.1)
    other = low_no_bed.copy()
    other.attrs = dict(low_no_bed.attrs, model_hash="0000000000000000")
    with pytest.raises(ValueError, match="model hash '0000000000000000', not today's"):
        ektdae.stability(other, k=0.1)
    wrong_q = low_no_bed.copy()
    wrong_q["Q"] = low_no_bed["Q"] * (1 + 1e-6)
    with pytest.raises(ValueError, match=r"as stored: re-integrated I\(R\) = "):
        ektdae.stability(wrong_q, k=0.1)


def test_operator_has_no_algebraic_row_left(low_no_bed):
    """After the elimination B is the identity: every eigenvalue of the reduced problem is finite."""
    disc = discretise(base_state(low_no_bed, 12), 0.1, "symmetric")
    assert np.all(disc.B[disc.algebraic] == 0)
    red = reduce(disc)
    assert red.M.shape[0] == disc.A.shape[0] - len(disc.algebraic)
    assert np.all(np.isfinite(np.linalg.eigvals(red.M)))


def test_a_family_gains_the_point_dimension():
    tr = ektdae.trace(8.0, max_points=3)
    st = ektdae.stability(tr, k=[0.0, 0.1], n=16, modes=3, functions=1, check=False)
    assert st.growth_rate.dims == ("point", "k", "mode") and st.sizes["point"] == tr.sizes["point"]
    assert st.attrs["method"] == "dense" and np.allclose(st["p"], tr["p"])
    assert "every eigenvalue" in st.attrs["modes_found"]
    assert np.all(np.abs(st.growth_rate.sel(k=0.0).max("mode")) < 1e-8)  # every point's mass mode


def test_wavenumbers_are_sorted_and_few_modes_keep_their_check(solve_at):
    """k in any order gives the spectrum on k sorted (st.sel(k=...) is that k's row); modes below the 5 checked
    modes check those there are (it was xarray's "conflicting sizes for dimension 'check'")."""
    ds = solve_at(5.0, 2.0)
    st = ektdae.stability(ds, k=[0.1, 0.0], n=16, modes=4, functions=1)  # (two k: the same assembly as one)
    assert list(st["k"].values) == [0.0, 0.1] and st.sizes["check"] == 4
    alone = ektdae.stability(ds, k=[0.1], n=16, modes=4, functions=1)
    assert np.array_equal(st.growth_rate.sel(k=0.1).values, alone.growth_rate.sel(k=0.1).values)
    assert np.array_equal(st.resolved.sel(k=0.1).values, alone.resolved.sel(k=0.1).values)


def test_unresolved_values_are_labelled_unresolved(short_waves):
    st = short_waves
    assert list(st["verdict"].values) == ["unstable", "unresolved", "unresolved"]
    assert list(st["converged"].values) == [1, 0, 0] and st["resolved"].dims == ("k", "check")
    assert np.all(st["resolved"].sel(k=0.01) == 1) and st["resolved"].sel(k=1.0)[0] == 0  # the leading mode's
    assert float(st["resolution_difference"].sel(k=1.0)[0]) > 1e-2  # 0.14: not a verdict's worth
    assert np.all(st["growth_rate"].sel(k=[1.0, 1e3])[:, 0] < -1.0)  # which alone would read "stable"


def test_the_verdict_rests_on_resolved_modes():
    from ektdae.stability.verdict import verdict_at_k

    g, sig = np.array([0.5, -1.0]), np.array([0.5 + 1j, -1.0])
    assert verdict_at_k(g, np.array([1e-12, 1e-12]), sig) == "unstable"
    assert verdict_at_k(g, np.array([1e-12, 0.3]), sig) == "unstable"  # a resolved mode grows
    assert verdict_at_k(-g, np.array([1e-12, 0.3]), -sig) == "unresolved"  # the second mode may be the first
    assert verdict_at_k(np.array([-4.0]), np.array([36.0]), np.array([-4.0])) == "unresolved"  # not "neutral"
    assert verdict_at_k(np.array([-4.0]), None) == "stable"  # no estimate asked for: the least stable mode alone
    assert verdict_at_k(np.array([1e-10]), np.array([1e-10]), np.array([1e-10])) == "neutral"


def test_a_finer_resolution_is_never_less_accurate(high_bed):
    """|sigma(n) - sigma(1.5 n)| at k = 0.01 on the high branch, antisymmetric (the modes where LAPACK's QR error,
    ~ eps |M| with |M| ~ n^4, made the difference grow with n: 2.6e-8 at n = 32, 5.8e-8 at 48 unrefined) does not
    grow with n beyond the estimate's absolute tolerance (docs/stability.md, "Resolution": measured to n = 200)."""
    from ektdae.stability.verdict import RESOLVED_ATOL

    diffs = []
    for n in (24, 32, 48):
        st = ektdae.stability(high_bed, k=[0.01], n=n, parity="antisymmetric", modes=3, functions=0)
        diffs.append(float(st["resolution_difference"].max()))
    for i in range(1, len(diffs)):
        assert diffs[i] <= max(min(diffs[:i]), RESOLVED_ATOL), diffs

