"""The saddle search and the pinching test on dispersion relations with closed-form answers (issue 27, check 1).

The model problems go through the same code as the chute (`open_flow.analyse` on `Pencil`s), so a defect of the
saddle search, the pinching test, the eigenvector formula or the edge speeds shows here; each check has a
mutant below that it fails on.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ektdae.stability import open_flow, pencil, saddle
from ektdae.stability.open_flow import analyse
from ektdae.stability.pencil import Pencil

#: Real k of the temporal scan (both signs: the models' coefficients are complex), and the wavenumber scale.
K_MODEL = np.linspace(-3.0, 3.0, 121)
SCALE = 0.1


def ginzburg_landau(mu: float, U: float, c: float) -> Pencil:
    """The linearised complex Ginzburg-Landau relation sigma = mu - i k U - (1 + i c) k^2 (K = i k: mu - U K +
    (1 + i c) K^2)."""
    return Pencil.scalar(mu, -U, 1 + 1j * c, "gl")


def gl_failures(mu: float, U: float, c: float) -> list[str]:
    """What the analysis gets wrong against the closed form: k0 = -i U / (2 (1 + i c)), Re sigma0 = mu -
    U^2 / (4 (1 + c^2)) (to 1e-10), the regime, the edge speeds U -+ 2 (mu (1 + c^2))^(1/2) (to 1e-8) and the
    largest temporal growth rate mu (at k = 0)."""
    of = analyse({"gl": ginzburg_landau(mu, U, c)}, K_MODEL, SCALE, count=1)
    out = []
    if of.relevant is None:
        return ["no pinching saddle"]
    s0 = mu - U**2 / (4 * (1 + c * c))
    if abs(of.relevant.saddle.k - (-1j * U / (2 * (1 + 1j * c)))) > 1e-10:
        out.append(f"k0 = {of.relevant.saddle.k}")
    if abs(of.absolute_growth_rate - s0) > 1e-10:
        out.append(f"Re sigma0 = {of.absolute_growth_rate}, closed form {s0}")
    expected = "stable" if mu <= 0 else ("absolute" if s0 > 0 else "convective")
    if of.regime != expected:
        out.append(f"regime {of.regime}, expected {expected}")
    if abs(of.scan.growth_max - mu) > 1e-10:
        out.append(f"largest temporal growth {of.scan.growth_max}")
    if mu > 0:
        half = 2 * math.sqrt(mu * (1 + c * c))
        if not (abs(of.edges.trailing - (U - half)) < 1e-8 and abs(of.edges.leading - (U + half)) < 1e-8):
            out.append(f"edges {of.edges.trailing}, {of.edges.leading}")
    if not of.contour_holds:
        out.append(f"contour check {of.contour}")
    return out


#: Both sides of the transition mu = U^2 / (4 (1 + c^2)) (0.2 and 0.5 below), waves downstream and upstream.
GL_CASES = [(0.3, 1.0, 0.5), (0.19, 1.0, 0.5), (0.21, 1.0, 0.5), (0.1, 1.0, 0.5), (-0.1, 1.0, 0.5),
            (0.6, -2.0, -1.0), (0.4, -2.0, -1.0)]  # fmt: skip


@pytest.mark.parametrize(("mu", "U", "c"), GL_CASES)
def test_ginzburg_landau_saddle_pinch_regime_and_edges(mu, U, c):
    assert gl_failures(mu, U, c) == []


def test_mutant_saddle_search_with_a_wrong_derivative_fails_the_gl_check(monkeypatch):
    """d sigma/dk from dA/dk = i (A1 + K A2) (the factor 2 of K^2 dropped): Newton finds a wrong k0."""
    monkeypatch.setattr(Pencil, "dA", lambda self, k: 1j * (self.A1 + 1j * k * self.A2))
    assert gl_failures(0.3, 1.0, 0.5) and gl_failures(0.1, 1.0, 0.5)


def test_mutant_pinching_with_the_halves_swapped_fails_the_gl_check(monkeypatch):
    monkeypatch.setattr(saddle, "opposite_halves", lambda a, b: a.imag * b.imag > 0)
    assert gl_failures(0.3, 1.0, 0.5) == ["no pinching saddle"]


# --- a saddle that does not pinch -----------------------------------------------------------------------

#: sigma = -i k + k^2 / 2 - k^4, as a 2 x 2 pencil with an algebraic row (B singular; `Pencil.quartic`): saddles
#: where -i + k - 4 k^3 = 0, k = i/2 (sigma = 5/16) and k = (+-7^(1/2) - i)/4 (sigma = -3/32 -+ 7 7^(1/2) i/32);
#: the largest temporal growth 1/16 at k = +-1/2. The two spatial branches that meet at i/2 both come from the
#: upper half plane (for sigma -> +inf, k^4 = -sigma: k = sigma^(1/4) exp(i pi/4), exp(3 i pi/4) there): the
#: saddle with the largest Re sigma0 does not pinch, and the flow is convectively unstable at Re sigma0 = -3/32.
QUARTIC = (0.0, -1.0, -0.5, 0.0, -1.0)


def quartic_failures() -> list[str]:
    of = analyse({"q": Pencil.quartic(QUARTIC)}, K_MODEL, SCALE, count=1)
    out = []
    top = [c for c in of.candidates if c.saddle is not None and abs(c.saddle.k - 0.5j) < 1e-10]
    if not top or abs(top[0].saddle.sigma - 5 / 16) > 1e-12 or top[0].pinch is None or top[0].pinch.pinches:
        out.append("the saddle at i/2 is not found, or not rejected")
    if of.relevant is None or abs(of.relevant.saddle.k - (math.sqrt(7) - 1j) / 4) > 1e-10:
        out.append(f"relevant saddle {of.relevant and of.relevant.saddle.k}")
    if abs(of.absolute_growth_rate + 3 / 32) > 1e-10 or of.regime != "convective":
        out.append(f"Re sigma0 {of.absolute_growth_rate}, regime {of.regime}")
    if abs(of.scan.growth_max - 1 / 16) > 1e-10:
        out.append(f"largest temporal growth {of.scan.growth_max}")
    return out


def test_a_saddle_that_does_not_pinch_is_rejected():
    assert quartic_failures() == []


def test_mutant_pinching_assumed_accepts_the_saddle_that_does_not_pinch(monkeypatch):
    monkeypatch.setattr(saddle, "opposite_halves", lambda a, b: True)
    assert quartic_failures()


# --- the eigenvector formula on a singular B --------------------------------------------------------------


def _slope_error(p: Pencil, k: complex, sigma_guess: complex, h: float = 1e-6) -> float:
    """|d sigma/dk (eigenvectors) - central difference of sigma along k| / |d sigma/dk|."""
    pair = p.eigenpair(k, sigma_guess)
    plus, minus = p.eigenpair(k + h, pair.sigma, pair.x, pair.u), p.eigenpair(k - h, pair.sigma, pair.x, pair.u)
    return abs(pair.slope - (plus.sigma - minus.sigma) / (2 * h)) / abs(pair.slope)


def test_the_slope_from_eigenvectors_is_a_derivative_with_an_algebraic_row():
    """Pencil.quartic has B = diag(1, 0) and K in its algebraic row: the left vector must be the pencil's."""
    q = Pencil.quartic(QUARTIC)
    k = 0.3 - 0.2j
    exact = np.polynomial.Polynomial([0, -1j, 0.5, 0, -1]).deriv()(k)
    assert abs(q.eigenpair(k, 0.0).slope - exact) < 1e-12 * abs(exact)
    assert _slope_error(q, k, 0.0) < 1e-6


