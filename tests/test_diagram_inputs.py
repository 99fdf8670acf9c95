"""Bad input to the diagram front ends: clear errors naming the value and the rule."""

import numpy as np
import pytest

from geardyn import GearModel
from geardyn.diagram import bifurcation_diagram, initial_conditions, parameter_plane

M = GearModel.seed_study(b=0.6)
OK = {"grid": (1, 1), "transient": 10, "record": 8, "max_period": 4, "lle_periods": 8}


@pytest.mark.parametrize("kw, exc, match", [
    ({"values": []}, ValueError, "values must not be empty"),
    ({"values": [1.0, np.nan]}, ValueError, "values must be finite, got nan at index 1"),
    ({"values": [1.0, np.inf]}, ValueError, "must be finite"),
    ({"values": [[1.0, 1.1]]}, ValueError, "one-dimensional"),
    ({"values": ["a"]}, TypeError, "values must be a 1-D sequence"),
    ({"values": [1.2, 1.1]}, ValueError, "strictly increasing"),
    ({"values": None}, ValueError, "values must be given"),
    ({"values": [-0.5, 1.0]}, ValueError, "Omega > 0"),
    ({"param": "omega"}, ValueError, "unknown parameter 'omega'"),
    ({"param": 3}, TypeError, "param must be a GearModel field"),
    ({"record": 0}, ValueError, "record must be >= 1"),
    ({"transient": -1}, ValueError, "transient must be >= 0"),
    ({"transient": 200_000}, ValueError, "max_transient = 100000"),
    ({"lle_periods": 0}, ValueError, "lle_periods must be >= 1"),
    ({"grid_lle_periods": -2}, ValueError, "grid_lle_periods must be >= 1"),
    ({"grid": (-1, 3)}, ValueError, r"grid\[0\] must be >= 1"),
    ({"grid": 5}, TypeError, "grid must be a pair"),
    ({"max_period": 5}, ValueError, "record >= 2 \\* max_period"),
    ({"period_tol": 0.0}, ValueError, "period_tol must be finite and > 0"),
    ({"settle_tol": -1e-9}, ValueError, "settle_tol must be >= 0"),
    ({"settle_tol": 1e-3}, ValueError, "smaller than period_tol"),
    ({"chunk": 0}, ValueError, "chunk must be >= 1"),
    ({"sweeps": ("up", "sideways")}, ValueError, "sweeps must be a subset"),
    ({"ics": [[0.1, np.nan]]}, ValueError, "ics must be finite"),
    ({"ics": [[0.1, 0.2, 0.3]]}, ValueError, "ics must have shape"),
    ({"sweep_start": [[0.1, 0.2]] * 3}, ValueError, "sweep_start must be one state"),
    ({"box": ((1.0, 0.0), (0.0, 1.0))}, ValueError, "lo < hi"),
    ({"bound": -1.0}, ValueError, "bound must be finite and > 0"),
    ({"chaos_margin": float("nan")}, ValueError, "chaos_margin must be finite"),
])
def test_bad_diagram_input(kw, exc, match):
    args = {"param": "Omega", "values": [1.0, 1.1], **OK}
    args.update(kw)
    with pytest.raises(exc, match=match):
        bifurcation_diagram(M, **args)


def test_limits_can_be_lifted_and_edge_cases_work():
    ds = bifurcation_diagram(M, "Omega", [1.0], transient=12, max_transient=12,
                             **{k: v for k, v in OK.items() if k != "transient"})
    assert ds.attrs["transient"] == 12
    # zero transient, a single value, no grid: fine
    ds = bifurcation_diagram(M, "Omega", [1.0], ics=np.empty((0, 2)), transient=0,
                             record=8, max_period=4, lle_periods=8)
    assert ds.kind.values.tolist() == ["up", "down"]
    with pytest.raises(ValueError, match="nothing to run"):
        bifurcation_diagram(M, "Omega", [1.0], ics=np.empty((0, 2)), sweeps=(), **OK)


def test_model_type_checked():
    with pytest.raises(TypeError, match="GearModel"):
        bifurcation_diagram({"b": 0.6}, "Omega", [1.0], **OK)


def test_initial_conditions():
    ic = initial_conditions(M, grid=(5, 5))
    assert ic.shape == (25, 2)
    assert ic[:, 0].min() == pytest.approx(-M.b - 0.5) and ic[:, 1].max() == 1.5
    r = initial_conditions(M, random=10, seed=3)
    np.testing.assert_array_equal(r, initial_conditions(M, random=10, seed=3))
    assert r.shape == (10, 2)
    with pytest.raises(ValueError, match="random must be >= 1"):
        initial_conditions(M, random=0)


def test_bad_plane_input():
    with pytest.raises(ValueError, match="must differ"):
        parameter_plane(M, "Omega", [1.0], "Omega", [1.0])
    with pytest.raises(ValueError, match="unknown parameter"):
        parameter_plane(M, "Omega", [1.0], "gap", [1.0])
    with pytest.raises(ValueError, match="y_values must not be empty"):
        parameter_plane(M, "Omega", [1.0], "b", [])
    with pytest.raises(ValueError, match="b >= 0"):
        parameter_plane(M, "Omega", [1.0], "b", [-0.1, 0.2])
