"""The subcommands do what they say: numbers checked against the library, files written."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import geardyn
from geardyn.cli.main import COMMANDS, run


def _json(capsys, argv, code=0):
    assert run(argv) == code, capsys.readouterr().err
    cap = capsys.readouterr()
    assert cap.err == "" or "error" not in cap.err
    return json.loads(cap.out)


def test_help_lists_every_command_and_model_flag(capsys):
    assert run([]) == 0  # bare ``geardyn``: the help
    assert capsys.readouterr().out.startswith("Usage: geardyn")
    assert run(["--help"]) == 0
    top = capsys.readouterr().out
    for name in COMMANDS:
        assert f"  {name}" in top, name
    for name in COMMANDS:
        assert run([name, "--help"]) == 0
        text = capsys.readouterr().out
        assert "Usage: geardyn " + name in text and "Example" in text, name
        if name in ("orbit", "continue", "diagram", "lyapunov", "basins", "simulate"):
            for flag in ("--zeta", "--wm", "--we", "--chi", "--beta", "--b", "--omega",
                         "--phi", "--json", "--out"):
                assert flag in text, (name, flag)
        if name in ("continue", "diagram", "basins", "simulate", "study", "reproduce"):
            assert "--progress" in text, name


def test_orbit_matches_shooting(capsys, tmp_path):
    d = _json(capsys, ["orbit", "--b", "0.6", "--omega", "0.61", "--phi", "pi", "--guess",
                       "0.8,0", "--period", "1", "--json", "--out", str(tmp_path)])
    m = geardyn.GearModel.seed_study(b=0.6, Omega=0.61)
    orb = geardyn.shoot(m, [0.8, 0.0])
    assert d["converged"] and d["label"] == orb.label == "1-0-0"
    np.testing.assert_allclose(d["y0"], orb.y0, atol=1e-12)
    prod = np.prod([complex(z["re"], z["im"]) for z in d["multipliers"]])
    assert abs(abs(prod) - m.liouville_det(1)) < 1e-10
    assert (tmp_path / "orbit.json").exists() and (tmp_path / "orbit.png").exists()
    assert (tmp_path / "orbit.svg").exists()


def test_orbit_pi_expressions_and_non_convergence(capsys):
    d = _json(capsys, ["orbit", "--phi", "pi/2", "--omega", "0.7", "--json"])
    assert d["model"]["phi"] == pytest.approx(math.pi / 2)
    d = _json(capsys, ["orbit", "--omega", "1.5", "--guess", "3,3", "--max-iter", "1",
                       "--json"], code=1)
    assert not d["converged"]


def test_lyapunov_chaos_and_sum_rule(capsys):
    d = _json(capsys, ["lyapunov", "--b", "0.6", "--omega", "1.5", "--periods", "1000",
                       "--transient", "300", "--json"])
    assert d["lle"] > 0.04 and d["classification"].startswith("chaotic")
    assert d["sum_rule_error"] < 1e-12


def test_continue_finds_the_seed_events(capsys, tmp_path):
    d = _json(capsys, ["continue", "--b", "0.6", "--omega", "0.2", "--to", "0.8", "--json",
                       "--out", str(tmp_path)])
    names = {r["name"]: r["value"] for r in d["special_points"]}
    assert names["GR2-SN2"] == pytest.approx(0.51199, abs=1e-4)
    assert names["GR1"] == pytest.approx(0.65779, abs=1e-4)
    for f in ("bifurcations.csv", "bifurcations.md", "continuation.png", "continuation.svg",
              "branch_00_P1.zarr"):
        assert (tmp_path / f).exists(), f
    br = geardyn.continuation.load_branch(tmp_path / "branch_00_P1.zarr")
    assert br.param.max() == pytest.approx(0.8)


def test_diagram_writes_a_resumable_dataset(capsys, tmp_path):
    argv = ["diagram", "--b", "0.6", "--from", "1.45", "--to", "1.55", "--n", "6", "--grid",
            "2", "--transient", "100", "--record", "32", "--lle-periods", "200", "--json",
            "--out", str(tmp_path)]
    d = _json(capsys, argv)
    assert d["chaos_intervals"], d  # b = 0.6, Omega ~ 1.5 is chaotic
    for f in ("diagram.zarr", "census.csv", "chaos.csv", "diagram.png", "diagram.svg",
              "store.zarr"):
        assert (tmp_path / f).exists(), f
    assert _json(capsys, argv) == d  # resumed from the store: same answer


def test_basins_census(capsys, tmp_path):
    d = _json(capsys, ["basins", "--omega", "0.61", "--resolution", "20", "--no-manifolds",
                       "--json", "--out", str(tmp_path)])
    labels = {r["label"] for r in d["census"]}
    assert {"1-0-0", "1-1-1", "1-1-0"} <= labels
    assert sum(r["fraction"] for r in d["census"]) <= 1.0 + 1e-12
    assert (tmp_path / "basins.nc").exists() and (tmp_path / "basins.png").exists()


def test_simulate_series_and_section(capsys, tmp_path):
    d = _json(capsys, ["simulate", "--omega", "0.61", "--periods", "3", "--samples", "64",
                       "--section", "40", "--json", "--out", str(tmp_path)])
    assert d["period_detected"] == 1 and d["section_points"] == 40
    ts = np.loadtxt(tmp_path / "timeseries.csv", delimiter=",", skiprows=1)
    assert ts.shape == (3 * 64 + 1, 3)
    for f in ("events.csv", "poincare.csv", "timeseries.png", "phase.svg", "poincare.png"):
        assert (tmp_path / f).exists(), f


def test_reproduce_prints_its_study(capsys):
    from geardyn.study import load_profile, load_text

    assert run(["reproduce", "--profile", "quick", "--print-study"]) == 0
    text = capsys.readouterr().out
    assert load_text(text).settings == load_profile("quick").settings
