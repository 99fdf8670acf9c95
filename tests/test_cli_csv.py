"""``--csv FILE`` of ``diagram`` (every recorded Poincare point), ``continue`` (every branch
point) and ``curves`` (every curve point)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from geardyn.cli.main import run
from support.cli import check_usage_error

#: bad arguments: (argv, words the error line must hold); also checked by test_cli_startup
BAD_ARGS = [
    (["continue", "--omega", "0.45", "--to", "0.8", "--csv", "/nonexistent/dir/b.csv"],
     ["--csv", "/nonexistent/dir", "does not exist"]),
    (["diagram", "--from", "1", "--to", "1.1", "--csv", "/nonexistent/dir/d.csv"],
     ["--csv", "does not exist"]),
    (["curves", "--x-from", "1", "--x-to", "1.4", "--y-from", "0.58", "--y-to", "0.62",
      "--csv", "/nonexistent/dir/c.csv"], ["--csv", "does not exist"]),
]


def _run(capsys, argv):
    code = run([*argv, "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    return json.loads(cap.out)


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_branch_points_are_fixed_points_of_the_map(capsys, tmp_path):
    import geardyn

    f = tmp_path / "branch.csv"
    d = _run(capsys, ["continue", "--omega", "0.45", "--to", "0.8", "--csv", str(f)])
    rows = _rows(f)
    assert str(f) in d["files"]
    assert len(rows) == sum(b["points"] for b in d["branches"])
    assert list(rows[0])[:5] == ["branch", "period", "Omega", "y1", "y2"]
    base = geardyn.GearModel.seed_study()
    for r in (rows[0], rows[len(rows) // 2], rows[-1]):  # independent: shoot at the row
        y = np.array([float(r["y1"]), float(r["y2"])])
        orb = geardyn.shoot(base.replace(Omega=float(r["Omega"])), y)
        assert orb.converged and np.max(np.abs(orb.y0 - y)) < 1e-8
        mu = sorted(abs(complex(float(r[f"mu{k}_re"]), float(r[f"mu{k}_im"]))) for k in (1, 2))
        np.testing.assert_allclose(mu, sorted(np.abs(orb.multipliers)), rtol=1e-6)
        assert (r["stable"] == "True") == bool(np.max(np.abs(orb.multipliers)) < 1)


def test_diagram_points(capsys, tmp_path):
    import xarray as xr

    f = tmp_path / "points.csv"
    _run(capsys, ["diagram", "--model", "one_sided_stop", "--from", "0.8", "--to", "1.0", "--n",
                  "3", "--transient", "20", "--record", "8", "--lle-periods", "10", "--csv",
                  str(f), "--out", str(tmp_path / "d")])
    rows = _rows(f)
    ds = xr.open_zarr(tmp_path / "d" / "diagram.zarr", consolidated=False).load()
    pts = ds["poincare"].values
    assert len(rows) == int(np.isfinite(pts).all(axis=-1).sum())
    assert list(rows[0])[:6] == ["Omega", "run", "kind", "point", "y", "v"]
    r = rows[-1]
    i = int(np.argmin(np.abs(ds["Omega"].values - float(r["Omega"]))))
    assert float(r["v"]) == pts[i, int(r["run"]), int(r["point"]), 1]


def test_curve_points(capsys, tmp_path):
    f = tmp_path / "curves.csv"
    d = _run(capsys, ["curves", "--x-from", "1.0", "--x-to", "1.4", "--y-from", "0.58",
                      "--y-to", "0.62", "--kinds", "PD", "--csv", str(f)])
    rows = _rows(f)
    assert len(rows) == sum(c["points"] for c in d["curves"])
    assert {r["kind"] for r in rows} == {"PD"}
    b = [float(r["b"]) for r in rows if r["curve"] == "0"]
    assert min(b) == pytest.approx(0.58) and max(b) == pytest.approx(0.62)


@pytest.mark.parametrize("argv,needles", BAD_ARGS, ids=[" ".join(a) for a, _ in BAD_ARGS])
def test_bad_arguments(capsys, argv, needles):
    check_usage_error(capsys, argv, *needles)
