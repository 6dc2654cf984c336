"""Check 6: the generated operator is the linearisation of the model, by an independent derivation.

The Chebyshev operator's rows (balances with their sigma terms, and every algebraic row: centreline, wall,
kinks, bed surface) equal the first-order part of a nonlinear residual typed from the paper in numpy
(nonlinear_residual.py, nonlinear_conditions.py, paper_closures.py: no symbolic/, no generated stab_*
kernel), row by row on the same perturbations, to 1e-6 of each part of the row (operator_check.py). What is
shared: the steady state at the nodes, the pieces and which branch of a switching closure each takes.
docs/stability.md ("The checks") lists what each check shares and the mutant it is shown to fail on.
"""

from __future__ import annotations

import mutants
import nonlinear_residual as nr
import numpy as np
import operator_check as oc
import pytest
from paper_closures import Closures

import ektdae
from ektdae import _generated
from ektdae.stability import base_state, discretise

K = (0.0, 0.01, 0.1, 1.0)
PARITIES = ("symmetric", "antisymmetric")
#: The kinds of row each flow at R = 14, Q = 150 holds (the high branch: a bed, both g0 branches, L = ell).
KINDS = {
    "low": {"centreline", "wall", "kink join", "collisional, g0 above its switch, L = 1",
            "collisional, g0 below its switch, L = 1"},
    "high": {"centreline", "wall", "kink join", "bed surface", "bed", "collisional, g0 above its switch, L = 1",
             "collisional, g0 above its switch, L = ell", "collisional, g0 below its switch, L = 1"},
}  # fmt: skip


@pytest.fixture(scope="module")
def bases(paper_flows):
    return {branch: base_state(ds, 32) for branch, ds in paper_flows.items()}


def _assert_passes(c: oc.Comparison) -> None:
    bad = {kind: (f"{v:.2e}", c.where[kind]) for kind, v in c.worst.items() if v > oc.TOLERANCE}
    assert not bad, bad


@pytest.mark.parametrize("branch", ["low", "high"])
@pytest.mark.parametrize("parity", PARITIES)
def test_operator_rows_are_the_linearised_model(bases, branch, parity):
    """Every row of both branches at R = 14, Q = 150, at k = 0, 0.01, 0.1, 1 (measured: at most 2e-8)."""
    seen = set()
    for k in K:
        c = oc.compare(bases[branch], k, parity)
        _assert_passes(c)
        seen |= set(c.worst)
    assert seen == KINDS[branch]


def test_wall_rows_with_the_correlation_length_at_the_wall(solve_at):
    """R = 20, p = 40: L_b = ell > 1 at the wall (1.77), so the wall rows carry dL_b/d(state) (2.9)."""
    base = base_state(solve_at(20.0, 40.0), 32)
    sides = [nr.side_of(Closures.of(base.params), rb.region, rb.Y) for rb in base.regions]
    assert oc.wall_is_long(Closures.of(base.params), sides[-1], base.regions[-1].Y)
    for k in (0.0, 1.0):
        _assert_passes(oc.compare(base, k, "symmetric"))


@pytest.mark.parametrize("model", list(_generated.MODELS))
def test_every_closure_variant(model, solve_at):
    """R = 8, p = 6 in every model: both g0 branches, its wall, and Torquato's kink, where nu' jumps and the
    kink moves with the volume fraction."""
    base = base_state(solve_at(8.0, 6.0, model), 32)
    for k in (0.0, 1.0):
        _assert_passes(oc.compare(base, k, "symmetric"))


def test_the_base_derivatives_are_the_steady_models(bases, solve_at):
    """The generated base derivatives (N', N'', U', U'', T', T'') equal those the independent steady relations
    give from the state (nonlinear_residual.base_jets), to 1e-10 of each field's size on the piece. A node
    whose nu lies beyond its piece's switch of g0 is evaluated where the core evaluates it, at the switch
    (`on_its_side`): at Torquato's kink, where nu' jumps, the core places the kink within 4e-10 of the chute,
    and the node's own nu would bring up to 1.4e-9 of the jumps into the comparison."""
    cases = [*bases.values(), base_state(solve_at(8.0, 6.0, "torquato"), 32)]
    for base in cases:
        closures = Closures.of(base.params)
        for rb in base.regions:
            side = nr.side_of(closures, rb.region, rb.Y)
            jets = nr.base_jets(side, nr.on_its_side(side, rb.Y))
            for name in ("N_y", "N_yy", "U_y", "U_yy", "T0_y", "T0_yy"):
                err = np.abs(jets[name] - rb.args[name]) / np.max(np.abs(rb.args[name]))
                assert np.max(err) < 1e-10, (rb.region, name)


