"""Params: defaults (section 5), validation messages and ranges, number types, immutability, the model variant."""

from __future__ import annotations

import dataclasses
import itertools
import math
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from ektdae import _generated as generated
from ektdae.model.params import (
    ALLOWED,
    DEFAULT_EPS_I,
    DEFAULT_SPECULARITY,
    DEFAULT_WALL_RESTITUTION,
    MIN_EFFECTIVE_RESTITUTION,
    Params,
)
from symbolic import variants as vr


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
        ("mu", -1e-9, "[0, 10]"),
        ("mu", -0.3, "[0, 10]"),
        ("mu", 10.5, "[0, 10]"),
        ("k_n", 0.0, "[1e2, 1e16]"),
        ("k_n", -5.0, "[1e2, 1e16]"),
        ("k_n", 1e-300, "[1e2, 1e16]"),  # overflowed the generated kernels (issue 12)
        ("k_n", 99.0, "[1e2, 1e16]"),
        ("k_n", 1.1e16, "[1e2, 1e16]"),
        ("theta", 0.0, "[0.01, pi/2)"),
        ("theta", 1e-300, "[0.01, pi/2)"),
        ("theta", math.pi / 2, "[0.01, pi/2)"),
        ("theta", -0.1, "[0.01, pi/2)"),
        ("theta", 2.0, "[0.01, pi/2)"),
        ("nu_c", 0.49, "(0.49, 0.64)"),
        ("nu_c", 0.64, "(0.49, 0.64)"),
        ("nu_c", 0.3, "(0.49, 0.64)"),
        ("nu_c", 0.7, "(0.49, 0.64)"),
        ("eps_i", 1e-300, "[1e-10, 0.01)"),  # divided by zero at the interface (issue 12)
        ("eps_i", 9e-11, "[1e-10, 0.01)"),
        ("eps_i", -1e-6, "[1e-10, 0.01)"),
        ("eps_i", 0.05, "[1e-10, 0.01)"),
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


def test_the_limit_of_the_offset_is_allowed():
    """eps_i = 0: the limit of the offset family (docs/model.md), besides the interval of fixed offsets."""
    assert Params(eps_i=0).eps_i == 0.0


EDGES = [
    {"k_n": 1e2},
    {"k_n": 1e16},
    {"eps_i": 1e-10},
    {"eps_i": 0.0099},
    {"theta": 0.01},
    {"theta": math.pi / 2 - 1e-9},
    {"mu": 10.0, "nu_c": 0.6},
    {"mu": 0.0, "e_n": 0.9, "nu_c": 0.63},
]


@pytest.mark.parametrize("model", ["ekt", "kt+torquato+johnson-jackson"])
@pytest.mark.parametrize("edge", EDGES, ids=[str(e) for e in EDGES])
def test_kernels_are_finite_at_the_edges_of_the_allowed_ranges(edge, model):
    """Every region and wall kernel, and the pressure inversions, give finite numbers at the range edges."""
    from ektdae.engine.integrate import bed_nu, bed_pressure_at_surface, collisional_w

    prm = Params(model=model, **edge)
    k = prm.kernels
    values = []
    for P in (1e-2, 20.0, 1e4):
        for gap in (prm.eps_i, 0.3):
            w = collisional_w(prm.nu_c - gap, P, prm)
            y = (math.log(gap), -3.0, 2.0, 0.1, math.log(w), 1.0)
            values += [*k.collisional.rhs(*y, math.log(P), *prm.kernel_args)]
            values += [*k.collisional.jac(*y, math.log(P), *prm.kernel_args)]
            values += [*k.wall.residuals(*y[:5], *prm.wall_args), *k.wall.jac(*y[:5], *prm.wall_args)]
            P_bed = bed_pressure_at_surface(w, prm)
            for lw in (math.log(w), math.log(w) - 20.0):  # at the bed surface and deep in the bed
                yb = (bed_nu(math.exp(lw), P_bed, prm), -3.0, 2.0, 0.1, lw, 1.0)
                values += [*k.bed.rhs(*yb, P_bed, *prm.kernel_args), *k.bed.jac(*yb, P_bed, *prm.kernel_args)]
    assert all(math.isfinite(v) for v in values)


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
    [
        (n, v)
        for n in FIELDS
        for v in ("0.5", None, [0.5], True, False, np.True_, 1 + 0j, Decimal("0.5"))
        if not (n == "nu_c" and v is None)
    ],
)
def test_non_numbers_are_rejected_with_name_value_and_what_was_expected(name, value):
    with pytest.raises(ValueError) as err:
        Params(**{name: value})
    msg = str(err.value)
    assert name in msg and repr(value) in msg
    assert "real number" in msg and ALLOWED[name] in msg


