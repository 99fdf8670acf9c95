"""``geardyn models``: every shipped model of the registry with its parameters, defaults, rules
and equation; ``geardyn models NAME`` for one."""

from __future__ import annotations

import dataclasses
import json

import pytest

import geardyn.models as gm
from geardyn.cli.main import run
from support.cli import check_usage_error

#: bad arguments: (argv, words the error line must hold); also checked by test_cli_startup
BAD_ARGS = [
    (["models", "nope"], ["unknown model", "nope", "one_sided_stop"]),
    (["models", "gear_pair", "extra"], ["unexpected extra argument", "extra"]),
]


def _out(capsys, argv):
    code = run(argv)
    cap = capsys.readouterr()
    assert code == 0, cap.err
    return cap.out


def test_lists_every_registered_model_with_defaults_and_rules(capsys):
    data = json.loads(_out(capsys, ["models", "--json"]))
    names = [m["name"] for m in data["models"]]
    assert names == list(gm.shipped_models())
    by = {m["name"]: m for m in data["models"]}
    stop = by["one_sided_stop"]
    defaults = {f.name: f.default for f in dataclasses.fields(gm.OneSidedStop)}
    assert {p["name"]: p["default"] for p in stop["parameters"]} == defaults
    assert stop["rules"]["stop_stiffness"] == "stop_stiffness >= 0"
    assert stop["rules"]["Omega"] == "Omega > 0"
    assert stop["state"] == ["y", "v"] and stop["dimension"] == 2
    # the gear pair: the preset the command line runs (phi = pi), its rules from the model
    gear = {p["name"]: p["default"] for p in by["gear_pair"]["parameters"]}
    assert gear["phi"] == pytest.approx(3.141592653589793) and gear["b"] == 0.6
    assert by["gear_pair"]["rules"]["chi"] == "0 <= chi < 1"
    harm = {p["name"]: p for p in by["impact_pair"]["parameters"]}["harmonics"]
    assert harm["kind"] == "structure" and harm["default"] == [[1, 1.0, 0.0]]


def test_text_lists_every_model(capsys):
    out = _out(capsys, ["models"])
    for name in gm.shipped_models():
        assert f"\n{name}: " in "\n" + out
    assert "[0 <= restitution <= 1]" in out


def test_the_registry_is_read_when_run(capsys, monkeypatch):
    from support.user_model import StiffeningSpring

    real = gm.shipped_models

    monkeypatch.setattr(gm, "shipped_models", lambda: {**real(), "spring": StiffeningSpring})
    monkeypatch.setattr("geardyn.models.model_class",
                        lambda name: StiffeningSpring if name == "spring" else
                        real()[name])
    out = _out(capsys, ["models"])
    assert "\nspring: " in out
    one = json.loads(_out(capsys, ["models", "spring", "--json"]))
    assert {p["name"]: p["default"] for p in one["parameters"]}["extra"] == 3.0


def test_one_model_shows_its_equation(capsys):
    one = json.loads(_out(capsys, ["models", "impact_pair", "--json"]))
    assert "y'' + damping y' = force" in one["equation"]
    assert one["class"] == "geardyn.models.impact_pair.ImpactPair"
    text = _out(capsys, ["models", "two_clearance"])
    assert "k12 (y1 - y2)" in text and "k2        = 2.0   [k2 >= 0 (a stiffness)]" in text


@pytest.mark.parametrize("argv,needles", BAD_ARGS, ids=[" ".join(a) for a, _ in BAD_ARGS])
def test_bad_arguments(capsys, argv, needles):
    check_usage_error(capsys, argv, *needles)
