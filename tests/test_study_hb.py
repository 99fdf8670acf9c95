"""The study parts ``frf`` (harmonic balance checked against exact shooting) and ``nvh`` (the
Table 2 pair's run-up waterfall, order cuts, spectra and contact loss), at reduced size: the
schema and its errors, the stored datasets against closed forms, resume per piece, the report
sections."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

from geardyn.gears import HelicalPair
from geardyn.models import OneSidedStop
from geardyn.report import build_report
from geardyn.report.document import plain_text
from geardyn.storage import load_dataset
from geardyn.study import SpecError, load_profile, load_text, run_study
from geardyn.study import frf_part as F

#: NLvib's unilateral spring x'' + 0.03 x' + x + 10 max(x - 1, 0) = 0.1 cos(Omega tau)
STOP = """
[study]
name = "stop-frf"
parts = ["frf"]

[model]
kind = "one_sided_stop"
damping = 0.03
stiffness = 1.0
stop_stiffness = 10.0
gap = 1.0
amplitude = 0.1

[frf]
range = [0.8, 1.6]
harmonics = 20
check_at = [0.93, 1.0]
sweep_points = 4
sweep_transient = 150

[output]
formats = ["png"]
"""

SEED = """
[study]
name = "seed-hb-nvh"
parts = ["frf", "nvh"]

[frf]
b = 0.6
omega_range = [0.58, 0.62]
harmonics = 8
check_at = [0.6]
exact = false
sweep_points = 0

[nvh]
runup_rpm = [8800.0, 9200.0]
rpm_per_s = 40000.0
window = 0.005
orders = 3
spectrum_rpm = [9000.0]
spectrum_periods = 8
transient = 100
contact_rpm = [9000.0, 12000.0]
contact_points = 2
contact_periods = 16

[output]
formats = ["png"]
"""


def _linear_amplitude(om):
    """The amplitude of x'' + 0.03 x' + x = 0.1 cos(Omega tau) (below the stop)."""
    return 0.1 / np.sqrt((1.0 - om ** 2) ** 2 + (0.03 * om) ** 2)


# -- schema ---------------------------------------------------------------------------------------
def test_frf_and_nvh_run_only_where_given_and_the_quick_profile_is_unchanged():
    quick = [p.kind for p in load_profile("quick").parts()]
    assert "frf" not in quick and "nvh" not in quick
    full = [p.kind for p in load_profile("full").parts()]
    assert full[-2:] == ["frf", "nvh"]
    st = load_text("[frf]\nharmonics = 5\n")  # given without [study] parts: it runs
    assert [p.kind for p in st.parts()][-1] == "frf"
    s = st.parts()[-1].settings
    assert s["model"]["kind"] == "gear_pair" and s["observables"] == ["y1"]
    assert s["param"] == "Omega" and s["range"] == [0.5, 0.8]


@pytest.mark.parametrize("text, words", [
    ("[model]\nkind = \"impact_pair\"\n[frf]\nrange = [0.8, 1.2]\n",
     ["[frf]", "impact laws", "ImpactPair"]),
    ("[model]\nkind = \"one_sided_stop\"\n[frf]\nobservables = [\"q\"]\n",
     ["[frf] observables", "'q'", "OneSidedStop"]),
    ("[model]\nkind = \"one_sided_stop\"\n[nvh]\n", ["[nvh]", "Table 2"]),
    ("[frf]\nharmonics = 0\n", ["[frf] harmonics", "1 <= harmonics"]),
    ("[frf]\ntolerence = 1e-3\n", ["did you mean 'tolerance'"]),
    ("[nvh]\nwindow = 0.5\n", ["[nvh] window", "longer than the run-up"]),
    ("[study]\nparts = [\"figure1\"]\n[frf]\n", ["[frf] is given", "parts"]),
])
def test_bad_frf_and_nvh_tables_name_the_key_and_the_rule(text, words):
    with pytest.raises(SpecError) as exc:
        load_text(text, "my.toml")
    for w in words:
        assert w in str(exc.value)


def test_check_points_are_every_crossing_of_the_branch():
    param = np.array([0.1, 0.2, 0.3, 0.25, 0.15])  # a fold between 0.3 and 0.25
    z = np.arange(5.0)[:, None] * np.ones((5, 2))
    pts = F.check_points(param, z, [0.22], 0)
    assert [p["index"] for p in pts] == [1, 3]
    assert np.allclose(pts[0]["z"], 1.2) and np.allclose(pts[1]["z"], 3.3)
    assert [p["index"] for p in F.check_points(param, z, [], 3)] == [0, 2, 4]


