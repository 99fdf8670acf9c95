"""Basin entropy, uncertainty exponent, continuation, plots and the study driver (issue 5)."""

import math
from pathlib import Path

import numpy as np
import pytest

import geardyn.basins as gb
from geardyn import GearModel
from geardyn.basins.grid import Grid
from geardyn.basins.study import check_trend, run_basin_study
from geardyn.plots.basins import evolution_figure, label_colour


def test_basin_entropy_of_known_grids():
    lab = np.zeros((10, 10), dtype=int)
    lab[5:] = 1
    assert gb.basin_entropy(lab, 5) == (0.0, 0.0)  # boundary on box edges
    sb, sbb = gb.basin_entropy(lab, 2)  # boxes 4-5 straddle: p = 1/2
    assert sbb == pytest.approx(math.log(2))
    assert sb == pytest.approx(math.log(2) / 5)
    rng = np.random.default_rng(0)
    noise = rng.integers(0, 3, (100, 100))
    sb, sbb = gb.basin_entropy(noise, 5)
    assert sbb > math.log(2) and sb == pytest.approx(sbb)
    with pytest.raises(ValueError, match="box"):
        gb.basin_entropy(lab, 0)


class _LineMapper:
    """A fake mapper with a straight boundary y1 = 0.3 (dimension 1, alpha = 1)."""

    grid = Grid.make(((-1, 1), (-1, 1)), (10, 10))

    def map_points(self, pts):
        return (np.asarray(pts)[:, 0] > 0.3).astype(int)


def test_uncertainty_exponent_of_a_smooth_boundary():
    ue = gb.uncertainty_exponent(_LineMapper(), n_samples=20000, seed=3)
    assert ue.alpha == pytest.approx(1.0, abs=max(3 * ue.alpha_se, 0.05))
    assert ue.dimension == pytest.approx(1.0, abs=max(3 * ue.alpha_se, 0.05))
    assert np.all(np.diff(ue.f) <= 0)


def test_uncertainty_exponent_of_a_fractal_boundary_is_below_one():
    m = GearModel.seed_study(b=0.6, Omega=0.61)
    reg = gb.AttractorRegistry(m)
    for g in ((0.8, 0.0), (1.0, -0.5), (0.3, -0.9)):
        reg.seed_orbit(g)
    mapper = gb.RecurrenceMapper(m, Grid.make(gb.DEFAULT_WINDOW, (50, 50)), reg)
    ue = gb.uncertainty_exponent(mapper, n_samples=400, seed=1)
    assert 0.0 < ue.alpha < 1.0 and ue.dimension > 1.0


def test_continuation_matches_attractors_across_values(tmp_path):
    m = GearModel.seed_study(b=0.6)
    cont = gb.basin_continuation(m, "Omega", [0.60, 0.61, 0.62], resolution=(50, 50))
    assert sorted(cont.names) == ["1-0-0", "1-1-0", "1-1-1"]  # 3 ids, not 9
    assert cont.fractions.shape == (3, 3)
    assert np.all(cont.fractions > 0)
    assert np.allclose(cont.fractions.sum(axis=1), 1.0, atol=0.05)
    fig, paths = evolution_figure(cont.results, tmp_path / "evo", ("png", "svg"),
                                  continuation=cont)
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)
    with pytest.raises(ValueError, match="unknown parameter"):
        gb.basin_continuation(m, "omega", [0.6])


def test_label_colours_are_fixed_and_distinct():
    labels = ["1-0-0", "1-1-0", "1-1-1", "2-1-0", "2-1-1", "2-2-0", "4-2-0", "chaos"]
    cols = [label_colour(lab) for lab in labels]
    assert len(set(cols)) == len(cols)
    assert label_colour("3-2-1") == label_colour("3-2-1")
    assert label_colour("1-1-0#2") != label_colour("1-1-0")


def test_trend_check_verdicts():
    class R:
        def __init__(self, f):
            self.attractors = [gb.Attractor(0, "1-0-0", "periodic", 1, np.zeros((1, 2)),
                                            np.zeros(2), None, -0.1, fraction=f)]
            self.grid = Grid.make(((0, 1), (0, 1)), (100, 100))

    sel = lambda lab: lab == "1-0-0"  # noqa: E731
    assert check_trend("x", [1, 2, 3], [R(0.5), R(0.4), R(0.3)], sel, -1).verdict == "agrees"
    assert check_trend("x", [1, 2], [R(0.3), R(0.5)], sel, -1).verdict == "disagrees"
    assert check_trend("x", [1, 2], [R(0.3), R(0.3005)], sel, -1).verdict == "inconclusive"


def test_study_driver_writes_census_and_figures(tmp_path):
    st = run_basin_study(omegas=(0.56, 0.61), out_dir=tmp_path, resolution=(40, 40),
                         cross_check_resolution=(30, 30), uncertainty_samples=40,
                         manifolds=False, formats=("png",))
    assert (tmp_path / "census.json").exists() and (tmp_path / "census.md").exists()
    assert {r["label"] for r in st.census[0.61]} == {"1-0-0", "1-1-0", "1-1-1"}
    claims = {t.claim: t for t in st.trends}
    assert claims["A: 1-1-0 basin expands"].fractions[0] == 0.0  # absent at 0.56
    assert all(t.verdict in ("agrees", "disagrees", "partly disagrees", "inconclusive")
               for t in st.trends)
    assert any(f.endswith(".nc") for f in st.files)
    pngs = [f for f in st.files if f.endswith(".png") and "basins_" in f]
    assert len(set(pngs)) == 2 and all(Path(f).exists() for f in pngs)
