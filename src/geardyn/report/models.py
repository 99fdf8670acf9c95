"""The report of a study on any model (``[model] kind``): ``report.md`` and ``report.html``.

Sections: the model (class, state coordinates, switching surfaces, impact laws, label rule,
parameters), the settings, the bifurcation diagram with its named observable, the census of
attractors (across the diagram's parameter values and on the basin slices), the continuation
with its special points and the surface each grazing touches, the Lyapunov spectra, the basins
on a 2-D slice, the seed-only parts that were not run and why, and the timings.  Everything is
read from the run directory, as for the seed study (``geardyn.report.build``); no claims table
is written (the seed's claims are about the seed gear pair).
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..storage import atomic_write_text
from ..study import claims as C
from ..study.spec import SEED_ONLY, build_model
from .document import (
    Doc,
    _f,
    _mults,
    _pct,
    plain_text,
    run_header,
    settings_section,
    timings_section,
)
from .hb_sections import frf_section

#: census rows shown in the report (the whole census is in the part's census.csv)
MAX_CENSUS_ROWS = 200


def build_model_report(run, manifest) -> dict:
    """Write ``report.md`` and ``report.html`` of the study on a model into ``run``; returns
    the paths, the model's class name and, for the callers of the seed report, zero claims."""
    run = Path(run)
    corrupt: dict = {}
    results = C.load_results(run, corrupt=corrupt)
    st = manifest["settings"]
    ms = st["model"]
    model = build_model(ms)
    cname = type(model).__name__
    doc = Doc()
    run_header(doc, run, manifest)
    planned = manifest.get("parts", {})
    missing = [p for p in planned if p not in results and p not in corrupt]
    doc.h(2, "Summary")
    doc.p(f"A study of the model {cname} ([model] kind = {ms['kind']!r}) with the generic "
          f"analyses of geardyn.models: parts {', '.join(planned) or 'none'}.")
    if missing:
        doc.p("Parts not finished in this run directory: " + ", ".join(missing) + ".")
    if corrupt:
        doc.p("Parts whose stored results failed verification and were not read (run the "
              "study again to recompute them): " + "; ".join(corrupt.values()) + ".")
    _model_section(doc, model, ms)
    doc.h(2, "Seed-only parts")
    doc.p(f"These parts were not run for {cname}: they belong to the seed gear pair's study "
          f"(a study file without [model] kind).")
    doc.table(["part", "why it is the seed's"], [[k if k != "claims" else "claims table",
                                                  v] for k, v in SEED_ONLY.items()])
    settings_section(doc, manifest)
    if "diagram" in results:
        _diagram_section(doc, run, results["diagram"])
    _census_section(doc, results)
    if "continuation" in results:
        _continuation_section(doc, run, results["continuation"])
    if "lyapunov" in results:
        _lyapunov_section(doc, results["lyapunov"])
    if "basins" in results:
        _basins_section(doc, run, results["basins"])
    if "frf" in results:
        frf_section(doc, run, "frf", results["frf"])
    timings_section(doc, run, manifest, results)
    atomic_write_text(run / "report.md", doc.markdown())
    atomic_write_text(run / "report.html", doc.html(f"geardyn report: {manifest['study']['name']}"))
    return {"report_md": str(run / "report.md"), "report_html": str(run / "report.html"),
            "claims": 0, "counts": {v: 0 for v in C.VERDICTS}, "missing_parts": missing,
            "corrupt_parts": corrupt, "model": cname, "kind": ms["kind"]}


