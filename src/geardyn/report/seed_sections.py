"""The sections of the seed study's report: the gear pair and its parameters, Figure 1 per b,
the continuation (Figure 2) per b, the basins along the intervals, the phase convention, the
two-parameter bifurcation set with the fault fingerprints, and the Table 2 pair's seed model
against the model from the geometry.  Each reads a part's ``results.json`` (and its figures)."""

from __future__ import annotations

import math
from pathlib import Path

from ..diagram.classify import UNRESOLVED_REASON
from ..study import claims as C
from .document import Doc, _f, _labels, _mults, _pct, _phi


def model_section(doc: Doc, st):
    m = st["model"]
    doc.h(2, "Model and parameters")
    doc.p("Dimensionless single-degree-of-freedom helical gear pair with backlash (seed, "
          "section 1.2), integrated exactly region by region (geardyn's Taylor propagators):")
    doc.pre("y1' = y2\n"
            "y2' = Wm + We Omega^2 cos(Omega tau + phi) - 2 zeta cos(beta) y2\n"
            "      - (1 + chi cos(Omega tau)) cos(beta) f(y1)\n"
            "f(y) = y - b (y > b),  0 (|y| <= b),  y + b (y < -b)\n"
            "Poincare section: tau = 0 mod T, T = 2 pi / Omega")
    doc.table(["parameter", "symbol", "value", "seed (Table 1)"], [
        ["damping ratio", "zeta", _f(m["zeta"]), "0.04"],
        ["mean load", "Wm", _f(m["Wm"]), "0.15"],
        ["error amplitude", "We", _f(m["We"]), "0.15"],
        ["stiffness fluctuation", "chi", _f(m["chi"]), "0.1"],
        ["helix angle (deg)", "beta", _f(m["beta_deg"]), "21"],
        ["phase of the error forcing", "phi", f"{m['phi']:.6f} ({m['phi'] / math.pi:.4g} pi)",
         "not stated (0 as written)"],
        ["half backlash", "b", "per part", "0.2 - 0.6"],
        ["frequency ratio", "Omega", "per part", "0.2 - 2.0"]])
    doc.p("The seed writes e(t) = E sin(omega t + phi) but forces with + We Omega^2 cos(Omega "
          "tau + phi) and never states phi. The section 'Phase convention' computes both "
          "readings; the claims table says which one reproduces the seed.")


def figure1_section(doc: Doc, run: Path, pname: str, res):
    b = res["b"]
    d = res["diagram"]
    doc.h(2, f"Figure 1, b = {b:g}: bifurcation diagram and largest Lyapunov exponent")
    for f in res["figures"]:
        doc.fig(run / "parts" / pname / f, f"parts/{pname}/{f}",
                f"Figure 1 counterpart, b = {b:g}, {_phi(res)}: Poincare y1 of {d['values']} "
                f"Omega values (step {d['step']:.4g}); grid initial conditions grey, up sweep "
                f"blue, down sweep red; shaded where a sweep is chaotic, hatched where only "
                f"grid runs are; bottom: largest Lyapunov exponent (per unit tau).")
    sweeps = d.get("chaos_sweeps", d["chaos_any"])
    grid = C.grid_only_bands(d)
    doc.p("Chaotic bands of the sweeps (windows < 0.005 merged; the bands the claims use): "
          + (", ".join(f"{C.span(x['lo'], x['hi'])} (max lle {x['max_lle']:.3g})"
                       for x in sweeps) or "none")
          + "; chaotic on grid runs only: " + (", ".join(grid) or "none") + ".")
    if d["hysteresis"]:
        doc.p("Hysteresis: Omega ranges where the up and down sweeps end on different "
              "attractors, with the labels each sweep shows there.")
        doc.table(["from Omega", "to Omega", "values", "up sweep", "down sweep"],
                  [[_f(h.get("lo")), _f(h.get("hi")), _labels(h.get("n_values", "-")),
                    _labels(h.get("up_labels", [])), _labels(h.get("down_labels", []))]
                   for h in d["hysteresis"]])
    doc.p(f"Runs labelled 'unresolved': {UNRESOLVED_REASON}.")
    doc.p(f"Tables: parts/{pname}/{res['tables']['census']} (attractor census per Omega), "
          f"{res['tables']['hysteresis']}, {res['tables']['events']}; dataset "
          f"parts/{pname}/{res['dataset']} (xarray/zarr, every setting in its attributes).")


