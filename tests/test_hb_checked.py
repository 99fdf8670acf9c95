"""geardyn.hb.checked_frc: the FRC with its shooting check as one Dataset, statuses and errors."""

from __future__ import annotations

import numpy as np
import pytest

import geardyn
from geardyn import hb
from geardyn.models import ImpactPair, OneSidedStop


def nlvib(Omega):
    return OneSidedStop(damping=0.03, stiffness=1.0, stop_stiffness=10.0, gap=1.0,
                        amplitude=0.1, Omega=Omega)


def test_checked_frc_tabulates_branch_specials_and_shooting_checks():
    """NLvib's spring at H = 10 over [0.8, 1.6]: the Dataset's checks are exact shooting from
    the HB states (state error below the H = 10 truncation error of the docs, 2.1e-2),
    stability agrees, and the special points are the grazing, the fold and the GR-SN of the
    resonance."""
    ds = hb.checked_frc(nlvib(0.8), 1.6, H=10, checks=5)
    assert ds.attrs["status"] == "complete" and ds.attrs["H"] == 10
    assert list(ds.special_kind.values) == ["GR", "SN", "GR-SN"]
    assert ds.sizes["check"] == 5 and ds.check_point.values[0] == 0
    assert ds.check_point.values[-1] == ds.sizes["point"] - 1
    assert bool(ds.check_converged.all()) and bool(ds.check_stable_agrees.all())
    assert float(ds.check_state_error.max()) < 2.1e-2
    assert np.allclose(ds.check_param, ds.param.values[ds.check_point.values])
    assert ds.attrs["worst_state_error"] == float(ds.check_state_error.max())
    assert float(ds.param[-1]) == pytest.approx(1.6)


def test_checked_frc_with_the_exact_branch():
    g = geardyn.GearModel.seed_study(Omega=0.64)
    ds = hb.checked_frc(g, 0.67, H=10, checks=2, exact=True, bounds=(0.64, 0.67))
    assert ds.attrs["exact_end_reason"].startswith("reached stop")
    top = float(ds.exact_param.max())
    assert top == pytest.approx(0.67)
    # the exact and HB maxima of delta at the end of the window agree to the check's error
    end = int(np.argmax(ds.exact_param.values))
    assert abs(float(ds.exact_y1_max[end]) - float(ds.x0_max[-1])) <= \
        2.0 * float(ds.check_state_error.max()) + 1e-9


def test_non_convergence_is_a_status_and_bad_input_an_error():
    ds = hb.checked_frc(nlvib(1.0), 1.2, H=10, max_iter=1)
    assert ds.attrs["status"] == "no_start" and "no convergence" in ds.attrs["message"]
    with pytest.raises(ValueError, match="observable"):
        hb.checked_frc(nlvib(1.0), 1.2, observable=2)
    with pytest.raises(ValueError, match="checks"):
        hb.checked_frc(nlvib(1.0), 1.2, checks=-1)
    with pytest.raises(ValueError, match="H = 0 violates"):
        hb.checked_frc(nlvib(1.0), 1.2, H=0)
    with pytest.raises(ValueError, match="impact resets on surface"):
        hb.checked_frc(ImpactPair(), 1.2, H=5)
