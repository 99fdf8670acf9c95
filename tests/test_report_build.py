"""The report's content: sections, tables, embedded figures, and the claims rules."""

from __future__ import annotations

import base64
import json
import math
import re

import pytest

from geardyn.study import claims as C
from geardyn.study import claims_figures as CF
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
                 "## Phase convention", "## Timings",
                 "## Two-parameter bifurcation set and fault fingerprints",
                 "### Codimension-2 points", "### Fault fingerprints",
                 "## Table 2 pair: seed model vs stiffness and TE from the geometry"):
        assert head in md, head
    for name in ("GR1", "SN1", "GR2-SN2", "SN3", "SN4"):
        assert f"| {name} |" in md, name
    # the bifurcation set: the grazing-fold point once, on both its curves (numbered by kind:
    # SN before GR, whatever order they were found in), the fingerprints
    assert re.search(r"\| GR-SN1 \| GR-SN \| 1 \| 0\.5054\d\d \| 0\.676\d\d\d \| "
                     r"\d+ \(SN\), \d+ \(GR\) \|", md)
    assert len(re.findall(r"\| GR-SN\d \| GR-SN \|", md)) == 1
    assert "Each point is listed once, with the curves that meet there" in md
    assert re.search(r"\| CP1 \| CP \| 1 \| 0\.5137\d\d \| 0\.697\d\d\d \|", md)
    # the curves over the brute-force plane, checked on its region boundaries, and in rpm x um
    assert re.search(r"Curves on the plane's region boundaries .* of (\d+) neighbouring grid "
                     r"points .*, \1 have a curve within one cell", md)
    assert "parts/bifurcation_set/bifurcation_set_rpm.png" in md
    assert "Physical units: HelicalPair.seed_table2() at " in md
    assert re.search(r"\| SN3 \| 0\.719002 \| -0\.71\d\d \|", md)
    assert "Events that move with b (backlash wear): GR2-SN2, SN3, SN4, GR3;" in md
    assert "events that do not (|d/db| <= 0.0001: orbits that never reach the back flank): " \
           "GR1, SN1." in md
    # the Table 2 pair: which events move, and by how much in rpm (500 rpm steps)
    assert "| seed one-harmonic | [5500, 6500] |" in md
    # (the geometric side as the loaded-contact model gives it since issue 22: the seed side
    # is unchanged)
    assert "| up | grazing | 1-0-0 -> 1-1-0 | 6250 | 5750 | -500 | 1-1-0 -> 1-0-0 |" in md
    assert re.search(r"Events that move: [^.]*up grazing 1-0-0 -> 1-1-0: 6250 -> 5750 rpm "
                     r"\(-500 rpm, geometric labels 1-1-0 -> 1-0-0\)", md)
    assert re.search(r"Seed events with no geometric counterpart: [^.]*down jump 1-1-0 -> "
                     r"1-1-1 at 6250 rpm", md)
    assert "### Danger zones: seed model vs stiffness and TE from the geometry" in md
    assert "| [5500, 6500] (coexistence, double-sided) | [6500, 8000] (coexistence) | +1000 | " \
           "+1500 |" in md
    assert "Zones that move: [5500, 6500] -> [6500, 8000] rpm (lower end +1000, upper end " \
           "+1500 rpm; reasons coexistence, double-sided -> coexistence)." in md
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
    assert CF._interval_a(res) == (0.566, 0.69)
    st, un = CF._labels_at(res, 0.65)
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
    assert CF._c_sn(res, claim).verdict == "agrees"
    pd = next(c for c in C.CLAIMS if c.id == "C-b0.6-05")
    m = CF._c_first_pd(res, pd)
    assert m.verdict == "disagrees" and m.value == 1.20
    assert "1.107" in m.how  # the nearest PD on another branch is named


def test_every_claim_is_not_run_without_results():
    rows = C.evaluate({})
    assert len(rows) == len(C.CLAIMS)
    assert {r["verdict"] for r in rows} == {"not run"}


# -- a report a researcher can read ---------------------------------------------------------------
def _figure1_results(hysteresis):
    return {"b": 0.6, "model": {"phi": math.pi},
            "diagram": {"values": 12, "step": 0.02, "range": [1.1, 1.3],
                        "chaos_any": [{"lo": 1.0, "hi": 1.1, "max_lle": 0.05}],
                        "chaos_sweeps": [{"lo": 1.0, "hi": 1.1, "max_lle": 0.05}],
                        "hysteresis": hysteresis},
            "figures": ["figure1_b0.6.png"],
            "tables": {"census": "c.csv", "hysteresis": "h.csv", "events": "e.csv"},
            "dataset": "d.zarr"}