def continuation_section(doc: Doc, run: Path, pname: str, res):
    b = res["b"]
    doc.h(2, f"Figure 2, b = {b:g}: continuation of periodic orbits")
    for f in res["figures"]:
        doc.fig(run / "parts" / pname / f, f"parts/{pname}/{f}",
                f"Figure 2 counterpart, b = {b:g}, {_phi(res)}: max y1 of the periodic orbits "
                f"against Omega (stable solid, unstable dashed; periods <= "
                f"{res['max_period']}), special points marked (SN circle, PD square, GR "
                f"triangle, GR-SN star) and named, segments labelled n-p-q.")
    doc.table(["branch", "period", "Omega range", "points", "end"],
              [[br["index"], br["period"], C.span(br["lo"], br["hi"], 6), br["points"],
                br["end_reason"]] for br in res["branches"]])
    doc.h(3, f"Bifurcation table, b = {b:g}")
    doc.table(["branch", "name", "kind", "Omega", "labels", "multipliers", "grazing",
               "note"],
              [[r["branch"], r["name"], r["kind"], _f(r["value"], 6),
                f"{r['label_before']} -> {r['label_after']}", r["multipliers"],
                _f(r["grazing"], 3) if r["grazing"] is not None else "-", r["note"]]
               for r in res["special_points"]])


def basins_section(doc: Doc, run: Path, parts, results):
    doc.h(2, "Basins of attraction (section 3.3)")
    for pname, res in parts:
        doc.h(3, f"Interval {res['interval']}: Omega = "
                 f"{', '.join(f'{o:g}' for o in res['omegas'])} (b = {res['b']:g})")
        at = {f"basins_Omega_{o:.3f}".replace(".", "p") + ".png": o for o in res["omegas"]}
        for f in res["figures"]:
            p = run / "parts" / pname / f
            if p.exists():
                if f in at:
                    what = (f"Omega = {at[f]:g}: basins, attractors, saddles and (when "
                            f"computed) their stable manifolds")
                else:
                    what = "basin evolution and basin fractions against Omega"
                doc.fig(p, f"parts/{pname}/{f}",
                        f"Interval {res['interval']}, b = {res['b']:g}, {_phi(res)}, {what}; "
                        f"{res['resolution'][0]} x {res['resolution'][1]} cells "
                        f"({res['method']}).")
        rows = []
        for om in res["omegas"]:
            for a in res["census"].get(f"{om:g}", []):
                rows.append([f"{om:g}", a["label"], a["kind"], a["period"],
                             _pct(a["fraction"], a["se"]), _mults(a.get("multipliers")),
                             _f(a.get("lyapunov"))])
        doc.p("Attractor census with basin fractions (binomial standard errors):")
        doc.table(["Omega", "attractor", "kind", "period", "basin fraction", "multipliers",
                   "Lyapunov"], rows)
        srows = []
        for om in res["omegas"]:
            for s in res["saddles"].get(f"{om:g}", []):
                srows.append([f"{om:g}", s["label"], f"({s['point'][0]:.4f}, "
                              f"{s['point'][1]:.4f})", _f(s["mu_u"], 3),
                              _f(s["boundary_fraction"], 2),
                              ", ".join(s.get("unstable_targets", []))])
        if srows:
            doc.p("Saddles (boundary share: fraction of stable-manifold points separating two "
                  f"basins; a saddle counts as on the boundary when its share is >= "
                  f"{C.BOUNDARY_SHARE:g}, the one threshold of the claims B-A-06 and B-B-04):")
            doc.table(["Omega", "saddle", "point", "mu_u", "boundary share",
                       "unstable manifold goes to"], srows)
        mrows = []
        for om in res["omegas"]:
            k = f"{om:g}"
            bd, cc = res["boundary"].get(k, {}), res["cross_check"].get(k, {})
            mrows.append([k, _f(bd.get("Sb"), 3), _f(bd.get("Sbb"), 3),
                          f"{_f(bd.get('alpha'), 3)} +- {_f(bd.get('alpha_se'), 3)}",
                          _f(bd.get("dimension"), 3),
                          f"{_pct(cc.get('agreement'))} ({cc.get('resolution', '-')})"])
        doc.table(["Omega", "basin entropy Sb", "Sbb", "uncertainty exponent",
                   "boundary dimension", "SCM vs recurrence"], mrows)
        wrows = [[f"{om:g}", w] for om in res["omegas"]
                 for w in res["cross_check"].get(f"{om:g}", {}).get("warnings", [])]
        if wrows:
            doc.p("Warnings on these basins (sink share, SCM agreement with the cells' own "
                  "trajectories, attractors the cell graph lost):")
            doc.table(["Omega", "warning"], wrows)
        f1 = results.get(f"figure1_b{res['b']:g}")
        if f1:
            crow = []
            for om in res["omegas"]:
                c = f1["census_at_basin_omegas"].get(f"{om:g}")
                if c:
                    crow.append([f"{om:g} (diagram {c['Omega']:.4g})", ", ".join(
                        f"{a['label']} {_pct(a['basin_fraction'])}" for a in c["attractors"])])
            if crow:
                doc.p("The same frequencies in the Figure-1 census (share of its grid initial "
                      "conditions, a coarser estimate):")
                doc.table(["Omega", "attractors (grid share)"], crow)


