"""Bifurcation diagrams of any model (``geardyn.bifurcation_diagram`` on the generic flow)."""

import numpy as np
import pytest

import geardyn
from geardyn.diagram import run_record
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


# -- parameter planes of any model (issue 10) ------------------------------------------------------
PLANE_KW = {"ics": [[0.2, 0.5], [1.0, 0.0]], "transient": 100, "record": 16, "lle_periods": 50,
            "max_period": 8}
OMEGAS = [0.6, 0.8, 1.0]
GAPS = [0.5, 0.63]


@pytest.fixture(scope="module")
def soft_plane():
    return geardyn.parameter_plane(OneSidedStop(), "Omega", OMEGAS, "gap", GAPS,
                                   observable="v", **PLANE_KW)


def test_plane_of_any_model_summarises_its_diagrams(soft_plane):
    """Every row of the plane of a model other than the gear pair is the per-point summary of
    that model's diagram at the row's value (attractors over the full state, the model's
    labels, the observable chosen by name)."""
    from geardyn.diagram.plane import dominant_runs, summarize_row

    pl = soft_plane
    assert pl.sizes == {"gap": 2, "Omega": 3} and pl.attrs["observable"] == "v"
    assert pl.attrs["model"] == "OneSidedStop" and run_record(pl)["pieces_computed"] == 2
    for j, g in enumerate(GAPS):
        ds = geardyn.bifurcation_diagram(OneSidedStop(gap=g), "Omega", OMEGAS,
                                         observable="v", **PLANE_KW)
        sm = summarize_row(ds)
        for k in ("n_attractors", "dominant_label", "dominant_period", "label_up",
                  "label_down", "hysteresis", "max_period"):
            np.testing.assert_array_equal(pl[k].values[j], sm[k].astype(pl[k].dtype), err_msg=k)
        for k in ("max_lle", "lle_up", "lle_down", "dominant_fraction"):
            np.testing.assert_array_equal(pl[k].values[j], sm[k], err_msg=k)
        dom, _ = dominant_runs(ds["attractor"].values, ds["kind"].values)
        for i, r in enumerate(dom):
            assert pl["v_min"].values[j, i] == ds["v"].values[i, r].min()
            assert pl["v_max"].values[j, i] == ds["v"].values[i, r].max()
    periodic = pl["dominant_period"].values > 0
    assert periodic.any()
    for lab in pl["dominant_label"].values[periodic]:
        assert len(lab.lstrip("U").split("-")) == 2  # n-c: one label event of the soft stop
    assert np.all(np.isfinite(pl["lle_up"].values))


def test_model_diagram_attractors():
    ds = geardyn.bifurcation_diagram(OneSidedStop(), "Omega", [0.6], ics=[[0.2, 0.5]] * 2,
                                     transient=100, record=16, lle_periods=0, max_period=8)
    att = ds["attractor"].values[0]
    assert att[0] == att[1] == 0  # identical runs share their attractor
    assert set(att) <= {0, 1, 2, 3}


def test_plane_of_any_model_resumes_from_its_store(soft_plane, tmp_path):
    store = tmp_path / "soft.zarr"

    class Stop(Exception):
        pass

    def stop(row, n_rows, _):
        raise Stop

    with pytest.raises(Stop):
        geardyn.parameter_plane(OneSidedStop(), "Omega", OMEGAS, "gap", GAPS, observable="v",
                                store=store, progress=stop, **PLANE_KW)
    again = geardyn.parameter_plane(OneSidedStop(), "Omega", OMEGAS, "gap", GAPS,
                                    observable="v", store=store, scheduler="serial",
                                    **PLANE_KW)
    assert run_record(again)["pieces_skipped"] == 1 and run_record(again)["pieces_computed"] == 1
    for k in soft_plane.data_vars:
        np.testing.assert_array_equal(again[k].values, soft_plane[k].values, err_msg=k)


def test_four_state_plane_by_observable_name():
    pl = geardyn.parameter_plane(TwoClearance(), "Omega", [0.9, 1.1], "b2", [0.3, 0.5],
                                 ics=[[0.5, 0, 0, 0]], transient=100, record=16,
                                 lle_periods=30, max_period=8, observable="y2")
    assert {"y2_min", "y2_max", "dominant_label"} <= set(pl.data_vars)
    assert pl.sizes == {"b2": 2, "Omega": 2}


def test_plane_of_any_model_bad_input():
    m = OneSidedStop()
    with pytest.raises(ValueError, match="unknown observable 'x'"):
        geardyn.parameter_plane(m, "Omega", OMEGAS, "gap", GAPS, observable="x")
    with pytest.raises(ValueError, match="unknown parameter name 'b'"):
        geardyn.parameter_plane(m, "Omega", OMEGAS, "b", GAPS)
    with pytest.raises(ValueError, match="must differ"):
        geardyn.parameter_plane(m, "gap", OMEGAS, "gap", GAPS)
    with pytest.raises(ValueError, match="y_values: .*damping >= 0"):
        geardyn.parameter_plane(m, "Omega", OMEGAS, "damping", [-1.0, 0.5])
    with pytest.raises(ValueError, match="neither 'local', 'serial'"):
        geardyn.parameter_plane(m, "Omega", OMEGAS, "gap", GAPS, scheduler="bogus")
    with pytest.raises(TypeError, match="PiecewiseLinearModel"):
        geardyn.parameter_plane(object(), "Omega", OMEGAS, "gap", GAPS)


def test_sweeps_start_from_the_static_equilibrium_at_their_first_value():
    """Without ``sweep_start`` each sweep starts, as the gear pair's do, from the static
    equilibrium of the model at its first parameter value (the origin where there is none):
    over the impact pair's mean force the up sweep starts on the lower stop, the down sweep
    on the upper one."""
    from geardyn.models import ImpactPair

    m = ImpactPair(force=-1.5, harmonics=((1, 0.1, 0.0),))
    ds = geardyn.diagram.model_diagram(m, "force", [-1.5, 1.5], transient=0, record=1)
    up = ds.sel(run=ds.kind == "up")["poincare"].values[:, 0, 0]
    down = ds.sel(run=ds.kind == "down")["poincare"].values[:, 0, 0]
    # the mass rests on the pressed stop: one period maps the rest state onto itself
    assert up[0].tolist() == [m.lower, 0.0] and down[1].tolist() == [m.upper, 0.0]
    explicit = [geardyn.diagram.model_diagram(m, "force", [-1.5, 1.5], sweeps=(s,),
                                              sweep_start=start, transient=0, record=1)
                for s, start in (("up", (m.lower, 0.0)), ("down", (m.upper, 0.0)))]
    np.testing.assert_array_equal(up, explicit[0]["poincare"].values[:, 0, 0])
    np.testing.assert_array_equal(down, explicit[1]["poincare"].values[:, 0, 0])
    # no static equilibrium (a free flight without force): the origin, as before
    free = ImpactPair(force=0.0)
    ds0 = geardyn.diagram.model_diagram(free, "Omega", [1.0], sweeps=("up",), transient=0,
                                        record=1)
    ref = geardyn.diagram.model_diagram(free, "Omega", [1.0], sweeps=("up",),
                                        sweep_start=(0.0, 0.0), transient=0, record=1)
    np.testing.assert_array_equal(ds0["poincare"].values, ref["poincare"].values)
