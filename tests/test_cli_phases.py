"""The contact-phase line of ``geardyn orbit`` / ``simulate`` (issue 23): the JSON field
``chatter_cut`` counts chatter sequences accumulated (resolved to their accumulation point),
not cut ones, and sliding phases are shown where a model slides."""

from __future__ import annotations

from geardyn.cli.common import contact_phases_line


def test_each_phase_named_and_counted():
    line = contact_phases_line({"sticking": 2, "sliding": 3, "chatter_cut": 1})
    assert line == ("  2 sticking phases, 3 sliding phases, 1 chatter sequences accumulated "
                    "(resolved to their accumulation point)")
    assert "cut" not in line


def test_only_the_phases_that_occur():
    assert contact_phases_line({"sticking": 0, "sliding": 4, "chatter_cut": 0}) == \
        "  4 sliding phases"
    assert contact_phases_line({"sticking": 0, "sliding": 0, "chatter_cut": 0}) == ""
    assert contact_phases_line({"sticking": None, "sliding": None, "chatter_cut": None}) == ""


def test_gear_simulate_has_every_models_surface_rows(capsys):
    """The gear pair's simulate gives the per-surface rows of every model, from its event log;
    on the period-1 orbit 1-0-0 at Omega = 0.61 the drive flank's grazing distance and the
    range of n.x - c agree with the shot orbit's (the map's own turning-point search)."""
    import json

    from geardyn.cli.main import run

    assert run(["orbit", "--omega", "0.61", "--guess", "0.8,0", "--json"]) == 0
    orb = json.loads(capsys.readouterr().out)
    y0 = ",".join(repr(v) for v in orb["y0"])
    assert run(["simulate", "--omega", "0.61", "--y0", y0, "--transient", "0", "--periods",
                "2", "--section", "4", "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in sim["surfaces"]] == orb["surfaces"]
    for row, graze, lo, hi in zip(sim["surfaces"], orb["grazing"], orb["s_min"], orb["s_max"],
                                  strict=True):
        assert abs(row["grazing"] - graze) < 1e-9
        assert abs(row["min"] - lo) < 1e-9 and abs(row["max"] - hi) < 1e-9
        assert row["crossings_down"] == row["crossings_up"] == 0
    assert sim["classification"] == "period 1" and sim["sliding"] == 0


def test_gear_simulate_counts_the_flank_crossings_of_its_events(capsys):
    import json

    from geardyn.cli.main import run

    assert run(["simulate", "--omega", "1.5", "--transient", "50", "--periods", "20",
                "--section", "4", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    drive, back = d["surfaces"]
    ev = d["events"]
    assert drive["crossings_up"] == ev.get("enter contact (y1 = b, upwards)", 0) > 0
    assert drive["crossings_down"] == ev.get("leave contact (y1 = b, downwards)", 0)
    assert back["crossings_down"] + back["crossings_up"] == \
        ev.get("enter back contact (y1 = -b, downwards)", 0) + \
        ev.get("leave back contact (y1 = -b, upwards)", 0)
