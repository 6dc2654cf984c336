"""ektdae.stability at complex wavenumbers: the temporal spectrum continued in k (issue 27), and its files."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import ektdae
from ektdae.results.dataset import write_netcdf
from ektdae.stability import polynomial

N = 32  # the default: the convergence estimate holds at these k
K_COMPLEX = [0.02, 0.05 - 0.01j, 0.01j]


@pytest.fixture(scope="module")
def complex_spectrum(low_no_bed):
    return ektdae.stability(low_no_bed, k=K_COMPLEX, n=N, modes=4, functions=1)


def test_complex_k_gives_the_same_dataset_with_complex_k(complex_spectrum):
    st = complex_spectrum
    assert st["k"].dtype.kind == "c" and st.growth_rate.dims == ("k", "mode")
    speed = st.phase_speed.values
    assert np.all(np.isfinite(speed[0])) and np.all(np.isnan(speed[1:]))  # defined for real k > 0 only
    assert np.all(st["converged"].values == 1)  # the convergence estimate holds at complex k too


def _continued_differs(st: xr.Dataset, base) -> float:
    """Largest relative difference between the spectrum of a three-k call (A(k) continued from the operator
    polynomial) and one assembly of the operator at each complex k (discretise with that k)."""
    worst = 0.0
    for k in K_COMPLEX[1:]:
        alone = ektdae.stability(base, k=[k], n=N, modes=4, functions=0, check=False)
        a = st.growth_rate.sel(k=k).values + 1j * st.frequency.sel(k=k).values
        b = alone.growth_rate.values[0] + 1j * alone.frequency.values[0]
        worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-2))))
    return worst


def test_the_polynomial_continuation_equals_the_assembly_at_complex_k(complex_spectrum, low_no_bed):
    """Three wavenumbers go through `OperatorPolynomial.at` (A0 + K A1 + K^2 A2), one through `discretise` at
    that k: the two share the generated coefficients, not the polynomial in K."""
    assert _continued_differs(complex_spectrum, low_no_bed) < 1e-9


def test_mutant_continuation_with_k_for_i_k_is_caught(low_no_bed, monkeypatch):
    """The check above fails on a continuation that uses K = k instead of K = i k (right at real k = 0 only)."""
    right = polynomial.OperatorPolynomial.at

    def wrong(self, k):
        return right(self, -1j * k)  # K = i (-i k) = k

    monkeypatch.setattr(polynomial.OperatorPolynomial, "at", wrong)
    st = ektdae.stability(low_no_bed, k=K_COMPLEX, n=N, modes=4, functions=0, check=False)
    assert _continued_differs(st, low_no_bed) > 1e-3


def test_real_k_given_as_complex_is_the_real_path_bit_for_bit(low_no_bed):
    a = ektdae.stability(low_no_bed, k=[0.0, 0.03, 0.1], n=N, modes=4, functions=1)
    b = ektdae.stability(low_no_bed, k=np.array([0.0, 0.03, 0.1]) + 0j, n=N, modes=4, functions=1)
    assert b["k"].dtype.kind == "f"
    for name in ("growth_rate", "frequency", "phase_speed", "mass_content", "nu_mode_re", "growth_rate_fine"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


@pytest.mark.parametrize(
    ("k", "named"),
    [([0.01, complex(np.nan, 1.0)], "k = "), ([complex(0.0, np.inf)], "k = "), ([-0.01 + 0.01j], "Re k >= 0")],
)
def test_bad_complex_k_is_named(low_no_bed, k, named):
    with pytest.raises(ValueError, match=named):
        ektdae.stability(low_no_bed, k=k, n=N)


def _round_trip_equal(st: xr.Dataset, back: xr.Dataset) -> bool:
    return back["k"].dtype == st["k"].dtype and all(
        np.array_equal(st[v].values, back[v].values, equal_nan=True) for v in ("k", "growth_rate", "phase_speed")
    )


def test_a_complex_k_dataset_round_trips_through_netcdf(complex_spectrum, tmp_path):
    """write_netcdf (and to_netcdf with auto_complex=True) store complex k as the netCDF4 library's compound
    type; ektdae.open_dataset reads it back as complex, equal to what was written."""
    st = complex_spectrum
    write_netcdf(st, tmp_path / "a.nc")
    st.to_netcdf(tmp_path / "b.nc", auto_complex=True)
    for name in ("a.nc", "b.nc"):
        back = ektdae.open_dataset(tmp_path / name)
        assert back.attrs["ektdae_kind"] == "stability" and _round_trip_equal(st, back)
    with pytest.raises(ValueError, match="auto_complex"):  # plain to_netcdf refuses complex data, says how
        st.to_netcdf(tmp_path / "c.nc")


def test_mutant_reader_without_auto_complex_fails_the_round_trip(complex_spectrum, tmp_path):
    write_netcdf(complex_spectrum, tmp_path / "a.nc")
    with xr.open_dataset(tmp_path / "a.nc", engine="netcdf4") as raw:  # the compound type as a record array
        assert not _round_trip_equal(complex_spectrum, raw.load())
