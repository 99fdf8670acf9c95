"""The seed's claims, and how each is measured from a run directory's stored results.

``CLAIMS`` is the catalogue: every statement of the seed study that a part of the study can
test (Figure 1 for b = 0.2 and 0.6, the continuation of section 3.2, the basins of section 3.3)
plus the phase-convention finding.  ``evaluate(run_dir)`` reads the parts' ``results.json`` and
returns one row per claim -- always all of them; a claim whose part is not in the run is
``not run``.

Verdicts are computed, never written down:

* a value ("~0.62", "~1.106") *agrees* when ``|measured - seed| <= tol`` with
  ``tol = max(1.5 units of the seed's last stated digit, the Omega step of the data)``
  (0.015 for "~0.62", 0.0015 for "~1.106"; continuation values are located to ~1e-10, so
  only the first term counts for them), and otherwise *disagrees*; *not found* when the
  feature is absent;
* "present" features agree when found; a bound ("> 1.94") agrees when the measured onset is
  at most ``seed + tol``;
* interval claims compare both ends (measured intervals are written ``[lo, hi]``, so that
  they do not read like n-p-q orbit labels); basin trends use the step test of
  ``geardyn.basins.study.check_trend`` (each step of the fraction must move by more than
  two combined binomial standard errors: agrees / disagrees / partly disagrees / inconclusive);
* statements about labels (which orbits coexist, which orbit a bifurcation produces) agree
  when the computed labels contain the seed's;
* a saddle lies on a basin boundary when at least ``BOUNDARY_SHARE`` (one half) of its
  stable-manifold points separate two basins -- one threshold for every interval;
* chaotic bands of the phase comparison are those of the sweeps (as for Figure 1, and as the
  figures shade them); bands where only grid runs are chaotic are named beside them.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..storage import check_record
from .claims_basins import _basin_claims, _phi_claims, grid_only_bands
from .claims_figures import _continuation_claims, _figure1_claims, components, coverage
from .verdicts import (
    BOUNDARY_SHARE,
    VERDICTS,
    Measured,
    SeedClaim,
    approx,
    at_most,
    interval,
    seed_tolerance,
    span,
)

__all__ = ["BOUNDARY_SHARE", "CLAIMS", "VERDICTS", "Measured", "SeedClaim", "approx",
           "at_most", "components", "counts", "coverage", "evaluate", "grid_only_bands",
           "interval", "load_results", "seed_tolerance", "span"]

CLAIMS: tuple[SeedClaim, ...] = tuple(_figure1_claims() + _continuation_claims()
                                      + _basin_claims() + _phi_claims())


# -- evaluation -----------------------------------------------------------------------------------
def load_results(run_dir, corrupt: dict | None = None) -> dict:
    """``{part name: results}`` of the finished parts of a run directory.

    A part's ``results.json`` is read only when it matches the size and SHA-256 recorded in
    its ``part.json`` (``geardyn.study.runner`` writes both); a part that does not is left
    out, and when ``corrupt`` is a dict its ``{part name: reason naming the file}`` is added
    there."""
    out = {}
    parts = Path(run_dir) / "parts"
    if parts.is_dir():
        for d in sorted(parts.iterdir()):
            f = d / "results.json"
            if not (f.is_file() and (d / "part.json").is_file()):
                continue
            shown = f"parts/{d.name}"
            try:
                with open(d / "part.json", encoding="utf-8") as fh:
                    rec = json.load(fh)["files"]["results.json"]
            except (OSError, ValueError, KeyError, TypeError):
                bad = f"{shown}/part.json is unreadable or lists no results.json"
            else:
                bad = check_record(f, rec, f"{shown}/results.json")
            if bad is None:
                try:
                    with open(f, encoding="utf-8") as fh:
                        out[d.name] = json.load(fh)
                    continue
                except (OSError, ValueError) as exc:
                    bad = f"{shown}/results.json is unreadable ({exc})"
            if corrupt is not None:
                corrupt[d.name] = bad
    return out


def evaluate(results: dict) -> list[dict]:
    """One row per claim of ``CLAIMS`` from ``{part: results}`` (see ``load_results``)."""
    rows = []
    for c in CLAIMS:
        res = results.get(c.part)
        if res is None:
            m = Measured("-", "not run", f"part {c.part} is not in this run")
        else:
            try:
                m = c.evaluate(res, c)
            except (KeyError, IndexError, TypeError, ValueError) as exc:
                m = Measured("-", "not found", f"could not be read from {c.part}: {exc!r}")
        assert m.verdict in VERDICTS, m.verdict
        rows.append({"id": c.id, "section": c.section, "topic": c.topic, "claim": c.claim,
                     "seed": c.seed, "measured": m.measured, "value": m.value,
                     "tolerance": m.tol, "delta": m.delta, "verdict": m.verdict,
                     "how": m.how, "part": c.part})
    return rows


def counts(rows) -> dict:
    out = {v: 0 for v in VERDICTS}
    for r in rows:
        out[r["verdict"]] += 1
    return out
