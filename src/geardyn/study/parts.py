"""The parts of a study: thin wrappers around the study drivers of the other packages.

Each runner takes ``(part, work_dir, progress)``, writes its files into ``work_dir`` and returns
``(results, files)``: ``results`` is a JSON-able summary of the numbers the claims and the
report need (deterministic: no timings), ``files`` the paths (relative to ``work_dir``) it
wrote.  The drivers used:

* ``figure1``: ``geardyn.diagram.study.run_figure1`` (one b per part; resumable chunk store);
* ``continuation``: ``geardyn.continuation.study.run_continuation_study`` (one b per part);
  the Figure-2 diagram is also re-drawn in every requested format (the driver writes PNG);
* ``basins``: ``geardyn.basins.study.run_basin_study`` (one interval per part); the seed's
  trend claims are checked here with ``geardyn.basins.study.check_trend`` for whatever Omega
  values the interval has (the driver checks them only at the seed's exact values);
* ``phi_comparison``: the period-1 continuation and a coarse diagram for the alternative phase
  and the model's phase (``geardyn.continuation`` and ``geardyn.bifurcation_diagram``);
* ``bifurcation_set``: ``geardyn.continuation.curves.bifurcation_set`` in (Omega, b) of the
  period-1 (and period-2) orbits (every curve saved, its codimension-2 points tabulated),
  a coarse ``parameter_plane`` under them with ``plane_boundaries`` (do the curves lie on its
  region boundaries), ``plot_curves`` over the plane and ``plot_curves_physical`` (rpm x um
  for the Table 2 pair) drawn, and
  ``geardyn.continuation.sensitivities`` of every located event of the period-1 branch at
  ``sensitivity_b`` (the fault fingerprints; a point that cannot be differentiated, e.g. a
  non-smooth fold, is recorded as refused with the reason);
* ``seed_vs_geometry``: ``geardyn.gears.compare.compare_with_seed`` for the seed's Table 2 pair
  (``HelicalPair.seed_table2``, ISO 1328-1 deviations of ``grade``) over ``rpm_points`` speeds
  (both diagrams stored, ``plot_comparison`` drawn in every format).
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from ..storage import write_zarr

#: parts whose work directory holds resumable stores (kept when a killed run restarts)
RESUMABLE = ("figure1", "phi_comparison")

#: windows between chaotic values narrower than this are merged (as in geardyn.diagram.study)
CHAOS_MERGE = 0.005


def _model(settings, **changes):
    from ..models.gear import GearModel

    m = settings["model"]
    return GearModel(**{**m, **changes})


def _records(df) -> list[dict]:
    """A DataFrame as JSON records (NaN -> None)."""
    return json.loads(df.to_json(orient="records", double_precision=15))


def _rel(work: Path, paths) -> list[str]:
    work = Path(work).resolve()
    out = []
    for p in paths:
        p = Path(p)  # the drivers get an absolute work directory, so they return absolute paths
        out.append(str(p.resolve().relative_to(work)) if p.is_absolute() else str(p))
    return out


def _diagram_summary(ds) -> dict:
    from ..diagram.census import hysteresis_intervals
    from ..diagram.events import chaos_intervals, sweep_events

    vals = ds[ds.attrs["param"]].values
    first_pd = None
    ev = sweep_events(ds, "up") if "up" in ds.attrs["sweeps"] else None
    if ev is not None and len(ev):
        pd_ = ev[(ev.kind == "PD") & ev["from"].str.startswith("1-")]
        if len(pd_):
            r = pd_.iloc[0]
            first_pd = {"at": float(r["at"]), "next": float(r["next"]),
                        "mid": 0.5 * (float(r["at"]) + float(r["next"])),
                        "from": str(r["from"]), "to": str(r["to"])}
    sweeps = [s for s in ("up", "down") if s in ds.attrs["sweeps"]]
    chaos_sw = []
    for s in sweeps:
        chaos_sw += _records(chaos_intervals(ds, s, merge_gap=CHAOS_MERGE))
    return {
        "values": int(vals.size),
        "step": float(np.median(np.diff(vals))) if vals.size > 1 else 0.0,
        "range": [float(vals[0]), float(vals[-1])],
        "chaos_any": _records(chaos_intervals(ds, "any", merge_gap=CHAOS_MERGE)),
        "chaos_sweeps": _merge_bands(chaos_sw),
        "hysteresis": _records(hysteresis_intervals(ds)),
        "first_pd_up": first_pd,
        "periods_integrated": int(ds.attrs.get("periods_integrated", 0)),
    }


def _merge_bands(rows) -> list[dict]:
    rows = sorted(rows, key=lambda r: r["lo"])
    out = []
    for r in rows:
        if out and r["lo"] <= out[-1]["hi"] + CHAOS_MERGE + 1e-12:
            out[-1]["hi"] = max(out[-1]["hi"], r["hi"])
            out[-1]["max_lle"] = max(out[-1]["max_lle"], r["max_lle"])
        else:
            out.append({"lo": r["lo"], "hi": r["hi"], "max_lle": r["max_lle"]})
    return out


# -- Figure 1 -------------------------------------------------------------------------------------
def run_figure1_part(part, work: Path, progress):
    from ..diagram.census import census_table
    from ..diagram.study import run_figure1

    s = part.settings
    b = float(s["b"])
    n_chunks = -(-s["resolution"] // s["chunk"])
    task = progress.task(f"Figure 1, b = {b:g}", total=n_chunks)

    def cb(ev):
        task.update(completed=ev.step + 1, total=ev.n_steps)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = run_figure1((b,), work, resolution=s["resolution"],
                        omega_range=tuple(s["omega_range"]), formats=tuple(s["formats"]),
                        resume=True, progress=cb, model=_model(s), save_datasets=True,
                        grid=tuple(s["grid"]), transient=s["transient"], record=s["record"],
                        lle_periods=s["lle_periods"], max_period=s["max_period"],
                        chunk=s["chunk"])
    task.done()
    ds = r["datasets"][b]
    tab = census_table(ds)
    vals = ds["Omega"].values
    near = {}
    for om in (0.56, 0.61, 0.65, 1.20, 1.22, 1.24):
        if vals[0] - 1e-9 <= om <= vals[-1] + 1e-9:
            v = float(vals[int(np.argmin(np.abs(vals - om)))])
            rows = tab[tab["Omega"] == v]
            near[f"{om:g}"] = {"Omega": v, "attractors": [
                {"label": str(x.label), "motion": str(x.motion), "period": int(x.period),
                 "basin_fraction": None if not math.isfinite(x.basin_fraction)
                 else float(x.basin_fraction), "lle": float(x.lle),
                 "in_up": bool(x.in_up), "in_down": bool(x.in_down)}
                for x in rows.itertuples()]}
    tag = f"b{b:g}"
    results = {
        "b": b, "model": s["model"],
        "claims": _records(r["claims"]),
        "diagram": _diagram_summary(ds),
        "census_at_basin_omegas": near,
        "n_attractor_rows": int(len(tab)),
        "figures": [f"figure1_{tag}.png"],
        "figure_files": _rel(work, r["figures"][b]),
        "tables": {"census": f"census_{tag}.csv", "hysteresis": f"hysteresis_{tag}.csv",
                   "events": "events.csv", "claims": "claims.csv"},
        "dataset": f"diagram_{tag}.zarr",
    }
    return results, _rel(work, r["files"])


# -- continuation (Figure 2) ----------------------------------------------------------------------
def branch_segments(br) -> list[dict]:
    """Maximal runs of one label along a branch with their parameter extent.

    Each run is extended to the located special points that bound it (the point between its
    last point and the next, or between the previous point and its first), so stability
    boundaries are at the located SN / PD values; a branch born at a period doubling starts at
    that point, so a run that starts right after the branch's first point includes it."""
    sps: dict[int, list] = {}
    for sp in br.special_points:
        sps.setdefault(int(sp.index), []).append(sp)
    x = np.asarray(br.param, dtype=float)
    out = []
    for i0, i1, lab in br.segments():
        vals = list(x[i0:i1 + 1])
        for sp in sps.get(i1, []) + sps.get(i0 - 1, []):
            vals.append(float(sp.value))
        if i0 == 1 and br.n > 1:
            vals.append(float(x[0]))
        out.append({"period": int(br.n), "label": lab, "stable": not lab.startswith("U"),
                    "lo": float(min(vals)), "hi": float(max(vals)), "points": i1 - i0 + 1})
    return out