# -- the frf part on NLvib's unilateral spring ----------------------------------------------------
@pytest.fixture(scope="module")
def stop_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("frf") / "run"
    res = run_study(load_text(STOP, "stop.toml"), out, progress="quiet", report=build_report)
    return out, res


@pytest.mark.slow  # the H = 20 branch over 0.8-1.6 and its exact branch: about 50 CPU-s
def test_frf_below_the_stop_is_the_linear_response_and_checks_agree(stop_run):
    out, res = stop_run
    r = json.loads((out / "parts" / "frf" / "results.json").read_text())
    assert r["status"] == "ok" and r["harmonics"] == 20
    ds = load_dataset(out / "parts" / "frf" / r["dataset"], "frf")
    om, xmax = ds["param"].values, ds["x0_max"].values
    lin = _linear_amplitude(om)
    off = xmax < 1.0 - 1e-9  # solutions that stay off the stop (gap 1)
    assert off.sum() >= 3 and (~off).sum() >= 3
    # closed form: off the stop the series is the linear steady state (mean 0, amplitude A)
    assert np.allclose(xmax[off], lin[off], rtol=1e-9)
    # between the touching frequencies of the linear response every solution is on the stop
    inside = (om > 0.950871 + 1e-6) & (om < 1.046396 - 1e-6)
    assert inside.any() and not np.any(off & inside)
    # every crossing of 0.93 and 1.0 checked against exact shooting, all agree at H = 20
    vals = sorted({round(c["value"], 12) for c in r["checks"]})
    assert vals == [0.93, 1.0]
    assert all(c["verdict"] == "agrees" and c["relative_error"] <= 1e-3 for c in r["checks"])
    assert r["counts"] == {"agrees": len(r["checks"])}
    assert r["exact"]["status"] == "ok" and r["sweep"]["points"] == 4
    # both folds as exact shooting places them; the lower one where the linear response
    # leaves the stop (closed form 1.046396)
    assert len(r["folds"]) == 2 and all(f["verdict"] == "agrees" for f in r["folds"])
    assert min(abs(f["hb_value"] - 1.046396) for f in r["folds"]) < 1e-5
    for f in ("frf.png", "frf_errors.png"):
        assert (out / "parts" / "frf" / f).stat().st_size > 1000
    md = (out / "report.md").read_text()
    assert "## Frequency response by harmonic balance in Omega" in md
    assert "Harmonic balance against exact shooting" in md and "| agrees |" in md
    raw = sys.modules[OneSidedStop.__module__].__doc__.strip()  # issue 23 item 11
    assert "``" in raw and plain_text(raw) in md


def test_frf_resumes_per_piece(tmp_path, monkeypatch):
    calls = {"frc": 0, "check": 0}
    frc, check = F.frc, F.check

    def frc_spy(*a, **k):
        calls["frc"] += 1
        return frc(*a, **k)

    def check_killed(*a, **k):  # the second check dies: the run is killed there
        calls["check"] += 1
        if calls["check"] == 2:
            raise KeyboardInterrupt
        return check(*a, **k)

    text = STOP.replace("sweep_points = 4", "sweep_points = 0").replace(
        "\nharmonics = 20", "\nharmonics = 6\nexact = false")
    st = load_text(text)
    monkeypatch.setattr(F, "frc", frc_spy)
    monkeypatch.setattr(F, "check", check_killed)
    with pytest.raises(KeyboardInterrupt):
        run_study(st, tmp_path / "r", progress="quiet")
    monkeypatch.setattr(F, "check", lambda *a, **k: (calls.__setitem__("check",
                                                                      calls["check"] + 1),
                                                      check(*a, **k))[1])
    res = run_study(st, tmp_path / "r", progress="quiet")
    assert [o.status for o in res.outcomes] == ["resumed"]
    r = json.loads((tmp_path / "r" / "parts" / "frf" / "results.json").read_text())
    n = len(r["checks"])
    assert calls["frc"] == 1  # the HB branch piece was reused
    assert calls["check"] == n + 1  # the first check was reused, the killed one redone


