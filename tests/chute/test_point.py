"""The one point type of a family (`point.FamilyPoint`): its distances along the family and its predictor;
and the integration options built from `Tolerances`. No solves: the points are made up."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ektdae.chute.point import FamilyPoint
from ektdae.engine.integrate import MAX_NUM_STEPS, IntegrationOptions
from ektdae.engine.layout import Condition, problem
from ektdae.engine.tolerances import Tolerances

PROB = problem(20.0, False, Condition("p", 10.0), (3, 4))
RNG = np.random.default_rng(18)
#: a cubic path X(s) = A + B s + C s^2 + D s^3 in s = ln p, and its derivative
A, B, C, D = (RNG.normal(size=PROB.n) for _ in range(4))


def _X(s: float) -> np.ndarray:
    return A + B * s + C * s**2 + D * s**3


def _dX(s: float) -> np.ndarray:
    return B + 2 * C * s + 3 * D * s**2


def _point(s: float, slope: float = 0.5, Q: float = 100.0) -> FamilyPoint:
    return FamilyPoint(PROB, _X(s), np.ones(6), _dX(s), slope, s, Q)


def test_the_predictor_follows_the_tangent_alone_without_a_previous_point():
    pt = _point(2.0)
    np.testing.assert_array_equal(pt.predict(0.1), pt.X + 0.1 * pt.tangent)


def test_the_cubic_predictor_reproduces_a_cubic_path():
    """Hermite extrapolation through two points and their tangents is exact for a cubic."""
    prev, base = _point(2.0), _point(2.05)
    for d in (0.01, 0.05, 0.2):
        np.testing.assert_allclose(base.predict(d, prev), _X(2.05 + d), rtol=1e-10, atol=1e-10)
    # ... where the tangent alone is not (the path curves)
    assert np.max(np.abs(base.predict(0.2) - _X(2.25))) > 1e-3


def test_the_cubic_predictor_ignores_a_previous_point_of_another_layout_or_the_same_place():
    base = _point(2.05)
    bed = problem(20.0, True, Condition("p", 10.0), (3, 4))
    with_bed = FamilyPoint(bed, np.zeros(bed.n), np.ones(6), np.ones(bed.n), 0.5, 2.0, 1.0)
    np.testing.assert_array_equal(base.predict(0.1, with_bed), base.X + 0.1 * base.tangent)
    np.testing.assert_array_equal(base.predict(0.1, _point(2.05)), base.X + 0.1 * base.tangent)


def test_a_point_without_a_tangent_predicts_itself_and_says_it_cannot():
    pt = FamilyPoint(PROB, _X(1.0), np.ones(6), None, math.nan, 1.0, 10.0)
    assert not pt.can_predict
    assert pt.predict(0.3) is pt.X
    assert _point(1.0).can_predict


def test_distances_along_the_family_in_ln_p():
    pt = _point(math.log(10.0), slope=-2.0, Q=150.0)
    assert pt.dlnp_to(Condition("p", 11.0)) == pytest.approx(math.log(1.1))
    assert pt.dlnp_to(Condition("Q", 160.0)) == pytest.approx(math.log(160.0 / 150.0) / -2.0)
    assert pt.dlnp_to_lnQ(math.log(160.0)) == pt.dlnp_to(Condition("Q", 160.0))
    i = PROB.unknowns.index("x0")
    assert pt.dlnp_to(Condition("x0", pt.x0 + 0.1)) == pytest.approx(0.1 / pt.tangent[i])
    flat = _point(math.log(10.0), slope=0.0)
    assert flat.dlnp_to(Condition("Q", 160.0)) == 0.0  # no slope: no distance to predict with
    with pytest.raises(ValueError, match="onset"):
        pt.dlnp_to(Condition("onset"))


def test_integration_options_are_built_from_tolerances():
    tol = Tolerances(rtol=1e-10, atol=1e-13, sens_atol=1e-7)
    o = IntegrationOptions.of(tol, n_out=11)
    assert (o.rtol, o.atol, o.sens_atol, o.n_out, o.y_out) == (1e-10, 1e-13, 1e-7, 11, None)
    assert o.max_num_steps == MAX_NUM_STEPS
    default, solve = IntegrationOptions.of(), Tolerances()
    assert (default.rtol, default.atol, default.sens_atol) == (solve.rtol, solve.atol, solve.sens_atol)
    mixed = IntegrationOptions.of(tol, rtol=1e-9, max_num_steps=5)
    assert (mixed.rtol, mixed.atol, mixed.sens_atol, mixed.max_num_steps) == (1e-9, 1e-13, 1e-7, 5)