def phi_section(doc: Doc, run: Path, res):
    doc.h(2, "Phase convention: phi as written vs the preset")
    doc.p(f"b = {res['b']:g}: the period-1 branch is continued and a diagram with "
          f"{res['resolution']} Omega values computed for both phases.")
    for f in res["figures"]:
        role = {res["alt"]["figure"]: "alt", res["preset"]["figure"]: "preset"}.get(f)
        if role is None:
            cap = (f"Period-1 orbits, b = {res['b']:g}, for both phases ({_phi(res['alt'])} "
                   f"and {_phi(res['preset'])}; stable solid, unstable dashed) with their "
                   f"special points.")
        else:
            cap = (f"Bifurcation diagram, b = {res['b']:g}, {_phi(res[role])} "
                   f"({'as written' if role == 'alt' else 'the preset'}); shaded where a "
                   f"sweep is chaotic, hatched where only grid runs are.")
        doc.fig(run / "parts" / "phi_comparison" / f, f"parts/phi_comparison/{f}", cap)
    rows = []
    for role in ("alt", "preset"):
        r = res[role]
        d = r["diagram"]
        rows.append([f"{r['phi']:.6f}", ", ".join(f"{x:.4f}" for x in r["pd"]) or "none",
                     ", ".join(f"{x:.4f}" for x in r["sn"]) or "none",
                     ", ".join(C.span(x["lo"], x["hi"], 3) for x in d["chaos_sweeps"])
                     or "none", ", ".join(C.grid_only_bands(d)) or "none",
                     _f(d["first_pd_up"]["mid"]) if d["first_pd_up"] else "-"])
    doc.table(["phi", "PD on the period-1 branch", "folds", "chaotic bands (sweeps)",
               "chaotic on grid runs only", "first PD on the up sweep"], rows)


#: |d Omega_event / d b| below this: the event does not move with backlash
B_INVARIANT = 1e-4