def test_a_truncated_series_on_the_stop_disagrees_with_shooting():
    """H = 3 on the stop at Omega = 1: the HB error exceeds 1e-3 of the peak (the verdict can
    fail); off the stop (Omega = 0.93) the series is exact and agrees."""
    from geardyn.hb import solve

    st = load_text(STOP)
    s = {**st.parts()[0].settings, "harmonics": 3}
    model = st.model()
    peak = 1.3
    rows = {}
    for om in (0.93, 1.0):
        sol = solve(model.replace(Omega=om), 3)
        rows[om], _ = F._check_piece(s, model, {"value": om, "index": 0, "z": sol.z}, peak, [])
    assert rows[0.93]["verdict"] == "agrees" and rows[0.93]["relative_error"] < 1e-12
    assert rows[1.0]["verdict"] == "disagrees" and rows[1.0]["relative_error"] > 1e-3
    assert "of the peak" in rows[1.0]["note"]


def test_bad_report_argument_is_refused(tmp_path):
    with pytest.raises(TypeError, match="report builder"):
        run_study(load_text(STOP), tmp_path / "x", report=True)


# -- the seed study's frf and nvh parts -----------------------------------------------------------
@pytest.fixture(scope="module")
def seed_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("nvh") / "run"
    run_study(load_text(SEED, "seed.toml"), out, progress="quiet", report=build_report)
    return out


def test_nvh_orders_lie_at_k_z1_rpm_over_60(seed_run):
    r = json.loads((seed_run / "parts" / "nvh" / "results.json").read_text())
    z1 = HelicalPair.seed_table2().z1
    wf = load_dataset(seed_run / "parts" / "nvh" / "waterfall.nc", "waterfall")
    df = wf.attrs["frequency_resolution"]
    for o in r["runup"]["orders"]:
        k = o["order"]
        line = k * z1 * o["rpm"] / 60.0  # the closed form of the mesh order k
        assert o["order_line_hz"] == pytest.approx(line, rel=1e-3, abs=0.6 * df)
        assert abs(o["peak_frequency_hz"] - line) <= o["tolerance_hz"] + 0.6 * df
        assert o["on_line"]
    assert [o["order"] for o in r["runup"]["orders"]] == [1, 2, 3]


def test_nvh_spectrum_and_contact_loss_are_consistent_with_their_datasets(seed_run):
    part = seed_run / "parts" / "nvh"
    r = json.loads((part / "results.json").read_text())
    (sp,) = r["spectra"]
    ds = load_dataset(part / sp["dataset"], "spectrum")
    assert sp["mesh_frequency_hz"] == pytest.approx(HelicalPair.seed_table2().z1 * 9000 / 60)
    top = max(sp["lines"], key=lambda ln: ln["amplitude"])
    assert top["order"] == pytest.approx(1.0)  # the mesh order dominates the DTE at 9000 rpm
    lines = ds["amplitude"].values[ds["order"].values > 0]  # order 0 is the mean
    assert float(lines.max()) == pytest.approx(top["amplitude"])
    assert float(ds["amplitude"].values[ds["order"].values == 0][0]) == pytest.approx(sp["mean"])
    cl = load_dataset(part / "contact_loss.nc", "contact")
    for reg in r["contact"]["regimes"]:
        sel = cl["period"].values == reg["period"]
        assert reg["speeds"] == int(sel.sum())
        assert reg["separation_fraction"] == pytest.approx(
            float(np.mean(cl["separation_fraction"].values[sel])))
        assert 0.0 <= reg["separation_fraction"] <= 1.0
    for f in r["figures"]:
        assert (part / f).stat().st_size > 1000


def test_seed_report_has_the_frf_and_nvh_sections(seed_run):
    md = (seed_run / "report.md").read_text()
    assert "## Frequency response by harmonic balance in Omega" in md
    assert "## NVH views of the Table 2 pair" in md
    assert "parts/nvh/waterfall.png" in md and "k z1 rpm / 60" in md
    r = json.loads((seed_run / "parts" / "frf" / "results.json").read_text())
    assert r["model"]["parameters"]["b"] == 0.6 and r["exact"] is None
    assert all(math.isfinite(c["state_error"]) for c in r["checks"])
    assert str(seed_run.resolve().parent) not in md  # no machine paths


def test_seed_report_with_frf_and_nvh_is_byte_reproducible(seed_run):
    first = (seed_run / "report.html").read_bytes()
    build_report(seed_run)
    assert (seed_run / "report.html").read_bytes() == first
    assert b"/tmp/" not in first and str(seed_run).encode() not in first
