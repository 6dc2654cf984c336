"""The one-screen summaries of a solve and a trace (printed by `solve`, `trace` and `info`)."""

from __future__ import annotations

import math


def params_line(ds) -> str:
    from ..results.dataset import params_of

    pp = params_of(ds)
    return (
        f"  params: model = {pp.model}, e_n = {pp.e_n:g}, mu = {pp.mu:g}, k_n = {pp.k_n:g}, "
        f"theta = {pp.theta:.4f}, nu_c = {pp.nu_c:.4f}, eps_i = {pp.eps_i:g}"
    )


def solve_summary(ds) -> str:
    """A one-screen summary of a solve Dataset (or of the `record.Record` it is made from)."""
    a = ds.attrs
    bed = bool(int(ds["has_bed"]))
    lines = [
        f"ektdae {a.get('ektdae_version', '?')} solve: R = {a['R']:g}, branch = {a.get('branch', '?')}, "
        f"{'with an erodible bed' if bed else 'fully collisional'}",
        params_line(ds),
        f"  wall pressure p     = {float(ds['p']):.6g}",
        f"  flow rate Q         = {float(ds['Q']):.6g}",
        f"  collisional width h1= {float(ds['h1']):.6g}",
        f"  bed width h2        = {float(ds['h2']):.6g}",
        f"  mean nu_bar         = {float(ds['nu_bar']):.6g}",
        f"  u at centre / wall  = {float(ds['u_centre']):.6g} / {float(ds['u_slip']):.6g}",
    ]
    if bed:
        lines.append(
            f"  bed pressure p_bed  = {float(ds['p_bed']):.6g} (jump {100 * float(ds['pressure_jump']):.2f} % at eps_i)"
        )
    lines.append(
        f"  max residual {float(a.get('residual_max', math.nan)):.2e}, "
        f"wall time {float(a.get('wall_time_s', math.nan)):.1f} s"
    )
    return "\n".join(lines)


def trace_summary(ds) -> str:
    """A one-screen summary of a trace Dataset: points, fold, bed onset, stop reason."""
    a = ds.attrs
    n = ds.sizes.get("point", 0)
    n_bed = int(ds["has_bed"].sum()) if "has_bed" in ds else 0
    lines = [
        f"ektdae {a.get('ektdae_version', '?')} trace: R = {a['R']:g}, {n} points ({n_bed} with an erodible bed)",
        params_line(ds),
    ]
    if n:
        lines.append(
            f"  p from {float(ds.p.min()):.6g} to {float(ds.p.max()):.6g}, Q from {float(ds.Q.min()):.6g} "
            f"to {float(ds.Q.max()):.6g}"
        )
    if math.isfinite(float(ds.Q_max)):
        lines.append(f"  fold: Q_max = {float(ds.Q_max):.8g} at p = {float(ds.p_fold):.8g}")
    else:
        lines.append("  fold: not reached")
    if math.isfinite(float(ds.p_onset)):
        lines.append(f"  bed onset: p = {float(ds.p_onset):.8g}, Q = {float(ds.Q_onset):.8g}")
    else:
        lines.append("  bed onset: not reached")
    lines.append(f"  stopped: {a.get('stop_reason', '?')}; wall time {float(a.get('wall_time_s', math.nan)):.1f} s")
    return "\n".join(lines)


def plane_shear_summary(ds) -> str:
    """A one-screen summary of a plane-shear Dataset (printed by `solve --geometry plane-shear` and `info`)."""
    a = ds.attrs
    imposed = a["wall"] != "bumpy"
    wall = f"imposed wall u = {a['wall_u']:g} U, T = {a['wall_T']:g} U^2" if imposed else "Richman's bumpy wall"
    return "\n".join([
        f"ektdae {a.get('ektdae_version', '?')} plane shear: H = {a['H']:g} d, nu_mean = {a['nu_mean']:g}, {wall}",
        params_line(ds).replace(f", eps_i = {float(a.get('param_eps_i', math.nan)):g}", ""),
        "  units: lengths d, densities rho_s, velocities U (the walls move at -U/2 and +U/2)",
        f"  pressure p          = {float(ds['p']):.6g}",
        f"  shear stress s      = {float(ds['s_wall']):.6g} (s/p = {float(ds['stress_ratio']):.6g})",
        f"  nu centre / mean    = {float(ds['nu_centre']):.6g} / {float(ds['nu_mean_solution']):.6g}",
        f"  u / T at the wall   = {float(ds['u_wall']):.6g} / {float(ds['T_wall']):.6g} (slip {float(ds['slip']):.6g})",
        f"  max residual {float(a.get('residual_max', math.nan)):.2e}, {a.get('segments', '?')} segments, "
        f"wall time {float(a.get('wall_time_s', math.nan)):.1f} s",
    ])  # fmt: skip


def result_summary(ds) -> str:
    """A summary of a result of any other kind (absolute-instability, spatial-growth, ...): its kind and base,
    its parameters, its dimensions and its 0-d values."""
    a = ds.attrs
    base = f" of a {a['base_kind']}" if "base_kind" in a else ""
    R = f", R = {float(a['R']):g}" if "R" in a else ""
    lines = [f"ektdae {a.get('ektdae_version', '?')} {a['ektdae_kind']}{base}{R}"]
    if any(k.startswith("param_") for k in a):
        lines.append(params_line(ds))
    if ds.sizes:
        lines.append("  dimensions: " + ", ".join(f"{d} ({n})" for d, n in ds.sizes.items()))
    for name, var in ds.data_vars.items():
        if var.ndim == 0:
            value = var.values.item()
            shown = value if isinstance(value, str) else f"{value:.6g}"
            lines.append(f"  {name:24s}= {shown}")
    return "\n".join(lines)