def moves_with_b(rows) -> tuple[list[str], list[str]]:
    """The names of the differentiated events that move with ``b`` and those that do not
    (``|d Omega / d b| <= B_INVARIANT``)."""
    ok = [r for r in rows if r["status"] == "ok" and r["derivatives"].get("b") is not None]
    move = [r["name"] for r in ok if abs(r["derivatives"]["b"]) > B_INVARIANT]
    still = [r["name"] for r in ok if abs(r["derivatives"]["b"]) <= B_INVARIANT]
    return move, still


def bifurcation_set_section(doc: Doc, run: Path, res):
    doc.h(2, "Two-parameter bifurcation set and fault fingerprints")
    (o0, o1), (b0, b1) = res["omega_range"], res["b_range"]
    periods = res.get("periods", [1])
    pw = " and ".join(f"period-{n}" for n in periods)
    counts = ", ".join(f"{sum(1 for c in res['curves'] if c.get('period', 1) == n)} of period "
                       f"{n}" for n in periods)
    doc.p(f"The codimension-1 curves (SN, PD, GR) of the {pw} orbits in the (Omega, b) "
          f"plane, Omega in [{o0:g}, {o1:g}], b in [{b0:g}, {b1:g}], {_phi(res)}, seeded from "
          f"the located points of the period-1 branches at b = "
          f"{', '.join(f'{v:g}' for v in res['seeds'])}"
          + (" and of the period-2 branches switched at their PD points" if 2 in periods
             else "")
          + f" (geardyn.continuation.curves.bifurcation_set): {len(res['curves'])} curves "
          f"({counts}). A PD curve of period n is the birth of period 2n.")
    captions = {
        "bifurcation_set.png": f"Two-parameter bifurcation set of the {pw} orbits in "
                               f"(Omega, b), {_phi(res)}, over the brute-force parameter plane "
                               f"(dominant attractor per point): SN, PD and GR curves with "
                               f"their codimension-2 points named.",
        "bifurcation_set_rpm.png": f"The same in physical units of the seed's Table 2 pair, "
                                   f"{_phi(res)}: pinion speed (rpm) x normal backlash (um)."}
    for f in res["figures"]:
        doc.fig(run / "parts" / "bifurcation_set" / f, f"parts/bifurcation_set/{f}",
                captions.get(f, f))
    ph = res.get("physical")
    if ph and ph.get("status") == "ok":
        doc.p(f"Physical units: HelicalPair.seed_table2() at {ph['torque_Nm']:.4g} N m (the "
              f"torque whose Wm is the model's), bc = {ph['bc_um']:g} um: Omega "
              f"[{o0:g}, {o1:g}] is {ph['rpm_range'][0]:.0f}-{ph['rpm_range'][1]:.0f} rpm, "
              f"b [{b0:g}, {b1:g}] is {ph['backlash_um_range'][0]:.3g}-"
              f"{ph['backlash_um_range'][1]:.3g} um of normal backlash.")
    elif ph:
        doc.p(f"Physical-units figure not drawn: {ph.get('note', '')}")
    bd = res.get("boundaries")
    if bd:
        pl = res["plane"]
        un = bd["unexplained"]
        doc.p(f"Curves on the plane's region boundaries (geardyn.continuation.curves."
              f"plane_boundaries, a {pl['points'][0]} x {pl['points'][1]} plane, up and down "
              f"sweeps in Omega): of {bd['checked']} neighbouring grid points where the swept "
              f"attractor changes between periodic attractors of the curves' periods, "
              f"{bd['explained']} have a curve within one cell; {bd['skipped']} changes to or "
              f"from chaotic, unresolved or longer-period motion are not boundaries of these "
              f"curves." + (" Not explained: " + "; ".join(
                  f"{u['variable']} {u['labels'][0]} -> {u['labels'][1]} between Omega "
                  f"{u['Omega'][0]:g}-{u['Omega'][1]:g}, b {u['b'][0]:g}-{u['b'][1]:g}"
                  for u in un[:8]) + ("; ..." if len(un) > 8 else "") + "." if un else ""))
    doc.table(["curve", "kind", "period", "points", "Omega range", "b range", "ends"],
              [[c["index"], c["kind"], c.get("period", 1), c["points"],
                C.span(*c["omega"], 6), C.span(*c["b"], 4), "; ".join(c["end_reasons"])]
               for c in res["curves"]])
    cd = res["codim2"]
    doc.h(3, "Codimension-2 points")
    if cd:
        doc.table(["name", "kind", "period", "Omega", "b", "on curves", "note"],
                  [[r["name"], r["kind"], r.get("period", 1), _f(r["Omega"], 6),
                    _f(r["b"], 6), ", ".join(r["curves"]), r["note"]] for r in cd])
        multi = [r for r in cd if len(r["curves"]) > 1 and "spread" in r]
        doc.p("Each point is listed once, with the curves that meet there "
              "(geardyn.continuation.curves.merge_codim2; curves numbered by period, kind and "
              "start point)" + (f"; located on each of them by Newton on its defining system, "
                                f"its locations agree to "
                                f"{max(r['spread'] for r in multi):.1e}" if multi else "")
              + ".")
    names = {"GR-SN": "grazing-fold (GR-SN) points", "CP": "cusps",
             "PD-GR": "flip-grazing (PD-GR) points"}
    said = []
    for kind, what in names.items():
        pts = [r for r in cd if r["kind"] == kind]
        said.append(f"{what}: " + ("; ".join(
            f"{r['name']}{'' if r.get('period', 1) == 1 else ' (period ' + str(r['period']) + ')'}"
            f" at Omega = {r['Omega']:.6f}, b = {r['b']:.6f}" for r in pts) or "none found"))
    doc.p("In this domain: " + ". ".join(said) + ".")
    bs = res["sensitivity_b"]
    doc.h(3, f"Fault fingerprints: event sensitivities, b = {bs:g}")
    ps = res["sensitivity_params"]
    rows = []
    for r in res["sensitivities"]:
        if r["status"] == "ok":
            rows.append([r["name"], _f(r["Omega"], 6)]
                        + [f"{r['derivatives'][p]:+.4f}" if r["derivatives"][p] is not None
                           else "-" for p in ps] + [""])
        else:
            rows.append([r["name"], _f(r["Omega"], 6)] + ["-"] * len(ps) + [r["note"]])
    doc.table(["event", "Omega"] + [f"d/d{p}" for p in ps] + ["note"], rows)
    move, still = moves_with_b(res["sensitivities"])
    doc.p(f"dOmega_event / dp of the located events of the period-1 branch at b = {bs:g} "
          f"(geardyn.continuation.sensitivities, implicit function theorem on each event's "
          f"defining system). Events that move with b (backlash wear): "
          f"{', '.join(move) or 'none'}; events that do not (|d/db| <= {B_INVARIANT:g}: orbits "
          f"that never reach the back flank): {', '.join(still) or 'none'}.")


