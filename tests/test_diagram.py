"""Bifurcation diagrams: classification against shooting, hysteresis confirmed by shooting,
census, the Dataset contract, early settling, other parameters, events, planes, plots."""

import numpy as np
import pytest

import geardyn
from geardyn import GearModel
from geardyn.diagram import (
    bifurcation_diagram,
    census_table,
    coexistence_intervals,
    hysteresis_intervals,
    parameter_plane,
)
from geardyn.diagram.events import chaos_intervals, sweep_events

SMALL = {"transient": 300, "record": 64, "max_period": 16, "lle_periods": 200}

# stable orbits of periods 1, 2, 4 (b = 0.6): (Omega, n, guess, label)
ORBITS = [
    (0.61, 1, (0.8, 0.0), "1-0-0"),
    (0.61, 1, (1.0, -0.5), "1-1-0"),
    (0.61, 1, (0.3, -0.9), "1-1-1"),
    (1.15, 2, (1.3412, -0.3710), "2-1-0"),
    (1.2, 2, (0.9625, 0.1184), "2-2-0"),
    (1.27, 4, (-0.3431, 0.0809), "4-2-0"),
]


@pytest.fixture(scope="module")
def hysteresis_ds():
    m = GearModel.seed_study(b=0.6)
    return bifurcation_diagram(m, "Omega", np.round(np.arange(0.50, 0.7201, 0.01), 10),
                               grid=(3, 3), chunk=8, **SMALL)


@pytest.mark.parametrize("omega, n, guess, label", ORBITS)
def test_classification_on_shooting_orbits(omega, n, guess, label):
    m = GearModel.seed_study(b=0.6, Omega=omega)
    o = geardyn.shoot(m, guess, period=n)
    assert o.converged and o.stable and o.label == label
    pts = o.poincare_points
    ics = np.vstack([pts + 1e-7, pts - 2e-7])  # every phase of the cycle, slightly off
    ds = bifurcation_diagram(m, "Omega", [omega], ics=ics, sweeps=(), grid_lle_periods=2000,
                             **SMALL)
    assert np.all(ds["period"].values == n)
    assert np.all(ds["label"].values == label)
    assert np.all(ds["motion"].values == "periodic")
    # the recorded points are the orbit's points
    got = np.stack((ds.y1.values[0, 0, -n:], ds.y2.values[0, 0, -n:]), axis=1)
    d = np.abs(got[:, None, :] - pts[None, :, :]).max(axis=2).min(axis=1)
    assert d.max() < 1e-8
    # one attractor in the census
    tab = census_table(ds)
    assert len(tab) == 1 and tab.label[0] == label and tab.basin_fraction[0] == 1.0
    # the exponent (2000 periods, cycle shortcut after the recorded window) is the orbit's
    # Floquet exponent up to the O(1/(N T)) finite-time bias
    expected = np.log(abs(o.multipliers[0])) / (n * m.period)
    np.testing.assert_allclose(ds.lle.values[0], expected, atol=5e-4)
    if abs(o.multipliers[0].imag) < 1e-12:  # real multipliers: not the trivial trace / 2
        assert abs(expected - m.trace / 2) > 5e-3
    assert np.all(ds.lle_periods.values == 2000)


def test_chaotic_and_divergent_classification():
    m = GearModel.seed_study(b=0.6, Omega=1.5)
    ds = bifurcation_diagram(m, "Omega", [1.5], ics=[(0.8, 0.0), (50.0, 0.0)], sweeps=(),
                             bound=20.0, **SMALL)
    assert ds.motion.values[0].tolist() == ["chaotic", "divergent"]
    assert ds.period.values[0].tolist() == [0, 0]
    assert ds.lle.values[0, 0] > 0.03
    assert ds.attractor.values[0].tolist() == [0, -1]
    assert np.all(np.isnan(ds.y1.values[0, 1]))


def test_hysteresis_loop_confirmed_by_shooting(hysteresis_ds):
    ds = hysteresis_ds
    hy = hysteresis_intervals(ds)
    assert len(hy) >= 1
    iv = hy.iloc[int(np.argmax(hy.n_values.values))]
    assert iv.lo < 0.6 < iv.hi
    up = int(np.flatnonzero(ds.kind.values == "up")[0])
    dn = int(np.flatnonzero(ds.kind.values == "down")[0])
    i = int(np.argmin(np.abs(ds.Omega.values - 0.6)))
    m = GearModel.seed_study(b=0.6, Omega=float(ds.Omega.values[i]))
    orbits = []
    for r in (up, dn):
        n = int(ds.period.values[i, r])
        assert n >= 1
        o = geardyn.shoot(m, [ds.y1.values[i, r, -1], ds.y2.values[i, r, -1]], period=n)
        assert o.converged and o.stable
        assert o.label == ds.label.values[i, r]
        orbits.append(o)
    # two distinct stable orbits at one Omega
    assert orbits[0].label != orbits[1].label
    assert np.abs(orbits[0].y0 - orbits[1].y0).max() > 0.1
    # outside the loop the sweeps agree
    j = int(np.argmin(np.abs(ds.Omega.values - 0.5)))
    assert ds.attractor.values[j, up] == ds.attractor.values[j, dn]


