"""Every run of a diagram has a label: the generic diagram labels aperiodic runs by their motion
as the gear engine does, so events read off a sweep never start or end at an empty label (the
tiny study's Table 2 listed ``down period change  -> 1-0-0`` from an unresolved geometric run)."""

import numpy as np

import geardyn
from geardyn.diagram.events import sweep_events


def test_aperiodic_runs_are_labelled_as_by_the_gear_engine():
    """A transient too short to settle leaves runs unresolved: the generic diagram labels them
    as the gear pair's engine (the reference) does, run by run, and no label is empty."""
    model = geardyn.GearModel.seed_study()
    values = np.linspace(0.55, 0.7, 4)
    start = [model.b + 1.5, 1.0]  # away from the attractor: the first periods do not repeat
    run = {"sweep_start": start, "transient": 0, "record": 16, "max_period": 8}
    fast = geardyn.bifurcation_diagram(model, "Omega", values, ics=np.empty((0, 2)),
                                       lle_periods=16, settle_tol=0.0, progress=False, **run)
    gen = geardyn.diagram.model_diagram(model, "Omega", values, **run)
    aperiodic = gen["period"].values == 0
    assert aperiodic.any()  # the test sees aperiodic runs
    labels = gen["label"].values
    assert all(str(x) for x in labels.ravel())
    np.testing.assert_array_equal(labels[aperiodic], gen["motion"].values[aperiodic])
    for kind in ("up", "down"):
        f = fast.sel(run=fast.kind == kind)
        g = gen.sel(run=gen.kind == kind)
        np.testing.assert_array_equal(g["period"].values, f["period"].values)
        same = g["motion"].values == f["motion"].values  # exponents: sweeps of the fast engine
        np.testing.assert_array_equal(g["label"].values[same], f["label"].values[same])
    for sweep in ("up", "down"):
        ev = sweep_events(gen.assign(y2=gen["poincare"].sel(state="y2", drop=True)), sweep)
        assert all(ev["from"].astype(str).str.len() > 0)
        assert all(ev["to"].astype(str).str.len() > 0)
