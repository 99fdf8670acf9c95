"""A tiny study end to end through the command line: every output file exists and opens, the
claims table has a row per claim, unchanged parts are reused, --update recomputes only the
changed part."""

from __future__ import annotations

import csv
import json
import shutil

import numpy as np
import pytest
import xarray as xr

from geardyn.cli.main import run
from geardyn.study.claims import CLAIMS, VERDICTS
from support.studies import TINY, events, reference_output, reference_run, write

PARTS = ["continuation_b0.6", "figure1_b0.6", "basins_A", "phi_comparison", "bifurcation_set",
         "seed_vs_geometry"]


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    return reference_run(tmp_path_factory)


def _open(path):
    """Open a result file by its type (fails if it cannot be read)."""
    suf = path.suffix
    if suf == ".json":
        return json.loads(path.read_text())
    if suf == ".csv":
        with open(path, newline="") as fh:
            return list(csv.reader(fh))
    if suf in (".md", ".toml", ".jsonl"):
        return path.read_text()
    if suf == ".png":
        import matplotlib.image as mpimg

        img = mpimg.imread(path)
        assert img.ndim == 3 and img.shape[0] > 50 and img.shape[1] > 50
        assert float(np.std(img[..., :3])) > 0.01  # not a blank image
        return img
    if suf == ".svg":
        text = path.read_text()
        assert "<svg" in text and text.rstrip().endswith("</svg>")
        return text
    if suf == ".pdf":
        assert path.read_bytes().startswith(b"%PDF")
        return None
    if suf == ".zarr":
        ds = xr.open_zarr(path, consolidated=False)
        assert len(ds.data_vars) > 0
        return ds
    if suf == ".nc":
        ds = xr.open_dataset(path)
        assert ("labels" in ds) or ("verdict" in ds)
        ds.load()
        ds.close()
        return ds
    raise AssertionError(f"unexpected result file {path}")


def test_every_output_file_exists_and_opens(ref):
    top = ["run.json", "study.toml", "log.jsonl", "timings.json", "claims.csv", "claims.json",
           "claims.md", "report.md", "report.html", "results.nc"]
    for name in top:
        assert (ref / name).exists(), name
        if name != "report.html":
            _open(ref / name)
    assert sorted(p.name for p in (ref / "parts").iterdir()) == sorted(PARTS)
    opened = 0
    for part in PARTS:
        d = ref / "parts" / part
        meta = json.loads((d / "part.json").read_text())
        assert meta["name"] == part and meta["hash"]
        listed = set(meta["files"])
        assert "results.json" in listed
        for rel, info in meta["files"].items():
            p = d / rel
            assert p.exists(), (part, rel)
            if not info.get("directory"):
                from geardyn.study.runner import sha256_file

                assert sha256_file(p) == info["sha256"], (part, rel)
            _open(p)
            opened += 1
        # every figure the part reports is on disk in every requested format
        res = json.loads((d / "results.json").read_text())
        for fig in res["figures"]:
            for fmt in ("png", "svg"):
                assert (d / fig).with_suffix(f".{fmt}").exists(), (part, fig, fmt)
    assert opened > 25
    assert not any((ref / ".work").iterdir())  # no unfinished work left


def test_stored_settings_versions_and_study_file(ref):
    m = json.loads((ref / "run.json").read_text())
    assert (ref / "study.toml").read_text() == TINY
    assert m["settings"]["figure1"]["resolution"] == 12
    assert m["environment"]["geardyn"] and m["environment"]["packages"]["numpy"]
    assert set(m["parts"]) == set(PARTS)
    ds = xr.open_zarr(ref / "parts" / "figure1_b0.6" / "diagram_b0.6.zarr", consolidated=False)
    assert ds.attrs["model_b"] == 0.6 and abs(ds.attrs["model_phi"] - np.pi) < 1e-15
    assert ds.sizes["Omega"] == 12


def test_results_dataset_carries_the_study(ref):
    ds = xr.open_dataset(ref / "results.nc")
    assert ds.sizes["claim"] == len(CLAIMS)
    assert ds.attrs["study_toml"] == TINY
    assert json.loads(ds.attrs["settings_json"])["basins"]["resolution"] == [24, 24]
    assert json.loads(ds.attrs["environment_json"])["geardyn"] == ds.attrs["geardyn_version"]
    assert list(ds["verdict"].values) == [r["verdict"] for r in
                                         json.loads((ref / "claims.json").read_text())]
    ds.close()


