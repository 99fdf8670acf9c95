"""Continuation of any model through the model interface (``ModelProblem``): the seed gear pair
reproduces the fast ``GearProblem`` branch event by event, and other models give folds with the
multipliers Floquet theory requires, grazings per surface, and branches that save and restart."""

import math

import numpy as np
import pytest

import geardyn
from geardyn.continuation import GearProblem, ModelProblem, problem_for
from geardyn.models import ImpactPair, OneSidedStop, TwoClearance


def test_seed_branch_through_the_interface_equals_the_fast_path():
    model = geardyn.GearModel.seed_study(Omega=0.2)
    start = [model.b + model.Wm / model.cos_beta, 0.0]
    fast = geardyn.continuation(GearProblem(model, "Omega"), None, start, 0.75)
    gen = geardyn.continuation(ModelProblem(model, "Omega"), None, start, 0.75)
    assert [s.name for s in gen.special_points] == [s.name for s in fast.special_points] == \
        ["GR1", "SN1", "GR2-SN2", "SN3", "SN4", "GR3"]
    for a, b in zip(fast.special_points, gen.special_points, strict=True):
        assert abs(a.value - b.value) <= 1e-10
        assert (a.label_before, a.label_after) == (b.label_before, b.label_after)


@pytest.fixture(scope="module")
def soft_stop_branch():
    model = OneSidedStop(Omega=0.6)
    orbit = geardyn.shoot(model, [0.2, 0.5])
    assert orbit.converged
    return model, geardyn.continuation(model, "Omega", orbit, 1.6)


def test_soft_stop_folds_and_grazing(soft_stop_branch):
    model, br = soft_stop_branch
    kinds = [s.kind for s in br.special_points]
    assert "SN" in kinds and any(k in ("GR", "GR-SN") for k in kinds)
    for sp in br.special_points:
        if sp.kind == "SN":
            mults = sorted(sp.multipliers, key=lambda z: -abs(z - 1))
            assert abs(mults[-1] - 1.0) <= 1e-8
            # the other multiplier is det M = exp(-c T) (Liouville)
            T = 2 * math.pi / sp.value
            assert abs(mults[0] - math.exp(-model.damping * T)) <= 1e-8
        if sp.kind == "GR":
            assert abs(sp.grazing) <= 1e-9


def test_model_branch_saves_loads_and_restarts(soft_stop_branch, tmp_path):
    model, br = soft_stop_branch
    path = br.save(tmp_path / "soft.zarr")
    again = geardyn.continuation.load_branch(path)
    assert isinstance(again.problem, ModelProblem) and again.problem.model == model
    np.testing.assert_array_equal(again.param, br.param)
    part = geardyn.continuation.restart(again, 10, float(br.param[10]) + 0.05)
    assert abs(part.param[0] - br.param[10]) <= 1e-12 and len(part.param) > 2


def test_four_state_branch_labels_every_surface():
    model = TwoClearance(Omega=1.0)
    orbit = geardyn.shoot(model, [0.5, 0.0, 0.0, 0.0])
    assert orbit.converged
    br = geardyn.continuation(model, "Omega", orbit, 1.05, step=0.005)
    assert br.end_reason.startswith("reached stop")
    assert all(len(lab.lstrip("U").split("-")) == 5 for lab in br.label)


def test_problem_for_and_bad_parameters():
    assert isinstance(problem_for(geardyn.GearModel(), "Omega"), GearProblem)
    assert isinstance(problem_for(ImpactPair(), "Omega"), ModelProblem)
    with pytest.raises(ValueError, match="unknown parameter name 'b'"):
        geardyn.continuation(ImpactPair(), "b", [0.0, 0.1], 2.0)


def test_model_branch_figure_marks_special_points_on_the_branch(soft_stop_branch):
    """The markers of a model's special points lie on its drawn curve (they fell back to the
    section state, off the branch), and the axis names the model's coordinate, not y1."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from geardyn.plots.branch import plot_branch

    model, br = soft_stop_branch
    ax = plot_branch(br)
    assert ax.get_ylabel() == "max $y$"
    y = br.amplitude("y1_max")
    markers = [ln for ln in ax.lines if len(ln.get_xdata()) == 1]
    assert len(markers) == len(br.special_points) > 0
    for sp, ln in zip(br.special_points, markers, strict=True):
        # between the branch's measure at the points around the special point
        i = int(np.argmin(np.abs(br.param - sp.value) + np.abs(y - ln.get_ydata()[0])))
        near = y[max(i - 2, 0): i + 3]
        assert near.min() - 1e-6 <= ln.get_ydata()[0] <= near.max() + 1e-6, (sp.name, near)
        assert abs(ln.get_ydata()[0] - sp.y0[0]) > 1e-3 or sp.kind == "GR"
    plt.close(ax.figure)