def _model_section(doc: Doc, model, ms):
    cname = type(model).__name__
    d = model.dimension
    doc.h(2, "Model and parameters")
    src = f" (source sha256 {ms['source_sha256'][:16]})" if ms.get("source_sha256") else ""
    doc.p(f"{cname} ([model] kind = {ms['kind']!r}{src}): a forced piecewise-linear system "
          f"with {d} state coordinates ({', '.join(model.state_names)}), Poincare section "
          f"tau = 0 mod T, T = 2 pi / Omega.")
    text = (getattr(sys.modules.get(type(model).__module__), "__doc__", None) or "").strip()
    if text:  # the model's own file says what it is (the equations of a shipped model)
        doc.pre(plain_text(text))
    desc = model.description
    surf = model.surfaces()
    resets = {(r.surface, r.side): r for r in model.resets()}
    rows = []
    for i, s in enumerate(surf):
        law = "; ".join(f"impact from side {side:+d}: restitution {r.restitution:g}"
                        + (", sticking" if r.sticking else "")
                        for (j, side), r in resets.items() if j == i) or "switching only"
        normal = ", ".join(f"{x:g}" for x in s.normal)
        rows.append([i, s.name or "-", f"[{normal}] . x = {float(s.offset):g}", law])
    doc.table(["surface", "name", "n . x = c", "law"], rows)
    events = ", ".join(f"{surf[i].name or i} ({'+' if sgn > 0 else '-'})"
                       for i, sgn in desc.label_events) or "none"
    doc.p(f"Orbit labels n-c1-c2-...: the period n and the counts over one cycle of the "
          f"crossings {events}; 'U' prefix when unstable.")
    doc.table(["parameter", "value"], [[k, str(v)] for k, v in ms["parameters"].items()])


def _diagram_section(doc: Doc, run: Path, res):
    p, obs = res["param"], res["observable"]
    doc.h(2, f"Bifurcation diagram in {p}")
    for f in res["figures"]:
        doc.fig(run / "parts" / "diagram" / f, f"parts/diagram/{f}",
                f"Poincare {obs} against {p}: {res['values']} values (step "
                f"{res['step']:.4g}), {res['grid_runs']} grid initial conditions on "
                f"({', '.join(res['axes'])}) grey, sweeps {', '.join(res['sweeps']) or 'none'} "
                f"(up blue, down red); bottom: largest Lyapunov exponent of the sweeps.")
    doc.p("Chaotic (some run with a positive largest exponent beyond the margin): "
          + (", ".join(C.span(x["lo"], x["hi"]) for x in res["chaotic"]) or "none") + ".")
    if res["hysteresis"]:
        doc.p(f"{p} ranges where the up and down sweeps end on differently labelled orbits:")
        doc.table([f"from {p}", f"to {p}", "values", "up sweep", "down sweep"],
                  [[_f(h["lo"]), _f(h["hi"]), h["n_values"], ", ".join(h["up_labels"]),
                    ", ".join(h["down_labels"])] for h in res["hysteresis"]])
    doc.p(f"Tables: parts/diagram/{res['tables']['census']} (the census); dataset "
          f"parts/diagram/{res['dataset']} (xarray/zarr: poincare states, {obs}, period, label, "
          f"lle, motion per value and run).")


def _census_section(doc: Doc, results):
    dg, bs = results.get("diagram"), results.get("basins")
    if not (dg or bs):
        return
    doc.h(2, "Census of attractors")
    if dg:
        p, obs = dg["param"], dg["observable"]
        rows = dg["census"]
        doc.p(f"Across the diagram's {dg['values']} values of {p}: the runs of each value "
              f"grouped into attractors (periodic runs with the same label whose cycles "
              f"coincide in every state coordinate, chaotic runs whose point clouds overlap), "
              f"labelled by the model's label rule; grid share = the share of the "
              f"{dg['grid_runs']} grid initial conditions that reach it.")
        shown = rows[:MAX_CENSUS_ROWS]
        doc.table([p, "attractor", "motion", "period", "grid share", "sweeps",
                   "largest exponent", f"{obs} range"],
                  [[_f(r[p]), r["label"] or f"({r['motion']})", r["motion"], r["period"],
                    _pct(r["basin_fraction"]),
                    "+".join(k for k in ("up", "down") if r[f"in_{k}"]) or "-",
                    _f(r["lle"]), f"[{_f(r[f'{obs}_min'])}, {_f(r[f'{obs}_max'])}]"]
                   for r in shown])
        if len(rows) > len(shown):
            doc.p(f"{len(rows) - len(shown)} more rows in parts/diagram/census.csv.")
    if bs:
        doc.p(f"On the basin slices ({', '.join(bs['axes'])}): the share of the cells whose "
              f"own trajectory converged to each attractor (binomial standard errors).")
        rows = []
        for key, sl in bs["slices"].items():
            for a in sl["attractors"]:
                rows.append([key, a["label"], a["period"], _pct(a["fraction"], a["se"])])
            fr = sl["fractions"]
            rows.append([key, "unresolved / diverged", "-",
                         f"{_pct(fr.get('unresolved'))} / {_pct(fr.get('diverged'))}"])
        doc.table([bs["param"], "attractor", "period", "basin fraction"], rows)


