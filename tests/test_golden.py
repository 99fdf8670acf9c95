"""Golden results: the quick study's claims (``claims.json``: verdict and measured value of
every seed claim) are compared with the committed file ``tests/data/golden/claims_quick.json``,
as AUTO's demo suite and Siconos's ``.ref`` files do, so that an unintended change of any
result fails the suite (issue 22).  A deliberate change regenerates the file with
``make golden`` and says why in its commit.

Tolerances: the id, verdict, part and the measured text of a claim without a numeric value
must be equal; a numeric value within ``REL`` (relative, at least ``ABS`` absolute) of the
golden one.  The quick study's values are located events (a fold, a grazing, an interval end)
and fractions, exact to far better than ``REL`` on any machine: a difference above it is a
changed result, not rounding.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from geardyn.report import build_report
from geardyn.study import load_profile, run_study

GOLDEN = Path(__file__).parent / "data" / "golden" / "claims_quick.json"
REL = 1e-6
ABS = 1e-9


def compare_claims(got: list[dict], want: list[dict]) -> list[str]:
    """Every difference between two claims tables beyond the module's tolerances."""
    errs = []
    g = {row["id"]: row for row in got}
    w = {row["id"]: row for row in want}
    for cid in sorted(set(g) ^ set(w)):
        errs.append(f"{cid}: only in {'this run' if cid in g else 'the golden file'}")
    for cid in sorted(set(g) & set(w)):
        a, b = g[cid], w[cid]
        for key in ("verdict", "part", "claim"):
            if a.get(key) != b.get(key):
                errs.append(f"{cid}: {key} {a.get(key)!r}, golden {b.get(key)!r}")
        va, vb = a.get("value"), b.get("value")
        if isinstance(vb, int | float) and not isinstance(vb, bool):
            if not (isinstance(va, int | float) and math.isfinite(va)
                    and abs(va - vb) <= max(ABS, REL * abs(vb))):
                errs.append(f"{cid}: value {va!r}, golden {vb!r} (tolerance "
                            f"{max(ABS, REL * abs(vb)):.1e})")
        elif va != vb or (vb is None and a.get("measured") != b.get("measured")):
            errs.append(f"{cid}: measured {a.get('measured')!r} / {va!r}, golden "
                        f"{b.get('measured')!r} / {vb!r}")
    return errs


def test_compare_claims_catches_what_it_should():
    row = {"id": "X", "verdict": "agrees", "part": "p", "claim": "c", "value": 1.0,
           "measured": "1"}
    assert compare_claims([row], [row]) == []
    assert compare_claims([{**row, "value": 1.0 + 2e-6}], [row])
    assert compare_claims([{**row, "value": 1.0 + 5e-7}], [row]) == []
    assert compare_claims([{**row, "verdict": "disagrees"}], [row])
    assert compare_claims([{**row, "value": None, "measured": "a"}],
                          [{**row, "value": None, "measured": "b"}])
    assert compare_claims([], [row]) == ["X: only in the golden file"]


@pytest.fixture(scope="module")
def quick_claims(tmp_path_factory):
    out = tmp_path_factory.mktemp("golden") / "quick"
    run_study(load_profile("quick"), out, progress="quiet", report=build_report)
    return json.loads((out / "claims.json").read_text())


def test_quick_study_claims_equal_the_golden_file(quick_claims):
    want = json.loads(GOLDEN.read_text())
    errs = compare_claims(quick_claims, want)
    assert not errs, "\n".join(errs) + "\n(regenerate with `make golden` if intended)"