def test_claims_table_has_a_row_per_claim(ref):
    rows = list(csv.DictReader(open(ref / "claims.csv", newline="")))
    assert len(rows) == len(CLAIMS) >= 50
    assert [r["id"] for r in rows] == [c.id for c in CLAIMS]
    assert len({r["id"] for r in rows}) == len(rows)
    assert all(r["verdict"] in VERDICTS for r in rows)
    md = (ref / "report.md").read_text()
    for r in rows:
        assert f"| {r['id']} |" in md
    # claims of parts that are not in the tiny study are "not run", the others are measured
    by_id = {r["id"]: r for r in rows}
    for c in CLAIMS:
        assert (by_id[c.id]["verdict"] == "not run") == (c.part not in PARTS), c.id
    # values the tiny study does measure (the continuation is exact even at toy resolution)
    assert by_id["C-b0.6-03"]["verdict"] == "agrees"  # GR2-SN2 ~ 0.512
    assert abs(float(by_id["C-b0.6-03"]["value"]) - 0.51199) < 1e-4
    assert by_id["C-b0.6-08"]["verdict"] == "agrees"  # interval A from 0.566
    assert by_id["P-01"]["verdict"] == "disagrees"  # phi = 0: PD near 1.41
    assert 1.35 < float(by_id["P-01"]["value"]) < 1.45
    assert by_id["P-02"]["verdict"] == "agrees"  # phi = pi: PD 1.1236
    assert by_id["P-05"]["verdict"] == "finding"
    assert "correspond to phi = 3.142, not to phi = 0" in by_id["P-05"]["measured"]
    out = reference_output()
    assert out["report"]["claims"] == len(CLAIMS)


def test_rerun_reuses_every_part(ref, tmp_path, capsys):
    out = tmp_path / "run"
    shutil.copytree(ref, out)
    before = {p: (out / "parts" / p / "part.json").stat().st_mtime_ns for p in PARTS}
    study = write(tmp_path / "tiny.toml", TINY)
    assert run(["study", str(study), "--out", str(out), "--progress", "plain", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert {p["name"]: p["status"] for p in info["parts"]} == {p: "reused" for p in PARTS}
    after = {p: (out / "parts" / p / "part.json").stat().st_mtime_ns for p in PARTS}
    assert before == after
    assert events(out)[-1]["event"] == "run_done"


def test_update_recomputes_only_the_changed_part(ref, tmp_path, capsys):
    out = tmp_path / "run"
    shutil.copytree(ref, out)
    changed = write(tmp_path / "tiny2.toml", TINY.replace("resolution = 12", "resolution = 10"))
    assert run(["study", str(changed), "--out", str(out), "--progress", "quiet"]) == 2
    assert "changed: figure1_b0.6" in capsys.readouterr().err
    assert run(["study", str(changed), "--out", str(out), "--update", "--progress", "quiet",
                "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    status = {p["name"]: p["status"] for p in info["parts"]}
    assert status == {"continuation_b0.6": "reused", "figure1_b0.6": "computed",
                      "basins_A": "reused", "phi_comparison": "reused",
                      "bifurcation_set": "reused", "seed_vs_geometry": "reused"}
    ds = xr.open_zarr(out / "parts" / "figure1_b0.6" / "diagram_b0.6.zarr", consolidated=False)
    assert ds.sizes["Omega"] == 10
    assert json.loads((out / "run.json").read_text())["settings"]["figure1"]["resolution"] == 10


def test_report_command_rebuilds_from_stored_results(ref, tmp_path, capsys):
    out = tmp_path / "run"
    shutil.copytree(ref, out)
    for f in ("report.md", "report.html", "claims.csv"):
        (out / f).unlink()
    shutil.rmtree(out / "parts" / "basins_A")  # a part that did not finish
    assert run(["report", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["missing_parts"] == ["basins_A"]
    rows = list(csv.DictReader(open(out / "claims.csv", newline="")))
    assert len(rows) == len(CLAIMS)
    assert all(r["verdict"] == "not run" for r in rows if r["part"] == "basins_A")
    assert (out / "report.html").stat().st_size > 10_000
