"""``geardyn diagram``: any model (``--model NAME --set k=v,...``), the dask scale-out
(``--scheduler``), and named JSON fields."""

from __future__ import annotations

import json

import numpy as np
import pytest

import geardyn
from geardyn.cli.main import run
from geardyn.models import OneSidedStop
from test_cli_json import convention_errors, strict_loads

TINY = ["--from", "1.0", "--to", "1.1", "--n", "3", "--grid", "1", "--transient", "20",
        "--record", "8", "--lle-periods", "10"]
SOFT = ["--model", "one_sided_stop", "--set", "gap=0.63", "--from", "0.6", "--to", "0.8",
        "--n", "3", "--transient", "50", "--record", "16", "--lle-periods", "20"]


def _json(capsys, argv):
    code = run([*argv, "--json"])
    out = capsys.readouterr().out
    assert code == 0, out
    return strict_loads(out)


def _error(capsys, argv) -> str:
    code = run(argv)
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    return err


def test_diagram_json_names_the_values(capsys):
    d = _json(capsys, ["diagram", *TINY])
    assert d["values"] == {"param": "Omega", "from": 1.0, "to": 1.1, "n": 3}
    assert convention_errors(d) == []


def test_diagram_of_another_model_by_name(capsys, tmp_path):
    d = _json(capsys, ["diagram", *SOFT, "--out", str(tmp_path / "soft")])
    assert d["model"]["model"] == "OneSidedStop" and d["observable"] == "y"
    ds = geardyn.bifurcation_diagram(OneSidedStop(gap=0.63), "Omega", np.linspace(0.6, 0.8, 3),
                                     transient=50, record=16, lle_periods=20, max_period=8)
    labels = {}
    for i in range(3):
        att, lab = ds["attractor"].values[i], ds["label"].values[i]
        for a in np.unique(att[att >= 0]):
            k = str(lab[np.flatnonzero(att == a)[0]])
            labels[k] = labels.get(k, 0) + 1
    assert d["labels"] == labels and d["attractor_rows"] == sum(labels.values())
    files = {f.rsplit("/", 1)[-1] for f in d["files"]}
    assert {"diagram.zarr", "census.csv", "chaos.csv", "diagram.png"} <= files
    assert convention_errors(d) == []
    # the observable by name
    v = _json(capsys, ["diagram", *SOFT, "--observable", "v"])
    assert v["observable"] == "v" and v["labels"] == d["labels"]


def test_diagram_on_the_scale_out_equals_this_process(capsys):
    a = _json(capsys, ["diagram", *TINY])
    b = _json(capsys, ["diagram", *TINY, "--scheduler", "serial"])
    for k in ("chaos_intervals", "hysteresis_intervals", "labels", "attractor_rows", "values"):
        assert a[k] == b[k], k
    assert a["scheduler"] == "none (this process)" and b["scheduler"] == "serial"


@pytest.mark.parametrize("argv, needle", [
    (["diagram", *TINY, "--scheduler", "tcp://127.0.0.1:notaport"], "port an integer"),
    (["diagram", *TINY, "--scheduler", "bogus"], "neither 'local', 'serial'"),
    (["diagram", *SOFT, "--scheduler", "serial"], "runs in this process"),
    (["diagram", *SOFT, "--param", "b"], "'b' is not a parameter of OneSidedStop"),
    (["diagram", *SOFT, "--fix", "v=0"], "--grid"),  # --grid itself is allowed (issue 23)
    (["diagram", *SOFT, "--observable", "x"], "unknown observable 'x'"),
    (["diagram", *TINY, "--observable", "y2"], "--observable"),
    (["diagram", *TINY, "--workers", "0"], "--workers"),
])
def test_bad_diagram_input(capsys, argv, needle):
    assert needle in _error(capsys, argv)


def test_diagram_json_is_written_in_full(capsys, tmp_path):
    """The JSON names every field of the run (model, parameter range, where it ran)."""
    d = _json(capsys, ["diagram", *TINY, "--scheduler", "serial", "--workers", "1"])
    assert set(d) >= {"model", "param", "values", "chaos_intervals", "hysteresis_intervals",
                      "attractor_rows", "labels", "scheduler", "workers"}
    json.dumps(d)  # plain JSON