def test_census_interval_a(hysteresis_ds):
    """Interval A of the seed: the three P-1 attractors coexist at Omega = 0.61."""
    tab = census_table(hysteresis_ds)
    at = tab[np.isclose(tab.Omega, 0.61)]
    assert set(at.label) >= {"1-0-0", "1-1-0", "1-1-1"}
    assert at.n_grid.sum() == 9  # every grid IC reaches one of them
    co = coexistence_intervals(hysteresis_ds, min_attractors=3)
    assert any(r.lo <= 0.61 <= r.hi for r in co.itertuples())


def test_dataset_contract(hysteresis_ds):
    ds = hysteresis_ds
    assert tuple(ds.y1.dims) == ("Omega", "run", "point")
    for v in ("y1", "y2", "period", "label", "lle", "p", "q", "motion", "attractor"):
        assert v in ds
    assert ds.kind.values.tolist() == ["grid"] * 9 + ["up", "down"]
    assert ds.sizes["point"] == 64
    for k in ("param", "transient", "record", "lle_periods", "grid_lle_periods", "max_period",
              "period_tol", "settle_tol", "chaos_margin", "model_b", "model_phi",
              "settings_json"):
        assert k in ds.attrs
    assert ds.attrs["model_phi"] == pytest.approx(np.pi)
    # sweeps average the exponent over lle_periods, grid runs over the recorded window
    assert np.all(ds.lle_periods.values[:, -2:] == 200)
    assert np.all(ds.lle_periods.values[:, :9] == 64)
    # the sum rule holds for every run
    np.testing.assert_allclose(ds.lle + ds.le2, GearModel.seed_study().trace, atol=1e-6)
    # labels are consistent with period, p, q
    i, r = 5, 10
    assert ds.label.values[i, r] == f"{ds.period.values[i, r]}-{ds.p.values[i, r]}-" \
                                   f"{ds.q.values[i, r]}"


def test_sweeps_continue_from_previous_value():
    m = GearModel.seed_study(b=0.6)
    vals = [0.60, 0.605, 0.61]
    ds = bifurcation_diagram(m, "Omega", vals, grid=(1, 1), chunk=2, **SMALL)
    up = int(np.flatnonzero(ds.kind.values == "up")[0])
    dn = up + 1
    # the up sweep at value i+1 starts from the final state at value i: redo it by hand
    start = (ds.y1_end.values[0, up], ds.y2_end.values[0, up])
    one = bifurcation_diagram(m, "Omega", [0.605], ics=[start], sweeps=(), **SMALL)
    assert ds.label.values[1, up] == one.label.values[0, 0]
    np.testing.assert_allclose(ds.y1.values[1, up], one.y1.values[0, 0], atol=1e-8)
    start = (ds.y1_end.values[2, dn], ds.y2_end.values[2, dn])
    one = bifurcation_diagram(m, "Omega", [0.605], ics=[start], sweeps=(), **SMALL)
    np.testing.assert_allclose(ds.y1.values[1, dn], one.y1.values[0, 0], atol=1e-8)


def test_early_settling_matches_brute_force():
    m = GearModel.seed_study(b=0.6)
    vals = [0.61, 1.2, 1.5]
    kw = dict(grid=(2, 2), chunk=2, **SMALL)
    fast = bifurcation_diagram(m, "Omega", vals, **kw)
    slow = bifurcation_diagram(m, "Omega", vals, settle_tol=0.0, **kw)
    assert fast.attrs["periods_integrated"] < 0.8 * slow.attrs["periods_integrated"]
    assert slow.attrs["periods_integrated"] == slow.attrs["periods_nominal"]
    np.testing.assert_array_equal(fast.label.values, slow.label.values)
    per = fast.period.values > 0
    # periodic runs: the same points (phase-aligned) and the same exponents
    np.testing.assert_allclose(fast.y1.values[per], slow.y1.values[per], atol=1e-7)
    np.testing.assert_allclose(fast.lle.values[per], slow.lle.values[per], atol=1e-6)
    # chaotic grid runs are integrated in full either way (sweeps into chaos start from states
    # that agree only to settle_tol, and chaos amplifies the difference)
    ch = (fast.motion.values == "chaotic") & (fast.kind.values == "grid")[None, :]
    assert ch.any()
    np.testing.assert_array_equal(fast.y1.values[ch], slow.y1.values[ch])


