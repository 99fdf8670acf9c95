"""``geardyn plane``: the two-parameter brute-force map from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from geardyn.cli.main import run
from support.cli import check_usage_error

TINY = ["--transient", "20", "--record", "8", "--lle-periods", "10"]

#: bad arguments: (argv, words the error line must hold); also checked by test_cli_startup
BAD_ARGS = [
    (["plane", "--x-from", "1", "--x-to", "0.5", "--y-from", "0.2", "--y-to", "0.4"],
     ["--x-to", "greater than --x-from"]),
    (["plane", "--x-from", "1", "--x-to", "1.2", "--y", "Omega", "--y-from", "0.2", "--y-to",
      "0.4"], ["--x and --y must differ"]),
    (["plane", "--x-from", "1", "--x-to", "1.2", "--y", "speed", "--y-from", "0.2", "--y-to",
      "0.4"], ["--y", "speed", "choose from"]),
    (["plane", "--x-from", "1", "--x-to", "1.2", "--y-from", "-0.2", "--y-to", "0.4"],
     ["--y-from", "b >= 0"]),
    (["plane", "--model", "one_sided_stop", "--x-from", "1", "--x-to", "1.2", "--y-from", "0.2",
      "--y-to", "0.4"], ["--y is required", "gap"]),
    (["plane", "--model", "one_sided_stop", "--x-from", "1", "--x-to", "1.2", "--y", "gap",
      "--y-from", "0.2", "--y-to", "0.4", "--grid", "3"], ["--grid", "sweeps"]),
    (["plane", "--model", "one_sided_stop", "--x-from", "1", "--x-to", "1.2", "--y", "gap",
      "--y-from", "0.2", "--y-to", "0.4", "--observable", "w"], ["--observable", "'w'"]),
    (["plane", "--x-from", "1", "--x-to", "1.2", "--y-from", "0.2", "--y-to", "0.4",
      "--scheduler", "nowhere"], ["scheduler", "nowhere"]),
    (["plane", "--x-from", "1", "--x-to", "1.2", "--y-from", "0.2", "--y-to", "0.4", "--ny",
      "1"], ["--ny 1", "--y-to"]),
    (["plane", "--x-from", "1", "--x-to", "1.2", "--y-from", "0.2", "--y-to", "0.4",
      "--record", "8", "--max-period", "8"], ["--record >= 16"]),
]


def _json(capsys, argv):
    code = run([*argv, "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    return json.loads(cap.out)


def test_gear_plane_matches_the_api_and_writes_its_files(capsys, tmp_path):
    import xarray as xr

    import geardyn

    argv = ["plane", "--x-from", "1.0", "--x-to", "1.2", "--nx", "3", "--y-from", "0.4",
            "--y-to", "0.6", "--ny", "2", "--grid", "1", *TINY, "--scheduler", "serial",
            "--out", str(tmp_path / "p")]
    d = _json(capsys, argv)
    assert d["x_param"] == "Omega" and d["y_param"] == "b"
    assert d["x_values"] == [1.0, 1.1, 1.2] and d["y_values"] == [0.4, 0.6]
    assert sum(d["dominant_motion_counts"].values()) == d["points"] == 6
    assert np.shape(d["max_lle"]) == (2, 3)
    files = {p.rsplit("/", 1)[-1] for p in d["files"]}
    assert files == {"plane.zarr", "plane.png", "plane.svg"}
    ds = xr.open_zarr(tmp_path / "p" / "plane.zarr", consolidated=False).load()
    ref = geardyn.parameter_plane(geardyn.GearModel.seed_study(), "Omega",
                                  np.linspace(1.0, 1.2, 3), "b", np.linspace(0.4, 0.6, 2),
                                  grid=(1, 1), transient=20, record=8, lle_periods=10,
                                  max_period=4, scheduler=None)
    for k in ("dominant_label", "n_attractors", "max_lle"):
        np.testing.assert_array_equal(ds[k].values.astype(ref[k].dtype), ref[k].values, k)
    assert ref["dominant_label"].values.tolist() == d["dominant_label"]


def test_model_plane_text(capsys):
    code = run(["plane", "--model", "one_sided_stop", "--x-from", "0.8", "--x-to", "1.2",
                "--nx", "3", "--y", "gap", "--y-from", "0.5", "--y-to", "0.7", "--ny", "2",
                *TINY])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert cap.out.startswith("parameter plane gap x Omega: Omega in [0.8, 1.2] (3 values) x "
                              "gap in [0.5, 0.7] (2 values)")
    assert "dominant attractor: " in cap.out and " of 6 points" in cap.out


@pytest.mark.parametrize("argv,needles", BAD_ARGS, ids=[" ".join(a) for a, _ in BAD_ARGS])
def test_bad_arguments(capsys, argv, needles):
    check_usage_error(capsys, argv, *needles)
