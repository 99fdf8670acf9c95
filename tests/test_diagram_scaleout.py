"""The parameter plane and the bifurcation diagram through the dask scale-out
(``scheduler=``): identical to the in-process run, resumable chunk by chunk, corrupt chunks
detected and recomputed, clear errors for a bad scheduler."""

from __future__ import annotations

import json

import numpy as np
import pytest

from geardyn import GearModel, scaleout
from geardyn.diagram import bifurcation_diagram, parameter_plane, run_record

M = GearModel.seed_study(b=0.6)
OMEGA = np.round(np.linspace(0.9, 1.3, 8), 10)
B = [0.4, 0.6]
KW = {"grid": (2, 2), "transient": 100, "record": 16, "max_period": 8, "lle_periods": 50,
      "chunk": 3}
#: 3 chunks per row: 3 grid + 3 up + 3 down pieces
PIECES_PER_ROW = 9
DIAGRAM_VARS = ("y1", "y2", "period", "label", "lle", "le2", "p", "q", "motion", "attractor",
                "status", "work", "y1_end", "y2_end", "y1_min", "y1_max", "settled")


class Stop(Exception):
    pass


def _same(a, b, names):
    for v in names:
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)


def _plane(**kw):
    return parameter_plane(M, "Omega", OMEGA, "b", B, **{**KW, **kw})


@pytest.fixture(scope="module")
def client():
    """One LocalCluster of 2 worker processes x 1 thread for the whole module."""
    with scaleout.cluster_client("local", workers=2, threads_per_worker=1) as c:
        yield c


@pytest.fixture(scope="module")
def plane_ref():
    return _plane()


@pytest.fixture(scope="module")
def diagram_ref():
    return bifurcation_diagram(M, "Omega", OMEGA, **KW)


def test_plane_on_a_local_cluster_equals_the_serial_plane(client, plane_ref):
    ds = _plane(scheduler=client)
    _same(ds, plane_ref, list(plane_ref.data_vars))
    assert run_record(ds)["pieces_computed"] == 2 * PIECES_PER_ROW
    rec = run_record(ds)
    assert rec["workers"] == 2 and rec["scheduler"].startswith("client of tcp://")
    assert run_record(plane_ref)["scheduler"].startswith("none")


def test_diagram_on_a_local_cluster_equals_the_serial_diagram(client, diagram_ref):
    events = []
    ds = bifurcation_diagram(M, "Omega", OMEGA, scheduler=client, progress=events.append, **KW)
    _same(ds, diagram_ref, DIAGRAM_VARS)
    assert run_record(ds)["pieces_computed"] == PIECES_PER_ROW == len(events)
    assert sorted(k for e in events for k in e.computed) == sorted(
        f"{k}/{c}" for k in ("grid", "up", "down") for c in range(3))
    # a sweep's chunks complete in chain order (each starts from its predecessor's end)
    order = [e.computed[0] for e in events]
    assert [k for k in order if k.startswith("up")] == ["up/0", "up/1", "up/2"]
    assert [k for k in order if k.startswith("down")] == ["down/2", "down/1", "down/0"]


def test_interrupted_plane_resumes_without_recomputing_finished_chunks(client, plane_ref,
                                                                       tmp_path):
    store = tmp_path / "plane.zarr"
    first = []

    def stop_after_five(row, n_rows, ev):
        first.extend(f"row{row}/{k}" for k in ev.computed)
        if len(first) >= 5:
            raise Stop

    with pytest.raises(Stop):
        _plane(scheduler=client, store=store, progress=stop_after_five)
    done = set(json.loads((store / "manifest.json").read_text())["pieces"])
    assert set(first) <= done and len(done) >= 5
    again = []
    ds = _plane(scheduler="serial", store=store,
                progress=lambda r, n, ev: again.extend(f"row{r}/{k}" for k in ev.computed))
    assert not set(again) & done  # nothing finished is computed again
    assert run_record(ds)["pieces_skipped"] == len(done)
    assert run_record(ds)["pieces_computed"] == len(again) == 2 * PIECES_PER_ROW - len(done)
    _same(ds, plane_ref, list(plane_ref.data_vars))
    # the in-process engine resumes the same store and finds it complete
    full = _plane(store=store)
    rec = run_record(full)
    assert rec["pieces_computed"] == 0 and rec["periods_this_call"] == 0
    _same(full, plane_ref, list(plane_ref.data_vars))


def test_interrupted_diagram_resumes_on_a_cluster(client, diagram_ref, tmp_path):
    store = tmp_path / "d.zarr"

    def stop_after_four(ev):
        if ev.step >= 3:
            raise Stop

    with pytest.raises(Stop):
        bifurcation_diagram(M, "Omega", OMEGA, scheduler="serial", store=store,
                            progress=stop_after_four, **KW)
    done = set(json.loads((store / "manifest.json").read_text())["pieces"])
    assert len(done) == 4
    events = []
    ds = bifurcation_diagram(M, "Omega", OMEGA, scheduler=client, store=store,
                             progress=events.append, **KW)
    computed = {k for e in events for k in e.computed}
    assert not computed & done and len(computed) == PIECES_PER_ROW - 4
    assert run_record(ds)["pieces_skipped"] == 4
    _same(ds, diagram_ref, DIAGRAM_VARS)