def _continuation_section(doc: Doc, run: Path, res):
    p = res["param"]
    lo, hi = res["range"]
    doc.h(2, f"Continuation in {p}")
    st = res["start"]
    doc.p(f"The period-{res['period']} orbit shot at {p} = {lo:g} from "
          f"({', '.join(f'{x:g}' for x in st['state'])}): "
          + (f"converged, label {st['label']}." if st["converged"] else
             f"not converged ({st['message']}, residual {_f(st['residual'], 3)}); no branch.")
          + (f" Continued towards {p} = {hi:g}: {res['points']} points, ended: "
             f"{res['end_reason']}." if res["status"] == "ok" else ""))
    if res["status"] != "ok":
        return
    for f in res["figures"]:
        doc.fig(run / "parts" / "continuation" / f, f"parts/continuation/{f}",
                f"Periodic orbits in {p} (stable solid, unstable dashed), special points "
                f"marked (SN circle, PD square, GR triangle, GR-SN star) and named.")
    doc.table(["labels", f"{p} range", "points"],
              [[s["label"], C.span(s["lo"], s["hi"], 6), s["points"]] for s in res["segments"]])
    doc.p(f"Special points (grazing: the surface a turning point of the orbit touches; "
          f"surfaces: {', '.join(res['surfaces']) or 'none'}):")
    doc.table(["name", "kind", p, "labels", "multipliers", "grazed surface", "located", "note"],
              [[r["name"], r["kind"], _f(r["value"], 6),
                f"{r['label_before']} -> {r['label_after']}", r["multipliers"],
                r["surface"] or "-", "yes" if r["located"] else "no", r["note"]]
               for r in res["special_points"]])


def _lyapunov_section(doc: Doc, res):
    p = res["param"]
    names = res["state_names"]
    doc.h(2, "Lyapunov spectrum")
    doc.p(f"All {len(names)} exponents (per unit tau; QR of the exact tangent maps, saltation "
          f"matrices included) after {res['transient']} transient periods over "
          f"{res['periods']} periods from ({', '.join(f'{x:g}' for x in res['y0'])}). Without "
          f"impact laws and with one mean trace of A in every region their sum equals that "
          f"trace (Liouville).")
    doc.table([p, "status", "exponents", "sum", "mean trace of A"],
              [[_f(r["value"]), r["status"],
                ", ".join(f"{x:+.5f}" for x in r["exponents"]) if r["exponents"] else "-",
                _f(r["sum"], 6), _f(r["trace"], 6)] for r in res["spectra"]])


def _basins_section(doc: Doc, run: Path, res):
    p = res["param"]
    (a0, a1), (b0, b1) = res["window"]
    ax = res["axes"]
    doc.h(2, "Basins on a slice")
    doc.p(f"Initial conditions on the cell centres of {res['resolution'][0]} x "
          f"{res['resolution'][1]} cells, {ax[0]} in [{a0:g}, {a1:g}], {ax[1]} in [{b0:g}, "
          f"{b1:g}], the other coordinates at ({', '.join(f'{x:g}' for x in res['fixed'])}); "
          f"each cell labelled by its own trajectory's fate in the full state space "
          f"(geardyn.basins.slice_basins: a label only once the state is within tol of a "
          f"stable orbit found by shooting, or has stayed 100 consecutive periods in the "
          f"fine cells of a chaotic set in the full state space, listed with period 0).")
    for key, sl in res["slices"].items():
        doc.fig(run / "parts" / "basins" / sl["figure"], f"parts/basins/{sl['figure']}",
                f"{p} = {key}: basins on the slice ({ax[0]}, {ax[1]}); attractors starred.")
        doc.table(["attractor", "period", "basin fraction", "multipliers", "state on the "
                   "section"],
                  [[a["label"], a["period"], _pct(a["fraction"], a["se"]),
                    _mults(a["multipliers"]), ", ".join(f"{x:.5f}" for x in a["state"])]
                   for a in sl["attractors"]])
