"""The study report: ``report.md`` and a self-contained ``report.html`` from a run directory.

Everything is read from the run directory (``run.json``, ``parts/*/results.json`` and the
figures), so ``geardyn report RUN_DIR`` rebuilds the report of any finished or partial run.
The claims table is evaluated here (``geardyn.study.claims``) and also written as
``claims.csv``, ``claims.json`` and ``claims.md``.  The HTML embeds every figure as a base64
PNG and its CSS inline: it needs no network and no other file.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import xarray as xr

from ..storage import atomic_write_json, atomic_write_text, write_netcdf
from ..study import claims as C
from .document import Doc, _f, _read_json, run_header, settings_section, timings_section
from .hb_sections import frf_section, nvh_section
from .models import build_model_report
from .seed_sections import (
    basins_section,
    bifurcation_set_section,
    continuation_section,
    figure1_section,
    model_section,
    phi_section,
    seed_vs_geometry_section,
    zone_moves,
)

__all__ = ["CLAIM_HEADERS", "Doc", "build_report", "claims_csv", "claims_table_rows",
           "write_results_dataset", "zone_moves"]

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

    model_section(doc, st)
    settings_section(doc, manifest)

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
            figure1_section(doc, run, pname, res)
    for pname, res in results.items():
        if pname.startswith("continuation_"):
            continuation_section(doc, run, pname, res)
    basin_parts = [(p, r) for p, r in results.items() if p.startswith("basins_")]
    if basin_parts:
        basins_section(doc, run, basin_parts, results)
    if "phi_comparison" in results:
        phi_section(doc, run, results["phi_comparison"])
    if "bifurcation_set" in results:
        bifurcation_set_section(doc, run, results["bifurcation_set"])
    if "seed_vs_geometry" in results:
        seed_vs_geometry_section(doc, run, results["seed_vs_geometry"])
    if "frf" in results:
        frf_section(doc, run, "frf", results["frf"])
    if "nvh" in results:
        nvh_section(doc, run, results["nvh"])
    timings_section(doc, run, manifest, results)

    md = doc.markdown()
    atomic_write_text(run / "report.md", md)
    atomic_write_text(run / "report.html", doc.html(f"geardyn report: {name}"))
    return {"report_md": str(run / "report.md"), "report_html": str(run / "report.html"),
            "claims": len(rows), "counts": counts, "missing_parts": missing,
            "corrupt_parts": corrupt}


def write_results_dataset(run: Path, manifest: dict, rows) -> Path:
    """``results.nc``: the claims table as an xarray Dataset (dimension ``claim``) with the
    study file, every setting, the package versions and the engine fingerprint as
    attributes, so the numbers and what produced them travel together."""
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
