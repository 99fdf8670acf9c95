"""A finished part is verified against its recorded hashes before it is reused: a changed,
truncated or swapped file (results.json, a chunk of a zarr store) is detected, named, and the
part is recomputed; the engine fingerprint covers all the numerics of a part."""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from geardyn.report import build_report
from geardyn.study import load_text, run_study
from geardyn.study import runner as R
from geardyn.study.claims import load_results
from support.studies import one_part

PART = "figure1_b0.6"
ENGINE = R.engine

#: the Figure-1 part of the tiny test study alone (about a second)
FIG1 = one_part("verify", "figure1")


@pytest.fixture(scope="module", autouse=True)
def _fixed_engine():
    """The fingerprint of the sources, taken once: other edits to the sources while this module
    runs must not turn a reuse test into an engine-change test."""
    fp = R.engine()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(R, "engine", lambda: fp)
        yield fp


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("verify") / "run"
    run_study(load_text(FIG1), out, progress="quiet", report=build_report)
    return out


def _rerun(base: Path, tmp_path: Path, corrupt) -> tuple[R.RunResult, str, Path]:
    out = tmp_path / "run"
    shutil.copytree(base, out)
    corrupt(out / "parts" / PART)
    stream = io.StringIO()
    res = run_study(load_text(FIG1), out, progress="plain", stream=stream, report=build_report)
    return res, stream.getvalue(), out


def _chunks(part: Path, var: str = "y1") -> list[Path]:
    return sorted(p for p in (part / "diagram_b0.6.zarr" / var).rglob("*")
                  if p.is_file() and p.name != "zarr.json")


def _check_recomputed(res, text: str, out: Path, base: Path, named: str) -> None:
    status = {o.name: o.status for o in res.outcomes}
    assert status == {PART: "computed"}, text
    assert f"parts/{PART}/{named}" in text, text
    assert "recomput" in text
    ev = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    bad = [e for e in ev if e["event"] == "part_corrupt"]
    assert len(bad) == 1 and bad[0]["part"] == PART and named in bad[0]["file"]
    # the recomputed part is the uncorrupted one, and verifies again
    a = json.loads((out / "parts" / PART / "results.json").read_text())
    b = json.loads((base / "parts" / PART / "results.json").read_text())
    assert a == b
    da = xr.open_zarr(out / "parts" / PART / "diagram_b0.6.zarr", consolidated=False)
    db = xr.open_zarr(base / "parts" / PART / "diagram_b0.6.zarr", consolidated=False)
    for v in ("y1", "y2", "lle", "period"):
        np.testing.assert_array_equal(da[v].values, db[v].values, err_msg=v)
    meta = json.loads((out / "parts" / PART / "part.json").read_text())
    assert R.verify_part(out / "parts" / PART, meta) is None
    assert json.loads((out / "claims.json").read_text()) == \
        json.loads((base / "claims.json").read_text())


def test_intact_part_is_reused(base, tmp_path):
    res, text, out = _rerun(base, tmp_path, lambda d: None)
    assert {o.name: o.status for o in res.outcomes} == {PART: "reused"}
    assert "corrupt" not in text


def test_zarr_stores_are_recorded_with_hashes(base):
    meta = json.loads((base / "parts" / PART / "part.json").read_text())
    rec = meta["files"]["diagram_b0.6.zarr"]
    assert rec["directory"] is True
    files = rec["files"]
    assert len(files) >= 10 and all(len(v["sha256"]) == 64 for v in files.values())
    some = next(k for k in files if k.startswith("y1/"))
    p = base / "parts" / PART / "diagram_b0.6.zarr" / some
    assert R.sha256_file(p) == files[some]["sha256"]


def test_edited_results_json_is_recomputed(base, tmp_path):
    def edit(d):
        f = d / "results.json"
        r = json.loads(f.read_text())
        r["diagram"]["step"] = 0.5  # still valid JSON, just wrong
        f.write_text(json.dumps(r))

    _check_recomputed(*_rerun(base, tmp_path, edit), base, "results.json")


def test_truncated_results_json_is_recomputed(base, tmp_path):
    def truncate(d):
        f = d / "results.json"
        f.write_bytes(f.read_bytes()[:100])

    _check_recomputed(*_rerun(base, tmp_path, truncate), base, "results.json")