VALID = {"e_n": 0.85, "mu": 0.15, "k_n": 3e6, "theta": 0.6, "nu_c": 0.6, "eps_i": 1e-5}


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("kind", [np.float64, np.float32, float, Fraction])
def test_any_real_number_type_is_accepted_and_stored_as_float(name, kind):
    """numbers.Real, numpy scalars included (issue 12): np.float32(0.85) is 0.85 to float32 precision."""
    value = kind(VALID[name])
    p = Params(**{name: value})
    assert type(getattr(p, name)) is float
    assert getattr(p, name) == float(value)


@pytest.mark.parametrize("kind", [np.int64, np.int32, np.int8, int])
def test_integers_of_any_type_are_accepted(kind):
    p = Params(e_n=kind(1), mu=kind(1), nu_c=0.6, k_n=kind(3000000) if kind is not np.int8 else 3000000)
    assert (p.e_n, p.mu, p.k_n) == (1.0, 1.0, 3e6)
    assert all(type(v) is float for v in (p.e_n, p.mu, p.k_n))


@pytest.mark.parametrize("name", ["e_n", "k_n", "mu"])
def test_integers_too_large_for_a_float_are_rejected_with_the_range(name):
    """Params(e_n=10**400) raised OverflowError (issue 12): now a ValueError naming the parameter and range."""
    with pytest.raises(ValueError) as err:
        Params(**{name: 10**400})
    msg = str(err.value)
    assert name in msg and ALLOWED[name] in msg and "finite" in msg
    assert len(msg) < 200  # the 401-digit number is not printed in full


# --- closure variants (the model) ------------------------------------------------------------------------


def test_default_model_is_the_papers():
    p = Params()
    assert p.model == "ekt"
    assert p.specularity is None and p.wall_restitution is None
    assert p.kernels.model_hash == generated.MODEL_HASH
    assert p.kernels.collisional is generated.collisional and p.kernels.wall is generated.wall
    assert p.wall_args == (*p.kernel_args, p.theta)


KINDS = ("collisional", "bed", "wall", "closures")


@pytest.mark.parametrize("model", sorted(generated.MODELS))
def test_every_generated_model_has_its_kernels_and_hash(model):
    """Each of the model's modules was generated from the model's own closures (symbolic/variants.py) in every
    slot it records, and lists the model among its users; the hash is the model's."""
    p = Params(model=model)
    k = p.kernels
    assert k.model == model
    assert k.model_hash == generated.MODELS[model]["model_hash"] == p.as_dict()["model_hash"]
    closures = vr.variant(model).closure_names()  # slot -> closure, e.g. {"g0": "torquato", ...}
    for kind in KINDS:
        module = getattr(k, kind)
        assert module.__name__ == f"{generated.__name__}.{generated.MODELS[model]['modules'][kind]}"
        assert module.CLOSURES.items() <= closures.items()
        assert model in module.USED_BY
        header = "".join(Path(module.__file__).read_text().splitlines(keepends=True)[:3])
        assert f"Used by the models {', '.join(module.USED_BY)} " in header
        assert all(f"{slot} {closure}" in header for slot, closure in module.CLOSURES.items())
    assert p.kernel_args == (p.e_n, p.eps, p.k_n, p.nu_c)
    assert len(p.wall_args) == 4 + len(k.wall.PARAMS)


@pytest.mark.parametrize("kind", KINDS)
def test_models_with_the_same_closures_share_one_module(kind):
    """Two models share their module of a kind exactly when they agree on the closures it was generated from;
    a module lists as its users exactly the models that resolve to it."""
    modules = {m: getattr(Params(model=m).kernels, kind) for m in generated.MODELS}
    for a, b in itertools.product(modules, repeat=2):
        agree = all(vr.variant(b).closure_names()[slot] == c for slot, c in modules[a].CLOSURES.items())
        assert (modules[a] is modules[b]) == agree, (kind, a, b)
    for module in modules.values():
        assert module.USED_BY == tuple(m for m in generated.MODELS if modules[m] is module)


