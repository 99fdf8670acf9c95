"""A diverged (or chattering) trajectory is never labelled or classified as an orbit: no n-p-q
label, not stable, no multipliers (API and CLI)."""

from __future__ import annotations

import json

import numpy as np

import geardyn
from geardyn.cli.main import run
from geardyn.kernels import layout as L
from geardyn.shooting import characterise


def test_shoot_from_a_diverging_guess_is_labelled_diverged():
    model = geardyn.GearModel.seed_study(Wm=1e300)
    orb = geardyn.shoot(model, [model.b + model.Wm / model.cos_beta, 0.0])
    assert not orb.converged
    assert orb.status == L.STATUS_DIVERGENT
    assert orb.label == "diverged"
    assert orb.stable is False
    assert np.all(np.isnan(orb.multipliers)) and np.all(np.isnan(orb.monodromy))
    assert "diverged" in orb.message


def test_characterise_of_a_diverging_state():
    model = geardyn.GearModel.seed_study(Omega=1.2)
    orb = characterise(model, [1e7, 0.0], 1)  # beyond the default bound 1e6
    assert orb.label == "diverged" and not orb.stable and orb.status == L.STATUS_DIVERGENT
    assert not orb.converged


def test_converged_orbit_keeps_its_label_and_status_ok():
    model = geardyn.GearModel.seed_study(Omega=0.61)
    orb = geardyn.shoot(model, [0.8, 0.0])
    assert orb.converged and orb.status == L.STATUS_OK and orb.label == "1-0-0"


def test_cli_orbit_diverged_is_not_stable(capsys):
    assert run(["orbit", "--wm", "1e300"]) == 1
    out = capsys.readouterr().out
    assert "stable" not in out.replace("unstable", "")
    assert "1-0-0" not in out
    assert "orbit diverged" in out
    assert run(["orbit", "--wm", "1e300", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["stable"] is False and data["label"] == "diverged"
    assert data["status"] == "diverged"
    assert data["multipliers"] is None or all(m is None for m in data["multipliers"])


def test_cli_simulate_diverged_is_not_called_quasi_periodic(capsys):
    assert run(["simulate", "--wm", "1e300", "--transient", "2", "--periods", "1",
                "--section", "4"]) == 1
    out = capsys.readouterr().out
    assert "quasi-periodic" not in out and "chaotic" not in out
    assert "diverged" in out


def test_cli_lyapunov_diverged_is_not_classified(capsys):
    assert run(["lyapunov", "--wm", "1e300", "--periods", "10", "--transient", "0"]) == 1
    out = capsys.readouterr().out
    assert "chaotic" not in out
    assert "diverged" in out