def test_the_transcribed_closures_are_the_generated_ones():
    """The one place the two sides meet by design: paper_closures against ektdae/_generated/closures*.py at
    points on both sides of each switch, to 1e-13 (every model's g0 and L; the bed is the same in all)."""
    nu = np.array([0.05, 0.3, 0.39, 0.41, 0.45, 0.5, 0.6, 0.615])
    T = np.array([3.0, 1.0, 0.5, 0.3, 0.2, 0.1, 1e-3, 1e-5])
    for model in ("ekt", "kt", "torquato"):
        prm = ektdae.Params(model=model)
        mine, gen = Closures.of(prm), prm.kernels.closures
        e_n, eps, k_n, nu_c = prm.kernel_args
        w, dense = np.sqrt(T), nu >= mine.switch
        for du in (0.01, 3.0):  # L = 1 and L = ell
            ell = np.array([mine.ell(n, t, du, d) for n, t, d in zip(nu, T, dense, strict=True)])
            got = {
                "p": [mine.pressure(n, t, d) for n, t, d in zip(nu, T, dense, strict=True)],
                "s": [mine.viscosity(n, t, d) * du for n, t, d in zip(nu, T, dense, strict=True)],
                "gamma": [mine.dissipation(n, t, du, d, e > 1) for n, t, d, e in zip(nu, T, dense, ell, strict=True)],
            }
            want = {"p": gen.pressure_collisional(nu, w, e_n, nu_c, k_n),
                    "s": gen.shear_stress_collisional(nu, w, du, e_n, nu_c, k_n),
                    "gamma": gen.dissipation_collisional(nu, w, du, e_n, eps, nu_c, k_n)}  # fmt: skip
            for name, v in got.items():
                assert np.allclose(v, want[name], rtol=1e-13, atol=0), (model, name)
        chi = gen.contact_factor(nu, w, nu_c, k_n)
        kappa = [mine.conductivity(n, t, d) for n, t, d in zip(nu, T, dense, strict=True)]
        lam = [mine.nu_gradient_coefficient(n, t, d) for n, t, d in zip(nu, T, dense, strict=True)]
        assert np.allclose(kappa, gen.f4(nu, e_n, nu_c) * w / chi, rtol=1e-13, atol=0), model
        assert np.allclose(lam, gen.f5(nu, e_n, nu_c) * w**3 / chi, rtol=1e-13, atol=0), model
    nb, Tb = np.array([0.616, 0.62]), np.array([1e-6, 1e-8])  # the bed: one closure for every model
    assert np.allclose(mine.bed_pressure(nb, Tb), gen.pressure_bed(nb, np.sqrt(Tb), e_n, nu_c, k_n), rtol=1e-13)
    assert np.allclose(mine.bed_dissipation(nb, Tb), gen.dissipation_bed(nb, np.sqrt(Tb), e_n, eps, nu_c, k_n),
                       rtol=1e-13)  # fmt: skip
    assert np.allclose(mine.bed_conductivity(nb, Tb), gen.conductivity_bed(nb, e_n, k_n), rtol=1e-13)


def test_the_transcribed_walls_are_the_generated_ones():
    """(4.1)-(4.4) and Johnson & Jackson's wall against the generated wall residuals, L_b = 1 and L_b = ell."""
    for model in ("ekt", "kt", "johnson-jackson"):
        prm = ektdae.Params(model=model)
        mine = Closures.of(prm)
        for nu, T, s in ((0.3, 2.0, -4.0), (0.55, 0.05, -30.0)):
            x, lw, u, q = np.log(prm.nu_c - nu), 0.5 * np.log(T), 3.0, 0.7
            dense = nu >= mine.switch
            long = mine.ell(nu, T, abs(s) / mine.viscosity(nu, T, dense), dense) > 1.0
            got = mine.wall_residuals(nu, T, u, s, q, dense, long)
            want = prm.kernels.wall.residuals(x, s, u, q / T, lw, *prm.wall_args)
            assert np.allclose(np.ravel(got), np.ravel(want), rtol=1e-12, atol=0), (model, nu, long)


# --- the check fails on mutants of the operator ---------------------------------------------------------------


def test_the_check_fails_when_the_energy_balance_has_a_wrong_time_coefficient(paper_flows):
    """(3/2) nu dT/dt made (1/2) nu dT/dt: the defect the earlier suite did not see (all its tests passed)."""
    with mutants.energy_time_coefficient():
        base = base_state(paper_flows["high"], 32)
        c = oc.compare(base, 0.0, "symmetric")
    assert not c.passed
    assert {kind for kind, v in c.worst.items() if v > oc.TOLERANCE} == {
        "bed", "collisional, g0 above its switch, L = 1", "collisional, g0 above its switch, L = ell",
        "collisional, g0 below its switch, L = 1"}  # fmt: skip
    assert "energy), B real" in c.where["bed"]


def test_the_check_fails_when_advection_is_dropped(paper_flows):
    """The advection N U du/dx of the x momentum balance dropped: seen at k = 0.01 (imaginary part)."""
    with mutants.dropped_advection():
        base = base_state(paper_flows["low"], 32)
        c0, c1 = oc.compare(base, 0.0, "symmetric"), oc.compare(base, 0.01, "symmetric")
    assert c0.passed  # k = 0: the term is multiplied by zero
    assert not c1.passed and "x_momentum), A imag" in c1.where["collisional, g0 below its switch, L = 1"]


def test_the_check_fails_on_a_wrong_sign_in_the_surface_traction(bases):
    """i k eta (p_bed - p_coll) of the tangential traction at the bed surface with the wrong sign."""
    base = bases["high"]
    disc = mutants.surface_traction_sign(base, discretise(base, 0.1, "symmetric"))
    c = oc.compare(base, 0.1, "symmetric", disc=disc)
    assert [kind for kind, v in c.worst.items() if v > oc.TOLERANCE] == ["bed surface"]
