"""Two identical diagram or plane runs write byte-identical files (issue 23 item 10): what one
call did (wall time, scheduler, pieces computed or skipped, the store's path) is its run record
(``geardyn.diagram.run_record``), kept out of the Dataset's attrs."""

from __future__ import annotations

import hashlib

import numpy as np

from geardyn import GearModel
from geardyn.cli.main import run
from geardyn.diagram import bifurcation_diagram, parameter_plane, run_record
from geardyn.diagram.runlog import RUN_FIELDS
from geardyn.storage import write_zarr

KW = {"grid": (1, 2), "transient": 20, "record": 8, "lle_periods": 10, "max_period": 4,
      "chunk": 2, "progress": False, "scheduler": None}
VALUES = np.linspace(1.0, 1.1, 3)
CLI = ["diagram", "--from", "1.0", "--to", "1.1", "--n", "3", "--grid", "1", "--transient",
       "20", "--record", "8", "--lle-periods", "10", "--progress", "quiet"]


def _digest(path) -> str:
    """SHA-256 over the relative names and bytes of every file below ``path``."""
    h = hashlib.sha256()
    for f in sorted(p for p in path.rglob("*") if p.is_file()):
        h.update(f.relative_to(path).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def test_identical_diagrams_write_identical_files(tmp_path):
    """Two runs into two stores, and a third that resumes the first store (every piece
    skipped): one file, byte for byte; the run records differ and stay out of the attrs."""
    model = GearModel.seed_study()
    runs = [bifurcation_diagram(model, "Omega", VALUES, store=tmp_path / f"s{k}.zarr", **KW)
            for k in (0, 1, 0)]
    for k, ds in enumerate(runs):
        assert not set(RUN_FIELDS) & set(ds.attrs)
        write_zarr(ds, tmp_path / f"d{k}.zarr")
    rec = [run_record(ds) for ds in runs]
    assert set(RUN_FIELDS) - {"rows_computed", "rows_skipped", "rows_resubmitted"} == set(rec[0])
    assert rec[0]["compute_seconds"] > 0
    assert rec[0]["store"] != rec[1]["store"]
    assert rec[2]["pieces_computed"] == 0 and rec[2]["pieces_skipped"] > 0
    assert _digest(tmp_path / "d0.zarr") == _digest(tmp_path / "d1.zarr")
    assert _digest(tmp_path / "d0.zarr") == _digest(tmp_path / "d2.zarr")


def test_identical_planes_write_identical_files(tmp_path):
    model = GearModel.seed_study()
    for k in range(2):
        pl = parameter_plane(model, "Omega", VALUES, "b", [0.3, 0.4],
                             **{**KW, "progress": None})
        assert not set(RUN_FIELDS) & set(pl.attrs) and run_record(pl)["pieces_computed"] > 0
        write_zarr(pl, tmp_path / f"p{k}.zarr")
    assert _digest(tmp_path / "p0.zarr") == _digest(tmp_path / "p1.zarr")


def test_identical_cli_diagrams_write_identical_files(tmp_path, capsys):
    """``geardyn diagram --out`` twice: every file it writes (the dataset, its store, the
    tables and the figures) is the same byte for byte."""
    for k in range(2):
        assert run([*CLI, "--out", str(tmp_path / f"out{k}")]) == 0, capsys.readouterr()
    names = sorted(p.relative_to(tmp_path / "out0").as_posix()
                   for p in (tmp_path / "out0").iterdir())
    assert "diagram.zarr" in names
    for name in names:
        a, b = tmp_path / "out0" / name, tmp_path / "out1" / name
        if a.is_dir():
            assert _digest(a) == _digest(b), name
        else:
            assert a.read_bytes() == b.read_bytes(), name