def event_moves(shifts, step: float) -> tuple[list[str], list[str], list[str]]:
    """The seed's events that move (by more than half the speed ``step``), those that stay and
    those without a geometric counterpart (no geometric event of the same kind and sweep within
    the pairing's ``max_shift_rpm`` was left for them: they exist in the seed model only), as
    phrases in rpm."""
    moved, stayed, lost = [], [], []
    for e in shifts:
        what = f"{e['sweep']} {e['kind']} {e['from']} -> {e['to']}"
        if e["shift_rpm"] is None:
            lost.append(f"{what} at {e['rpm']:.0f} rpm")
        else:
            other = ""
            if e.get("geometric_from") is not None and \
                    (e["geometric_from"], e["geometric_to"]) != (e["from"], e["to"]):
                other = f", geometric labels {e['geometric_from']} -> {e['geometric_to']}"
            if abs(e["shift_rpm"]) > 0.5 * step:
                moved.append(f"{what}: {e['rpm']:.0f} -> {e['geometric_rpm']:.0f} rpm "
                             f"({e['shift_rpm']:+.0f} rpm{other})")
            else:
                stayed.append(f"{what} at {e['rpm']:.0f} rpm" + (f" ({other[2:]})" if other
                                                                  else ""))
    return moved, stayed, lost