def test_other_parameter_shift_invariance():
    """An orbit that never reaches y1 < -b only shifts with b (x = y1 - b)."""
    m = GearModel.seed_study(Omega=0.4)
    vals = [0.2, 0.4, 0.6]
    ds = bifurcation_diagram(m, "b", vals, ics=[(0.6, 0.0)], sweeps=("up",), **SMALL)
    assert tuple(ds.y1.dims) == ("b", "run", "point")
    assert np.all(ds.label.values == "1-0-0")
    shifted = ds.y1.values[:, 0, -1] - np.array(vals)
    np.testing.assert_allclose(shifted, shifted[0], atol=1e-9)
    np.testing.assert_allclose(ds.y2.values[:, 0, -1], ds.y2.values[0, 0, -1], atol=1e-9)
    for p in ("Wm", "zeta", "chi", "We"):
        base = getattr(m, p)
        d = bifurcation_diagram(m, p, [0.9 * base, base], ics=[(0.6, 0.0)], sweeps=(),
                                transient=100, record=16, max_period=4, lle_periods=16)
        assert d[p].values.tolist() == [0.9 * base, base]
        assert not np.allclose(d.y1.values[0, 0, -1], d.y1.values[1, 0, -1])


def test_events_period_doubling_located_by_shooting():
    m = GearModel.seed_study(b=0.6)
    vals = np.round(np.arange(1.08, 1.1801, 0.01), 10)
    ds = bifurcation_diagram(m, "Omega", vals, grid=(1, 1), sweeps=("up",), **SMALL)
    ev = sweep_events(ds, "up")
    pd_ = ev[ev.kind == "PD"]
    assert len(pd_) >= 1
    a, b = float(pd_["at"].iloc[0]), float(pd_["next"].iloc[0])
    assert pd_["from"].iloc[0] == "1-1-0"
    # shooting: the 1-1-0 orbit's flip test changes sign inside [a, b]
    guess = (1.0249, -0.0596)
    oa = geardyn.shoot(m.replace(Omega=a - 0.005), guess)
    ob = geardyn.shoot(m.replace(Omega=b), oa.y0)
    assert geardyn.floquet.flip_test(oa.monodromy) * geardyn.floquet.flip_test(ob.monodromy) < 0


def test_events_jumps_and_chaos(hysteresis_ds):
    ev = sweep_events(hysteresis_ds, "up")
    jumps = ev[ev.kind == "jump"]
    # the up sweep leaves the 1-1-0 branch it reached at grazing (seed: SN near 0.69)
    assert len(jumps) >= 1 and np.any((jumps["at"] > 0.6) & (jumps["at"] < 0.72))
    m = GearModel.seed_study(b=0.6)
    ds = bifurcation_diagram(m, "Omega", [1.2, 1.5, 1.6], grid=(1, 1), **SMALL)
    ch = chaos_intervals(ds, "any")
    assert len(ch) == 1 and ch.lo[0] == 1.5 and ch.hi[0] == 1.6 and ch.max_lle[0] > 0.03


def test_parameter_plane_consistent_with_diagram():
    m = GearModel.seed_study()
    xs = [0.61, 1.2, 1.5]
    pl = parameter_plane(m, "Omega", xs, "b", [0.4, 0.6], grid=(2, 2), transient=200,
                         record=32, max_period=8, lle_periods=100)
    assert tuple(pl.max_lle.dims) == ("b", "Omega")
    for v in ("n_attractors", "dominant_label", "dominant_motion", "max_lle", "hysteresis",
              "chaotic_fraction", "lle_up", "lle_down"):
        assert v in pl
    row = bifurcation_diagram(m.replace(b=0.6), "Omega", xs, grid=(2, 2), transient=200,
                              record=32, max_period=8, lle_periods=100)
    up = int(np.flatnonzero(row.kind.values == "up")[0])
    np.testing.assert_array_equal(pl.lle_up.sel(b=0.6).values, row.lle.values[:, up])
    assert pl.dominant_motion.sel(b=0.6, Omega=1.5).item() == "chaotic"
    assert pl.max_lle.sel(b=0.6, Omega=1.5).item() > 0.03
    assert pl.n_attractors.sel(b=0.6, Omega=0.61).item() >= 2


def test_figure_files(tmp_path, hysteresis_ds):
    from geardyn.plots.diagram import plot_diagram, save_figure

    for raster in (False, True):
        fig = plot_diagram(hysteresis_ds, raster=raster)
        paths = save_figure(fig, tmp_path / f"fig_b0.6_{raster}", formats=("png", "svg", "pdf"))
        assert [p.suffix for p in paths] == [".png", ".svg", ".pdf"]
        for p in paths:
            assert p.stat().st_size > 5000
        assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert b"<svg" in paths[1].read_bytes()[:2000]
    assert not list(tmp_path.glob(".*tmp*"))  # no temporary files left behind


