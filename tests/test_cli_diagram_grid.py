"""``geardyn diagram``: a --grid of initial conditions for any model (the study files' census:
cell centres of --window on the --slice coordinates, the others --fix'ed) and intervals
written ``[lo, hi]`` with rounded ends (issue 23 defect 8: ``1.3-1.31``, ``1.95-1.95``, JSON
ends 1.2999999999999998)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from geardyn.cli.diagram import _rounded
from geardyn.cli.main import run
from geardyn.cli.sweeps import interval_text
from support.cli import check_usage_error

TINY = ["--transient", "0", "--record", "4", "--lle-periods", "10"]
STOP = ["diagram", "--model", "one_sided_stop", "--from", "0.8", "--to", "1.0", "--n", "3"]

#: bad arguments: (argv, words the error line must hold); also checked by test_cli_startup
BAD_ARGS = [
    ([*STOP, "--window=-1,1,-1,1"], ["--grid N[xM] too"]),
    ([*STOP, "--grid", "2", "--window=1,-1,-1,1"], ["--window", "xmin < xmax"]),
    ([*STOP, "--grid", "2", "--slice", "y,w"], ["--slice", "'w'"]),
    ([*STOP, "--grid", "2", "--fix", "y=1"], ["--fix", "slice coordinate"]),
    (["diagram", "--from", "1", "--to", "1.2", "--slice", "y1,y2"], ["--slice", "gear pair"]),
]


def test_interval_text_and_rounded_json_ends():
    assert interval_text(1.2999999999999998, 1.31) == "[1.3, 1.31]"
    assert interval_text(1.95, 1.95) == "[1.95]"
    assert interval_text(1.95, 1.9500000000000002) == "[1.95]"
    rec = _rounded([{"lo": 1.2999999999999998, "hi": 1.8200000000000003, "max_lle": 0.1234567}])
    assert rec == [{"lo": 1.3, "hi": 1.82, "max_lle": 0.1234567}]


def test_model_grid_runs_from_the_window_cell_centres(capsys, tmp_path):
    import xarray as xr

    import geardyn

    code = run([*STOP, "--grid", "2", "--window=-1,1,-0.5,0.5", *TINY, "--out",
                str(tmp_path / "d"), "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    d = json.loads(cap.out)
    assert d["grid_runs"] == 4
    ds = xr.open_zarr(tmp_path / "d" / "diagram.zarr", consolidated=False).load()
    assert list(ds["kind"].values) == ["grid"] * 4 + ["up", "down"]
    # the cell centres of the window, y major (written out here, not by the code under test)
    ics = [[-0.5, -0.25], [-0.5, 0.25], [0.5, -0.25], [0.5, 0.25]]
    m = geardyn.models.OneSidedStop()
    ref = geardyn.diagram.model_diagram(m, "Omega", np.linspace(0.8, 1.0, 3), ics=ics,
                                        sweeps=(), transient=0, record=4, lle_periods=10,
                                        max_period=2)
    np.testing.assert_array_equal(ds["poincare"].values[:, :4], ref["poincare"].values)


def test_intervals_are_written_lo_hi(capsys):
    # b = 0.6, Omega ~ 1.5 is chaotic (tests/test_cli_commands.py); the sweeps end apart
    code = run(["diagram", "--from", "1.45", "--to", "1.55", "--n", "3", "--grid", "1",
                "--transient", "100", "--record", "32", "--lle-periods", "200"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    lines = {ln.split(": ", 1)[0].strip(): ln.split(": ", 1)[1] for ln in cap.out.splitlines()
             if "intervals: " in ln}
    assert lines["chaotic intervals"].startswith("["), lines
    for text in lines.values():
        for part in text.split("), "):
            assert text == "none" or part.startswith("["), text
            assert "-" not in part.split("]")[0].replace("e-", ""), text


@pytest.mark.parametrize("argv,needles", BAD_ARGS, ids=[" ".join(a) for a, _ in BAD_ARGS])
def test_bad_arguments(capsys, argv, needles):
    check_usage_error(capsys, argv, *needles)
