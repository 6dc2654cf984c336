"""The open-flow analysis continued along a family (`stability/along.py`), on dispersion relations with closed-form
answers: the continued pinch point and edges are the closed form's, and a continued saddle that fails the
pinching test or the contour check falls back to the full search (each with a mutant it is shown to fail on).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_absolute import K_MODEL, QUARTIC, SCALE, ginzburg_landau  # tests/stability/test_absolute.py

from ektdae.stability import along
from ektdae.stability.along import analyse_along
from ektdae.stability.open_flow import analyse
from ektdae.stability.pencil import Pencil

#: A Ginzburg-Landau family across the transition: mu = 0.3, c = 0.5, U from 0.8 (absolute: Re sigma0 =
#: 0.3 - U^2 / 5 = 0.172) to 1.6 (convective: -0.212), the transition at U = 1.5^(1/2).
GL_U = (0.8, 0.9, 1.05, 1.2, 1.25, 1.4, 1.6)
MU, C = 0.3, 0.5


def _family(pencils: list[dict], **kw) -> list[along.Step]:
    steps, previous = [], None
    for p in pencils:
        steps.append(analyse_along(p, K_MODEL, SCALE, previous, count=1, **kw))
        previous = steps[-1].flow
    return steps


def gl_family_failures(steps: list[along.Step]) -> list[str]:
    """Per point what differs from the closed form (k0, Re sigma0 to 1e-10, regime, edges to 1e-8)."""
    out = []
    for U, st in zip(GL_U, steps, strict=True):
        of = st.flow
        s0 = MU - U**2 / (4 * (1 + C * C))
        half = 2 * math.sqrt(MU * (1 + C * C))
        if of.relevant is None:
            out.append(f"U = {U}: no pinch point")
            continue
        k0 = -1j * U / (2 * (1 + 1j * C))
        if abs(of.relevant.saddle.k - k0) > 1e-10 or abs(of.absolute_growth_rate - s0) > 1e-10:
            out.append(f"U = {U}: k0 {of.relevant.saddle.k}, Re sigma0 {of.absolute_growth_rate} (closed form {s0})")
        if of.regime != ("absolute" if s0 > 0 else "convective"):
            out.append(f"U = {U}: regime {of.regime}")
        if not (abs(of.edges.trailing - (U - half)) < 1e-8 and abs(of.edges.leading - (U + half)) < 1e-8):
            out.append(f"U = {U}: edges {of.edges.trailing}, {of.edges.leading}")
    return out


@pytest.fixture(scope="module")
def gl_pencils():
    return [{"gl": ginzburg_landau(MU, U, C)} for U in GL_U]


def test_the_continued_gl_family_is_the_closed_form(gl_pencils):
    steps = _family(gl_pencils)
    assert gl_family_failures(steps) == []
    assert [s.continued for s in steps] == [False] + [True] * (len(GL_U) - 1)
    assert [s.edges_continued for s in steps] == [False] + [True] * (len(GL_U) - 1)
    assert all(s.flow.contour_holds for s in steps)


def test_mutant_edges_not_moved_fails_the_gl_family(gl_pencils, monkeypatch):
    """The previous point's edge speed kept (no Newton in v): the continued edges miss U -+ 2 (mu (1 + c^2))^(1/2)."""
    monkeypatch.setattr(along, "EDGE_TOL", math.inf)
    assert gl_family_failures(_family(gl_pencils))


def _stay(monkeypatch):
    """A defect of the continuation: the continued saddle taken where it was (no Newton at the new point)."""
    from ektdae.stability.open_flow import Candidate
    from ektdae.stability.saddle import Saddle, curvature

    def stay(pencils, points, scale, max_step, say):
        out = []
        for st in points:
            pair = pencils[st.label].eigenpair(st.k, st.sigma)
            out.append(Candidate(st, Saddle(pair, curvature(pencils[st.label], pair, scale), 0)))
        return out

    monkeypatch.setattr(along, "search", stay)


def test_a_continued_saddle_left_at_its_start_fails_pinching_and_falls_back(gl_pencils, monkeypatch):
    _stay(monkeypatch)
    steps = _family(gl_pencils)
    assert gl_family_failures(steps) == []
    assert [s.continued for s in steps] == [False] * len(GL_U)