def run_continuation_part(part, work: Path, progress):
    from ..continuation.study import run_continuation_study
    from ..continuation.table import special_point_rows
    from ..plots.branch import plot_branches

    s = part.settings
    b = float(s["b"])
    task = progress.task(f"continuation, b = {b:g} (periods <= {s['max_period']})")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run_continuation_study(_model(s), work, b_values=(b,),
                                     omega_range=tuple(s["omega_range"]),
                                     max_period=s["max_period"], verbose=False, step=s["step"],
                                     max_step=s["max_step"], max_points=s["max_points"])
    task.done()
    branches = res.branches[b]
    files = _rel(work, res.files[b])
    tag = f"b{b:g}".replace(".", "p")
    stem = work / f"continuation_{tag}"
    for fmt in s["formats"]:
        if fmt == "png":
            continue  # the driver wrote it
        plot_branches(branches, f"{stem}.{fmt}",
                      title=f"b = {b:g}: periodic orbits in Omega (stable solid, unstable "
                            f"dashed)")
        files.append(f"{stem.name}.{fmt}")
    rows = special_point_rows(branches)
    for r in rows:
        for k in ("grazing", "separation", "value"):
            r[k] = None if r[k] is None or not math.isfinite(r[k]) else float(r[k])
        r["located"] = bool(r["located"])
    info = []
    for k, br in enumerate(branches):
        info.append({"index": k, "period": int(br.n), "points": len(br),
                     "lo": float(np.min(br.param)), "hi": float(np.max(br.param)),
                     "end_reason": br.end_reason, "parent": br.parent,
                     "start_label": str(br.label[0]),
                     "first_stable_label": next((str(lab) for lab in br.label
                                                 if not str(lab).startswith("U")), None),
                     "segments": branch_segments(br),
                     "file": f"branch_{tag}_{k:02d}_P{br.n}.zarr"})
    results = {"b": b, "model": s["model"], "omega_range": s["omega_range"],
               "max_period": s["max_period"], "branches": info, "special_points": rows,
               "figures": [f"{stem.name}.png"],
               "tables": {"csv": f"bifurcations_{tag}.csv", "md": f"bifurcations_{tag}.md"}}
    return results, files


