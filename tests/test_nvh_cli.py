"""``geardyn nvh``: the three views from the command line (JSON, netCDF and figures under
--out, progress on stderr only) and the one-line errors of bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from geardyn.cli.main import run
from support.cli import check_usage_error


def _json(capsys, argv):
    code = run(argv)
    cap = capsys.readouterr()
    assert code == 0, cap.err
    return json.loads(cap.out), cap.err


def test_waterfall_writes_datasets_and_figures(capsys, tmp_path):
    data, err = _json(capsys, ["nvh", "waterfall", "--from", "7800", "--to", "8800",
                               "--rate", "20000", "--window", "0.01", "--orders", "3",
                               "--out", str(tmp_path), "--json", "--progress", "plain"])
    assert "geardyn nvh waterfall: run-up 7800 -> 8800 rpm" in err
    assert data["units"] == "um" and data["windows"] >= 7
    assert data["frequency_resolution_hz"] == pytest.approx(100.0, rel=1e-3)
    assert set(data["order_max"]) == {"1", "2", "3"}
    assert 0.3 < data["separation_fraction_max"] <= 1.0
    for name in ("waterfall.nc", "order_cuts.nc", "order_track.nc", "waterfall.png",
                 "waterfall.svg", "order_cuts.png", "runup_contact_loss.nc",
                 "runup_contact_loss.png"):
        assert (tmp_path / name).is_file(), name
    wf = xr.open_dataset(tmp_path / "waterfall.nc")
    # order 1 sits at z1 rpm / 60 in every window of the file
    f = wf["frequency"].values
    fm = 25 * wf["rpm"].values / 60.0
    peak = f[np.argmax(wf["amplitude"].values[:, 1:], axis=1) + 1]
    assert np.all(np.abs(peak - fm) <= wf.attrs["frequency_resolution"])
    assert wf["amplitude"].attrs["units"] == "um" and wf["rpm"].attrs["units"] == "rpm"
    wf.close()


def test_spectrum_of_period_two_motion_has_the_half_order(capsys, tmp_path):
    data, _ = _json(capsys, ["nvh", "spectrum", "--rpm", "12000", "--periods", "8",
                             "--observable", "force", "--json", "--out", str(tmp_path)])
    assert data["period"] == 2 and data["units"] == "N"
    orders = {round(ln["order"], 6): ln["amplitude"] for ln in data["lines"]}
    assert 0.5 in orders and 1.0 in orders
    assert data["mesh_frequency_hz"] == pytest.approx(25 * 12000 / 60.0)
    assert (tmp_path / "spectrum.nc").is_file() and (tmp_path / "spectrum.png").is_file()


def test_contact_loss_table(capsys):
    code = run(["nvh", "contact-loss", "--from", "4000", "--to", "12000", "--points", "3",
                "--periods", "8"])
    out = capsys.readouterr().out
    assert code == 0
    rows = [ln.split() for ln in out.splitlines()[2:]]
    assert [r[0] for r in rows] == ["4000", "8000", "12000"]
    assert float(rows[0][1]) == 0.0 and float(rows[1][1]) > 0.1  # apart at 8000 rpm
    assert rows[2][5] == "2"  # period 2 at 12000 rpm


@pytest.mark.parametrize("argv, needles", [
    (["nvh", "spectrum", "--rpm", "-5"], ("--rpm -5", "> 0")),
    (["nvh", "spectrum", "--torque", "17000"], ("torque", "N mm")),
    (["nvh", "waterfall", "--window", "0.5"], ("--window 0.5 s is longer than the run",)),
    (["nvh", "waterfall", "--from", "0"], ("--from 0", "> 0")),
    (["nvh", "waterfall", "--overlap", "1"], ("--overlap 1",)),
    (["nvh", "waterfall", "--orders", "0"], ("--orders", "0")),
    (["nvh", "waterfall", "--from", "9000", "--to", "9000"], ("both 9000 rpm",)),
    (["nvh", "contact-loss", "--to", "-1"], ("--to -1",)),
    (["nvh", "spectrum", "--rpm", "1e6"], ("pitch-line velocity",)),
    (["nvh", "frobnicate"], ("frobnicate",)),
])
def test_bad_input_is_one_line(capsys, argv, needles):
    check_usage_error(capsys, argv, *needles)
