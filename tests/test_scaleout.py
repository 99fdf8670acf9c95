"""dask.distributed scale-out: LocalCluster on loopback, a worker killed mid-sweep, resume after
an interruption, identical results whatever ran them."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
import xarray as xr

from geardyn import scaleout
from geardyn.diagram.engine import MemorySink
from geardyn.diagram.runlog import run_record
from geardyn.gears import HelicalPair, OperatingPoint
from geardyn.gears import design as D

PAIR = HelicalPair.seed_table2()
OP = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0, backlash_um=8.0, te_amplitude_um=1.5,
                    zeta=0.04, bc_um=10.0)
# rows of a few tenths of a second each, so that a kill lands while rows are in flight
MAP = {"rpm": np.linspace(3000, 16000, 40), "backlash_um": np.linspace(4.0, 12.0, 8),
       "transient": 200, "record": 32, "lle_periods": 200, "max_period": 16}


def _data(ds):
    return ds.drop_attrs()


@pytest.fixture(scope="module")
def reference():
    return D.design_map(PAIR, OP, scheduler="serial", **MAP)


@pytest.fixture(scope="module")
def client():
    with scaleout.cluster_client("local", workers=2, threads_per_worker=1) as c:
        yield c


def test_local_cluster_listens_on_loopback(client):
    info = client.scheduler_info()
    assert info["address"].startswith("tcp://127.0.0.1:")
    assert len(info["workers"]) == 2
    for addr, w in info["workers"].items():
        assert addr.startswith("tcp://127.0.0.1:") and w["nthreads"] == 1
    # the scheduler's HTTP server (health and metrics routes; the dashboard would live there)
    # listens on loopback only, and the dashboard is off
    http = client.run_on_scheduler(lambda dask_scheduler: [
        s.getsockname()[:2] for s in dask_scheduler.http_server._sockets.values()])
    assert http and all(h == "127.0.0.1" for h, _ in http)
    import urllib.error
    import urllib.request

    port = http[0][1]
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=10) as r:
        assert r.status == 200
    with pytest.raises(urllib.error.HTTPError):
        urllib.request.urlopen(f"http://127.0.0.1:{port}/status", timeout=10)


def test_worker_killed_mid_sweep_completes_identically(client, reference, tmp_path):
    state = {"killed": None}

    def kill_busy_worker(done, total, key):
        if state["killed"] is None:
            busy = [w for w, keys in client.processing().items() if keys]
            assert busy, "expected rows in flight"
            pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            state["killed"] = (busy[0], done)

    dm = D.design_map(PAIR, OP, scheduler=client, store=tmp_path / "kill.zarr",
                      progress=kill_busy_worker, **MAP)
    assert state["killed"] is not None and state["killed"][1] < dm.sizes["b"]
    assert run_record(dm)["rows_computed"] == dm.sizes["b"]
    assert np.all(dm["n_attractors"].values >= 1)  # every point computed
    xr.testing.assert_identical(_data(dm), _data(reference))
    client.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker


def test_interrupted_sweep_resumes(client, reference, tmp_path):
    store = tmp_path / "resume.zarr"

    class Stop(Exception):
        pass

    def stop_after_three(done, total, key):
        if done >= 3:
            raise Stop

    with pytest.raises(Stop):
        D.design_map(PAIR, OP, scheduler=client, store=store, progress=stop_after_three, **MAP)
    seen = []
    dm = D.design_map(PAIR, OP, scheduler="serial", store=store,
                      progress=lambda d, t, k: seen.append(k), **MAP)
    rec = run_record(dm)
    assert rec["rows_skipped"] >= 3
    assert rec["rows_computed"] == dm.sizes["b"] - rec["rows_skipped"] == len(seen)
    xr.testing.assert_identical(_data(dm), _data(reference))
    # a complete store computes nothing
    again = D.design_map(PAIR, OP, scheduler="serial", store=store, **MAP)
    assert run_record(again)["rows_computed"] == 0
    with pytest.raises(ValueError, match="other settings"):
        D.design_map(PAIR, OP, scheduler="serial", store=store, **{**MAP, "transient": 201})


def _square(x):
    return {"v": np.array([x * x])}


def _boom(x):
    raise RuntimeError(f"bad piece {x}")


def test_run_pieces_generic(client):
    pieces = [scaleout.Piece(f"p/{i}", (i,)) for i in range(6)]
    for sched in ("serial", client):
        sink = MemorySink()
        got = {}
        st = scaleout.run_pieces(_square, pieces, sink,
                                 lambda k, r, got=got: got.__setitem__(k, int(r["v"][0])),
                                 scheduler=sched)
        assert got == {f"p/{i}": i * i for i in range(6)} and st.computed == 6
        assert all(sink.is_done(p.key) for p in pieces)
        st2 = scaleout.run_pieces(_square, pieces, sink, lambda k, r: None, scheduler=sched)
        assert st2.computed == 0 and st2.skipped == 6
    with pytest.raises(RuntimeError, match="bad piece"):  # a task's own error is not retried
        scaleout.run_pieces(_boom, pieces[:1], MemorySink(), lambda k, r: None,
                            scheduler=client)


@pytest.mark.parametrize("bad, exc, match", [
    ("", ValueError, "empty"), ("bogus", ValueError, "neither"), (3, TypeError, "string"),
])
def test_check_scheduler(bad, exc, match):
    with pytest.raises(exc, match=match):
        scaleout.check_scheduler(bad)
    assert scaleout.check_scheduler(None) == "local"
    assert scaleout.check_scheduler("tcp://10.1.2.3:8786") == "tcp://10.1.2.3:8786"


def test_bad_worker_counts():
    with pytest.raises(ValueError, match="workers"):
        with scaleout.cluster_client("local", workers=0):
            pass
