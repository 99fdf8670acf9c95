"""A study killed with SIGKILL at several points and restarted gives the results of an
uninterrupted run, without recomputing the parts that had finished."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time

import numpy as np
import pytest
import xarray as xr

from support.studies import TINY, env, events, geardyn_cmd, reference_run, write


def _pieces(out, part: str) -> int:
    """Completed chunk-store pieces of a part in progress (0 when none)."""
    n = 0
    for m in (out / ".work").glob(f"{part}-*/store/**/manifest.json"):
        try:
            n += len(json.loads(m.read_text())["pieces"])
        except (OSError, ValueError, KeyError):
            pass
    return n


def _run_until(cmd, out, condition, timeout=240.0):
    """Run ``cmd``; SIGKILL it as soon as ``condition(events, out)`` holds.  Returns
    "killed" or "finished"."""
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env())
    t0 = time.monotonic()
    try:
        while True:
            if p.poll() is not None:
                err = p.stderr.read().decode()
                assert p.returncode == 0, err
                return "finished"
            if condition(events(out), out):
                os.kill(p.pid, signal.SIGKILL)
                p.wait()
                return "killed"
            assert time.monotonic() - t0 < timeout, "study did not reach the kill point"
            time.sleep(0.01)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        p.stderr.close()


def _started(name, delay=0.0):
    def cond(ev, out):
        hits = [e for e in ev if e["event"] == "part_start" and e["part"] == name]
        if not hits:
            return False
        cond.t = getattr(cond, "t", None) or time.monotonic()
        return time.monotonic() - cond.t >= delay
    return cond


def _chunks(name, k):
    return lambda ev, out: _pieces(out, name) >= k


def _finished_parts(out) -> dict:
    return {d.name: (d / "part.json").stat().st_mtime_ns
            for d in (out / "parts").glob("*") if (d / "part.json").exists()}


def _last_run_events(out):
    ev = events(out)
    k = max(i for i, e in enumerate(ev) if e["event"] == "run_start")
    return ev[k:]


@pytest.mark.slow
def test_sigkill_at_several_points_then_resume(tmp_path, tmp_path_factory):
    ref = reference_run(tmp_path_factory)
    study = write(tmp_path / "tiny.toml", TINY)
    out = tmp_path / "run"
    cmd = [*geardyn_cmd(), "study", str(study), "--out", str(out), "--progress", "plain"]
    kill_points = [
        ("during the continuation", _started("continuation_b0.6", 0.3)),
        ("inside the Figure-1 diagram, after its first chunk", _chunks("figure1_b0.6", 3)),
        ("during the basins", _started("basins_A", 0.4)),
        ("inside the phase-comparison diagrams", _chunks("phi_comparison", 1)),
    ]
    killed = []
    for what, cond in kill_points:
        done_before = _finished_parts(out) if (out / "parts").exists() else {}
        status = _run_until(cmd, out, cond)
        assert status == "killed", f"the run finished before the kill point {what!r}"
        killed.append(what)
        # finished parts were not touched by the killed run
        after = _finished_parts(out)
        for name, mtime in done_before.items():
            assert after.get(name) == mtime, (what, name)
        if done_before:
            ev = _last_run_events(out)
            reused = {e["part"] for e in ev if e["event"] == "part_reused"}
            assert set(done_before) <= reused, (what, reused)
            assert not {e["part"] for e in ev if e["event"] == "part_start"} & set(done_before)
    # a chunk store in progress was resumed, not restarted
    fig_starts = [e for e in events(out) if e["event"] == "part_start"
                  and e["part"] == "figure1_b0.6"]
    assert any(e["resumed"] for e in fig_starts)
    done_before = _finished_parts(out)
    assert _run_until(cmd, out, lambda ev, o: False) == "finished"
    ev = _last_run_events(out)
    assert {e["part"] for e in ev if e["event"] == "part_reused"} == set(done_before)
    assert len(killed) == 4

    # identical to the uninterrupted reference run
    for part in ("continuation_b0.6", "figure1_b0.6", "basins_A", "phi_comparison"):
        a = json.loads((out / "parts" / part / "results.json").read_text())
        b = json.loads((ref / "parts" / part / "results.json").read_text())
        assert a == b, part
    assert json.loads((out / "claims.json").read_text()) == \
        json.loads((ref / "claims.json").read_text())
    for rel in ("figure1_b0.6/diagram_b0.6.zarr", "phi_comparison/diagram_phi_alt.zarr",
                "phi_comparison/diagram_phi_model.zarr"):
        da = xr.open_zarr(out / "parts" / rel, consolidated=False)
        db = xr.open_zarr(ref / "parts" / rel, consolidated=False)
        for v in ("y1", "y2", "lle", "period"):
            np.testing.assert_array_equal(da[v].values, db[v].values, err_msg=f"{rel} {v}")
    for name in ("basins_Omega_0p610.nc", "basins_Omega_0p650.nc"):
        la = xr.open_dataset(out / "parts" / "basins_A" / name)["labels"].values
        lb = xr.open_dataset(ref / "parts" / "basins_A" / name)["labels"].values
        np.testing.assert_array_equal(la, lb)
    assert not any((out / ".work").iterdir())