def test_truncated_zarr_chunk_is_recomputed(base, tmp_path):
    def truncate(d):
        c = _chunks(d)[0]
        c.write_bytes(c.read_bytes()[:-7])

    chunk = _chunks(base / "parts" / PART)[0].relative_to(base / "parts" / PART)
    _check_recomputed(*_rerun(base, tmp_path, truncate), base, str(chunk))


def test_deleted_stored_file_is_reported_and_recomputed(base, tmp_path):
    """A deleted file is named and logged like a changed one (it was recomputed silently)."""
    _check_recomputed(*_rerun(base, tmp_path, lambda d: (d / "results.json").unlink()), base,
                      "results.json")
    chunk = _chunks(base / "parts" / PART)[0].relative_to(base / "parts" / PART)
    out2 = tmp_path / "again"
    out2.mkdir()
    _check_recomputed(*_rerun(base, out2, lambda d: (d / chunk).unlink()), base, str(chunk))


def test_deleted_part_json_is_reported_and_recomputed(base, tmp_path):
    _check_recomputed(*_rerun(base, tmp_path, lambda d: (d / "part.json").unlink()), base,
                      "part.json")


def test_swapped_zarr_chunks_are_recomputed(base, tmp_path):
    """Chunks of two variables of the same shape swapped: every file is intact, the store
    opens, and only the hashes tell (y1 would read y2's values)."""
    def swap(d):
        a, b = _chunks(d, "y1")[0], _chunks(d, "y2")[0]
        da, db = a.read_bytes(), b.read_bytes()
        assert da != db
        a.write_bytes(db)
        b.write_bytes(da)

    _check_recomputed(*_rerun(base, tmp_path, swap), base, "diagram_b0.6.zarr/y1/c/")


def test_extra_file_in_a_store_is_detected(base, tmp_path):
    def add(d):
        (d / "diagram_b0.6.zarr" / "y1" / "stray").write_bytes(b"x")

    _check_recomputed(*_rerun(base, tmp_path, add), base, "diagram_b0.6.zarr/y1/stray")


def test_store_recorded_without_hashes_is_recomputed(base, tmp_path):
    def legacy(d):
        f = d / "part.json"
        meta = json.loads(f.read_text())
        meta["files"]["diagram_b0.6.zarr"] = {"directory": True}
        f.write_text(json.dumps(meta))

    _check_recomputed(*_rerun(base, tmp_path, legacy), base, "diagram_b0.6.zarr")


def test_report_reads_no_corrupt_results(base, tmp_path):
    """``geardyn report`` alone: a truncated results.json is named, not a bare JSON error."""
    out = tmp_path / "run"
    shutil.copytree(base, out)
    f = out / "parts" / PART / "results.json"
    f.write_bytes(f.read_bytes()[:100])
    bad: dict = {}
    assert load_results(out, corrupt=bad) == {}
    assert list(bad) == [PART] and f"parts/{PART}/results.json" in bad[PART]
    from geardyn.report import build_report

    info = build_report(out)
    assert info["corrupt_parts"] == {PART: bad[PART]}
    md = (out / "report.md").read_text()
    assert f"parts/{PART}/results.json" in md


# -- the engine fingerprint -----------------------------------------------------------------------
def _scratch_package(tmp_path: Path) -> Path:
    src = Path(R.__file__).resolve().parent.parent
    dst = tmp_path / "geardyn"
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    return dst


@pytest.mark.parametrize("rel", ["continuation/branch.py", "basins/mappers.py",
                                 "diagram/census.py", "kernels/periodmap.py", "shooting.py",
                                 "lyapunov.py", "study/parts.py", "plots/branch.py"])
def test_fingerprint_covers_the_numerics(tmp_path, rel):
    pkg = _scratch_package(tmp_path)
    before = R.numerics_fingerprint(pkg)
    f = pkg / rel
    assert f.exists(), rel
    f.write_text(f.read_text() + "\n# changed\n")
    assert R.numerics_fingerprint(pkg) != before


@pytest.mark.parametrize("rel", ["cli/main.py", "report/build.py", "study/claims.py"])
def test_fingerprint_ignores_presentation_code(tmp_path, rel):
    pkg = _scratch_package(tmp_path)
    before = R.numerics_fingerprint(pkg)
    f = pkg / rel
    f.write_text(f.read_text() + "\n# changed\n")
    assert R.numerics_fingerprint(pkg) == before


def test_engine_is_the_package_fingerprint():
    assert ENGINE() == R.numerics_fingerprint()
