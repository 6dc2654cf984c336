"""Print the table of docs/model.md, "The interface offset and its limit": the paper's flows at fixed offsets
and at the limit eps_i -> 0 (not a test; about a minute).

    .venv/bin/python docs/tools/offset_table.py
"""

from __future__ import annotations

import ektdae

MAT_51 = {"mu": 0.5, "e_n": 0.7, "k_n": 1.2e6}
CASES = (  # (label, R, Q, material)
    ("5.1, Q = 147", 20.0, 147.0, MAT_51),
    ("5.1, Q = 105", 20.0, 105.0, MAT_51),
    ("5.1, Q = 65", 20.0, 65.0, MAT_51),
    ("defaults R = 14, Q = 150", 14.0, 150.0, {}),
    ("defaults R = 14, Q = 245 (thin bed)", 14.0, 245.0, {}),
    ("defaults R = 20, Q = 300", 20.0, 300.0, {}),
)
OFFSETS = (1e-5, 3e-6, 0.0)


def main() -> None:
    print("| flow | eps_i | p | nu_bar | h2 | pressure jump | offset at the surface |")
    print("|---|---|---|---|---|---|---|")
    for label, R, Q, mat in CASES:
        for eps_i in OFFSETS:
            d = ektdae.solve(R, Q=Q, params=ektdae.Params(eps_i=eps_i, **mat))
            e = "-> 0 (limit)" if eps_i == 0 else f"{eps_i:g}"
            cells = [label, e, f"{float(d.p):.4f}", f"{float(d.nu_bar):.5f}", f"{float(d.h2):.3f}"]
            cells += [f"{100 * float(d.pressure_jump):.1f} %", f"{float(d.interface_offset):.3g}"]
            print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