def test_hysteresis_table_has_no_python_list_reprs(tmp_path):
    from geardyn.report.build import Doc
    from geardyn.report.seed_sections import figure1_section

    doc = Doc()
    figure1_section(doc, tmp_path, "figure1_b0.6", _figure1_results(
        [{"lo": 0.62, "hi": 0.688, "n_values": 18, "up_labels": ["1-0-0", "1-1-0"],
          "down_labels": ["1-1-1"]}]))
    md = doc.markdown()
    rows = [line for line in md.splitlines() if line.startswith("| 0.62")]
    assert len(rows) == 1, md
    assert "[" not in rows[0] and "'" not in rows[0] and "=" not in rows[0], rows[0]
    assert "1-0-0, 1-1-0" in rows[0] and "1-1-1" in rows[0]
    # intervals are not printed like orbit labels (1.0 to 1.1 is not "1-1.1")
    assert "1-1.1" not in md and "[1, 1.1]" in md


def test_report_has_no_quasi_periodic_and_names_unresolved_runs(ref, tmp_path):
    md = (ref / "report.md").read_text()
    assert "quasi-periodic" not in md.lower()
    html = (ref / "report.html").read_text()
    assert "quasi-periodic" not in html.lower()
    from geardyn.diagram.classify import MOTIONS, UNRESOLVED_REASON

    assert "unresolved" in MOTIONS and "quasi-periodic" not in MOTIONS
    assert UNRESOLVED_REASON in md  # the reason is stated


def test_captions_state_phi(ref):
    md = (ref / "report.md").read_text()
    caps = re.findall(r"!\[([^\]]*)\]\(", md)
    assert len(caps) >= 8
    for c in caps:
        assert "φ = " in c, c


def test_intervals_are_not_printed_like_orbit_labels(ref):
    """A decimal interval is written [lo, hi]; "1.33-1.83" reads like an n-p-q label."""
    rows = json.loads((ref / "claims.json").read_text())
    # number-number, but not a complex multiplier (a-bj)
    pat = re.compile(r"\d\.\d+-\d+(?:\.\d+)?(?![\d.]*j)|\d-\d+\.\d+(?![\d.]*j)")
    for r in rows:
        if not r["id"].startswith("F1-"):  # Figure-1 rows are measured by geardyn.diagram
            assert not pat.search(r["measured"]), (r["id"], r["measured"])
            assert not pat.search(r["how"]), (r["id"], r["how"])
    md = (ref / "report.md").read_text()
    own = [line for line in md.splitlines()
           if not re.match(r"\| (F1|C|B|P)-", line) and "seed" not in line.lower()]
    bad = [line for line in own if pat.search(line)]
    assert bad == [], bad[:5]


def test_one_boundary_share_threshold():
    assert 0.0 < C.BOUNDARY_SHARE < 1.0
    res = {"manifolds": True, "omegas": [1.2],
           "saddles": {"1.2": [{"label": "U2-1-0", "boundary_fraction": 0.6},
                               {"label": "U2-1-1", "boundary_fraction": 0.6},
                               {"label": "U1-1-0", "boundary_fraction": 0.6}]}}
    a = next(c for c in C.CLAIMS if c.id == "B-A-06")
    b = next(c for c in C.CLAIMS if c.id == "B-B-04")
    va, vb = a.evaluate(res, a), b.evaluate(res, b)
    assert va.verdict == vb.verdict == "agrees"  # the same share counts for both intervals
    assert f">= {C.BOUNDARY_SHARE:g}" in va.how and f">= {C.BOUNDARY_SHARE:g}" in vb.how


def test_model_docstrings_are_plain_text_in_the_report():
    """Issue 23 item 11: the model's RST docstring is rendered as plain text (one rule)."""
    import sys

    from geardyn.models import shipped_models
    from geardyn.report.document import plain_text

    got = plain_text("Title\n=====\n\nsee :class:`Foo`, ``f_b(y) = y - b`` and `bar <http://x>`_"
                     " with **strong** and *emphasis*; a * b * c stays::\n\n    x'' = -x\n"
                     ".. math::\n\n   y = 2*pi*x\n")
    assert got == ("Title\n\nsee Foo, f_b(y) = y - b and bar with strong and emphasis; "
                   "a * b * c stays:\n\n    x'' = -x\n\n   y = 2*pi*x")
    for name, cls in shipped_models().items():
        text = plain_text(sys.modules[cls.__module__].__doc__ or "")
        assert "`" not in text and ":math:" not in text, name
