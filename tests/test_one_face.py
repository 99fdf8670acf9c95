"""One result type per analysis, whatever the model: ``lyapunov`` of every shipped model
returns a ``LyapunovResult`` with all d exponents, and where the model's regions share one
mean trace (no resets) the exponents sum to it (Liouville), independently of how they were
computed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import geardyn
from geardyn.lyapunov import LyapunovResult
from geardyn.models import shipped_models


@pytest.mark.parametrize("name", sorted(shipped_models()))
def test_lyapunov_returns_one_type_for_every_model(name):
    cls = shipped_models()[name]
    model = cls.preset()
    y0 = np.asarray(getattr(model, "static_equilibrium", np.zeros(model.dimension)),
                    dtype=float) + 1e-3
    res = geardyn.lyapunov(model, y0, periods=40, transient=10)
    assert isinstance(res, LyapunovResult)
    assert res.exponents.shape == (model.dimension,)
    assert res.history.shape[1:] == (model.dimension,)
    assert res.period == pytest.approx(2 * math.pi / model.Omega)
    if res.ok:
        assert np.all(np.diff(res.exponents) <= 0)            # largest first
        trace = model.description.common_trace()
        if trace is not None:
            assert res.exponents.sum() == pytest.approx(trace, abs=1e-9)
            assert res.sum_rule_error < 1e-9


def test_lyapunov_refuses_what_is_not_a_model():
    with pytest.raises(TypeError, match="model must be"):
        geardyn.lyapunov(object(), [0.0, 0.0])


def test_a_state_of_the_wrong_dimension_is_refused():
    from geardyn.models import TwoClearance

    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        geardyn.lyapunov(TwoClearance(), [0.0, 0.0], periods=5)
