"""``geardyn plot``: stored results re-plotted with other limits, observable or measure."""

from __future__ import annotations

import json

import numpy as np
import pytest

from geardyn.cli.main import run
from geardyn.cli.plot import replot
from support.cli import check_usage_error

#: bad arguments: (argv, words the error line must hold); also checked by test_cli_startup
BAD_ARGS = [
    (["plot", "/nonexistent/diagram.zarr", "--out", "/tmp"], ["/nonexistent/diagram.zarr",
                                                              "does not exist"]),
    (["plot", ".", "--out", "/tmp", "--xlim", "2,1"], ["--xlim", "lo < hi"]),
    (["plot", ".", "--out", "/tmp", "--formats", "png,gif"], ["--formats", "gif"]),
    (["plot", "."], ["--out"]),
]


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A model's diagram and a gear branch, stored by their commands."""
    root = tmp_path_factory.mktemp("stored")
    for argv in (["diagram", "--model", "one_sided_stop", "--from", "0.8", "--to", "1.0",
                  "--n", "3", "--transient", "20", "--record", "8", "--lle-periods", "10",
                  "--out", str(root / "diag")],
                 ["continue", "--omega", "0.45", "--to", "0.8", "--out", str(root / "cont")]):
        assert run([*argv, "--progress", "quiet"]) == 0
    return root


def test_diagram_with_another_observable_and_limits(stored, capsys):
    import xarray as xr

    kind, fig = replot(stored / "diag" / "diagram.zarr", xlim=(0.85, 0.95), ylim=(-1.0, 1.0),
                       observable="v")
    assert kind == "diagram"
    ax = fig.axes[0]
    assert ax.get_xlim() == (0.85, 0.95) and ax.get_ylim() == (-1.0, 1.0)
    assert ax.get_ylabel() == "v (Poincare section)"
    ds = xr.open_zarr(stored / "diag" / "diagram.zarr", consolidated=False).load()
    v = ds["poincare"].sel(state="v").values
    drawn = np.concatenate([c.get_offsets()[:, 1] for c in ax.collections
                            if len(c.get_offsets())])
    assert set(np.round(drawn, 12)) <= set(np.round(v[np.isfinite(v)], 12))


def test_run_directory_every_store(stored, capsys, tmp_path):
    code = run(["plot", str(stored / "cont"), "--measure", "amplitude", "--out",
                str(tmp_path / "fig"), "--formats", "png", "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    d = json.loads(cap.out)
    assert [p["kind"] for p in d["plotted"]] == ["branch"]
    assert d["files"] == [str(tmp_path / "fig" / "branch_00_P1.png")]
    assert (tmp_path / "fig" / "branch_00_P1.png").stat().st_size > 0


def test_option_for_another_kind_is_refused(stored, capsys, tmp_path):
    check_usage_error(capsys, ["plot", str(stored / "cont"), "--observable", "v", "--out",
                               str(tmp_path)], "--observable applies to a diagram", "branch")
    check_usage_error(capsys, ["plot", str(stored / "diag"), "--observable", "w", "--out",
                               str(tmp_path)], "--observable 'w'", "y, v")


def test_directory_without_results(capsys, tmp_path):
    (tmp_path / "empty").mkdir()
    check_usage_error(capsys, ["plot", str(tmp_path / "empty"), "--out", str(tmp_path / "o")],
                      "no stored result")


@pytest.mark.parametrize("argv,needles", BAD_ARGS, ids=[" ".join(a) for a, _ in BAD_ARGS])
def test_bad_arguments(capsys, argv, needles):
    check_usage_error(capsys, argv, *needles)
