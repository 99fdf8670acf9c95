"""The study report: ``report.md`` and a self-contained ``report.html`` from a run directory.

Everything is read from the run directory (``run.json``, ``parts/*/results.json`` and the
figures), so ``geardyn report RUN_DIR`` rebuilds the report of any finished or partial run.
The claims table is evaluated here (``geardyn.study.claims``) and also written as
``claims.csv``, ``claims.json`` and ``claims.md``.  The HTML embeds every figure as a base64
PNG and its CSS inline: it needs no network and no other file.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
from pathlib import Path

from ..diagram.classify import UNRESOLVED_REASON
from ..storage import atomic_write_json, atomic_write_text
from ..study import claims as C

# -- a tiny document model rendered to Markdown and HTML ------------------------------------------


class Doc:
    def __init__(self):
        self.blocks: list[tuple] = []

    def h(self, level: int, text: str):
        self.blocks.append(("h", level, text))

    def p(self, text: str):
        self.blocks.append(("p", text))

    def ul(self, items):
        self.blocks.append(("ul", list(items)))

    def pre(self, text: str):
        self.blocks.append(("pre", text))

    def table(self, headers, rows, cls: str = ""):
        self.blocks.append(("table", list(headers), [list(r) for r in rows], cls))

    def fig(self, path: Path, rel: str, caption: str):
        self.blocks.append(("fig", Path(path), rel, caption))

    # rendering --------------------------------------------------------------------------------
    def markdown(self) -> str:
        out = []
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                out.append("#" * b[1] + " " + b[2])
            elif kind == "p":
                out.append(b[1])
            elif kind == "ul":
                out.append("\n".join(f"- {x}" for x in b[1]))
            elif kind == "pre":
                out.append("```\n" + b[1].rstrip() + "\n```")
            elif kind == "table":
                esc = [[_md_cell(c) for c in r] for r in b[2]]
                lines = ["| " + " | ".join(_md_cell(c) for c in b[1]) + " |",
                         "|" + "---|" * len(b[1])]
                lines += ["| " + " | ".join(r) + " |" for r in esc]
                out.append("\n".join(lines))
            elif kind == "fig":
                out.append(f"![{b[3]}]({b[2]})\n\n*{b[3]}*")
        return "\n\n".join(out) + "\n"

    def html(self, title: str) -> str:
        body = []
        toc = []
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                anchor = f"s{len(toc)}"
                if b[1] == 2:
                    toc.append((anchor, b[2]))
                body.append(f'<h{b[1]} id="{anchor}">{html.escape(b[2])}</h{b[1]}>')
            elif kind == "p":
                body.append(f"<p>{html.escape(b[1])}</p>")
            elif kind == "ul":
                body.append("<ul>" + "".join(f"<li>{html.escape(str(x))}</li>" for x in b[1])
                            + "</ul>")
            elif kind == "pre":
                body.append(f"<pre>{html.escape(b[1])}</pre>")
            elif kind == "table":
                head = "".join(f"<th>{html.escape(str(c))}</th>" for c in b[1])
                rows = []
                for r in b[2]:
                    cells = []
                    for c in r:
                        s = str(c)
                        cls = f' class="v-{s.replace(" ", "-")}"' if s in C.VERDICTS else ""
                        cells.append(f"<td{cls}>{html.escape(s)}</td>")
                    rows.append("<tr>" + "".join(cells) + "</tr>")
                body.append(f'<table class="{b[3]}"><thead><tr>{head}</tr></thead><tbody>'
                            + "".join(rows) + "</tbody></table>")
            elif kind == "fig":
                data = base64.b64encode(b[1].read_bytes()).decode("ascii")
                body.append(f'<figure><img alt="{html.escape(b[3])}" '
                            f'src="data:image/png;base64,{data}"><figcaption>'
                            f"{html.escape(b[3])}</figcaption></figure>")
        nav = "".join(f'<li><a href="#{a}">{html.escape(t)}</a></li>' for a, t in toc)
        return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
                f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
                f"<nav><ol>{nav}</ol></nav><main>{''.join(body)}</main></body></html>\n")


_CSS = """
body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;margin:0;color:#1a1a1a;
background:#fff;line-height:1.45}
nav{position:fixed;top:0;left:0;width:15rem;height:100%;overflow:auto;background:#f3f4f6;
font-size:.85rem;border-right:1px solid #ddd}
nav ol{padding-left:1.6rem}main{margin-left:16rem;padding:1rem 2rem;max-width:72rem}
h1{font-size:1.6rem}h2{border-bottom:2px solid #1f5fbf;padding-bottom:.2rem;margin-top:2.2rem}
table{border-collapse:collapse;margin:.6rem 0 1.2rem 0;font-size:.8rem}
th,td{border:1px solid #ccc;padding:.2rem .45rem;vertical-align:top;text-align:left}
th{background:#eef2f8}tr:nth-child(even) td{background:#fafafa}
td.v-agrees{background:#d9f2d9!important}td.v-disagrees{background:#f8d7d7!important}
td.v-partly-disagrees{background:#fbe8c8!important}td.v-inconclusive{background:#eee!important}
td.v-not-found{background:#f8d7d7!important}td.v-not-run{color:#888}
td.v-finding{background:#dde8fb!important}td.v-beyond-the-seed{background:#e8e1f5!important}
figure{margin:1rem 0 1.6rem 0}img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.85rem;color:#444;margin-top:.3rem}
pre{background:#f6f8fa;padding:.6rem;overflow:auto;font-size:.8rem}
table.claims td:nth-child(3){max-width:22rem}td:first-child{white-space:nowrap}
"""


def _md_cell(c) -> str:
    return str(c).replace("|", "\\|").replace("\n", " ")


def _f(v, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def _pct(f, se=None) -> str:
    if f is None:
        return "-"
    return f"{100 * f:.1f}%" + (f" +- {100 * se:.2f}" if se is not None else "")


def _phi(res) -> str:
    """``φ = π`` (or 0, π/2, or the value) of a part's model, for captions."""
    phi = res.get("phi", (res.get("model") or {}).get("phi"))
    if phi is None:
        return "φ = ?"
    r = float(phi) / math.pi
    for num, den, txt in ((0, 1, "0"), (1, 1, "π"), (-1, 1, "-π"), (1, 2, "π/2"),
                          (-1, 2, "-π/2")):
        if abs(r - num / den) < 1e-12:
            return f"φ = {txt}"
    return f"φ = {float(phi):.6g}"


def _labels(v) -> str:
    """A list of labels as plain text (``1-0-0, 1-1-0``), a scalar as itself."""
    if isinstance(v, list | tuple):
        return ", ".join(str(x) for x in v) or "-"
    return str(v)


def _mults(m) -> str:
    if not m:
        return "-"
    out = []
    for re_, im in m:
        out.append(f"{re_:+.4f}" if abs(im) < 1e-12 else f"{re_:+.4f}{im:+.4f}j")
    return ", ".join(out)


# -- the report -----------------------------------------------------------------------------------
def _read_json(path: Path, default=None):
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, json.JSONDecodeError):
        return default


def claims_csv(rows) -> str:
    buf = io.StringIO()
    cols = ["id", "section", "topic", "claim", "seed", "measured", "value", "tolerance",
            "delta", "verdict", "how", "part"]
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r[k] is None else r[k]) for k in cols})
    return buf.getvalue()


def claims_table_rows(rows):
    return [[r["id"], r["topic"], r["claim"], r["seed"], r["measured"],
             _f(r["tolerance"]) if r["tolerance"] is not None else "-", r["verdict"]]
            for r in rows]


CLAIM_HEADERS = ["id", "topic", "seed claim", "seed", "this run", "tolerance", "verdict"]


def build_report(run_dir) -> dict:
    """Write ``claims.*``, ``report.md`` and ``report.html`` into ``run_dir``; returns the
    paths and the verdict counts."""
    run = Path(run_dir)
    manifest = _read_json(run / "run.json")
    if manifest is None:
        raise ValueError(f"{run} is not a geardyn run directory (no readable run.json)")
    if (manifest.get("settings", {}).get("model") or {}).get("kind"):
        from .models import build_model_report  # a study on [model] kind: no seed claims

        return build_model_report(run, manifest)
    corrupt: dict = {}
    results = C.load_results(run, corrupt=corrupt)
    rows = C.evaluate(results)
    counts = C.counts(rows)
    atomic_write_text(run / "claims.csv", claims_csv(rows))
    atomic_write_json(run / "claims.json", rows)
    d_claims = Doc()
    d_claims.table(CLAIM_HEADERS, claims_table_rows(rows))
    atomic_write_text(run / "claims.md", d_claims.markdown())
    write_results_dataset(run, manifest, rows)

    doc = Doc()
    st = manifest["settings"]
    name = manifest["study"]["name"]
    run_header(doc, run, manifest)

    planned = manifest.get("parts", {})
    missing = [p for p in planned if p not in results and p not in corrupt]
    doc.h(2, "Summary")
    summary = [f"{counts[v]} {v}" for v in C.VERDICTS if counts[v]]
    doc.p(f"{len(rows)} claims of the seed checked: " + ", ".join(summary) + ".")
    if missing:
        doc.p("Parts not finished in this run directory (their claims read 'not run'): "
              + ", ".join(missing) + ".")
    if corrupt:
        doc.p("Parts whose stored results failed verification and were not read (run the "
              "study again to recompute them): " + "; ".join(corrupt.values()) + ".")

    _model_section(doc, st)
    _settings_section(doc, manifest)

    doc.h(2, "Seed claims vs this run")
    doc.p("Every verdict is computed from this run's stored results (geardyn.study.claims). "
          "A value agrees when |this run - seed| <= tolerance, the tolerance being 1.5 units "
          "of the seed's last stated digit or the Omega step of the data, whichever is "
          "larger; intervals compare both ends; basin trends need every step to exceed two "
          "combined binomial standard errors.")
    doc.table(CLAIM_HEADERS, claims_table_rows(rows), "claims")
    doc.h(3, "How each value was measured")
    doc.table(["id", "part", "how"], [[r["id"], r["part"], r["how"]] for r in rows])

    for pname, res in results.items():
        if pname.startswith("figure1_"):
            _figure1_section(doc, run, pname, res)
    for pname, res in results.items():
        if pname.startswith("continuation_"):
            _continuation_section(doc, run, pname, res)
    basin_parts = [(p, r) for p, r in results.items() if p.startswith("basins_")]
    if basin_parts:
        _basins_section(doc, run, basin_parts, results)
    if "phi_comparison" in results:
        _phi_section(doc, run, results["phi_comparison"])
    if "bifurcation_set" in results:
        _bifurcation_set_section(doc, run, results["bifurcation_set"])
    if "seed_vs_geometry" in results:
        _seed_vs_geometry_section(doc, run, results["seed_vs_geometry"])
    _timings_section(doc, run, manifest, results)

    md = doc.markdown()
    atomic_write_text(run / "report.md", md)
    atomic_write_text(run / "report.html", doc.html(f"geardyn report: {name}"))
    return {"report_md": str(run / "report.md"), "report_html": str(run / "report.html"),
            "claims": len(rows), "counts": counts, "missing_parts": missing,
            "corrupt_parts": corrupt}


def run_header(doc: Doc, run: Path, manifest) -> None:
    """The report's title, description and the run's provenance (directory, study file,
    versions, machine, engine fingerprint)."""
    st = manifest["settings"]
    env = manifest.get("environment", {})
    doc.h(1, f"geardyn study report: {manifest['study']['name']}")
    if st["study"].get("description"):
        doc.p(st["study"]["description"])
    pk = env.get("packages", {})
    # names, not machine paths: a report moved or compared between machines says the same
    doc.ul([f"run directory: {run.resolve().name} (the folder of this report)",
            f"study file: {Path(str(manifest['study']['source'])).name} (sha256 "
            f"{manifest['study']['text_sha256'][:16]}, copy in study.toml)",
            f"created {manifest.get('created')}, updated {manifest.get('updated')}",
            f"geardyn {env.get('geardyn')}, Python {env.get('python')}, numpy "
            f"{pk.get('numpy')}, numba {pk.get('numba')}, scipy {pk.get('scipy')}, xarray "
            f"{pk.get('xarray')}, zarr {pk.get('zarr')}, matplotlib {pk.get('matplotlib')}",
            f"machine: {env.get('platform')}, {env.get('cpu_count')} CPUs",
            f"engine fingerprint (sources of the numerics, numba/numpy/scipy versions): "
            f"{manifest.get('engine', '')[:16]}"])


def write_results_dataset(run: Path, manifest: dict, rows) -> Path:
    """``results.nc``: the claims table as an xarray Dataset (dimension ``claim``) with the
    study file, every setting, the package versions and the engine fingerprint as
    attributes, so the numbers and what produced them travel together."""
    import numpy as np
    import xarray as xr

    from ..storage import write_netcdf

    def num(k):
        return np.array([np.nan if r[k] is None else float(r[k]) for r in rows])

    def txt(k):
        return np.array([str(r[k]) for r in rows], dtype=object)

    ds = xr.Dataset(
        {"value": ("claim", num("value")), "tolerance": ("claim", num("tolerance")),
         "delta": ("claim", num("delta")), "verdict": ("claim", txt("verdict")),
         "measured": ("claim", txt("measured")), "seed": ("claim", txt("seed")),
         "statement": ("claim", txt("claim")), "topic": ("claim", txt("topic")),
         "part": ("claim", txt("part")), "how": ("claim", txt("how"))},
        coords={"claim": txt("id")},
        attrs={"title": f"geardyn study {manifest['study']['name']}: seed claims vs this run",
               "study_toml": (run / "study.toml").read_text(encoding="utf-8")
               if (run / "study.toml").exists() else "",
               "settings_json": json.dumps(manifest["settings"], sort_keys=True),
               "parts_json": json.dumps({k: {"kind": v["kind"], "hash": v["hash"]}
                                         for k, v in manifest["parts"].items()},
                                        sort_keys=True),
               "environment_json": json.dumps(manifest.get("environment", {}),
                                              sort_keys=True),
               "geardyn_version": str(manifest.get("environment", {}).get("geardyn", "")),
               "engine_fingerprint": manifest.get("engine", "")})
    return write_netcdf(ds, run / "results.nc")


def _model_section(doc: Doc, st):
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


def _settings_section(doc: Doc, manifest):
    doc.h(2, "Study settings")
    rows = []
    for pname, p in manifest.get("parts", {}).items():
        s = {k: v for k, v in p["settings"].items() if k not in ("model", "formats")}
        rows.append([pname, p["kind"], json.dumps(s, separators=(", ", "=")), p["hash"][:12]])
    doc.table(["part", "kind", "settings", "hash"], rows)


def _figure1_section(doc: Doc, run: Path, pname: str, res):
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


def _continuation_section(doc: Doc, run: Path, pname: str, res):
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


def _basins_section(doc: Doc, run: Path, parts, results):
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


def _phi_section(doc: Doc, run: Path, res):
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


def _bifurcation_set_section(doc: Doc, run: Path, res):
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


def _seed_vs_geometry_section(doc: Doc, run: Path, res):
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


def _timings_section(doc: Doc, run: Path, manifest, results):
    doc.h(2, "Timings")
    hist = manifest.get("history", [])
    last = hist[-1]["parts"] if hist else {}
    rows, total = [], 0.0
    for pname in manifest.get("parts", {}):
        meta = _read_json(run / "parts" / pname / "part.json", {})
        sec = meta.get("seconds")
        total += sec or 0.0
        rows.append([pname, last.get(pname, "-"), _f(sec, 1) if sec is not None else "-",
                     meta.get("finished", "-")])
    rows.append(["total compute", "", _f(total, 1), ""])
    doc.table(["part", "status in the last run", "compute seconds", "computed at"], rows)
    if hist:
        doc.p(f"Runs of this directory: {len(hist)}; the last took {hist[-1]['seconds']:.1f} s "
              f"(wall clock, report excluded).")
