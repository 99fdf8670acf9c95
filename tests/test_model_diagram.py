"""Bifurcation diagrams of any model (``geardyn.bifurcation_diagram`` on the generic flow)."""

import numpy as np
import pytest

import geardyn
from geardyn.diagram.model_diagram import run_period
from geardyn.models import OneSidedStop, TwoClearance


def test_seed_sweeps_through_the_interface_equal_the_fast_engine():
    """With early settling off, the gear pair's engine and the generic diagram map the same
    sweeps: the same Poincaré points, periods and labels."""
    model = geardyn.GearModel.seed_study()
    values = np.linspace(0.55, 0.7, 4)
    start = list(model.static_equilibrium)
    fast = geardyn.bifurcation_diagram(model, "Omega", values, ics=np.empty((0, 2)),
                                       sweep_start=start, transient=100, record=16,
                                       lle_periods=16, max_period=8, settle_tol=0.0,
                                       progress=False)
    gen = geardyn.diagram.model_diagram(model, "Omega", values, sweep_start=start,
                                        transient=100, record=16, max_period=8)
    for kind in ("up", "down"):
        f = fast.sel(run=fast.kind == kind)
        g = gen.sel(run=gen.kind == kind)
        np.testing.assert_allclose(g["y1"].values, f["y1"].values, atol=1e-10)
        np.testing.assert_array_equal(g["period"].values, f["period"].values)
        np.testing.assert_array_equal(g["label"].values, f["label"].values)


def test_four_state_diagram_by_name():
    model = TwoClearance()
    ds = geardyn.bifurcation_diagram(model, "Omega", [0.9, 1.0, 1.1],
                                     ics=[[0.5, 0, 0, 0], [-0.5, 0, 0.2, 0]], transient=200,
                                     record=16, lle_periods=50, observable="y2")
    assert ds["y2"].shape == (3, 4, 16) and list(ds.kind.values) == ["grid", "grid", "up",
                                                                       "down"]
    np.testing.assert_array_equal(ds["y2"].values, ds["poincare"].values[..., 2])
    periodic = ds["period"].values > 0
    assert periodic.any()
    for lab in ds["label"].values[periodic]:
        assert len(lab.lstrip("U").split("-")) == 5
    sweeps = ds.kind.values != "grid"
    assert np.all(np.isfinite(ds["lle"].values[:, sweeps]))


def test_soft_stop_period_and_lle_of_a_stable_orbit():
    model = OneSidedStop(Omega=0.6)
    orbit = geardyn.shoot(model, [0.2, 0.5])
    ds = geardyn.bifurcation_diagram(model, "Omega", [0.6], sweeps=("up",),
                                     sweep_start=orbit.y0, transient=50, record=16,
                                     lle_periods=2000)
    assert int(ds["period"][0, 0]) == 1 and str(ds["label"].values[0, 0]) == orbit.label
    # stable periodic orbit: lle = ln|mu_max| / T
    expected = np.log(np.max(np.abs(orbit.multipliers))) / model.period
    assert abs(float(ds["lle"][0, 0]) - expected) <= 1e-5


def test_run_period_and_bad_input():
    pts = np.tile(np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 3.0, 4.0]]), (8, 1))
    assert run_period(pts, 32, 1e-9) == 2
    with pytest.raises(ValueError, match="unknown observable 'z'"):
        geardyn.bifurcation_diagram(TwoClearance(), "Omega", [1.0], observable="z")
    with pytest.raises(ValueError, match="unknown parameter name 'b'"):
        geardyn.bifurcation_diagram(TwoClearance(), "b", [1.0])
