"""The seed's one-harmonic model next to the geometric one, in rpm (issue 12)."""

import numpy as np
import pytest

from geardyn.gears import HelicalPair, OperatingPoint
from geardyn.gears.compare import compare_with_seed, plot_comparison
from geardyn.gears.te import Deviations, model_scaling
from geardyn.models import MultiHarmonicGear
from support.studies import one_part

PAIR = HelicalPair.seed_table2()
OP = OperatingPoint(torque_Nm=17.0, speed_rpm=9000.0, backlash_um=8.0, te_amplitude_um=1.5,
                    bc_um=10.0)


def test_compare_runs_each_model_on_its_own_scaling(tmp_path):
    rpm = np.linspace(5000.0, 5600.0, 3)
    r = compare_with_seed(PAIR, OP, rpm, order=3, deviations=Deviations.from_grade(PAIR, 5),
                          diagram={"grid": (1, 1), "transient": 20, "record": 8,
                                   "lle_periods": 20, "max_period": 4},
                          n_roll=32, n_slices=10)
    seed, geo = r["models"]["seed"], r["models"]["geometric"]
    assert isinstance(geo, MultiHarmonicGear) and len(geo.error) == 3
    assert geo.b == seed.b
    # the geometric model on the loaded contact's stiffness: Wm ~ 1 / Km, Omega ~ 1 / sqrt(Km)
    sc, sg = OP.scaling(PAIR), model_scaling(PAIR, OP, geo)
    assert r["scalings"]["geometric"].Km == sg.Km and sg.Km < 0.5 * sc.Km
    assert geo.Wm == pytest.approx(seed.Wm * sc.Km / sg.Km, rel=1e-12)
    for name, s in (("seed", sc), ("geometric", sg)):
        ds = r["datasets"][name]
        assert np.allclose(ds["Omega"].values, s.omega_of_rpm(rpm))
        assert set(r[name]) == {"events", "chaos", "hysteresis"}
    for s in r["shifts"]:
        assert s["shift_rpm"] is None or s["geometric_rpm"] - s["rpm"] == pytest.approx(
            s["shift_rpm"])
    plot_comparison(r, path=tmp_path / "cmp.png")
    assert (tmp_path / "cmp.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="increasing"):
        compare_with_seed(PAIR, OP, [6000.0, 5000.0])


def _ev(sweep, kind, rpm):
    return {"sweep": sweep, "kind": kind, "rpm": rpm, "from": "1-1-0", "to": "1-0-0",
            "jump": kind == "jump"}


def test_shifts_match_events_one_to_one():
    """Three seed up-jumps and one geometric up-jump (the quick run's case): only the nearest
    seed jump gets it, the other two have no counterpart; a geometric event is never used
    twice, and the unmatched geometric events are listed."""
    from geardyn.gears.compare import match_events

    seed = [_ev("up", "jump", 5000.0), _ev("up", "jump", 7600.0), _ev("up", "jump", 9000.0),
            _ev("down", "jump", 6000.0)]
    geo = [_ev("up", "jump", 7400.0), _ev("down", "jump", 5900.0), _ev("down", "PD", 8000.0)]
    shifts, unmatched = match_events(seed, geo)
    got = [(s["rpm"], s["geometric_rpm"], s["shift_rpm"]) for s in shifts]
    assert got == [(5000.0, None, None), (7600.0, 7400.0, -200.0), (9000.0, None, None),
                   (6000.0, 5900.0, -100.0)]
    assert [(g["sweep"], g["kind"], g["rpm"]) for g in unmatched] == [("down", "PD", 8000.0)]


def test_shifts_assignment_minimises_total_distance():
    """Two seed events and two geometric ones where greedy nearest-first would cross: the
    assignment pairs them in order (total |shift| 200 rpm, not 300)."""
    from geardyn.gears.compare import match_events

    seed = [_ev("up", "grazing", 5000.0), _ev("up", "grazing", 5300.0)]
    geo = [_ev("up", "grazing", 4900.0), _ev("up", "grazing", 5200.0)]
    shifts, unmatched = match_events(seed, geo)
    assert [s["geometric_rpm"] for s in shifts] == [4900.0, 5200.0]
    assert unmatched == []


#: the seed_vs_geometry part of the tiny test study alone, on a 2 x 2 grid
STUDY = one_part("seed_vs_geometry only", "seed_vs_geometry", grid=[2, 2])


def test_study_part_reports_both_models_danger_zones(tmp_path):
    """The [seed_vs_geometry] part stores the danger zones of both models and their pairing,
    and its report section tabulates them side by side and says which zones move, by how much
    in rpm (and which events have no counterpart either way)."""
    import json

    from geardyn.gears import design as D
    from geardyn.gears.compare import compare_with_seed
    from geardyn.report import build_report
    from geardyn.study.runner import run_study
    from geardyn.study.spec import load_text

    run_study(load_text(STUDY), tmp_path / "run", progress="quiet", report=build_report)
    res = json.loads((tmp_path / "run" / "parts" / "seed_vs_geometry" / "results.json")
                     .read_text())
    rpm = np.linspace(5000.0, 8000.0, 7)
    op = OP.replace(speed_rpm=5000.0)
    r = compare_with_seed(PAIR, op, rpm, order=3,
                          deviations=Deviations.from_grade(PAIR, 5, lead=False),
                          diagram={"grid": (2, 2), "transient": 60, "record": 16,
                                   "lle_periods": 20, "max_period": 8})
    for name in ("seed", "geometric"):
        assert [(z["rpm_lo"], z["rpm_hi"], tuple(z["reasons"]))
                for z in res["danger_zones"][name]] == \
            [(z.rpm_lo, z.rpm_hi, tuple(z.reasons)) for z in r["danger_zones"][name]]
    assert len(res["zone_shifts"]) >= max(len(v) for v in res["danger_zones"].values())
    md = (tmp_path / "run" / "report.md").read_text()
    assert "### Danger zones: seed model vs stiffness and TE from the geometry" in md
    for z in res["zone_shifts"]:
        if z["seed"] is not None and z["geometric"] is not None:
            a, g = z["seed"], z["geometric"]
            assert f"| [{a[0]:.0f}, {a[1]:.0f}] ({', '.join(a[2])}) | " \
                   f"[{g[0]:.0f}, {g[1]:.0f}] ({', '.join(g[2])}) | " \
                   f"{z['lo_shift_rpm']:+.0f} | {z['hi_shift_rpm']:+.0f} |" in md
    assert "Zones that move: " in md and "Geometric events with no seed counterpart: " in md
    assert "paired one-to-one" in md
    geo = res["geometric_model"]  # the loaded contact's level, said in the report (issue 22)
    assert geo["stiffness_ratio"] == pytest.approx(r["models"]["geometric"].stiffness_ratio)
    assert f"on the loaded contact's mesh stiffness ({geo['stiffness_ratio']:.3f} of" in md
    assert res["max_shift_rpm"] == 1000.0
    assert "of the same kind and sweep at most 1000 rpm away" in md
    assert "events farther apart are not paired: each exists in one model only" in md
    for e in res["shifts"]:
        assert e["shift_rpm"] is None or abs(e["shift_rpm"]) <= res["max_shift_rpm"]
    assert D.line_danger_zones  # the reduction the part uses is public


def test_zone_moves_sentences():
    from geardyn.report.build import zone_moves

    rows = [{"seed": (5600.0, 7600.0, ("coexistence",)),
             "geometric": (6000.0, 7200.0, ("coexistence",)),
             "lo_shift_rpm": 400.0, "hi_shift_rpm": -400.0},
            {"seed": (9200.0, 10000.0, ("coexistence",)), "geometric": None,
             "lo_shift_rpm": None, "hi_shift_rpm": None},
            {"seed": (11600.0, 14000.0, ("chaos", "coexistence")),
             "geometric": (11600.0, 14000.0, ("coexistence",)),
             "lo_shift_rpm": 0.0, "hi_shift_rpm": 0.0},
            {"seed": None, "geometric": (4000.0, 4400.0, ("double-sided",)),
             "lo_shift_rpm": None, "hi_shift_rpm": None}]
    s = zone_moves(rows, 400.0)
    assert ("Zones that move: [5600, 7600] -> [6000, 7200] rpm (lower end +400, upper end "
            "-400 rpm)." in s)
    assert "Zones that stay: [11600, 14000] rpm (reasons chaos, coexistence -> coexistence)." in s
    assert "Seed zones the geometric model does not have: [9200, 10000] rpm (coexistence)." in s
    assert "Zones only the geometric model has: [4000, 4400] rpm (double-sided)." in s


def test_shifts_prefer_the_event_with_the_same_labels():
    """The full run's case: the seed's up grazing 1-0-0 -> 1-1-0 at 6450 rpm has the geometric
    grazings 1-1-0 -> 1-0-0 at 5750 (nearer, but the reverse transition) and 1-0-0 -> 1-1-0 at
    7350 rpm: its counterpart is the one with the same labels; the geometric labels are given.
    The seed's grazing at 11950 rpm and the geometric one at 13550 rpm (other labels, 1600 rpm
    apart, beyond the default cap) are not paired: each is listed as the other model's lack."""
    from geardyn.gears.compare import match_events

    def ev(rpm, a, b):
        return {"sweep": "up", "kind": "grazing", "rpm": rpm, "from": a, "to": b,
                "jump": False}

    seed = [ev(6450.0, "1-0-0", "1-1-0"), ev(11950.0, "2-2-0", "2-1-0")]
    geo = [ev(5750.0, "1-1-0", "1-0-0"), ev(7350.0, "1-0-0", "1-1-0"),
           ev(13550.0, "2-1-0", "2-1-1")]
    shifts, unmatched = match_events(seed, geo)
    assert [(s["geometric_rpm"], s["geometric_from"], s["geometric_to"]) for s in shifts] == \
        [(7350.0, "1-0-0", "1-1-0"), (None, None, None)]
    assert [g["rpm"] for g in unmatched] == [5750.0, 13550.0]


def test_shifts_are_capped_by_max_shift_rpm():
    """No pair farther apart than ``max_shift_rpm``: the seed's up grazing at 11950 rpm and the
    geometric one at 13550 rpm (1600 rpm apart, other labels: the full run's case) are two
    events that each exist in one model only, not one event that moved by 1600 rpm; the
    run-down jump 200 rpm away stays paired.  With the cap raised above 1600 rpm the far pair
    is formed again."""
    from geardyn.gears.compare import DEFAULT_MAX_SHIFT_RPM, match_events

    def ev(sweep, kind, rpm, a, b):
        return {"sweep": sweep, "kind": kind, "rpm": rpm, "from": a, "to": b,
                "jump": kind == "jump"}

    seed = [ev("up", "grazing", 11950.0, "2-2-0", "2-1-0"),
            ev("down", "jump", 6150.0, "1-1-0", "1-0-0")]
    geo = [ev("down", "jump", 5950.0, "1-1-0", "1-0-0"),
           ev("up", "grazing", 13550.0, "2-1-0", "2-1-1")]
    assert 200.0 < DEFAULT_MAX_SHIFT_RPM < 1600.0
    for shifts, unmatched in (match_events(seed, geo),
                              match_events(seed, geo, max_shift_rpm=1000.0)):
        assert [(s["rpm"], s["geometric_rpm"], s["shift_rpm"]) for s in shifts] == \
            [(11950.0, None, None), (6150.0, 5950.0, -200.0)]
        assert shifts[0]["geometric_from"] is None and shifts[0]["geometric_to"] is None
        assert [g["rpm"] for g in unmatched] == [13550.0]
    shifts, unmatched = match_events(seed, geo, max_shift_rpm=2000.0)
    assert [s["shift_rpm"] for s in shifts] == [1600.0, -200.0] and unmatched == []
    # exactly at the cap is admissible
    shifts, _ = match_events(seed, geo, max_shift_rpm=200.0)
    assert [s["shift_rpm"] for s in shifts] == [None, -200.0]


def test_capped_assignment_stays_optimal_among_admissible_pairs():
    """The cap removes pairs before the assignment, not after it: the seed's up jump 1-1-0 ->
    1-0-0 at 5000 rpm has a geometric jump with the same labels 1600 rpm away and one with
    other labels 100 rpm away.  Same labels first would take the far one; with the far pair
    inadmissible the near one is its counterpart (dropping the far pair after an uncapped
    assignment would leave the seed event alone).  Two seed and two geometric events whose
    same-label pairs are both too far: the two near pairs with other labels are formed."""
    from geardyn.gears.compare import match_events

    def ev(rpm, a, b):
        return {"sweep": "up", "kind": "jump", "rpm": rpm, "from": a, "to": b, "jump": True}

    seed = [ev(5000.0, "1-1-0", "1-0-0")]
    geo = [ev(6600.0, "1-1-0", "1-0-0"), ev(5100.0, "2-1-0", "1-0-0")]
    shifts, unmatched = match_events(seed, geo)
    assert [(s["geometric_rpm"], s["geometric_from"]) for s in shifts] == [(5100.0, "2-1-0")]
    assert [g["rpm"] for g in unmatched] == [6600.0]
    assert match_events(seed, geo, max_shift_rpm=2000.0)[0][0]["geometric_rpm"] == 6600.0

    seed = [ev(5000.0, "1-1-0", "1-0-0"), ev(6500.0, "2-1-0", "1-0-0")]
    geo = [ev(6600.0, "1-1-0", "1-0-0"), ev(5100.0, "2-1-0", "1-0-0")]
    shifts, unmatched = match_events(seed, geo)
    assert [s["shift_rpm"] for s in shifts] == [100.0, 100.0] and unmatched == []


@pytest.mark.parametrize("bad, err, rule", [
    (0.0, ValueError, "finite and > 0"), (-100.0, ValueError, "finite and > 0"),
    (float("nan"), ValueError, "finite and > 0"), (float("inf"), ValueError, "finite and > 0"),
    ("500", TypeError, "a real number"), (True, TypeError, "a real number"),
    (None, TypeError, "a real number")])
def test_max_shift_rpm_is_validated(bad, err, rule):
    from geardyn.gears.compare import match_events

    msg = f"max_shift_rpm must be {rule}, got {bad!r}"
    with pytest.raises(err) as e:
        match_events([_ev("up", "jump", 5000.0)], [_ev("up", "jump", 5100.0)],
                     max_shift_rpm=bad)
    assert msg in str(e.value)
    with pytest.raises(err) as e:  # refused before any diagram is computed
        compare_with_seed(PAIR, OP, [5000.0, 5600.0], max_shift_rpm=bad)
    assert msg in str(e.value)


def test_study_spec_passes_max_shift_rpm():
    """[seed_vs_geometry] max_shift_rpm: the library's default, checked like every spec key."""
    from geardyn.gears.compare import DEFAULT_MAX_SHIFT_RPM
    from geardyn.study.spec import SpecError, load_text

    assert load_text("").settings["seed_vs_geometry"]["max_shift_rpm"] == DEFAULT_MAX_SHIFT_RPM
    assert load_text("[seed_vs_geometry]\nmax_shift_rpm = 400\n", "s.toml").settings[
        "seed_vs_geometry"]["max_shift_rpm"] == 400.0
    with pytest.raises(SpecError) as e:
        load_text("[seed_vs_geometry]\nmax_shift_rpm = 0\n", "s.toml")
    assert "max_shift_rpm" in str(e.value) and "0 < max_shift_rpm <= 100000" in str(e.value)
