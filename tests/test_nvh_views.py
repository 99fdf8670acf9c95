"""geardyn.nvh.runup_views: the NVH views of one run-up in one Dataset."""

from __future__ import annotations

import numpy as np
import pytest

import geardyn
from geardyn.nvh import runup_views


def test_runup_views_of_a_seed_run_up():
    """Dimensionless seed run-up: the order lines at k Omega / 2 pi (the closed form of the
    mesh frequency), the order cuts on the waterfall's times, and per period the fractions of
    separation, contact and back contact summing to 1 (the exact events partition a period)."""
    m = geardyn.GearModel.seed_study(b=0.6)
    r = geardyn.run_up(m, geardyn.SpeedRamp(0.55, 0.6, 1e-3))
    ds = runup_views(m, r, window=20.0, orders=(1, 2))
    assert ds.waterfall.dims == ("time", "frequency")
    assert np.allclose(ds.order_frequency.values,
                       np.outer([1.0, 2.0], ds.Omega.values) / (2.0 * np.pi))
    assert ds.order_amplitude.dims == ("order", "time")
    assert np.all(np.isfinite(ds.order_amplitude.values))
    total = ds.separation_fraction + ds.contact_fraction + ds.back_contact_fraction
    assert np.allclose(total, 1.0)
    assert ds.sizes["period"] == len(r.Omega) and "period_Omega" in ds.coords


def test_runup_views_refuses_bad_input():
    m = geardyn.GearModel.seed_study(b=0.6)
    with pytest.raises(TypeError, match="RunUp"):
        runup_views(m, object(), window=20.0)
    r = geardyn.run_up(m, geardyn.SpeedRamp(0.55, 0.6, 1e-3))
    with pytest.raises(ValueError, match="longer than the run"):
        runup_views(m, r, window=1e4)