def test_mutant_right_vector_for_the_left_fails_the_slope_check(monkeypatch):
    right = pencil.Pencil._pair
    monkeypatch.setattr(pencil.Pencil, "_pair", lambda self, k, s, x, u: right(self, k, s, x, x))
    assert _slope_error(Pencil.quartic(QUARTIC), 0.3 - 0.2j, 0.0) > 1e-3


def test_spatial_roots_of_the_linearisation_are_the_polynomial_roots():
    q = Pencil.quartic(QUARTIC)
    sigma = 0.4 - 0.3j
    roots = np.sort_complex(q.spatial_roots(sigma))
    exact = np.sort_complex(np.polynomial.Polynomial([-sigma, -1j, 0.5, 0, -1]).roots())
    assert np.allclose(roots, exact, atol=1e-12)
    local = q.spatial_pair(sigma, exact[0] + 0.01)
    assert abs(local.k - exact[0]) < 1e-12


def test_regimes_are_classified_at_the_thresholds():
    assert open_flow.regime(0.0, -1.0) == "stable" and open_flow.regime(1e-9, 1.0) == "stable"
    assert open_flow.regime(0.1, -1e-12) == "convective" and open_flow.regime(0.1, 1e-12) == "absolute"


def test_a_branch_lost_at_a_temporal_maximum_is_a_named_failure_not_a_crash(monkeypatch):
    """sigma'' at a temporal maximum comes from following the branch a step to each side; where that loses the
    branch (the section 5.1 flow at R = 40, k = 1e-4: BranchLost escaped and the regime map's job of the whole
    family failed), the maximum keeps its grid point and the packet's edges name the failure."""
    from ektdae.stability import edges as edges_module

    def lost(pencil_, pair, scale):
        raise saddle.BranchLost(f"the branch of sigma = {pair.sigma:.6g} lost")

    monkeypatch.setattr(open_flow, "curvature", lost)
    monkeypatch.setattr(edges_module, "curvature", lost)
    of = analyse({"gl": ginzburg_landau(0.3, 1.0, 0.5)}, K_MODEL, SCALE, count=1)
    assert of.regime == "absolute"  # the saddle search does not need the maximum's curvature
    assert of.scan.peaks and all(pair.k.real in K_MODEL for _, pair in of.scan.peaks)
    assert "curvature at the maximum" in of.edges.failure and math.isnan(of.edges.leading)
