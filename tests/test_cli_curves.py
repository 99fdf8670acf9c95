"""``geardyn curves``: the bifurcation set in a parameter plane from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from geardyn.cli.main import run
from support.cli import check_usage_error

BOX = ["--x-from", "1.0", "--x-to", "1.4", "--y-from", "0.58", "--y-to", "0.62"]

#: bad arguments: (argv, words the error line must hold); also checked by test_cli_startup
BAD_ARGS = [
    (["curves", "--x-from", "1.4", "--x-to", "1.0", "--y-from", "0.5", "--y-to", "0.7"],
     ["--x-to", "greater than --x-from"]),
    (["curves", *BOX, "--seeds", "0.9"], ["--seeds", "0.9", "outside"]),
    (["curves", *BOX, "--seeds", "abc"], ["--seeds"]),
    (["curves", *BOX, "--periods", "3"], ["--periods", "powers of two"]),
    (["curves", *BOX, "--kinds", "SN,HB"], ["--kinds", "SN, PD, GR"]),
    (["curves", *BOX, "--y", "Omega"], ["--x and --y must differ"]),
    (["curves", *BOX, "--guess", "1,2,3"], ["--guess", "2 comma-separated"]),
    (["curves", "--model", "impact_pair", "--x-from", "1", "--x-to", "2", "--y-from", "0",
      "--y-to", "1"], ["--y is required", "restitution"]),
    (["curves", "--x-from", "1", "--x-to", "1.4", "--y-from", "-0.1", "--y-to", "0.6"],
     ["--y-from", "b >= 0"]),
]


def test_period_one_set_holds_its_defining_conditions(capsys, tmp_path):
    import geardyn
    from geardyn.continuation import load_curve

    code = run(["curves", *BOX, "--out", str(tmp_path / "c"), "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    d = json.loads(cap.out)
    assert d["x_param"] == "Omega" and d["y_param"] == "b" and d["seeds"] == [0.6]
    pd = [c for c in d["curves"] if c["kind"] == "PD" and c["period"] == 1]
    assert pd, d["curves"]  # the seed's period doubling near Omega 1.12 at b = 0.6
    assert all(r.endswith(("b = 0.58", "b = 0.62")) for r in pd[0]["end_reasons"])
    names = {p.rsplit("/", 1)[-1] for p in d["files"]}
    assert {"codim2.csv", "curves.png", "curves.svg"} <= names
    f = next(p for p in d["files"] if p.endswith(f"curve_{pd[0]['index']:02d}_PD_P1.zarr"))
    c = load_curve(f)
    base = geardyn.GearModel.seed_study()
    for i in (0, len(c) // 2, len(c) - 1):  # independent: shoot at the stored point
        om, b = c.values["Omega"][i], c.values["b"][i]
        orb = geardyn.shoot(base.replace(Omega=float(om), b=float(b)), c.y0[i])
        assert orb.converged and np.max(np.abs(orb.y0 - c.y0[i])) < 1e-8
        assert np.min(np.abs(np.asarray(orb.multipliers) + 1.0)) < 1e-6, orb.multipliers


def test_text(capsys):
    code = run(["curves", *BOX, "--kinds", "PD"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert cap.out.startswith("bifurcation set in (Omega, b) over [1, 1.4] x [0.58, 0.62]")
    assert "curve 0: PD of period 1" in cap.out


@pytest.mark.parametrize("argv,needles", BAD_ARGS, ids=[" ".join(a) for a, _ in BAD_ARGS])
def test_bad_arguments(capsys, argv, needles):
    check_usage_error(capsys, argv, *needles)
