"""docs/stability.md's results at R = 14, Q = 150, read from the page and checked at their printed precision.

The table "Results at R = 14, Q = 150" (the least stable mode of both parities per k: growth rate, phase speed,
parity, and the Dataset's verdict) and the long-wave claims below it: both branches grow at small k, the mass
mode's growth rate is D k^2 with D = 5.7e3 (low) and 3.6e5 (high) at k = 1e-5, its phase speed +72.7 and -176.7
at k = 1e-6; and "The bed surface": the steady pressure jump there and the high branch's growth rate at k = 0.1
with the x-component and with the tangential component of the traction continuous. A number printed with m
digits after the point is checked to half a unit of its last digit.
"""

from __future__ import annotations

import re
from pathlib import Path

import mutants
import numpy as np
import pytest
import scipy.linalg as sla

import ektdae
from ektdae.stability import base_state, discretise, reduce
from ektdae.stability.spectrum import one_blas_thread

DOC = Path(__file__).resolve().parents[2] / "docs" / "stability.md"
NUMBER = r"[+-]?\d+(?:\.\d+)?(?:e[+-]?\d+)?"


def table_rows() -> list[dict]:
    """The rows of the results table: branch, k and the printed growth rate, phase speed, parity, verdict."""
    text = DOC.read_text()
    body = text[text.index("## Results at R = 14, Q = 150") :].split("\n\n")[1:3]
    lines = [ln for ln in "\n".join(body).splitlines() if ln.startswith("|") and not ln.startswith("|---")]
    rows, branch = [], None
    for line in lines[1:]:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip("|"))]  # (\| is a printed bar)
        branch = cells[0].split()[0] if cells[0] else branch
        rows.append(dict(branch=branch, k=float(cells[1]), growth=cells[2], speed=cells[3], parity=cells[4],
                         verdict=cells[5]))  # fmt: skip
    return rows


def printed(value: float, text: str) -> bool:
    """Whether value rounds to the number printed as `text` (half a unit of its last digit)."""
    mantissa, _, exponent = text.lstrip("+").partition("e")
    digits = len(mantissa.split(".")[1]) if "." in mantissa else 0
    unit = 10.0 ** (-digits) * 10.0 ** (int(exponent) if exponent else 0)
    return abs(value - float(text)) <= 0.5 * unit * (1 + 1e-9)


ROWS = table_rows()
K = sorted({row["k"] for row in ROWS} | {1e-6, 1e-5})


@pytest.fixture(scope="module")
def spectra(paper_flows):
    return {b: ektdae.stability(ds, k=K, modes=6, functions=0, check=True) for b, ds in paper_flows.items()}


def test_the_table_is_read():
    assert len(ROWS) == 10 and {r["branch"] for r in ROWS} == {"low", "high"}
    assert [r["k"] for r in ROWS] == [0.0, 1e-3, 0.01, 0.1, 1.0] * 2


@pytest.mark.parametrize("row", ROWS, ids=lambda r: f"{r['branch']}-k{r['k']}")
def test_a_row_of_the_results_table(spectra, row):
    st = spectra[row["branch"]].sel(k=row["k"])
    g, c, parity = float(st.growth_rate[0]), float(st.phase_speed[0]), str(st.parity.values[0])
    growth = row["growth"]
    if growth.startswith("\\|sigma\\| <"):
        assert abs(complex(g, float(st.frequency[0]))) < float(re.findall(NUMBER, growth)[0])
    else:
        assert printed(g, re.match(NUMBER, growth).group()), (g, growth)
        if "frequency" in growth:
            assert printed(abs(float(st.frequency[0])), re.findall(NUMBER, growth.split("frequency")[1])[0])
    if row["speed"] != "-":
        assert printed(c, row["speed"]), (c, row["speed"])
    if row["parity"] == "either":  # the least stable modes of both parities are the same (to 1e-6)
        other = st.where(st.parity != parity, drop=True)
        assert abs(float(other.growth_rate[0]) - g) < 1e-6 * abs(g)
    else:
        assert parity == row["parity"]
    assert str(st.verdict.values) == row["verdict"]  # the Dataset's: unresolved where n and 1.5 n disagree


def _mass_mode(st, k: float) -> tuple[float, float]:
    """Growth rate and phase speed of the symmetric mode that carries mass at k."""
    row = st.sel(k=k)
    content = np.where(row["parity"].values == "symmetric", row["mass_content"].values, -1.0)
    i = int(np.nanargmax(content))
    return float(row.growth_rate[i]), float(row.phase_speed[i])


@pytest.mark.parametrize(("branch", "D", "c0"), [("low", "5.7e3", "+72.7"), ("high", "3.6e5", "-176.7")])
def test_both_branches_are_long_wave_unstable(spectra, branch, D, c0):
    """The least stable mode grows at every k from 1e-6 to 0.01; at k = 1e-6 and 1e-5 it is the mass mode (or,
    on the high branch, the antisymmetric oscillation, with the mass mode growing too), which grows like D k^2
    at k = 1e-5 and travels at dQ/dM (its phase speed at k = 1e-6)."""
    st = spectra[branch]
    for k in (1e-6, 1e-5, 1e-3, 0.01):
        assert float(st.sel(k=k).growth_rate[0]) > 0, (branch, k)
    for k in (1e-6, 1e-5):
        assert _mass_mode(st, k)[0] > 0, (branch, k)
    assert printed(_mass_mode(st, 1e-5)[0] / 1e-10, D)
    assert printed(_mass_mode(st, 1e-6)[1], c0)


def test_printed_precision_is_half_a_unit_of_the_last_digit():
    """The comparison can fail: a value a unit of the last digit away from the printed one does."""
    assert printed(3.314e-3, "+3.31e-3") and printed(3.306e-3, "3.31e-3") and not printed(3.316e-3, "3.31e-3")
    assert printed(-85.654, "-85.65") and not printed(-85.656, "-85.65") and not printed(0.19185, "+0.1917")


#: "The bed surface": the pressure jump and the two growth rates, as the page prints them (spaces joined).
TRACTION = re.compile(rf"jump is large, ({NUMBER}) % of p_bed on the high branch at R = 14, Q = 150 .*?"
                      rf"depends on the choice: ({NUMBER}) with the x-component, ({NUMBER}) with the tangential one")


def test_the_traction_at_the_bed_surface_is_a_choice_that_moves_the_high_branch(paper_flows):
    """The steady pressure jump (p_bed - p_coll) / p_bed at the bed surface, and the least stable growth rate
    (both parities) at k = 0.1 with the operator's x-component of the traction continuous and with the tangential
    component (its term i k eta (p_bed - p_coll) dropped: `mutants.surface_pressure_term`)."""
    jump, x_component, tangential = TRACTION.search(" ".join(DOC.read_text().split())).groups()
    base = base_state(paper_flows["high"], 32)
    surface = next(j for j in range(len(base.regions) - 1) if base.regions[j].region != base.regions[j + 1].region)
    p_bed, p_coll = base.regions[surface].args["p"][-1], base.regions[surface + 1].args["p"][0]
    assert printed(100 * (p_bed - p_coll) / p_bed, jump)
    for factor, text in ((1.0, x_component), (0.0, tangential)):
        growth = []
        for parity in ("symmetric", "antisymmetric"):
            disc = mutants.surface_pressure_term(base, discretise(base, 0.1, parity), factor)
            with one_blas_thread():  # (a small dense solve: threads only contend)
                growth.append(float(np.max(sla.eigvals(reduce(disc).M).real)))
        assert printed(max(growth), text), (factor, growth, text)
