"""``geardyn orbit --model NAME --set ...``: any shipped model (or a user's class) from the
command line; bad model input is one line on stderr with exit code 2."""

from __future__ import annotations

import json
import math

import pytest

import geardyn
from geardyn.cli.main import run
from geardyn.models import ImpactPair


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
    assert run(["orbit", *argv]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("geardyn: error: ") and needle in err[0], err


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
