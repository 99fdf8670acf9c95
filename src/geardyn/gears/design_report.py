"""The design-map section of a report: the map, its danger zones, curves and robustness as
Markdown (``report_section``)."""

from __future__ import annotations

import json

import numpy as np

from ..diagram.runlog import run_record
from .design_rows import RESPONSES


def report_section(ds, zones, *, curves=None, robustness=None, figures=()) -> str:
    """A short markdown section: the design, the map's content, the danger zones."""
    a = ds.attrs
    lines = ["## Design map and danger zones", ""]
    res = (f"Omega = 1 at {a['rpm_resonance']:.0f} rpm (omega_n = {a['omega_n_rad_s']:.0f} "
           f"rad/s, the speed scale; the linear mesh resonance is at Omega = sqrt(cos beta))")
    if a.get("model", "seed") == "geometric":
        grade = a.get("accuracy_grade")
        flanks = ("perfect flanks" if grade is None or grade == "none" else
                  f"ISO 1328-1 grade-{grade} pitch and profile deviations")
        if "accuracy_grade" not in a:
            flanks = "the flank modifications and deviations it was given"
        lines.append(f"Model: stiffness and transmission error from the geometry "
                     f"({a['model_class']}, geardyn.gears.te.geometric_model: the thin-slice "
                     f"loaded contact with {flanks}), {a['harmonics']} harmonics of the loaded "
                     f"mesh stiffness and of the kinematic TE; mesh stiffness Km "
                     f"{a['Km_N_per_m']:.4g} N/m ({a.get('stiffness_ratio', 1.0):.3f} of the ISO "
                     f"6336-1 value at this load), mean kinematic TE "
                     f"{a.get('error_mean_um', 0.0):.3g} um.")
        st = json.loads(a["stiffness"])
        er = json.loads(a["error"])
        lines.append(f"Operating point: torque {a['torque_Nm']:g} N m, damping ratio "
                     f"{a['zeta']:g}, design backlash {a['design_backlash_um']:g} um "
                     f"({a['backlash_kind']}); bc = {a['bc_um']:g} um (the operating point's "
                     f"transmission-error amplitude is not used: the TE is the geometry's). "
                     f"Dimensionless: Wm = {a['Wm']:.4g}, zeta = {a['zeta']:g}, beta = "
                     f"{a['beta_deg']:.4g} deg, stiffness harmonics chi_j = "
                     f"{', '.join(f'{h[0]:.4g}' for h in st)}, TE harmonics We_j = "
                     f"{', '.join(f'{h[0]:.4g}' for h in er)} (phases in the map's attributes); "
                     f"{res}.")
    else:
        lines.append("Model: the seed's one-harmonic gear-pair model (GearModel).")
        lines.append(f"Operating point: torque {a['torque_Nm']:g} N m, transmission-error "
                     f"amplitude {a['te_amplitude_um']:g} um, damping ratio {a['zeta']:g}, "
                     f"design backlash {a['design_backlash_um']:g} um ({a['backlash_kind']}); "
                     f"bc = {a['bc_um']:g} um. Dimensionless: Wm = {a['Wm']:.4g}, We = "
                     f"{a['We']:.4g}, chi = {a['chi']:.4g}, zeta = {a['zeta']:g}, beta = "
                     f"{a['beta_deg']:.4g} deg; {res}.")
    lines.append("")
    rpm = ds["rpm"].values
    bl = ds["backlash_um"].values
    lines.append(f"Map: {ds.sizes['Omega']} speeds {rpm[0]:.0f}-{rpm[-1]:.0f} rpm x "
                 f"{ds.sizes['b']} backlash values {bl[0]:g}-{bl[-1]:g} um, {a['n_ics']} initial "
                 f"conditions per point plus run-up and run-down sweeps "
                 f"({a['points']} points{_run_text(ds)}).")
    total = ds.sizes["Omega"] * ds.sizes["b"]
    shares = ", ".join(f"{name} {np.mean(ds['response'].values == k) * 100:.0f} %"
                       for k, name in enumerate(RESPONSES)
                       if np.any(ds["response"].values == k))
    lines.append(f"Dominant response over the map: {shares}; coexisting attractors at "
                 f"{int(ds['coexistence'].values.sum())} of {total} points, chaos reachable at "
                 f"{int(ds['chaos'].values.sum())}.")
    lines.append("")
    lines.append(f"Danger zones at the design backlash ({a['design_backlash_um']:g} um):")
    lines.append("")
    if not zones:
        lines.append("none on this grid.")
    else:
        lines.append("| from [rpm] | to [rpm] | band [rpm] | Omega | reasons |")
        lines.append("|---|---|---|---|---|")
        for z in zones:
            lines.append(f"| {z.rpm_lo:.0f} | {z.rpm_hi:.0f} | {z.band_lo:.0f}-{z.band_hi:.0f} "
                         f"| {z.omega_lo:.3f}-{z.omega_hi:.3f} | {', '.join(z.reasons)} |")
    if curves is not None and curves.sizes.get("point", 0):
        lines.append("")
        kinds = {}
        for k in curves["kind"].values:
            kinds[str(k)] = kinds.get(str(k), 0) + 1
        lines.append("Bifurcation curves (continuation of the period-1 branch per backlash): "
                     + ", ".join(f"{v} {k}" for k, v in sorted(kinds.items())) + " points.")
    if robustness is not None:
        lines.append("")
        for r in robustness["rpm"].values:
            row = robustness.sel(rpm=r)
            lines.append(f"Basin robustness at {r:.0f} rpm: desired attractor "
                         f"{str(row['desired'].values) or '-'}, basin share of the window "
                         f"{float(row['basin_fraction']):.2f}, robust radius "
                         f"{float(row['robust_radius']):g} (x bc = "
                         f"{float(row['robust_radius']) * robustness.attrs['bc_um']:.3g} um).")
    if figures:
        lines.append("")
        lines.extend(f"![{f}]({f})" for f in figures)
    lines.append("")
    return "\n".join(lines)


def _run_text(ds) -> str:
    """``", <seconds> s, scheduler <name>"`` from the map's run record (``run_record``), empty
    for a map read from a file (which has none)."""
    rec = run_record(ds)
    if "compute_seconds" not in rec:
        return ""
    return f", {rec['compute_seconds']:.1f} s, scheduler {rec['scheduler']}"