def seed_vs_geometry_section(doc: Doc, run: Path, res):
    doc.h(2, "Table 2 pair: seed model vs stiffness and TE from the geometry")
    op, sm = res["operating_point"], res["seed_model"]
    lo, hi = res["rpm_range"]
    step = res["rpm_step"]
    doc.p(f"The seed's Table 2 pair ({res['pair']}) at {op['torque_Nm']:g} N m, normal backlash "
          f"{op['backlash_um']:g} um, bc = {op['bc_um']:g} um, TE amplitude "
          f"{op['te_amplitude_um']:g} um, zeta = {op['zeta']:g}, from {lo:.0f} to {hi:.0f} rpm in "
          f"{res['rpm_points']} speeds ({step:.0f} rpm steps): the seed's one-harmonic model "
          f"(chi = {sm['chi']:.4f}, We = {sm['We']:.4f}, Wm = {sm['Wm']:.4f}, b = {sm['b']:.4f}, "
          f"{_phi(sm)}) next to the model with {res['order']} harmonics of the loaded stiffness "
          f"and of the kinematic TE from the geometry{_loaded(res.get('geometric_model', {}))}"
          f" (ISO 1328-1 grade-{res['grade']} "
          f"{'pitch, profile and lead' if res.get('lead_deviations') else 'pitch and profile'}"
          f" deviations{'' if res.get('lead_deviations') else '; no lead deviations'}), same "
          f"multi-IC diagram with run-up and run-down sweeps "
          f"(geardyn.gears.compare.compare_with_seed).")
    for f in res["figures"]:
        doc.fig(run / "parts" / "seed_vs_geometry" / f, f"parts/seed_vs_geometry/{f}",
                f"Poincare y1 against pinion speed: seed one-harmonic model ({_phi(sm)}) "
                f"left, stiffness and TE from the geometry right; dashed lines are jumps "
                f"(red run-up, blue run-down).")

    def spans(rows):
        return ", ".join(f"[{r['lo_rpm']:.0f}, {r['hi_rpm']:.0f}]" for r in rows) or "none"

    doc.table(["model", "coexistence (run-up and run-down differ) [rpm]", "chaotic [rpm]"],
              [[name, spans(res[key]["hysteresis"]), spans(res[key]["chaos"])]
               for name, key in (("seed one-harmonic", "seed"),
                                 ("geometric", "geometric"))])
    doc.table(["sweep", "kind", "labels", "seed [rpm]", "geometric [rpm]", "shift [rpm]",
               "geometric labels"],
              [[e["sweep"], e["kind"], f"{e['from']} -> {e['to']}", f"{e['rpm']:.0f}",
                "-" if e["geometric_rpm"] is None else f"{e['geometric_rpm']:.0f}",
                "-" if e["shift_rpm"] is None else f"{e['shift_rpm']:+.0f}",
                "-" if e.get("geometric_from") is None
                else f"{e['geometric_from']} -> {e['geometric_to']}"]
               for e in res["shifts"]])
    moved, stayed, lost = event_moves(res["shifts"], step)
    extra = [f"{g['sweep']} {g['kind']} {g['from']} -> {g['to']} at {g['rpm']:.0f} rpm"
             for g in res.get("unmatched_geometric", [])]
    cap = res.get("max_shift_rpm")  # absent from results written before the cap existed
    within = "" if cap is None else f" at most {cap:.0f} rpm away"
    doc.p(f"The seed's events are paired one-to-one with the geometric events of the same kind "
          f"and sweep{within} (same labels first, then the assignment of least total rpm "
          f"distance; events farther apart are not paired: each exists in one model only; "
          f"event positions are "
          f"midpoints between speeds, +- {step / 2:.0f} rpm). "
          f"Events that move: {'; '.join(moved) or 'none'}. Events that stay: "
          f"{'; '.join(stayed) or 'none'}. Seed events with no geometric counterpart: "
          f"{'; '.join(lost) or 'none'}. Geometric events with no seed counterpart: "
          f"{'; '.join(extra) or 'none'}.")
    if "danger_zones" in res:
        _seed_vs_geometry_zones(doc, res, step)


