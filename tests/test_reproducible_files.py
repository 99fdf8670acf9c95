"""Identical results give byte-identical files: figures in every format (no creation date in
SVG / PDF, SVG ids from a fixed salt) and the datasets geardyn writes (netCDF, zarr), so that
checksums of two identical runs agree (issue 23 item 10)."""

from __future__ import annotations

import hashlib
import time

import matplotlib
import numpy as np
import xarray as xr

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from geardyn.plots import save_figure  # noqa: E402
from geardyn.plots.branch import plot_branches  # noqa: E402
from geardyn.storage import write_netcdf, write_zarr  # noqa: E402


def _digest(path) -> str:
    if path.is_dir():
        h = hashlib.sha256()
        for f in sorted(p for p in path.rglob("*") if p.is_file()):
            h.update(f.relative_to(path).as_posix().encode())
            h.update(f.read_bytes())
        return h.hexdigest()
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _figure():
    fig, ax = plt.subplots()
    ax.plot(np.linspace(0, 1, 50), np.sin(np.linspace(0, 6, 50)), label="a")
    ax.set_title("one figure")
    ax.legend()
    return fig


def test_figures_are_byte_identical_in_every_format(tmp_path):
    for k in range(2):
        fig = _figure()
        save_figure(fig, tmp_path / f"fig{k}", formats=("png", "svg", "pdf"))
        plt.close(fig)
        time.sleep(1.1)  # a creation date would now differ
    for fmt in ("png", "svg", "pdf"):
        assert _digest(tmp_path / f"fig0.{fmt}") == _digest(tmp_path / f"fig1.{fmt}"), fmt


def test_datasets_are_byte_identical(tmp_path):
    ds = xr.Dataset({"y1": (("Omega", "run"), np.arange(12.0).reshape(4, 3)),
                     "label": (("Omega",), np.array(["1-0-0", "1-1-0", "U2-1-0", "x"]))},
                    coords={"Omega": np.linspace(0.5, 1.0, 4)}, attrs={"param": "Omega"})
    for k in range(2):
        write_netcdf(ds, tmp_path / f"d{k}.nc")
        write_zarr(ds, tmp_path / f"d{k}.zarr")
        time.sleep(1.1)
    assert _digest(tmp_path / "d0.nc") == _digest(tmp_path / "d1.nc")
    assert _digest(tmp_path / "d0.zarr") == _digest(tmp_path / "d1.zarr")


def test_branch_figure_goes_through_the_reproducible_writer(tmp_path, monkeypatch):
    """plot_branches(path=...) writes through save_figure (it had its own savefig)."""
    import geardyn.plots as P

    seen = []
    real = P.save_figure
    monkeypatch.setattr(P, "save_figure", lambda *a, **k: seen.append(a) or real(*a, **k))

    class _Problem:
        period = 1

    class _Branch:
        param_name, n, special_points, problem = "Omega", 1, [], _Problem()
        param = np.linspace(0.5, 1.0, 5)
        stable = np.ones(5, dtype=bool)

        def amplitude(self, measure):
            return np.linspace(1.0, 2.0, 5)

        def segments(self):
            return [(0, 4, "1-0-0")]

    plot_branches([_Branch()], tmp_path / "b.svg")
    assert (tmp_path / "b.svg").exists() and len(seen) == 1


def test_report_names_no_machine_paths(tmp_path):
    """The report says the run folder's and study file's names, not absolute paths."""
    from geardyn.cli.main import run
    from support.studies import EMPTY, write

    (tmp_path / "deep").mkdir()
    study = write(tmp_path / "deep" / "empty.toml", EMPTY)
    out = tmp_path / "somewhere" / "run"
    assert run(["study", str(study), "--out", str(out), "--progress", "quiet"]) == 0
    for name in ("report.md", "report.html"):
        text = (out / name).read_text()
        assert str(tmp_path) not in text, name
    md = (out / "report.md").read_text()
    assert "run directory: run (the folder of this report)" in md
    assert "study file: empty.toml" in md


def test_stored_datasets_open_without_warnings(tmp_path):
    """``xarray.open_zarr`` of a store geardyn wrote (a branch.zarr, a diagram) gives no
    'unconsolidated metadata' warning (issue 23 item 11)."""
    import warnings

    ds = xr.Dataset({"y1": (("x",), np.arange(4.0))})
    write_zarr(ds, tmp_path / "d.zarr")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        back = xr.open_zarr(tmp_path / "d.zarr")
    np.testing.assert_array_equal(back["y1"].values, ds["y1"].values)
