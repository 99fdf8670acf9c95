"""Resumable diagrams (interrupted in-process and by SIGKILL) and the storage helpers."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from geardyn import GearModel
from geardyn.diagram import bifurcation_diagram, run_record
from geardyn.storage import (
    ChunkStore,
    SettingsMismatch,
    atomic_path,
    atomic_write_json,
    atomic_write_text,
    canonical,
    settings_hash,
)

VALUES = np.round(np.linspace(0.55, 0.75, 12), 10)
KW = {"grid": (2, 2), "transient": 200, "record": 32, "max_period": 8, "lle_periods": 100,
      "chunk": 3}
DATA_VARS = ("y1", "y2", "period", "label", "lle", "le2", "p", "q", "motion", "attractor",
             "status", "work", "y1_end", "y2_end", "y1_min", "y1_max")


class Stop(Exception):
    pass


def _assert_identical(a, b):
    for v in DATA_VARS:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)


@pytest.fixture(scope="module")
def reference():
    m = GearModel.seed_study(b=0.6)
    return bifurcation_diagram(m, "Omega", VALUES, **KW)


def _interrupted_after_two_steps(store):
    """The seed study's model and its diagram ``store``, interrupted in process (an exception
    from the progress callback) after its first two steps."""
    m = GearModel.seed_study(b=0.6)

    def stop_after_two(ev):
        if ev.step == 1:
            raise Stop

    with pytest.raises(Stop):
        bifurcation_diagram(m, "Omega", VALUES, store=store, progress=stop_after_two, **KW)
    return m, store


def test_interrupted_run_resumes_bit_identical(tmp_path, reference):
    m, store = _interrupted_after_two_steps(tmp_path / "d.zarr")
    manifest = json.loads((store / "manifest.json").read_text())
    done = set(manifest["pieces"])
    assert done == {"grid/0", "up/0", "down/3", "grid/1", "up/1", "down/2"}
    mtimes = {p: p.stat().st_mtime_ns for p in store.rglob("*") if p.is_file()
              and p.name != "manifest.json"}
    events = []
    ds = bifurcation_diagram(m, "Omega", VALUES, store=store, progress=events.append, **KW)
    assert [set(e.skipped) for e in events[:2]] == [{"grid/0", "up/0", "down/3"},
                                                    {"grid/1", "up/1", "down/2"}]
    assert [e.computed for e in events[:2]] == [(), ()]
    assert all(e.computed and not e.skipped for e in events[2:])
    # finished chunks were not rewritten
    for p, t in mtimes.items():
        assert p.stat().st_mtime_ns == t, p
    _assert_identical(ds, reference)
    assert run_record(ds)["periods_this_call"] < ds.attrs["periods_integrated"]
    # a third call computes nothing and still gives the same Dataset
    again = bifurcation_diagram(m, "Omega", VALUES, store=store, **KW)
    assert run_record(again)["periods_this_call"] == 0
    _assert_identical(again, reference)


def test_killed_subprocess_resumes_bit_identical(tmp_path, reference):
    store = tmp_path / "killed.zarr"
    script = textwrap.dedent(f"""
        import time, numpy as np
        from geardyn import GearModel
        from geardyn.diagram import bifurcation_diagram, run_record
        m = GearModel.seed_study(b=0.6)
        bifurcation_diagram(m, "Omega", np.array({VALUES.tolist()!r}), store={str(store)!r},
                            progress=lambda ev: time.sleep(0.4), **{KW!r})
    """)
    proc = subprocess.Popen([sys.executable, "-c", script])
    manifest = store / "manifest.json"
    t0 = time.time()
    try:
        while time.time() - t0 < 90:
            if manifest.exists():
                try:
                    if json.loads(manifest.read_text())["pieces"]:
                        break
                except (json.JSONDecodeError, KeyError):  # pragma: no cover - atomic writes
                    pytest.fail("torn manifest read")
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        time.sleep(0.15)  # somewhere in the next step
        killed = proc.poll() is None
        if killed:
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:  # pragma: no cover
            proc.kill()
    done = json.loads(manifest.read_text())["pieces"]
    assert killed and 0 < len(done) < 12, "the child must be killed mid-run"
    m = GearModel.seed_study(b=0.6)
    events = []
    ds = bifurcation_diagram(m, "Omega", VALUES, store=store, progress=events.append, **KW)
    assert sum(len(e.skipped) for e in events) == len(done)
    _assert_identical(ds, reference)


def test_store_refuses_other_settings(tmp_path):
    m = GearModel.seed_study(b=0.6)
    store = tmp_path / "s.zarr"
    small = dict(KW, chunk=6)
    bifurcation_diagram(m, "Omega", VALUES[:6], store=store, **small)
    with pytest.raises(SettingsMismatch, match="other settings"):
        bifurcation_diagram(m, "Omega", VALUES[:6], store=store, **dict(small, transient=201))
    ds = bifurcation_diagram(m, "Omega", VALUES[:6], store=store, overwrite=True,
                             **dict(small, transient=201))
    assert ds.attrs["transient"] == 201
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "file.txt").write_text("x")
    with pytest.raises(SettingsMismatch, match="not a geardyn chunk store"):
        ChunkStore(tmp_path / "junk", {"a": 1})


def test_settings_hash_is_content_based():
    a = {"x": 1.0, "y": (1, 2), "m": GearModel.seed_study()}
    b = {"y": [1, 2], "m": GearModel.seed_study(), "x": 1.0}
    assert settings_hash(a) == settings_hash(b)
    assert settings_hash(a) != settings_hash({**a, "x": 1.0 + 1e-16 * 4})
    assert canonical(np.array([1.0, np.nan])) == {"__ndarray__": [1.0, "nan"],
                                                  "dtype": "float64", "shape": [2]}
    with pytest.raises(TypeError, match="cannot hash"):
        settings_hash({"f": object()})


def test_atomic_writes(tmp_path):
    f = tmp_path / "sub" / "a.json"
    atomic_write_json(f, {"b": 0.1, "a": [1, 2]})
    assert json.loads(f.read_text()) == {"a": [1, 2], "b": 0.1}
    atomic_write_text(f, "new")
    assert f.read_text() == "new"
    with pytest.raises(RuntimeError), atomic_path(f) as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer crashed")
    assert f.read_text() == "new"  # untouched
    assert sorted(p.name for p in f.parent.iterdir()) == ["a.json"]  # temp removed
    with atomic_path(tmp_path / "x.png") as tmp:
        assert tmp.suffix == ".png"
        tmp.write_bytes(b"1")
    assert (tmp_path / "x.png").read_bytes() == b"1"
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "x.png").stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's 0600


def test_chunkstore_roundtrip(tmp_path):
    st = ChunkStore(tmp_path / "c.zarr", {"n": 4})
    st.require_array("a", (4, 3), (2, 3), "f8")
    st.write("a", (slice(0, 2),), np.ones((2, 3)))
    st.mark_done("a/0", {"carry": [0.1, 1 / 3]})
    again = ChunkStore(tmp_path / "c.zarr", {"n": 4})
    assert again.is_done("a/0") and not again.is_done("a/1")
    assert again.meta("a/0")["carry"] == [0.1, 1 / 3]  # floats round-trip exactly
    got = again.read("a")
    np.testing.assert_array_equal(got[:2], 1.0)
    assert np.all(np.isnan(got[2:]))
    with pytest.raises(ValueError, match="expected"):
        again.require_array("a", (4, 3), (1, 3), "f8")


def test_torn_array_metadata_of_a_killed_first_run_is_recreated(tmp_path):
    st = ChunkStore(tmp_path / "t.zarr", {"n": 1})
    st.require_array("a", (4,), (2,), "f8")
    (tmp_path / "t.zarr" / "a" / "zarr.json").write_text('{"zarr_format": 3, "node_ty')
    again = ChunkStore(tmp_path / "t.zarr", {"n": 1})
    arr = again.require_array("a", (4,), (2,), "f8")
    assert arr.shape == (4,)
    again.mark_done("a/0")
    (tmp_path / "t.zarr" / "a" / "zarr.json").write_text("{")
    with pytest.raises(ValueError, match="unreadable"):
        ChunkStore(tmp_path / "t.zarr", {"n": 1}).require_array("a", (4,), (2,), "f8")


def _chunk_file(store, name, c):
    """The zarr chunk file of chunk ``c`` (first axis) of array ``name``."""
    files = sorted((store / name / "c" / str(c)).rglob("*"))
    files = [f for f in files if f.is_file()]
    assert len(files) == 1, files
    return files[0]


@pytest.mark.parametrize("how", ["flip", "truncate", "delete"])
def test_corrupt_chunk_of_an_unfinished_store_is_detected_and_recomputed(tmp_path, reference,
                                                                         how):
    """A resumed store (the study's ``.work/<part>/store``) is verified piece by piece by size
    and SHA-256; a changed, truncated or missing chunk file is named and only its piece is
    recomputed, and the diagram equals the uninterrupted one."""
    m, store = _interrupted_after_two_steps(tmp_path / "v.zarr")
    f = _chunk_file(store, "up_pts", 1)  # the up sweep's second chunk, marked complete
    data = f.read_bytes()
    if how == "flip":
        f.write_bytes(data[:10] + bytes([data[10] ^ 0xFF]) + data[11:])
    elif how == "truncate":
        f.write_bytes(data[: len(data) // 2])
    else:
        f.unlink()
    events = []
    with pytest.warns(UserWarning, match=r"up_pts/c/1/.*(SHA-256|bytes|missing)"):
        ds = bifurcation_diagram(m, "Omega", VALUES, store=store, progress=events.append, **KW)
    computed = [k for e in events for k in e.computed]
    assert sorted(computed) == sorted(["up/1", "grid/2", "up/2", "down/1", "grid/3", "up/3",
                                       "down/0"])
    assert "up_pts/c/1" in run_record(ds)["store_recomputed"]
    _assert_identical(ds, reference)
    # the recomputed piece verifies on the next open: nothing is recomputed
    again = bifurcation_diagram(m, "Omega", VALUES, store=store, **KW)
    rec = run_record(again)
    assert rec["periods_this_call"] == 0 and rec["store_recomputed"] == ""


def test_chunkstore_records_and_verifies_piece_files(tmp_path):
    st = ChunkStore(tmp_path / "h.zarr", {"n": 4})
    st.require_array("a", (4, 3), (2, 3), "f8")
    st.write("a", (slice(0, 2),), np.ones((2, 3)))
    st.mark_done("a/0", {"carry": [1.0]})
    st.write("a", (slice(2, 4),), np.full((2, 3), np.nan))  # fill values only: no chunk file
    st.mark_done("a/1")
    manifest = json.loads((tmp_path / "h.zarr" / "manifest.json").read_text())
    rec = manifest["files"]["a/0"]
    assert list(rec) == ["a/c/0/0"] and rec["a/c/0/0"]["bytes"] > 0
    assert len(rec["a/c/0/0"]["sha256"]) == 64
    assert manifest["files"]["a/1"] == {"a/c/1/0": {"absent": True}}
    assert ChunkStore(tmp_path / "h.zarr", {"n": 4}).corrupt == []
    # a chunk file where the piece left none, and a piece recorded without file hashes (a store
    # written before pieces were hashed) are both recomputed
    (tmp_path / "h.zarr" / "a" / "c" / "1").mkdir()
    (tmp_path / "h.zarr" / "a" / "c" / "0" / "0").replace(tmp_path / "h.zarr" / "a" / "c" / "1"
                                                           / "0")
    manifest["files"].pop("a/0")
    (tmp_path / "h.zarr" / "manifest.json").write_text(json.dumps(manifest))
    again = ChunkStore(tmp_path / "h.zarr", {"n": 4})
    assert not again.is_done("a/0") and not again.is_done("a/1")
    assert len(again.corrupt) == 2
    assert "without file hashes" in again.corrupt[0] and "a/c/1/0" in again.corrupt[1]
    assert not (tmp_path / "h.zarr" / "a" / "c" / "1" / "0").exists()  # removed for the rerun
    assert json.loads((tmp_path / "h.zarr" / "manifest.json").read_text())["pieces"] == {}