def _loaded(geo: dict) -> str:
    """The geometric model's loaded-contact level, for results that hold it (issue 22)."""
    if "stiffness_ratio" not in geo:
        return ""
    return (f", on the loaded contact's mesh stiffness ({geo['stiffness_ratio']:.3f} of the ISO "
            f"6336-1 value: Wm = {geo['Wm']:.4f}, Omega = 1 at {geo['rpm_resonance']:.0f} rpm) "
            f"with its mean kinematic TE {geo['error_mean_um']:.3g} um")


def _seed_vs_geometry_zones(doc: Doc, res, step: float):
    """The danger zones of both models side by side and how they move (issue 12)."""
    doc.h(3, "Danger zones: seed model vs stiffness and TE from the geometry")

    def zone(z):
        if z is None:
            return "-"
        return f"[{z[0]:.0f}, {z[1]:.0f}] ({', '.join(z[2])})"

    def d(v):
        return "-" if v is None else f"{v:+.0f}"

    doc.table(["seed one-harmonic [rpm] (reasons)", "geometric [rpm] (reasons)",
               "shift of lower end [rpm]", "shift of upper end [rpm]"],
              [[zone(r["seed"]), zone(r["geometric"]), d(r["lo_shift_rpm"]),
                d(r["hi_shift_rpm"])] for r in res["zone_shifts"]])
    doc.p(f"Danger zones at the design backlash ({res['operating_point']['backlash_um']:g} um) "
          f"from the same runs as the diagrams above, reduced as a one-backlash design map "
          f"(geardyn.gears.design.line_danger_zones; design_map(model='geometric') gives the "
          f"same zones): grid speeds with chaos, coexisting attractors, back-side impacts or "
          f"divergence; zone ends are grid speeds, +- {step:.0f} rpm. Zones whose bands overlap "
          f"are paired one-to-one. " + zone_moves(res["zone_shifts"], step))


def zone_moves(zone_shifts, step: float) -> str:
    """The danger-zone differences of the two models as sentences in rpm."""
    moved, same, gone, new = [], [], [], []
    for r in zone_shifts:
        a, g = r["seed"], r["geometric"]
        if a is None:
            new.append(f"[{g[0]:.0f}, {g[1]:.0f}] rpm ({', '.join(g[2])})")
        elif g is None:
            gone.append(f"[{a[0]:.0f}, {a[1]:.0f}] rpm ({', '.join(a[2])})")
        elif abs(r["lo_shift_rpm"]) < 0.5 * step and abs(r["hi_shift_rpm"]) < 0.5 * step:
            what = f"[{a[0]:.0f}, {a[1]:.0f}] rpm"
            if tuple(a[2]) != tuple(g[2]):
                what += f" (reasons {', '.join(a[2])} -> {', '.join(g[2])})"
            same.append(what)
        else:
            what = (f"[{a[0]:.0f}, {a[1]:.0f}] -> [{g[0]:.0f}, {g[1]:.0f}] rpm (lower end "
                    f"{r['lo_shift_rpm']:+.0f}, upper end {r['hi_shift_rpm']:+.0f} rpm")
            if tuple(a[2]) != tuple(g[2]):
                what += f"; reasons {', '.join(a[2])} -> {', '.join(g[2])}"
            moved.append(what + ")")
    return (f"Zones that move: {'; '.join(moved) or 'none'}. Zones that stay: "
            f"{'; '.join(same) or 'none'}. Seed zones the geometric model does not have: "
            f"{'; '.join(gone) or 'none'}. Zones only the geometric model has: "
            f"{'; '.join(new) or 'none'}.")