def test_mutant_pinching_assumed_takes_the_unmoved_saddle(gl_pencils, monkeypatch):
    """Without the pinching test the unmoved saddle (the last point's k0) passes: the closed form fails."""
    _stay(monkeypatch)
    monkeypatch.setattr(along, "pinch_point", lambda pencils, scan, found, scale, say: found[0])
    steps = _family(gl_pencils)
    assert gl_family_failures(steps) and all(s.continued for s in steps[1:])


# --- the fallback: a continued saddle that fails the checks ------------------------------------------------

#: sigma = mu - i k + k^2 / 2 - k^4 (test_absolute.QUARTIC shifted by mu): the saddle at i/2 does not pinch, the
#: pinch point (7^(1/2) - i)/4 has Re sigma0 = mu - 3/32: convective below mu = 3/32, absolute above.
QUARTIC_MU = (0.0, 0.05, 0.12)


@pytest.fixture(scope="module")
def quartic_pencils():
    return [{"q": Pencil.quartic((mu, *QUARTIC[1:]), "q")} for mu in QUARTIC_MU]


def quartic_family_failures(steps: list[along.Step]) -> list[str]:
    out = []
    for mu, st in zip(QUARTIC_MU, steps, strict=True):
        of = st.flow
        k0 = of.relevant.saddle.k if of.relevant is not None else complex(math.nan)
        if abs(k0 - (math.sqrt(7) - 1j) / 4) > 1e-10 or abs(of.absolute_growth_rate - (mu - 3 / 32)) > 1e-10:
            out.append(f"mu = {mu}: k0 {k0}, Re sigma0 {of.absolute_growth_rate}")
        if of.regime != ("absolute" if mu > 3 / 32 else "convective"):
            out.append(f"mu = {mu}: regime {of.regime}")
    return out


def _start_at_the_top(monkeypatch):
    """A defect of the continuation: it starts from the previous point's highest saddle (i/2, which does not
    pinch) instead of its pinch point."""
    original = along.continued_starts

    def top(pencils, previous):
        starts = original(pencils, previous)
        high = max((c for c in previous.candidates if c.saddle is not None), key=lambda c: c.saddle.sigma.real)
        starts[0].k, starts[0].sigma = high.saddle.k, along._nearest_pair_start(pencils["q"], high.saddle.k,
                                                                                high.saddle.sigma)  # fmt: skip
        return starts[:1]

    monkeypatch.setattr(along, "continued_starts", top)


def test_the_continued_quartic_family_is_the_closed_form(quartic_pencils):
    steps = _family(quartic_pencils)
    assert quartic_family_failures(steps) == []
    assert [s.continued for s in steps] == [False, True, True]


def test_a_continued_saddle_that_does_not_pinch_falls_back_to_the_search(quartic_pencils, monkeypatch):
    _start_at_the_top(monkeypatch)
    steps = _family(quartic_pencils)
    assert quartic_family_failures(steps) == []  # the full search's answer
    assert [s.continued for s in steps] == [False, False, False]
    assert all(s.note == "no continued saddle pinches" for s in steps[1:])


def test_mutant_pinching_assumed_in_the_continuation_fails_the_quartic_family(quartic_pencils, monkeypatch):
    """With pinching assumed, the non-pinching saddle i/2 (Re sigma0 = mu + 5/16) passes for the pinch point."""
    from ektdae.stability import saddle

    _start_at_the_top(monkeypatch)
    monkeypatch.setattr(saddle, "opposite_halves", lambda a, b: True)
    assert quartic_family_failures(_family(quartic_pencils))


def test_a_continued_saddle_that_fails_the_contour_check_falls_back(quartic_pencils, monkeypatch):
    """The contour check of the continued saddles made to fail: the full search runs (and its own check holds)."""
    real = along.contour_maximum
    monkeypatch.setattr(along, "contour_maximum", lambda p, f, r, k: (r.saddle.sigma.real + 1.0, *real(p, f, r, k)[1:]))
    steps = _family(quartic_pencils)
    assert quartic_family_failures(steps) == []
    assert [s.continued for s in steps] == [False, False, False]
    assert all(s.note.startswith("the contour check fails") and s.flow.contour_holds for s in steps[1:])


def test_the_first_point_is_the_one_solution_analysis(quartic_pencils):
    one = analyse(quartic_pencils[0], K_MODEL, SCALE, count=1)
    first = _family(quartic_pencils[:1])[0].flow
    assert first.relevant.saddle.k == one.relevant.saddle.k and first.regime == one.regime
    assert np.array_equal(first.scan.sigma["q"], one.scan.sigma["q"])
