"""Every closure variant: finite spectra, the mass mode at k = 0, long waves at dQ/dM, resolution (issue 17, 5)."""

from __future__ import annotations

import numpy as np
import pytest

import ektdae
from ektdae import _generated

R, P = 8.0, 6.0  # a small fully collisional chute, quick to solve in every variant


@pytest.mark.parametrize("model", list(_generated.MODELS))
def test_variant_spectra(model, solve_at, dQ_dM):
    ds = solve_at(R, P, model)
    k = 1e-6
    st = ektdae.stability(ds, k=[0.0, k], n=24, parity="symmetric", modes=5, functions=0)
    assert np.all(np.isfinite(st.growth_rate.values)) and np.all(np.isfinite(st.frequency.values))
    assert st.attrs["converged"] == 1, st.resolution_difference.values
    sigma0 = st.growth_rate.sel(k=0.0).values + 1j * st.frequency.sel(k=0.0).values
    assert np.min(np.abs(sigma0)) < 1e-8
    c = dQ_dM(ds, model, warm="torquato" not in model)  # through Torquato's kink a cold solve is faster (conftest)
    i = int(np.argmin(np.abs(st.frequency.sel(k=k).values + k * c)))
    assert abs(float(st.phase_speed.sel(k=k)[i]) / c - 1.0) < 1e-4
