"""``geardyn runup``: the speed-ramp transient from the command line; a ramp too fast to take
one excitation period per speed step is refused (issue 23 defect 3: ``run_up`` returned one
period at Omega = 12.79 with status ok for ImpactPair(force=0), SpeedRamp(0.5, 1.5, 50))."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from geardyn.cli.main import run
from geardyn.cli.runup import ramp_periods
from support.cli import check_usage_error

#: bad arguments: (argv, words the error line must hold); also checked by test_cli_startup
BAD_ARGS = [
    (["runup", "--model", "impact_pair", "--set", "force=0", "--from", "0.5", "--to", "1.5",
      "--rate", "50"], ["--rate 50 is too fast", "0.00318 excitation periods", "0.0159"]),
    (["runup", "--from", "0.5", "--to", "0.8", "--rate=-1e-3"], ["--rate", "> 0", "run-up"]),
    (["runup", "--from", "0.8", "--to", "0.5", "--rate", "1e-3"], ["--rate", "< 0"]),
    (["runup", "--from", "0.5", "--to", "0.5", "--rate", "1e-3"], ["must change the speed"]),
    (["runup", "--from", "0", "--to", "0.5", "--rate", "1e-3"], ["--from", "Omega > 0"]),
    (["runup", "--from", "0.5", "--to", "0.8", "--rate", "1e-3", "--y0", "1,2,3"],
     ["--y0", "2 comma-separated"]),
    (["runup", "--from", "0.5", "--to", "0.8"], ["--rate"]),
]


def test_ramp_period_count_is_the_phase_over_two_pi():
    # independent: the phase of Omega(tau) = lo + rate tau, integrated numerically
    lo, hi, rate = 0.5, 0.8, 1e-3
    tau = np.linspace(0.0, (hi - lo) / rate, 200001)
    phase = np.trapezoid(lo + rate * tau, tau)
    assert ramp_periods(lo, hi, rate) == pytest.approx(phase / (2 * math.pi), rel=1e-9)


def test_gear_run_up(capsys, tmp_path):
    import xarray as xr

    from geardyn.runup import SpeedRamp

    code = run(["runup", "--from", "0.5", "--to", "0.8", "--rate", "1e-3", "--out",
                str(tmp_path / "r"), "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    d = json.loads(cap.out)
    assert d["status"] == "ok" and d["message"] == "ok"
    # the periods the ramp takes: its phase over 2 pi, the last period started before the end
    assert abs(d["periods"] - ramp_periods(0.5, 0.8, 1e-3)) <= 1.0
    np.testing.assert_allclose(d["Omega"], SpeedRamp(0.5, 0.8, 1e-3).schedule()[1])
    assert np.all(np.diff(d["Omega"]) > 0) and np.all(np.array(d["x_max"]) >= d["x_min"])
    ds = xr.open_zarr(tmp_path / "r" / "runup.zarr", consolidated=False).load()
    np.testing.assert_array_equal(ds["x_max"].values, d["x_max"])
    assert d["largest"]["x_max"] == max(d["x_max"])
    head = (tmp_path / "r" / "runup.csv").read_text().splitlines()[0].split(",")
    assert {"Omega", "x_max", "x_min", "impacts", "deflection_factor"} <= set(head)


def test_model_run_down_text(capsys):
    code = run(["runup", "--model", "one_sided_stop", "--from", "1.4", "--to", "1.2",
                "--rate=-2e-3"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert cap.out.startswith("run-down Omega 1.4 -> 1.2 at -0.002 per unit tau: ")
    assert "largest y: " in cap.out and "dynamic factor" not in cap.out


@pytest.mark.parametrize("argv,needles", BAD_ARGS, ids=[" ".join(a) for a, _ in BAD_ARGS])
def test_bad_arguments(capsys, argv, needles):
    check_usage_error(capsys, argv, *needles)
