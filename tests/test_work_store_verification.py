"""An unfinished study part resumes from its chunk store in ``.work/<part>-<hash>/store``; the
store's completed chunks are verified (size and SHA-256) before they are reused, so a corrupt
chunk there is recomputed instead of flowing into the part's results."""

from __future__ import annotations

import json
import shutil

import pytest

from geardyn.diagram import study as DS
from geardyn.diagram.runlog import run_record
from geardyn.report import build_report
from geardyn.study import load_text, run_study
from geardyn.study import parts as P
from geardyn.study import runner as R
from test_part_verification import FIG1, PART


class Stop(Exception):
    pass


@pytest.fixture(scope="module", autouse=True)
def _fixed_engine():
    fp = R.engine()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(R, "engine", lambda: fp)
        yield fp


def test_corrupt_chunk_in_an_unfinished_work_store_is_recomputed(tmp_path, monkeypatch):
    base = tmp_path / "base"
    run_study(load_text(FIG1), base, progress="quiet", report=build_report)
    out = tmp_path / "run"
    original = P.RUNNERS["figure1"]

    def killed_after_the_diagram(*a, **kw):
        original(*a, **kw)
        raise Stop  # the part's stores are complete, its results not yet written

    monkeypatch.setitem(P.RUNNERS, "figure1", killed_after_the_diagram)
    with pytest.raises(Stop):
        run_study(load_text(FIG1), out, progress="quiet", report=build_report)
    monkeypatch.setitem(P.RUNNERS, "figure1", original)
    stores = list((out / ".work").glob(f"{PART}-*/store/*.zarr"))
    assert len(stores) == 1
    chunk = sorted(p for p in (stores[0] / "grid_pts" / "c" / "1").rglob("*") if p.is_file())[0]
    data = bytearray(chunk.read_bytes())
    data[len(data) // 2] ^= 0xFF
    chunk.write_bytes(bytes(data))
    seen = []
    diagram = DS.bifurcation_diagram

    def spy(*a, **kw):
        ds = diagram(*a, **kw)
        seen.append(run_record(ds))
        return ds

    monkeypatch.setattr(DS, "bifurcation_diagram", spy)
    # the part silences warnings
    res = run_study(load_text(FIG1), out, progress="quiet", report=build_report)
    assert {o.name: o.status for o in res.outcomes} == {PART: "resumed"}
    assert len(seen) == 1 and seen[0]["pieces_computed"] == 1
    assert "grid_pts/c/1/" in seen[0]["store_recomputed"]
    assert "SHA-256" in seen[0]["store_recomputed"]
    a = json.loads((out / "parts" / PART / "results.json").read_text())
    b = json.loads((base / "parts" / PART / "results.json").read_text())
    assert a == b
    shutil.rmtree(base)
