"""The report's content: sections, tables, embedded figures, and the claims rules."""

from __future__ import annotations

import base64
import json
import math
import re

import pytest

from geardyn.study import claims as C
from support.studies import reference_run


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    return reference_run(tmp_path_factory)


def test_markdown_sections_and_tables(ref):
    md = (ref / "report.md").read_text()
    for head in ("# geardyn study report: tiny", "## Summary", "## Model and parameters",
                 "## Study settings", "## Seed claims vs this run",
                 "## Figure 1, b = 0.6", "## Figure 2, b = 0.6", "### Bifurcation table",
                 "## Basins of attraction", "Attractor census with basin fractions",
                 "## Phase convention", "## Timings"):
        assert head in md, head
    for name in ("GR1", "SN1", "GR2-SN2", "SN3", "SN4"):
        assert f"| {name} |" in md, name
    # every figure referenced by the markdown exists
    figs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(figs) >= 8
    for f in figs:
        assert (ref / f).exists(), f
    # the census rows carry fractions with standard errors
    assert re.search(r"\| 0\.61 \| 1-1-1 \| periodic \| 1 \| \d+\.\d% \+- \d+\.\d\d \|", md)


def test_html_embeds_decodable_pngs(ref):
    html = (ref / "report.html").read_text()
    blobs = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
    md_figs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", (ref / "report.md").read_text())
    assert len(blobs) == len(md_figs)
    for b in blobs:
        assert base64.b64decode(b)[:8] == b"\x89PNG\r\n\x1a\n"
    assert html.count("<tr>") > 100


def test_claims_json_agrees_with_csv_and_stored_results(ref):
    rows = json.loads((ref / "claims.json").read_text())
    again = C.evaluate(C.load_results(ref))
    assert rows == json.loads(json.dumps(again))  # reproducible from the stored results


# -- the rules on synthetic data (they can fail) ---------------------------------------------------
def test_seed_tolerance_rule():
    assert C.seed_tolerance("~0.62") == pytest.approx(0.015)
    assert C.seed_tolerance("~1.106") == pytest.approx(0.0015)
    assert C.seed_tolerance("~1.106", step=0.004) == pytest.approx(0.004)
    assert C.seed_tolerance("> 1.94") == pytest.approx(0.015)
    assert C.approx(0.634, 0.62, "~0.62", 0.0, "").verdict == "agrees"
    assert C.approx(0.636, 0.62, "~0.62", 0.0, "").verdict == "disagrees"
    assert C.approx(None, 0.62, "~0.62", 0.0, "").verdict == "not found"
    assert C.at_most(1.951, 1.94, "> 1.94", 0.0, "").verdict == "agrees"
    assert C.at_most(1.96, 1.94, "> 1.94", 0.0, "").verdict == "disagrees"
    m = C.interval(1.33, 1.90, 1.32, 1.82, "~1.32-1.82", 0.0, "")
    assert m.verdict == "partly disagrees" and math.isclose(m.delta, 0.08)


def _seg(lo, hi, period, label):
    return {"lo": lo, "hi": hi, "period": period, "label": label,
            "stable": not label.startswith("U"), "points": 5}


def test_coverage_and_coexistence_intervals():
    segs = [_seg(0.2, 0.69, 1, "1-0-0"), _seg(0.51, 0.72, 1, "1-1-1"),
            _seg(0.566, 1.12, 1, "1-1-0"), _seg(0.6, 0.7, 1, "U1-1-0")]
    pieces = C.coverage(segs, lambda s: s["stable"])
    assert C.components(pieces, 3) == [(0.566, 0.69)]
    res = {"branches": [{"segments": segs}]}
    assert C._interval_a(res) == (0.566, 0.69)
    st, un = C._labels_at(res, 0.65)
    assert st == {"1-0-0", "1-1-1", "1-1-0"} and un == {"U1-1-0"}


def test_continuation_claims_on_synthetic_branches():
    sp = [{"branch": "0:P1", "name": "SN1", "kind": "SN", "value": 0.6184,
           "label_before": "1-1-1", "label_after": "U1-1-1"},
          {"branch": "0:P1", "name": "PD1", "kind": "PD", "value": 1.20,
           "label_before": "1-1-0", "label_after": "U1-1-0"},
          {"branch": "1:P2", "name": "PD1", "kind": "PD", "value": 1.107,
           "label_before": "2-1-1", "label_after": "U2-1-1"}]
    res = {"special_points": sp, "branches": [], "max_period": 2}
    claim = next(c for c in C.CLAIMS if c.id == "C-b0.2-01")
    assert C._c_sn(res, claim).verdict == "agrees"
    pd = next(c for c in C.CLAIMS if c.id == "C-b0.6-05")
    m = C._c_first_pd(res, pd)
    assert m.verdict == "disagrees" and m.value == 1.20
    assert "1.107" in m.how  # the nearest PD on another branch is named


def test_every_claim_is_not_run_without_results():
    rows = C.evaluate({})
    assert len(rows) == len(C.CLAIMS)
    assert {r["verdict"] for r in rows} == {"not run"}
