"""Params: defaults (section 5), validation messages, immutability."""

from __future__ import annotations

import dataclasses
import math

import pytest

from ektdae.params import DEFAULT_EPS_I, MIN_EFFECTIVE_RESTITUTION, Params


def test_defaults_are_the_papers():
    p = Params()
    assert p.k_n == 3e6
    assert p.mu == 0.15
    assert p.e_n == 0.85
    assert p.theta == math.pi / 5
    assert p.nu_c == pytest.approx(0.587 + 0.056 * math.exp(-4.5 * 0.15), rel=1e-14)  # ERRATA 3
    assert p.eps_i == DEFAULT_EPS_I == 1e-5
    assert p.eps == pytest.approx(0.85 - 1.5 * 0.15 * math.exp(-0.45), rel=1e-14)  # (2.10)
    assert p.kernel_args == (p.e_n, p.eps, p.k_n, p.nu_c)


def test_nu_c_follows_mu_unless_given():
    assert Params(mu=0.5).nu_c == pytest.approx(0.5929, abs=1e-4)
    assert Params(mu=0.5, nu_c=0.6).nu_c == 0.6
    p = Params(nu_c=0.6)
    assert p.replace(mu=0.5).nu_c == pytest.approx(0.5929, abs=1e-4)
    assert p.replace(e_n=0.7).nu_c == 0.6


def test_frozen():
    p = Params()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.e_n = 0.5  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.nu_c = 0.6  # type: ignore[misc]
    assert hash(p) == hash(Params())


def test_values_are_stored_as_floats():
    p = Params(e_n=1, k_n=1000000)
    assert type(p.e_n) is float and type(p.k_n) is float


@pytest.mark.parametrize(
    "name, value, allowed",
    [
        ("e_n", 0.0, "(0, 1]"),
        ("e_n", -0.2, "(0, 1]"),
        ("e_n", 1.0000001, "(0, 1]"),
        ("mu", -1e-9, "[0, inf)"),
        ("mu", -0.3, "[0, inf)"),
        ("k_n", 0.0, "(0, inf)"),
        ("k_n", -5.0, "(0, inf)"),
        ("theta", 0.0, "(0, pi/2)"),
        ("theta", math.pi / 2, "(0, pi/2)"),
        ("theta", -0.1, "(0, pi/2)"),
        ("theta", 2.0, "(0, pi/2)"),
        ("nu_c", 0.49, "(0.49, 0.64)"),
        ("nu_c", 0.64, "(0.49, 0.64)"),
        ("nu_c", 0.3, "(0.49, 0.64)"),
        ("nu_c", 0.7, "(0.49, 0.64)"),
        ("eps_i", 0.0, "(0, 0.01)"),
        ("eps_i", -1e-6, "(0, 0.01)"),
        ("eps_i", 0.05, "(0, 0.01)"),
    ],
)
def test_out_of_range_names_parameter_value_and_range(name, value, allowed):
    with pytest.raises(ValueError) as err:
        Params(**{name: value})
    msg = str(err.value)
    assert name in msg
    assert repr(value) in msg
    assert allowed in msg


@pytest.mark.parametrize("e_n", [1.0, 0.5, 1e-3 + MIN_EFFECTIVE_RESTITUTION + 1.5 * 0.15 * math.exp(-0.45)])
def test_edges_that_are_allowed(e_n):
    Params(e_n=e_n)


def test_nu_c_from_mu_out_of_range_is_explained():
    """mu -> 0 gives nu_c = 0.643 > 0.64: the message names mu, the value of nu_c and the range."""
    with pytest.raises(ValueError) as err:
        Params(mu=0.0)
    msg = str(err.value)
    assert "nu_c" in msg and "mu" in msg and "(0.49, 0.64)" in msg and "0.643" in msg
    Params(mu=0.0, e_n=0.9, nu_c=0.63)  # passing nu_c explicitly is the documented way out


def test_effective_restitution_below_f0_bound_is_rejected():
    """ERRATA 7: the base of the 3/2 power in f0 (2.11) must be positive down to nu = 0.

    At nu = 0 the base is 1 - 26 (1 - eps) 0.49 / (15 * 0.64), positive iff eps > 0.2465.
    e_n = 0.2, mu = 0.01 gives eps = 0.185 and must be rejected with the value and the allowed range.
    """
    assert MIN_EFFECTIVE_RESTITUTION == pytest.approx(1 - 15 * 0.64 / (26 * 0.49), rel=1e-15)
    with pytest.raises(ValueError) as err:
        Params(e_n=0.2, mu=0.01, nu_c=0.6)
    msg = str(err.value)
    eps = 0.2 - 1.5 * 0.01 * math.exp(-0.03)
    assert "eps" in msg and f"{eps:.6g}" in msg
    assert f"{MIN_EFFECTIVE_RESTITUTION:.6f}" in msg and "f0" in msg


def test_effective_restitution_just_above_the_bound_is_accepted():
    """e_n = 0.3, mu = 0.01 gives eps = 0.285 > 0.2465: the base of f0 is small but positive at nu = 0."""
    p = Params(e_n=0.3, mu=0.01, nu_c=0.6)
    base_at_0 = 1 - 26 * (1 - p.eps) * 0.49 / (15 * 0.64)
    assert 0 < base_at_0 < 0.1


def test_effective_restitution_of_one_is_rejected():
    """e_n = 1, mu = 0 gives eps = 1: f0 (2.11) divides by 1 - eps^2."""
    with pytest.raises(ValueError) as err:
        Params(e_n=1.0, mu=0.0, nu_c=0.6)
    assert "eps" in str(err.value) and "1" in str(err.value)


FIELDS = ("e_n", "mu", "k_n", "theta", "nu_c", "eps_i")


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_is_rejected_with_name_and_value(name, value):
    with pytest.raises(ValueError) as err:
        Params(**{name: value})
    msg = str(err.value)
    assert name in msg and repr(value) in msg


@pytest.mark.parametrize(
    "name, value",
    # nu_c = None is allowed: it means "take nu_c from mu"
    [(n, v) for n in FIELDS for v in ("0.5", None, [0.5], True, 1 + 0j) if not (n == "nu_c" and v is None)],
)
def test_non_numbers_are_rejected_with_name_and_value(name, value):
    with pytest.raises(ValueError) as err:
        Params(**{name: value})
    msg = str(err.value)
    assert name in msg and repr(value) in msg


@pytest.mark.parametrize("name, allowed", [("e_n", "(0, 1]"), ("k_n", "(0, inf)")])
def test_non_finite_message_also_names_the_range(name, allowed):
    with pytest.raises(ValueError) as err:
        Params(**{name: math.nan})
    assert allowed in str(err.value)