def test_run_figure1_small(tmp_path):
    from geardyn.diagram.study import run_figure1

    res = run_figure1((0.2, 0.6), tmp_path, resolution=7, omega_range=(0.55, 0.7),
                      formats=("png",), progress=False, grid=(2, 2), transient=150,
                      record=32, max_period=8, lle_periods=60, chunk=4)
    assert set(res["datasets"]) == {0.2, 0.6}
    cl = res["claims"]
    assert set(cl.b) == {0.2, 0.6} and {"seed", "measured", "delta", "how"} <= set(cl.columns)
    for f in ("claims.md", "claims.csv", "events.csv", "figure1_b0.2.png", "census_b0.6.csv",
              "diagram_b0.6.zarr"):
        assert (tmp_path / f).exists()
    import xarray as xr

    back = xr.open_zarr(tmp_path / "diagram_b0.6.zarr", consolidated=False).load()
    np.testing.assert_array_equal(back.label.values, res["datasets"][0.6].label.values)
    # resumed: the second call finds every piece in the stores
    seen = []
    res2 = run_figure1((0.6,), tmp_path, resolution=7, omega_range=(0.55, 0.7),
                       formats=("png",), progress=seen.append, grid=(2, 2), transient=150,
                       record=32, max_period=8, lle_periods=60, chunk=4)
    assert seen and all(not ev.computed for ev in seen)
    np.testing.assert_array_equal(res2["datasets"][0.6].y1.values,
                                  res["datasets"][0.6].y1.values)


def test_divergent_sweep_restarts_from_sweep_start_whatever_the_chunking():
    m = GearModel.seed_study(b=0.6, Omega=1.2)
    kw = dict(grid=(1, 1), transient=50, record=16, max_period=4, lle_periods=20, bound=5.0)
    vals = [0.05, 0.1, 2.0, 3.0]
    a = bifurcation_diagram(m, "We", vals, chunk=1, **kw)
    b = bifurcation_diagram(m, "We", vals, chunk=4, **kw)
    assert np.all(a.motion.values[2:] == "divergent")
    assert np.all(a.motion.values[:2] != "divergent")  # the down sweep recovered
    for v in ("y1", "lle", "status", "y1_end", "label"):
        np.testing.assert_array_equal(a[v].values, b[v].values)
    # after the divergent values the down sweep restarted from its start state (the static
    # equilibrium, independent of We): the same as a fresh sweep over the remaining values
    dn = int(np.flatnonzero(a.kind.values == "down")[0])
    fresh = bifurcation_diagram(m, "We", vals[:2], ics=np.empty((0, 2)), sweeps=("down",),
                                **kw)
    np.testing.assert_array_equal(fresh.y1.values[:, 0], a.y1.values[:2, dn])


def test_points_bit_identical_to_the_foundation_map():
    """With settle_tol = 0 every run is the plain stroboscopic map: the recorded points equal
    ``geardyn.strobe`` bit for bit, although the values of one chunk share concatenated (and,
    where the Taylor degree differs, zero-padded) tables."""
    from geardyn.stroboscopic import propagators

    m = GearModel.seed_study(b=0.6)
    vals = [0.3, 0.61, 1.2, 1.5, 1.95]
    shapes = {propagators(m.replace(Omega=v)).coef.shape[:3:2] for v in vals}
    assert len(shapes) > 1  # different grids (and possibly degrees) in one chunk
    ics = np.array([[0.8, 0.0], [0.3, -0.9]])
    ds = bifurcation_diagram(m, "Omega", vals, ics=ics, settle_tol=0.0, chunk=8, **SMALL)
    for i, v in enumerate(vals):
        ref = geardyn.strobe(m.replace(Omega=v), ics, periods=SMALL["transient"] + 64,
                             record=64)
        np.testing.assert_array_equal(ds.y1.values[i, :2], ref.poincare[:, :, 0])
        np.testing.assert_array_equal(ds.y2.values[i, :2], ref.poincare[:, :, 1])


def test_plane_plot(tmp_path):
    from geardyn.plots.diagram import plot_plane, save_figure

    m = GearModel.seed_study()
    pl = parameter_plane(m, "Omega", [0.61, 1.2, 1.5], "b", [0.4, 0.6], grid=(1, 2),
                         transient=100, record=16, max_period=8, lle_periods=30)
    paths = save_figure(plot_plane(pl), tmp_path / "plane", formats=("png", "pdf"))
    assert all(p.stat().st_size > 5000 for p in paths)
