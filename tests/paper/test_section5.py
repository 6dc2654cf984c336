"""Section 5 of the paper: critical volume fractions and the comparison with DEM (section 5.1, figure 10).

Section 5.1 uses mu = 0.5, e_n = 0.7, k_n = 1.2e6 at R = 20 and quotes nu_bar_total = 0.608, 0.612, 0.616
for Q = 147, 105, 65. The paper does not state its interface offset; these runs use eps_i = 1e-5 (not tuned
to the paper). The solutions are pinned to docs/model.md's table at its printed precision (nu_bar to 4
decimals, h2 to 2, the jump to 0.1 %; printed by docs/tools/offset_table.py), and their distance
below the paper to the range that table shows. A check at abs = 0.01 of the paper's values, wider than their
spread (0.008), would pass one value for all three flows. Run with -s to see the values.
"""

from __future__ import annotations

import pytest

import ektdae
from ektdae import Params

SECTION_51 = Params(mu=0.5, e_n=0.7, k_n=1.2e6, eps_i=1e-5)
R_51 = 20.0
#: (Q, nu_bar_total quoted in the caption of figure 10)
CASES_51 = [(147.0, 0.608), (105.0, 0.612), (65.0, 0.616)]
#: Q -> (nu_bar, h2, pressure jump in %) at eps_i = 1e-5: docs/model.md, "Results against the paper (section 5.1)"
DOCS_TABLE = {147.0: (0.5998, 10.48, 10.7), 105.0: (0.6051, 11.14, 10.3), 65.0: (0.6135, 12.55, 9.4)}


@pytest.mark.parametrize(("mu", "nu_c"), [(0.5, 0.5929), (0.32, 0.6003), (0.1105, 0.6211)])
def test_critical_volume_fraction(mu, nu_c):
    # ERRATA 3: nu_c = 0.587 + 0.056 exp(-4.5 mu), as printed, reproduces the quoted values
    assert Params(mu=mu).nu_c == pytest.approx(nu_c, abs=5e-5)


@pytest.fixture(scope="module")
def section_51():
    out = {}
    for Q, _ in CASES_51:
        out[Q] = ektdae.solve(R_51, Q=Q, params=SECTION_51, branch="high")
    print(f"\nsection 5.1 (mu = 0.5, e_n = 0.7, k_n = 1.2e6, R = 20, eps_i = {SECTION_51.eps_i:g}):")
    for Q, nu_paper in CASES_51:
        ds = out[Q]
        print(
            f"  Q = {Q:5.0f}: p = {float(ds['p']):.5f}, p_bed = {float(ds['p_bed']):.5f}, h2 = {float(ds['h2']):.4f}, "
            f"nu_bar = {float(ds['nu_bar']):.5f} (paper {nu_paper}), pressure_jump = {float(ds['pressure_jump']):.4f}"
        )
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("Q", "nu_paper"), CASES_51)
def test_section_51_dem_comparison(section_51, Q, nu_paper):
    ds = section_51[Q]
    assert ds.attrs["residual_max"] < 1e-8
    assert float(ds["Q"]) == pytest.approx(Q, rel=1e-8)
    assert int(ds["has_bed"]) == 1
    nu_bar, h2, jump = DOCS_TABLE[Q]
    assert float(ds["nu_bar"]) == pytest.approx(nu_bar, abs=5e-5)
    assert float(ds["h2"]) == pytest.approx(h2, abs=5e-3)
    assert 100 * float(ds["pressure_jump"]) == pytest.approx(jump, abs=0.05)
    assert 0.002 < nu_paper - float(ds["nu_bar"]) < 0.009  # below the paper, as the table shows (0.0025-0.0082)


@pytest.mark.slow
def test_section_51_trends(section_51):
    # smaller flow rate: denser, higher pressure, wider bed (figure 10 and section 5)
    dss = [section_51[Q] for Q, _ in CASES_51]  # decreasing Q
    nu = [float(d["nu_bar"]) for d in dss]
    p = [float(d["p"]) for d in dss]
    h2 = [float(d["h2"]) for d in dss]
    assert nu[0] < nu[1] < nu[2]
    assert p[0] < p[1] < p[2]
    assert h2[0] < h2[1] < h2[2]


def test_lower_restitution_lowers_the_dense_pressure_at_fixed_Q():
    """Figure 9's trend at one flow rate (REPORT.md measures it on the three traces of figure 9)."""
    a = ektdae.solve(14.0, Q=150.0, branch="high")
    b = ektdae.solve(14.0, Q=150.0, branch="high", params=ektdae.Params(e_n=0.75))
    assert float(b.p) < float(a.p)