def test_model_hashes_differ_between_models():
    hashes = [entry["model_hash"] for entry in generated.MODELS.values()]
    assert len(set(hashes)) == len(hashes) == 8
    assert {Params(model=m).kernels.model_hash for m in generated.MODELS} == set(hashes)
    assert {Params(model=m).as_dict()["model_hash"] for m in generated.MODELS} == set(hashes)


@pytest.mark.parametrize(
    "given, canonical",
    [("torquato+kt", "kt+torquato"), (" KT + Torquato ", "kt+torquato"), ("johnson-jackson+kt", "kt+johnson-jackson")],
)
def test_model_names_are_canonical(given, canonical):
    assert Params(model=given).model == canonical
    assert Params(model=given) == Params(model=canonical)


@pytest.mark.parametrize("model", ["foo", "kt+kt", "ekt+kt", "", 3, None])
def test_unknown_models_are_refused_with_the_known_ones(model):
    with pytest.raises(ValueError) as err:
        Params(model=model)
    msg = str(err.value)
    assert "model" in msg and repr(model) in msg
    assert all(name in msg for name in ("ekt", "kt", "torquato", "johnson-jackson"))


def test_johnson_jackson_parameters_default_when_the_model_uses_them():
    p = Params(model="johnson-jackson")
    assert (p.specularity, p.wall_restitution) == (DEFAULT_SPECULARITY, DEFAULT_WALL_RESTITUTION)
    assert p.kernels.wall.PARAMS == ("specularity", "wall_restitution")
    assert p.wall_args == (*p.kernel_args, DEFAULT_SPECULARITY, DEFAULT_WALL_RESTITUTION)
    q = Params(model="johnson-jackson", specularity=np.float32(0.25), wall_restitution=1)
    assert q.wall_args[-2:] == (0.25, 1.0)


@pytest.mark.parametrize("model", ["ekt", "kt", "torquato", "kt+torquato"])
@pytest.mark.parametrize("name", ["specularity", "wall_restitution"])
def test_variant_only_parameters_are_refused_by_models_that_do_not_use_them(model, name):
    with pytest.raises(ValueError) as err:
        Params(model=model, **{name: 0.5})
    msg = str(err.value)
    assert name in msg and "johnson-jackson" in msg and repr(Params(model=model).model) in msg


@pytest.mark.parametrize(
    "name, value",
    [
        ("specularity", 0.0),
        ("specularity", 1.5),
        ("specularity", -0.1),
        ("wall_restitution", 0.0),
        ("wall_restitution", 1.01),
        ("specularity", math.nan),
        ("wall_restitution", True),
        ("specularity", "0.5"),
    ],
)
def test_variant_only_parameters_are_validated(name, value):
    with pytest.raises(ValueError) as err:
        Params(model="johnson-jackson", **{name: value})
    msg = str(err.value)
    assert name in msg and repr(value) in msg and ALLOWED[name] in msg


def test_replace_lets_the_wall_parameters_follow_the_model():
    jj = Params(model="johnson-jackson", specularity=0.3)
    assert jj.replace(model="ekt") == Params()
    assert jj.replace(e_n=0.8).specularity == 0.3
    assert Params().replace(model="johnson-jackson").specularity == DEFAULT_SPECULARITY
    assert jj.replace(model="kt+johnson-jackson", specularity=0.2).specularity == 0.2


def test_as_dict_records_the_model_and_its_hash_and_only_used_parameters():
    d = Params().as_dict()
    assert d["model"] == "ekt" and d["model_hash"] == generated.MODEL_HASH
    assert "specularity" not in d and "wall_restitution" not in d
    d = Params(model="johnson-jackson").as_dict()
    assert (
        d["specularity"] == DEFAULT_SPECULARITY and d["model_hash"] == generated.MODELS["johnson-jackson"]["model_hash"]
    )
    assert all(isinstance(v, (float, str)) for v in d.values())  # netCDF-writable attrs


@pytest.mark.parametrize("name, allowed", [("e_n", "(0, 1]"), ("k_n", "[1e2, 1e16]")])
def test_non_finite_message_also_names_the_range(name, allowed):
    with pytest.raises(ValueError) as err:
        Params(**{name: math.nan})
    assert allowed in str(err.value)