def test_corrupt_plane_chunk_is_detected_and_recomputed(plane_ref, tmp_path):
    store = tmp_path / "p.zarr"
    _plane(scheduler="serial", store=store)
    chunk = sorted(p for p in (store / "row1" / "down_pts" / "c" / "1").rglob("*")
                   if p.is_file())[0]
    data = bytearray(chunk.read_bytes())
    data[len(data) // 2] ^= 0x01
    chunk.write_bytes(bytes(data))
    events = []
    with pytest.warns(UserWarning, match=r"row1/down_pts/c/1/.*SHA-256"):
        ds = _plane(scheduler="serial", store=store,
                    progress=lambda r, n, ev: events.append((r, ev.computed)))
    assert events == [(1, ("down/1",))]
    rec = run_record(ds)
    assert rec["pieces_computed"] == 1 and "row1/down_pts/c/1" in rec["store_recomputed"]
    _same(ds, plane_ref, list(plane_ref.data_vars))


def test_bad_scheduler_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(scaleout, "CONNECT_TIMEOUT", 1.0)
    with pytest.raises(ValueError, match=r"tcp://127.0.0.1:1.*no dask scheduler answered"):
        _plane(scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ValueError, match="port an integer"):
        bifurcation_diagram(M, "Omega", OMEGA, scheduler="tcp://127.0.0.1:notaport", **KW)
    with pytest.raises(ValueError, match="neither 'local', 'serial'"):
        _plane(scheduler="bogus")
    with pytest.raises(TypeError, match="scheduler must be a string"):
        bifurcation_diagram(M, "Omega", OMEGA, scheduler=3, **KW)
    with pytest.raises(ValueError, match="workers"):
        _plane(scheduler="local", workers=0)


def test_run_pieces_follow_ups_run_in_chain_order(client):
    """A piece's follow-ups are submitted once it is complete, serially and on a cluster."""
    from geardyn.diagram.engine import MemorySink

    for sched in ("serial", client):
        sink = MemorySink()
        order = []

        def write(key, result, order=order):
            order.append(key)
            return {"value": int(result["v"][0])}

        def follow(key, result, sink=sink):
            i = int(key.split("/")[1])
            return [scaleout.Piece(f"c/{i + 1}", (sink.meta(key)["value"],))] if i < 3 else []

        st = scaleout.run_pieces(_double, [scaleout.Piece("c/0", (1,))], sink, write,
                                 scheduler=sched, follow=follow, total=4, skipped=0)
        assert order == ["c/0", "c/1", "c/2", "c/3"] and st.computed == 4
        assert [sink.meta(f"c/{i}")["value"] for i in range(4)] == [2, 4, 8, 16]


def _double(x):
    return {"v": np.array([2 * x])}


def test_plane_of_another_model_on_a_local_cluster(client):
    from geardyn.models import OneSidedStop

    kw = {"ics": [[0.2, 0.5]], "transient": 60, "record": 16, "lle_periods": 30,
          "max_period": 8, "observable": "v"}
    ref = parameter_plane(OneSidedStop(), "Omega", [0.6, 0.8], "gap", [0.5, 0.63], **kw)
    ds = parameter_plane(OneSidedStop(), "Omega", [0.6, 0.8], "gap", [0.5, 0.63],
                         scheduler=client, **kw)
    _same(ds, ref, list(ref.data_vars))
    assert run_record(ds)["pieces_computed"] == 2 and run_record(ds)["workers"] == 2


def test_worker_killed_mid_plane_completes_identically(client, plane_ref):
    """A worker killed while chunks are in flight: its chunks are resubmitted, the sweeps'
    chains go on from their last complete chunk, and the plane is the in-process one."""
    import os
    import signal

    state = {"killed": None}

    def kill_busy_worker(row, n_rows, ev):
        if state["killed"] is None:
            busy = [w for w, keys in client.processing().items() if keys]
            if not busy:
                return
            pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            state["killed"] = busy[0]

    ds = _plane(scheduler=client, progress=kill_busy_worker)
    assert state["killed"] is not None
    assert run_record(ds)["pieces_computed"] == 2 * PIECES_PER_ROW
    _same(ds, plane_ref, list(plane_ref.data_vars))
    client.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker


def test_auto_scheduler_is_this_process_for_small_work_and_a_local_cluster_for_big(
        monkeypatch, diagram_ref, plane_ref):
    """The default ``scheduler="auto"``: below ``AUTO_CLUSTER_STEPS`` grid steps this process
    (no dask), from it on a LocalCluster; the results are the same either way."""
    from geardyn.diagram import settings

    assert run_record(diagram_ref)["scheduler"] == "none (this process)"
    assert run_record(plane_ref)["scheduler"] == "none (this process)"
    assert settings.auto_scheduler("auto", settings.AUTO_CLUSTER_STEPS) == "local"
    assert settings.auto_scheduler("auto", settings.AUTO_CLUSTER_STEPS / 2) is None
    assert settings.auto_scheduler("serial", 1e30) == "serial"
    monkeypatch.setattr(settings, "AUTO_CLUSTER_STEPS", 1.0)
    ds = bifurcation_diagram(M, "Omega", OMEGA, **KW, workers=1)
    assert run_record(ds)["scheduler"].startswith("local")
    _same(ds, diagram_ref, DIAGRAM_VARS)
