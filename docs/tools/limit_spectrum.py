"""Print the measurements of docs/stability.md, "At the offset's limit": the spectrum that `ektdae.stability`
extrapolates to eps_i = 0 for the bed of R = 14, Q = 150 (high branch, n = 32), the short-wave mode at offsets
nearer the limit, the open-flow analysis at two fixed offsets and dQ/dM of the limit's family (not a test; about
four minutes).

    .venv/bin/python docs/tools/limit_spectrum.py
"""

from __future__ import annotations

import ektdae

R, Q = 14.0, 150.0
KS = [0.0, 1e-6, 1e-3, 1e-2, 0.1]


def main() -> None:
    limit = ektdae.solve(R, Q=Q, params=ektdae.Params(eps_i=0.0), branch="high")
    p, offset = float(limit.p), float(limit.interface_offset)
    a, b = (ektdae.solve(R, p=p * (1 + h), params=ektdae.Params(eps_i=0.0), guess=limit) for h in (1e-4, -1e-4))
    print(f"limit: p = {p:.6f}, offset at the surface {offset:.4g}, dQ/dM = "
          f"{(float(a.Q) - float(b.Q)) / (float(b.s[-1]) - float(a.s[-1])):.3f}")  # fmt: skip
    st = ektdae.stability(limit, k=KS, parity="both", modes=4, functions=0, check=True)
    print("offsets", st.attrs["limit_offsets"], "pieces (nearest state)", st.attrs["degrees"])
    for k in KS:
        s = st.sel(k=k)
        print(f"k = {k:g}: verdict {s.verdict.item()}")
        for j in range(st.sizes["mode"]):
            at = " / ".join(f"{g:.7g}" for g in s.growth_rate_offsets.values[j])
            speed = f", phase speed {float(s.phase_speed[j]):.2f}" if k > 0 else ""
            print(f"  {s.parity.values[j]:>13} {float(s.growth_rate[j]):+.7g} {float(s.frequency[j]):+.5g}i "
                  f"+- {float(s.limit_error[j]):.1e} (known {int(s.limit_known[j])}){speed}; at the offsets {at}")
    for factor in (1.05, 1.02):
        fixed = ektdae.solve(R, p=p, params=ektdae.Params(eps_i=factor * offset), guess=limit)
        # one k per call (the operator assembled at k): at 1.02 times the offset (sr = 0.02 at the surface, below
        # where the layer's pieces resolve) the polynomial in k of a three-k call has spurious modes
        rates = {k: ektdae.stability(fixed, k=[k], n=48, parity="symmetric", modes=1, functions=0, check=False)
                 for k in (1e-3, 1e-2, 0.1)}  # fmt: skip
        print(f"offset {factor:g} x the limit's (n = 48): least stable growth rate",
              ", ".join(f"{float(r.growth_rate.values[0, 0]):.7g} at k = {k:g}" for k, r in rates.items()))
    for factor in (1.4, 1.1):  # the open-flow analysis near the limit (about 80 s each)
        fixed = ektdae.solve(R, p=p, params=ektdae.Params(eps_i=factor * offset), guess=limit)
        a = ektdae.absolute_instability(fixed)
        print(f"offset {factor:g} x the limit's: absolute_instability regime {str(a.regime.values)!r}, k0 "
              f"{complex(a.k0.values):.5g}, largest temporal growth {float(a.max_growth_rate):.4g} at k = "
              f"{complex(a.k_max_growth.values).real:.4g}")  # fmt: skip
    default = ektdae.stability(ektdae.solve(R, Q=Q, branch="high"), k=[0.0], parity="antisymmetric", modes=1,
                               functions=0, check=False)  # fmt: skip
    sigma = complex(default.growth_rate.values[0, 0], default.frequency.values[0, 0])
    print(f"eps_i = 1e-5: the least stable antisymmetric mode at k = 0 {sigma:.5g}")


if __name__ == "__main__":
    main()
