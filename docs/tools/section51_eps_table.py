"""Print the table of section 5.1 against eps_i that docs/model.md shows (not a test; ~2-5 min).

    .venv/bin/python docs/tools/section51_eps_table.py
"""

from __future__ import annotations

import ektdae

PAPER = ((147.0, 0.608), (105.0, 0.612), (65.0, 0.616))  # (Q, the paper's nu_bar), section 5.1
EPS_I = (3e-6, 1e-5, 3e-5)


def main() -> None:
    print("| Q | paper nu_bar | " + " | ".join(f"eps_i = {e:g}" for e in EPS_I) + " |")
    print("|---" * (2 + len(EPS_I)) + "|")
    for Q, paper in PAPER:
        cells = []
        for eps_i in EPS_I:
            prm = ektdae.Params(mu=0.5, e_n=0.7, k_n=1.2e6, eps_i=eps_i)
            ds = ektdae.solve(20.0, Q=Q, params=prm)
            cells.append(f"{float(ds.nu_bar):.4f} (h2 {float(ds.h2):.2f}, jump {100 * float(ds.pressure_jump):.1f} %)")
        print(f"| {Q:g} | {paper} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