# -- basins (section 3.3) -------------------------------------------------------------------------
def run_basins_part(part, work: Path, progress):
    from ..basins.study import CLAIMS, check_trend, run_basin_study

    s = part.settings
    oms = [float(o) for o in s["omegas"]]
    name = s["interval"]
    task = progress.task(f"basins, interval {name} (Omega = "
                         f"{', '.join(f'{o:g}' for o in oms)}; {s['resolution'][0]} x "
                         f"{s['resolution'][1]})")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        st = run_basin_study(_model(s, b=float(s["b"])), oms, work,
                             resolution=tuple(s["resolution"]), method=s["method"],
                             window=tuple(tuple(w) for w in s["window"]),
                             cross_check_resolution=tuple(s["cross_check_resolution"]),
                             uncertainty_samples=s["uncertainty_samples"],
                             manifolds=s["manifolds"], formats=tuple(s["formats"]))
    task.done()
    by_om = {}
    for cont in st.continuations.values():
        for r in cont.results:
            by_om[float(r.model.Omega)] = r
    trends = []
    for claim, grp, select, direction in CLAIMS:
        if grp != name or len(oms) < 2:
            continue
        t = check_trend(claim, oms, [by_om[o] for o in oms], select, direction)
        trends.append(t.as_dict())
    n_cells = {f"{o:g}": int(by_om[o].grid.n_cells) for o in oms}
    figures, files = [], _rel(work, st.files)
    for o in oms:
        figures.append(f"basins_Omega_{o:.3f}".replace(".", "p") + ".png")
    evo = sorted({Path(f).stem for f in files if Path(f).name.startswith("evolution_")})
    figures += [f"{e}.png" for e in evo]

    def _clean(x):
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {k: _clean(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [_clean(v) for v in x]
        if isinstance(x, np.floating | np.integer):
            return _clean(x.item())
        return x

    results = {"b": float(s["b"]), "interval": name, "omegas": oms, "model": s["model"],
               "resolution": s["resolution"], "method": s["method"], "window": s["window"],
               "manifolds": bool(s["manifolds"]),
               "census": _clean({f"{k:g}": v for k, v in st.census.items()}),
               "saddles": _clean({f"{k:g}": v for k, v in st.saddles.items()}),
               "cross_check": _clean({f"{k:g}": {kk: vv for kk, vv in v.items()
                                                 if kk != "recurrence_census"}
                                      for k, v in st.cross_check.items()}),
               "boundary": _clean({f"{k:g}": {kk: v[kk] for kk in ("Sb", "Sbb", "alpha",
                                                                   "alpha_se", "dimension")}
                                   for k, v in st.boundary.items()}),
               "trends": _clean(trends), "n_cells": n_cells, "figures": figures,
               "summary": "census.md"}
    return results, files


# -- the phase convention -------------------------------------------------------------------------
def run_phi_part(part, work: Path, progress):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..continuation import continuation
    from ..continuation.study import period_one_start
    from ..diagram.sweep import bifurcation_diagram
    from ..plots.branch import marker_handles, plot_branch
    from ..plots.diagram import plot_diagram, save_figure

    s = part.settings
    b = float(s["b"])
    lo, hi = s["omega_range"]
    phis = [("alt", float(s["phi"])), ("model", float(s["model"]["phi"]))]
    files, out, branches = [], {}, {}
    values = np.linspace(lo, hi, s["resolution"])
    for role, phi in phis:
        tag = f"phi_{role}"
        m = _model(s, b=b, Omega=float(lo), phi=phi)
        task = progress.task(f"phase comparison: continuation, phi = {phi:.4g}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            br = continuation(m, "Omega", period_one_start(m), float(hi))
        task.done()
        branches[role] = br
        bfile = f"branch_{tag}_P1.zarr"
        br.save(work / bfile)
        files.append(bfile)
        n_chunks = -(-s["resolution"] // s["chunk"])
        task = progress.task(f"phase comparison: diagram, phi = {phi:.4g}", total=n_chunks)

        def cb(ev, task=task):
            task.update(completed=ev.step + 1, total=ev.n_steps)

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = bifurcation_diagram(m, "Omega", values, grid=tuple(s["grid"]),
                                     transient=s["transient"], record=s["record"],
                                     lle_periods=s["lle_periods"], max_period=s["max_period"],
                                     chunk=s["chunk"], store=work / "store" / f"{tag}.zarr",
                                     progress=cb)
            write_zarr(ds, work / f"diagram_{tag}.zarr")
        task.done()
        files.append(f"diagram_{tag}.zarr")
        fig = plot_diagram(ds, title=rf"b = {b:g}, $\varphi = {_pi_text(phi)}$")
        files += _rel(work, save_figure(fig, work / f"diagram_{tag}", formats=s["formats"]))
        plt.close(fig)
        sps = [{"name": sp.name, "kind": sp.kind, "value": float(sp.value),
                "label_before": sp.label_before, "label_after": sp.label_after}
               for sp in br.special_points]
        out[role] = {"phi": phi, "special_points": sps,
                     "pd": sorted(p["value"] for p in sps if p["kind"] == "PD"),
                     "sn": sorted(p["value"] for p in sps if p["kind"] in ("SN", "GR-SN")),
                     "diagram": _diagram_summary(ds), "branch": bfile,
                     "figure": f"diagram_{tag}.png"}
    # both period-1 branches in one figure; the period doublings named (the comparison)
    fig, ax = plt.subplots(figsize=(8, 4.8), constrained_layout=True)
    for (role, phi), col in zip(phis, ("tab:red", "tab:blue"), strict=True):
        br = branches[role]
        plot_branch(br, ax, color=col, label_segments=False, name_points=False,
                    place=False)
        ax.plot([], [], color=col, label=rf"$\varphi = {_pi_text(phi)}$")
        for sp in br.special("PD"):
            y = float(sp.orbit.y1_max)
            ax.annotate(f"PD {sp.value:.4f}", (sp.value, y), textcoords="offset points",
                        xytext=(-10, 9 if role == "alt" else -14), fontsize=7, color=col)
    ax.set_xlabel(r"$\Omega$")
    ax.set_title(rf"Period-1 orbits, b = {b:g}: $\varphi = {_pi_text(phis[0][1])}$ (as "
                 rf"written) vs $\varphi = {_pi_text(phis[1][1])}$; stable solid, unstable "
                 "dashed", fontsize=8)
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + marker_handles(), fontsize=8, loc="upper left",
              bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.grid(alpha=0.3)
    files += _rel(work, save_figure(fig, work / "phi_branches", formats=s["formats"]))
    plt.close(fig)
    results = {"b": b, "model": s["model"], "omega_range": s["omega_range"],
               "resolution": s["resolution"], "alt": out["alt"], "preset": out["model"],
               "figures": ["phi_branches.png", out["alt"]["figure"], out["model"]["figure"]]}
    return results, files


def _pi_text(phi: float) -> str:
    """``phi`` for a mathtext label: 0, \\pi, \\pi/2, or a decimal multiple of \\pi."""
    r = phi / math.pi
    for num, den in ((0, 1), (1, 1), (-1, 1), (1, 2), (-1, 2), (3, 2), (1, 4), (2, 1)):
        if abs(r - num / den) < 1e-12:
            if num == 0:
                return "0"
            top = {1: "", -1: "-"}.get(num, str(num))
            return rf"{top}\pi" + (f"/{den}" if den != 1 else "")
    return rf"{r:.4g}\pi"


# -- the two-parameter bifurcation set and the fault fingerprints (issue 13) --------------------
def _period_one_guess(m):
    """A state guess of the period-1 orbit at the lowest Omega: the loaded static position."""
    return [m.b + m.Wm / m.cos_beta, 0.0]


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else None


#: the brute-force plane under the curves: one IC plus the up / down sweeps per b row, short
#: exponent runs (the curves' check needs the swept attractors' labels only)
PLANE_SETTINGS = {"grid": (1, 1), "transient": 300, "record": 32, "lle_periods": 50,
                  "max_period": 16}


def run_bifurcation_set_part(part, work: Path, progress):
    import matplotlib

    matplotlib.use("Agg")

    from ..continuation import continuation, sensitivities
    from ..continuation.curves import bifurcation_set, plane_boundaries
    from ..continuation.sensitivity import DEFAULT_PARAMS
    from ..diagram.plane import parameter_plane
    from ..gears import HelicalPair, OperatingPoint
    from ..gears.operating import torque_of_Wm
    from ..plots import save_figure
    from ..plots.curves import plot_curves, plot_curves_physical

    s = part.settings
    lo, hi = (float(v) for v in s["omega_range"])
    bounds = {"Omega": (lo, hi), "b": tuple(float(v) for v in s["b_range"])}
    seeds = [float(v) for v in s["seeds"]]
    periods = (1, 2) if int(s.get("curve_periods", 1)) == 2 else (1,)
    task = progress.task(f"bifurcation set (Omega, b), periods "
                         f"{', '.join(map(str, periods))}, seeds b = "
                         f"{', '.join(f'{v:g}' for v in seeds)}")
    m0 = _model(s, Omega=lo, b=float(s["sensitivity_b"]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        curves = bifurcation_set(m0, ("Omega", "b"), bounds, seeds, _period_one_guess,
                                 periods=periods)
    task.done()
    # the brute-force plane under the curves: up / down sweeps in Omega per b row
    nx, ny = (int(v) for v in s.get("plane_points", (73, 20)))
    task = progress.task(f"brute-force parameter plane {nx} x {ny}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plane = parameter_plane(m0, "Omega", np.linspace(lo, hi, nx), "b",
                                np.linspace(*bounds["b"], ny), **PLANE_SETTINGS)
    task.done()
    write_zarr(plane, work / "plane.zarr")
    check = plane_boundaries(curves, plane, periods=periods) if curves else None
    files, info, codim2 = [], [], []
    for k, c in enumerate(curves):
        f = f"curve_{k:02d}_{c.kind}.zarr"
        c.save(work / f)
        files.append(f)
        info.append({"index": k, "kind": c.kind, "period": c.n, "points": len(c),
                     "omega": [float(np.min(c.values["Omega"])),
                               float(np.max(c.values["Omega"]))],
                     "b": [float(np.min(c.values["b"])), float(np.max(c.values["b"]))],
                     "end_reasons": [str(r) for r in c.end_reasons], "file": f})
    # every codimension-2 point once, with the curves that meet there (merge_codim2)
    for q in getattr(curves, "codim2", ()):
        codim2.append({"name": q.name, "kind": q.kind, "period": q.period,
                       "Omega": float(q.values["Omega"]), "b": float(q.values["b"]),
                       "curves": [f"{k} ({kind})" for k, kind, _ in q.curves],
                       "located": bool(q.located), "note": q.note, "spread": float(q.spread)})
    figures = []
    physical = None
    if curves:
        fig = plot_curves(curves, plane=plane)
        files += _rel(work, save_figure(fig, work / "bifurcation_set", formats=s["formats"],
                                        dpi=150))
        figures.append("bifurcation_set.png")
        # physical units: the Table 2 pair at the torque whose Wm is the model's
        pair = HelicalPair.seed_table2()
        bc = float(s.get("bc_um", 10.0))
        try:
            torque = torque_of_Wm(pair, float(m0.Wm), bc)
            sc = OperatingPoint(torque_Nm=torque, speed_rpm=9000.0, backlash_um=10.0,
                                bc_um=bc).scaling(pair)
        except ValueError as exc:
            physical = {"status": "refused", "note": str(exc)}
        else:
            fig = plot_curves_physical(curves, sc, plane=plane)
            files += _rel(work, save_figure(fig, work / "bifurcation_set_rpm",
                                            formats=s["formats"], dpi=150))
            figures.append("bifurcation_set_rpm.png")
            physical = {"status": "ok", "torque_Nm": float(torque), "bc_um": bc,
                        "rpm_range": [float(sc.rpm_of_omega(lo)), float(sc.rpm_of_omega(hi))],
                        "backlash_um_range": [float(sc.backlash_of_b(v))
                                              for v in bounds["b"]]}
    # the fingerprints: d(event)/dp of the located events of one period-1 branch
    bs = float(s["sensitivity_b"])
    task = progress.task(f"event sensitivities, b = {bs:g}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        br = continuation(m0, "Omega", _period_one_guess(m0), hi)
        sens = []
        for sp in br.special_points:
            if not sp.located:
                continue
            row = {"name": sp.name or sp.kind, "kind": sp.kind, "Omega": float(sp.value)}
            try:
                e = sensitivities(sp)
            except ValueError as exc:
                row.update({"status": "refused", "note": str(exc), "derivatives": None})
            else:
                row.update({"status": "ok", "note": "", "Omega": float(e.value),
                            "derivatives": {p: _finite(e.derivatives[p])
                                            for p in DEFAULT_PARAMS},
                            "condition": _finite(e.condition)})
            sens.append(row)
    task.done()
    results = {"model": s["model"], "omega_range": [lo, hi], "b_range": list(bounds["b"]),
               "seeds": seeds, "curves": info, "codim2": codim2,
               "sensitivity_b": bs, "sensitivity_params": list(DEFAULT_PARAMS),
               "sensitivities": sens, "periods": list(periods),
               "plane": {"points": [nx, ny], "file": "plane.zarr", **PLANE_SETTINGS,
                         "grid": list(PLANE_SETTINGS["grid"])},
               "boundaries": None if check is None else {
                   "checked": check["checked"], "explained": check["explained"],
                   "skipped": check["skipped"], "cells": list(check["cells"]),
                   "unexplained": [{k: (list(v) if isinstance(v, tuple) else v)
                                    for k, v in u.items()} for u in check["unexplained"]]},
               "physical": physical, "figures": figures}
    return results, files


# -- the seed's Table 2 pair: one-harmonic model vs stiffness and TE from the geometry (issue 12) --
def run_seed_vs_geometry_part(part, work: Path, progress):
    import dataclasses

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..gears import HelicalPair, OperatingPoint
    from ..gears.compare import compare_with_seed, plot_comparison
    from ..gears.te import Deviations
    from ..plots import save_figure

    s = part.settings
    pair = HelicalPair.seed_table2()
    rpm = np.linspace(float(s["rpm_range"][0]), float(s["rpm_range"][1]), s["rpm_points"])
    op = OperatingPoint(torque_Nm=s["torque_Nm"], speed_rpm=float(rpm[0]),
                        backlash_um=s["backlash_um"], te_amplitude_um=s["te_amplitude_um"],
                        zeta=s["zeta"], bc_um=s["bc_um"])
    task = progress.task(f"Table 2 pair, seed vs geometric model ({s['rpm_points']} speeds, "
                         f"{s['order']} harmonics)")
    diagram = {k: (tuple(s[k]) if k == "grid" else s[k])
               for k in ("grid", "transient", "record", "lle_periods", "max_period")}
    r = compare_with_seed(pair, op, rpm, order=s["order"],
                          deviations=Deviations.from_grade(pair, s["grade"], lead=False),
                          diagram=diagram, max_shift_rpm=s["max_shift_rpm"])
    task.done()
    files = []
    for name, ds in r["datasets"].items():
        write_zarr(ds, work / f"diagram_{name}.zarr")
        files.append(f"diagram_{name}.zarr")
    fig = plot_comparison(r)
    files += _rel(work, save_figure(fig, work / "seed_vs_geometry", formats=s["formats"],
                                    dpi=120))
    plt.close(fig)
    seed, geo = r["models"]["seed"], r["models"]["geometric"]
    results = {"pair": "HelicalPair.seed_table2()",
               "operating_point": {k: s[k] for k in ("torque_Nm", "backlash_um",
                                                     "te_amplitude_um", "bc_um", "zeta")},
               "rpm_range": [float(rpm[0]), float(rpm[-1])], "rpm_points": int(rpm.size),
               "rpm_step": float(rpm[1] - rpm[0]), "grade": s["grade"], "order": s["order"],
               "lead_deviations": False,
               "seed_model": {"chi": float(seed.chi), "We": float(seed.We),
                              "Wm": float(seed.Wm), "b": float(seed.b),
                              "phi": float(seed.phi)},
               "geometric_model": {"Wm": float(geo.Wm), "b": float(geo.b),
                                   "harmonics": int(s["order"]),
                                   "stiffness_ratio": float(geo.stiffness_ratio),
                                   "error_mean_um": float(geo.error_mean) * op.bc_um,
                                   "rpm_resonance": float(
                                       r["scalings"]["geometric"].rpm_resonance)},
               "seed": r["seed"], "geometric": r["geometric"], "shifts": r["shifts"],
               "unmatched_geometric": r["unmatched_geometric"],
               "max_shift_rpm": r["max_shift_rpm"],
               "danger_zones": {k: [dataclasses.asdict(z) for z in v]
                                for k, v in r["danger_zones"].items()},
               "zone_shifts": r["zone_shifts"],
               "figures": ["seed_vs_geometry.png"]}
    return json.loads(json.dumps(results, default=float)), files


RUNNERS = {"figure1": run_figure1_part, "continuation": run_continuation_part,
           "basins": run_basins_part, "phi_comparison": run_phi_part,
           "bifurcation_set": run_bifurcation_set_part,
           "seed_vs_geometry": run_seed_vs_geometry_part}
