"""A bed surface next to the singular line of (3.11): the layer's mapped pieces and the perturbations that follow
the surface (stability/base.py `layer_pieces`, stability/operator.py `_follow_surface`; docs/stability.md)."""

from __future__ import annotations

import numpy as np
import pytest

import ektdae
from ektdae.stability import base as base_module
from ektdae.stability.base import NEAR_LINE, base_state, surface_layer
from ektdae.stability.spectral import Chebyshev

#: The thin bed at R = 14, Q = 245 (defaults) at 1.1 times its limit offset (3.466e-7): singular ratio 0.087 at
#: the surface. The single collisional piece there had a spurious eigenvalue +45 at k = 0 and its kinematic wave
#: 4e-4 off dQ/dM at n = 32.
R, Q, OFFSET = 14.0, 245.0, 3.8e-7
K = 1e-6


@pytest.mark.parametrize("origin_below", [1e-7, 1e-3])
def test_a_mapped_piece_is_exact_on_powers_of_the_square_root(origin_below):
    """(y - y0)^(3/2) is a cubic in s = ((y - y0)/(b - y0))^(1/2): differentiated and integrated to rounding; the
    plain piece misses the derivative of the same function next to a (the check's mutant)."""
    a, b = 1.0, 2.0
    y0 = a - origin_below
    mapped, plain = Chebyshev(24, a, b, origin=y0), Chebyshev(24, a, b)
    f = lambda y: (y - y0) ** 1.5  # noqa: E731
    df = lambda y: 1.5 * (y - y0) ** 0.5  # noqa: E731
    assert mapped.y[0] == a and mapped.y[-1] == b and np.all(np.diff(mapped.y) > 0)
    assert np.max(np.abs(mapped.D @ f(mapped.y) - df(mapped.y))) < 1e-10
    assert mapped.weights @ f(mapped.y) == pytest.approx(((b - y0) ** 2.5 - (a - y0) ** 2.5) / 2.5, rel=1e-13)
    inside = np.array([1.0 + origin_below, 1.3, 1.9])
    assert np.max(np.abs(mapped.interpolate(f(mapped.y), inside) - f(inside))) < 1e-12
    if origin_below < 1e-5:  # the plain piece: the square root's slope at a is not resolved
        assert np.max(np.abs(plain.D @ f(plain.y) - df(plain.y))) > 1e-4


@pytest.fixture(scope="module")
def near_line():
    """The thin bed at OFFSET, and dQ/dM of its family from two solves at p (1 +- 1e-4)."""
    params = ektdae.Params(eps_i=OFFSET)
    ds = ektdae.solve(R, Q=Q, params=params, branch="high")
    p = float(ds.p)
    up, down = (ektdae.solve(R, p=p * (1 + s), params=params, guess=ds) for s in (1e-4, -1e-4))
    return ds, (float(up.Q) - float(down.Q)) / (float(down.s[-1]) - float(up.s[-1]))


def _spectrum_checks(ds, c) -> tuple[float, float]:
    """(the largest growth rate at k = 0, the mass mode's phase speed at K relative to dQ/dM, minus 1)."""
    st = ektdae.stability(ds, k=[0.0, K], n=32, parity="symmetric", modes=4, functions=0, check=False)
    i = int(np.argmin(np.abs(st.frequency.sel(k=K).values + K * c)))
    return float(st.growth_rate.sel(k=0.0).max()), float(st.phase_speed.sel(k=K)[i]) / c - 1.0


def test_a_bed_next_to_the_line_gets_the_layer_pieces(near_line, high_bed):
    ds, _ = near_line
    steady = base_module.steady_of(ds)
    sr, depth = surface_layer(steady.system(), steady.X, steady.h2)
    assert sr < NEAR_LINE and 0.0 < depth < steady.h2
    layer = [rb.grid for rb in base_state(steady, 32).regions if rb.grid.origin is not None]
    assert layer and layer[0].a == steady.h2 and all(g.origin == pytest.approx(steady.h2 - depth) for g in layer)
    # the paper's flows (eps_i = 1e-5: sr ~ 0.9 at the surface) keep the plain pieces
    default = base_module.steady_of(high_bed)
    assert surface_layer(default.system(), default.X, default.h2)[0] > NEAR_LINE


def test_next_to_the_line_the_mass_mode_is_neutral_and_travels_at_dq_dm(near_line):
    ds, c = near_line
    top, speed_error = _spectrum_checks(ds, c)
    assert top < 1e-8  # no spurious growing mode: the mass mode (0) is the least stable at k = 0
    assert abs(speed_error) < 1e-4


def test_without_the_layer_pieces_the_same_checks_fail(near_line, monkeypatch):
    """The mutant: the plain piece next to the surface (NEAR_LINE = 0)."""
    ds, c = near_line
    monkeypatch.setattr(base_module, "NEAR_LINE", 0.0)
    top, speed_error = _spectrum_checks(ds, c)
    assert top > 1.0 or abs(speed_error) > 1e-4


@pytest.mark.parametrize("reach", ["inside", "past"])
def test_the_layers_pieces_end_where_the_layer_does_and_plain_pieces_take_the_rest(monkeypatch, reach):
    """`layer_pieces` on a given surface layer (sr, h2 - y0): mapped pieces from the surface to y0 + (h2 - y0)
    LAYER_REACH / sr^2, then plain pieces each spanning at most BEYOND_RATIO in y - y0, together the first piece;
    a first piece that ends within LAYER_LAST of the layer's end is all layer."""
    sr, depth, h2 = 0.1, 1e-4, 1.0
    y0 = h2 - depth
    end = y0 + depth * base_module.LAYER_REACH / sr**2
    first = Chebyshev(32, h2, 20.0 if reach == "inside" else y0 + 2.0 * (end - y0))
    monkeypatch.setattr(base_module, "surface_layer", lambda *args: (sr, depth))
    grids = base_module.layer_pieces(first, 32, None, None, h2)
    assert grids[0].a == first.a and grids[-1].b == first.b
    assert all(lo.b == hi.a for lo, hi in zip(grids[:-1], grids[1:], strict=False))
    layer = [g for g in grids if g.origin is not None]
    plain = grids[len(layer) :]
    assert layer and all(g.origin == pytest.approx(y0) for g in layer)
    assert all(g.origin is None for g in plain)
    if reach == "inside":
        assert layer[-1].b == pytest.approx(end) and len(plain) == 3  # y - y0 from 0.1 to 1, 10 and 19
        assert all((g.b - y0) / (g.a - y0) <= base_module.BEYOND_RATIO * (1 + 1e-12) for g in plain)
    else:
        assert not plain
    monkeypatch.setattr(base_module, "surface_layer", lambda *args: (NEAR_LINE, depth))
    assert base_module.layer_pieces(first, 32, None, None, h2) == [first]
