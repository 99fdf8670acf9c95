"""``geardyn orbit --model NAME --set ...``: any shipped model (or a user's class) from the
command line; bad model input is one line on stderr with exit code 2."""

from __future__ import annotations

import json
import math

import pytest

import geardyn
from geardyn.cli.main import run
from geardyn.models import ImpactPair
from support.cli import check_usage_error


def test_orbit_of_the_impact_pair(capsys):
    code = run(["orbit", "--model", "impact_pair", "--set", "restitution=0.8,force=0",
                "--omega", "1", "--guess", "0.5,0.5", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["converged"] and data["label"] == "1-1-2"
    orbit = geardyn.shoot(ImpactPair(restitution=0.8, force=0.0, Omega=1.0), [0.5, 0.5])
    assert max(abs(a - b) for a, b in zip(data["y0"], orbit.y0, strict=True)) < 1e-12
    det = math.prod(complex(z["re"], z["im"]) for z in data["multipliers"]).real
    assert abs(det - math.exp(-0.05 * 2 * math.pi) * 0.8 ** 6) < 1e-10
    assert data["crossings"] == [[1, 0], [0, 2]]


def test_list_valued_setting_and_four_states(capsys):
    assert run(["orbit", "--model", "impact_pair", "--set",
                "harmonics=[[1, 1.0, 0.0], [2, 0.0, 0.2]]", "--guess", "0.5,0.5"]) == 0
    assert "ImpactPair" in capsys.readouterr().out
    code = run(["orbit", "--model", "two_clearance", "--guess", "0.5,0,0,0", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and len(data["label"].lstrip("U").split("-")) == 5


def test_user_model_class_by_import_path(capsys):
    code = run(["orbit", "--model", "geardyn.models.one_sided_stop:OneSidedStop", "--set",
                "gap=0.63", "--omega", "0.6", "--guess", "0.2,0.5"])
    assert code == 0 and "orbit 1-2" in capsys.readouterr().out


def test_gear_pair_by_name_is_the_default(capsys):
    run(["orbit", "--omega", "0.61", "--guess", "0.8,0", "--json"])
    a = json.loads(capsys.readouterr().out)
    run(["orbit", "--model", "gear_pair", "--set", "Omega=0.61", "--guess", "0.8,0", "--json"])
    b = json.loads(capsys.readouterr().out)
    assert a["y0"] == b["y0"] and a["label"] == b["label"] == "1-0-0"


@pytest.mark.parametrize("argv, needle", [
    (["--model", "nope"], "unknown model 'nope'"),
    (["--model", "impact_pair", "--b", "0.3"], "--b is a gear-pair flag"),
    (["--model", "impact_pair", "--set", "gap=1"], "gap"),
    (["--model", "impact_pair", "--set", "restitution=2"], "restitution"),
    (["--model", "impact_pair", "--set", "restitution"], "name=value"),
    (["--model", "two_clearance", "--guess", "0.5,0"], "4 comma-separated"),
    (["--model", "os:path"], "not a geardyn.models.PiecewiseLinearModel"),
    (["--model", "no_such_module_x:Thing"], "cannot import"),
])
def test_bad_model_input(capsys, argv, needle):
    assert needle in check_usage_error(capsys, ["orbit", *argv])


def test_continue_any_model(capsys, tmp_path):
    code = run(["continue", "--model", "one_sided_stop", "--omega", "0.6", "--guess", "0.2,0.5",
                "--to", "1.0", "--json", "--out", str(tmp_path / "c")])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["model"]["model"] == "OneSidedStop"
    kinds = [sp["kind"] for sp in data["special_points"]]
    assert "SN" in kinds
    sn = next(sp for sp in data["special_points"] if sp["kind"] == "SN")
    assert min(abs(complex(z["re"], z["im"]) - 1) for z in sn["multipliers"]) < 1e-8
    assert any(f.endswith(".zarr") for f in data["files"])


def test_lyapunov_spectrum_of_four_states(capsys):
    code = run(["lyapunov", "--model", "two_clearance", "--y0", "0.3,0.1,-0.2,0.4",
                "--periods", "200", "--transient", "20", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and len(data["exponents"]) == 4
    assert abs(data["sum"] - (-0.2)) < 1e-10


def test_continue_unknown_parameter_of_the_model(capsys):
    assert run(["continue", "--model", "impact_pair", "--param", "gap", "--to", "1"]) == 2
    err = capsys.readouterr().err
    assert "'gap' is not a parameter of ImpactPair" in err and "restitution" in err


# -- basins and simulate of any model; start states; bad input ---------------------------------
def _json_of(capsys, argv, codes=(0,)):
    from test_cli_json import convention_errors, strict_loads

    code = run(argv)
    cap = capsys.readouterr()
    assert code in codes, (argv, code, cap.err)
    data = strict_loads(cap.out)
    assert not convention_errors(data), convention_errors(data)
    return data, cap.err


def test_basins_of_the_soft_impact_oscillator_is_the_slice_of_the_api(capsys, tmp_path):
    import numpy as np
    import xarray as xr

    from geardyn.basins import slice_basins
    from geardyn.models import OneSidedStop

    data, _ = _json_of(capsys, ["basins", "--model", "one_sided_stop", "--set",
                                "gap=0.63,stop_stiffness=20", "--omega", "0.6", "--method",
                                "slice", "--window=-1.5,1.5,-1.5,1.5", "--resolution", "8",
                                "--json", "--out", str(tmp_path)])
    ref = slice_basins(OneSidedStop(gap=0.63, stop_stiffness=20.0, Omega=0.6),
                       ((-1.5, 1.5), (-1.5, 1.5)), (8, 8))
    assert data["method"] == "slice" and data["slice"] == ["y", "v"] and data["fixed"] == {}
    assert data["model"]["model"] == "OneSidedStop" and data["model"]["gap"] == 0.63
    assert sorted((r["label"], r["fraction"]) for r in data["census"]) == \
        sorted((a.label, ref.fractions[a.label]) for a in ref.attractors)
    row = data["census"][0]
    assert row["kind"] == "periodic" and len(row["multipliers"]) == 2
    assert np.allclose(row["point"], ref.attractors[0].y0, rtol=0, atol=1e-12)
    assert data["outcomes"]["unresolved"]["fraction"] == ref.fractions["unresolved"]
    assert data["saddles"] == [] and data["basin_entropy"] is not None
    ds = xr.open_dataset(tmp_path / "basins.nc")
    assert ds["labels"].dims == ("y", "v") and (ds["labels"].values == ref.labels).all()
    assert (tmp_path / "basins.png").exists() and (tmp_path / "basins.svg").exists()
    run(["basins", "--model", "one_sided_stop", "--omega", "0.6", "--resolution", "4",
         "--window=-1,1,-1,1", "--method", "slice"])
    text = capsys.readouterr().out
    assert "slice y, v" in text and "OneSidedStop(" in text and "basin entropy" in text


def test_basins_of_a_two_state_model_by_cell_mapping_with_saddles(capsys, tmp_path):
    import xarray as xr

    from geardyn.basins import basins
    from geardyn.models import OneSidedStop

    data, _ = _json_of(capsys, ["basins", "--model", "one_sided_stop", "--set",
                                "gap=0.63,stop_stiffness=20", "--omega", "2.2",
                                "--window=-3,3,-3,3", "--resolution", "16", "--no-manifolds",
                                "--json", "--out", str(tmp_path)])
    ref = basins(OneSidedStop(gap=0.63, stop_stiffness=20.0, Omega=2.2), ((-3, 3), (-3, 3)),
                 (16, 16), "scm", manifolds=False)
    assert data["method"] == "scm" and data["model"]["model"] == "OneSidedStop"
    assert [(r["label"], r["fraction"], r["se"]) for r in data["census"]] == ref.census()
    assert {r["label"] for r in data["census"]} == {"1-0", "2-1"}
    assert [s["label"] for s in data["saddles"]] == [s.label for s in ref.saddles]
    assert data["saddles"] and all(len(s["multipliers"]) == 2 for s in data["saddles"])
    assert data["warnings"] == list(ref.warnings)
    assert xr.open_dataset(tmp_path / "basins.nc")["labels"].shape == (16, 16)
    assert (tmp_path / "basins.png").exists()


def test_basins_on_a_slice_of_the_four_state_model(capsys):
    import numpy as np

    from geardyn.basins import slice_basins
    from geardyn.models import TwoClearance

    data, _ = _json_of(capsys, ["basins", "--model", "two_clearance", "--slice", "y1,y2",
                                "--fix", "v1=0.1,v2=-0.2", "--window=-1,1,-0.8,0.8",
                                "--resolution", "6x4", "--max-periods", "400", "--json"])
    ref = slice_basins(TwoClearance(), ((-1, 1), (-0.8, 0.8)), (6, 4), axes=(0, 2),
                       fixed=[0.0, 0.1, 0.0, -0.2], max_periods=400)
    assert data["periods_mapped"] == ref.periods_mapped <= 400 + 32
    assert data["slice"] == ["y1", "y2"] and data["fixed"] == {"v1": 0.1, "v2": -0.2}
    assert data["resolution"] == [6, 4]
    assert sorted(r["fraction"] for r in data["census"]) == \
        sorted(ref.fractions[a.label] for a in ref.attractors)
    assert data["outcomes"]["unresolved"]["fraction"] == ref.fractions["unresolved"]
    assert all(len(r["point"]) == 4 and (r["kind"] == "chaotic" or len(r["multipliers"]) == 4)
               for r in data["census"])
    # the coordinates not fixed default to the model's static equilibrium
    data, _ = _json_of(capsys, ["basins", "--model", "two_clearance", "--slice", "y1,y2",
                                "--fix", "v2=0", "--window=-1,1,-0.8,0.8", "--resolution", "4",
                                "--max-periods", "100", "--json"])
    assert data["fixed"] == {"v1": 0.0, "v2": 0.0}
    assert np.isclose(data["base_state"][0], TwoClearance().static_equilibrium[0])


def test_simulate_of_the_impact_pair_names_states_and_impacts(capsys, tmp_path):
    import numpy as np

    from geardyn.flow import strobe_flow

    model = ImpactPair(restitution=0.8, force=0.0, Omega=1.0)
    data, _ = _json_of(capsys, ["simulate", "--model", "impact_pair", "--set",
                                "restitution=0.8,force=0", "--omega", "1", "--y0", "0.5,0.5",
                                "--transient", "30", "--periods", "3", "--samples", "32",
                                "--section", "8", "--json", "--out", str(tmp_path)])
    assert data["state_names"] == ["y", "v"] and data["y0"] == [0.5, 0.5]
    assert set(data["ranges"]) == {"y", "v"}
    assert -1.0 - 1e-12 <= data["ranges"]["y"][0] <= data["ranges"]["y"][1] <= 1.0 + 1e-12
    # per-surface observables over the dense periods, as the map counts them
    start = strobe_flow(model, [0.5, 0.5], 30).y
    st = strobe_flow(model, start, 3).stats
    names = [s["name"] for s in data["surfaces"]]
    assert names == ["lower stop", "upper stop"]
    ys = np.loadtxt(tmp_path / "timeseries.csv", delimiter=",", skiprows=1)[:, 1]
    for i, s in enumerate(data["surfaces"]):
        assert [s["crossings_down"], s["crossings_up"]] == st.crossings[i].tolist()
        # the exact range of y - c: the impacts on the stop bound it
        assert s["min"] <= (ys - (-1.0, 1.0)[i]).min() and s["max"] >= (ys - (-1.0, 1.0)[i]).max()
    assert abs(data["surfaces"][0]["min"]) < 1e-12 and abs(data["surfaces"][1]["max"]) < 1e-12
    # from (0.5, 0.5) the trajectory settles on the stable 2-2-2 orbit: one impact on each stop
    # per period, every stop crossing an impact
    assert geardyn.shoot(model, data["last_section_points"][-1], 2).label == "2-2-2"
    assert [s["impacts"] for s in data["surfaces"]] == [3, 3] == st.crossings.sum(axis=1).tolist()
    assert data["period_detected"] == 2 and data["sticking"] == 0
    head = (tmp_path / "timeseries.csv").read_text().splitlines()[0]
    assert head == "tau,y,v"
    ev = np.loadtxt(tmp_path / "events.csv", delimiter=",", skiprows=1)
    assert (tmp_path / "events.csv").read_text().startswith("tau,kind,surface,rate,y,v")
    assert int(np.sum(ev[:, 1] == 2)) == 6  # impact rows
    lo, hi = data["ranges"]["v"]  # exact: both sides of every impact inside the range
    v_pre = ev[ev[:, 1] == 2, 5]
    v_all = np.concatenate((v_pre, -0.8 * v_pre))  # the CSV holds 12 digits
    assert lo <= v_all.min() + 1e-9 and hi >= v_all.max() - 1e-9
    assert data["ranges"]["y"] == [-1.0, 1.0]
    assert (tmp_path / "poincare.csv").read_text().startswith("y,v")
    assert (tmp_path / "timeseries.png").exists() and (tmp_path / "phase.png").exists()
    run(["simulate", "--model", "impact_pair", "--set", "force=0", "--y0", "0.5,0.5",
         "--transient", "30", "--periods", "2", "--samples", "16", "--section", "8"])
    text = capsys.readouterr().out
    assert "y in [" in text and "v in [" in text and "upper stop:" in text and "impacts" in text


def test_simulate_starts_from_the_static_equilibrium_or_the_origin(capsys):
    from geardyn.models import TwoClearance

    data, _ = _json_of(capsys, ["simulate", "--model", "two_clearance", "--transient", "0",
                                "--periods", "1", "--samples", "16", "--section", "4",
                                "--json"], codes=(0, 1))
    assert data["y0"] == list(TwoClearance().static_equilibrium)
    assert len(data["surfaces"]) == 4
    data, err = _json_of(capsys, ["simulate", "--model", "impact_pair", "--transient", "0",
                                  "--periods", "1", "--samples", "16", "--section", "4",
                                  "--json"], codes=(0, 1))
    assert data["y0"] == [0.0, 0.0] and "no static equilibrium" in err and "origin" in err


def test_simulate_without_a_period_says_unresolved(capsys):
    # four section points from the static equilibrium: no period is detected
    assert run(["simulate", "--omega", "0.61", "--transient", "0", "--periods", "1",
                "--samples", "16", "--section", "4"]) == 0
    out = capsys.readouterr().out
    assert "unresolved (" in out and "quasi-periodic" not in out


def test_gear_simulate_is_unchanged_through_the_model_option(capsys):
    argv = ["simulate", "--omega", "0.61", "--transient", "5", "--periods", "1", "--samples",
            "16", "--section", "4", "--json"]
    a, _ = _json_of(capsys, argv)
    b, _ = _json_of(capsys, [*argv, "--model", "gear_pair"])
    assert a == b and a["y0"] == list(geardyn.GearModel.seed_study(Omega=0.61,
                                                                   b=0.6).static_equilibrium)


BAD_ANY_MODEL = [
    (["basins", "--model", "nope"], ["unknown model 'nope'"]),
    (["simulate", "--model", "nope"], ["unknown model 'nope'"]),
    (["basins", "--model", "one_sided_stop", "--set", "stiffnes=2", "--window=-1,1,-1,1"],
     ["'stiffnes' is not a parameter of OneSidedStop", "stop_stiffness"]),
    (["simulate", "--model", "one_sided_stop", "--set", "stiffnes=2"], ["'stiffnes'"]),
    (["basins", "--model", "one_sided_stop", "--set", "gap"], ["name=value", "'gap'"]),
    (["simulate", "--set", "gap"], ["name=value"]),
    (["simulate", "--model", "one_sided_stop", "--set", "gap=NaN"], ["gap"]),
    (["basins", "--model", "one_sided_stop", "--window=-1,1,-1,1", "--set", "gap=Infinity"],
     ["gap"]),
    (["basins", "--model", "two_clearance", "--slice", "y1,w", "--window=-1,1,-1,1"],
     ["--slice", "'w' is not a state of TwoClearance", "y1, v1, y2, v2"]),
    (["basins", "--model", "two_clearance", "--slice", "y1,y1", "--window=-1,1,-1,1"],
     ["--slice", "two different"]),
    (["basins", "--model", "two_clearance", "--slice", "y1", "--window=-1,1,-1,1"],
     ["--slice", "two"]),
    (["basins", "--model", "two_clearance", "--fix", "y2=nan", "--window=-1,1,-1,1"],
     ["--fix y2", "finite"]),
    (["basins", "--model", "two_clearance", "--fix", "y2=1e999", "--window=-1,1,-1,1"],
     ["--fix y2", "finite"]),
    (["basins", "--model", "two_clearance", "--fix", "v1", "--window=-1,1,-1,1"],
     ["--fix", "name=value"]),
    (["basins", "--model", "two_clearance", "--fix", "q=0", "--window=-1,1,-1,1"],
     ["--fix", "'q' is not a state"]),
    (["basins", "--model", "two_clearance", "--fix", "y1=0", "--window=-1,1,-1,1"],
     ["--fix", "y1", "slice coordinate"]),
    (["basins", "--model", "one_sided_stop"], ["--window", "required"]),
    (["basins", "--model", "two_clearance", "--method", "scm", "--window=-1,1,-1,1"],
     ["--method scm", "2-state", "TwoClearance has 4 states", "--method slice"]),
    (["basins", "--model", "two_clearance", "--saddles", "--window=-1,1,-1,1"],
     ["--saddles", "scm", "--method slice"]),
    (["basins", "--model", "one_sided_stop", "--method", "slice", "--manifolds",
      "--window=-1,1,-1,1"], ["--manifolds", "--method slice"]),
    (["basins", "--model", "one_sided_stop", "--fix", "v=0", "--window=-1,1,-1,1"],
     ["--fix", "--method slice"]),
    (["basins", "--fix", "y1=0"], ["--fix", "--method slice"]),
    (["basins", "--transient", "10"], ["--transient", "--method slice"]),
    (["basins", "--model", "one_sided_stop", "--window=1,-1,-1,1"], ["ymin < ymax"]),
    (["simulate", "--model", "two_clearance", "--y0", "0.5,0"], ["--y0", "4 comma-separated"]),
    (["lyapunov", "--model", "two_clearance", "--y0", "0.5,0"], ["--y0", "4 comma-separated"]),
    (["simulate", "--model", "impact_pair", "--b", "0.3"], ["--b is a gear-pair flag"]),
]


@pytest.mark.parametrize("argv, needles", BAD_ANY_MODEL,
                         ids=[" ".join(c[0]) for c in BAD_ANY_MODEL])
def test_bad_input_of_basins_and_simulate(capsys, argv, needles):
    line = check_usage_error(capsys, argv)
    for n in needles:
        assert n in line, (n, line)


def test_model_help_lists_every_shipped_model(capsys):
    from geardyn.models import shipped_models

    assert run(["basins", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for name in shipped_models():
        assert name in text, name


def test_simulate_of_a_trajectory_that_fails_in_its_transient(capsys):
    # y = 2 lies beyond the upper stop of the impact pair: a region the model does not declare
    data, _ = _json_of(capsys, ["simulate", "--model", "impact_pair", "--y0", "2,0",
                                "--periods", "2", "--samples", "16", "--section", "4", "--json"],
                       codes=(1,))
    assert data["status"] == "forbidden_region" and data["status_code"] == 3
    assert data["section_points"] == 0
    assert data["section_status"] is None and data["period_detected"] is None
    assert data["classification"].startswith("unclassified: reached a region")
    assert run(["simulate", "--model", "impact_pair", "--y0", "2,0", "--periods", "2",
                "--samples", "16", "--section", "4"]) == 1
    assert "failed within the 200 transient periods" in capsys.readouterr().out
