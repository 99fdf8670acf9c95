"""b = 0 (no backlash) is a smooth linear model: the map must be its exact linear flow.

With b = 0, f(y) = y in both contact regions and the free region is the single line y1 = 0, so

    y'' + 2 zeta cb y' + (1 + chi cos Omega tau) cb y = Wm + We Omega^2 cos(Omega tau + phi).

For chi = 0 the map is ``P(y) = expm(A T) (y - y*) + y*`` with the periodic orbit's section state
``y*`` (mean Wm / cb plus the forced response of amplitude
``We Omega^2 / sqrt((cb - Omega^2)^2 + (2 zeta cb Omega)^2)``); for chi > 0 it is checked
against the independent solve_ivp reference.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import geardyn
from geardyn.kernels import layout as L
from geardyn.reference import reference_map


def _linear(model):
    """``(A, T, y*)``: the chi = 0, b = 0 system matrix, period and periodic section state."""
    cb, z, om = model.cos_beta, model.zeta, model.Omega
    a = np.array([[0.0, 1.0], [-cb, -2.0 * z * cb]])
    # y = Wm/cb + Re(X exp(i (Omega tau + phi))),  X = We Omega^2 / (cb - Omega^2 + 2 i z cb Om)
    x = model.We * om**2 / complex(cb - om**2, 2.0 * z * cb * om)
    e = x * np.exp(1j * model.phi)
    y_star = np.array([model.Wm / cb + e.real, (1j * om * e).real])
    return a, model.period, y_star, abs(x)


def test_map_from_the_origin_moves_and_matches_the_closed_form():
    """The issue's case: the force at (0, 0) is nonzero, so the state must move (status 0)."""
    model = geardyn.GearModel.seed_study(b=0.0, Omega=0.61, chi=0.0)
    a, t, y_star, _ = _linear(model)
    res = geardyn.strobe(model, [0.0, 0.0], periods=1, monodromy=True)
    assert res.status == L.STATUS_OK
    expect = expm(a * t) @ (np.zeros(2) - y_star) + y_star
    np.testing.assert_allclose(res.y, expect, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.monodromy, expm(a * t), rtol=0, atol=1e-12)


@pytest.mark.parametrize("omega, we", [(0.61, 0.15), (1.2, 0.15), (0.9, 1.0)])
def test_map_of_a_batch_is_the_linear_flow(omega, we):
    """Any state, including those whose trajectories cross y1 = 0 (We = 1 swings through 0)."""
    model = geardyn.GearModel.seed_study(b=0.0, Omega=omega, We=we, chi=0.0)
    a, t, y_star, _ = _linear(model)
    rng = np.random.default_rng(3)
    y0 = np.vstack([[0.0, 0.0], [0.0, 0.3], [0.0, -0.3], rng.uniform(-1.5, 1.5, (40, 2))])
    res = geardyn.strobe(model, y0, periods=3, monodromy=True)
    assert np.all(res.status == L.STATUS_OK)
    m = np.linalg.matrix_power(expm(a * t), 3)
    expect = (y0 - y_star) @ m.T + y_star
    np.testing.assert_allclose(res.y, expect, rtol=0, atol=1e-11)
    np.testing.assert_allclose(res.monodromy, np.broadcast_to(m, (len(y0), 2, 2)),
                               rtol=0, atol=1e-11)


def test_periodic_orbit_has_the_closed_form_mean_amplitude_and_label():
    model = geardyn.GearModel.seed_study(b=0.0, Omega=0.9, We=1.0, chi=0.0)
    a, t, y_star, amp = _linear(model)
    orb = geardyn.shoot(model, [0.0, 0.0], period=1)
    assert orb.converged, orb.message
    np.testing.assert_allclose(orb.y0, y_star, atol=1e-10)
    mean = model.Wm / model.cos_beta
    assert orb.y1_max == pytest.approx(mean + amp, abs=1e-9)
    assert orb.y1_min == pytest.approx(mean - amp, abs=1e-9)
    np.testing.assert_allclose(np.sort(np.abs(orb.multipliers)),
                               np.sort(np.abs(np.linalg.eigvals(expm(a * t)))), atol=1e-11)
    # the orbit swings through y1 = 0 once each way: one entry into y1 > 0, one into y1 < 0
    assert mean - amp < 0 < mean + amp
    assert orb.label == "1-1-1" and orb.stable


@pytest.mark.parametrize("y0", [(0.0, 0.0), (0.4, -0.2), (-0.3, 0.5)])
def test_parametric_excitation_matches_the_reference(y0):
    """chi > 0: no closed form; the independent solve_ivp reference is the judge."""
    model = geardyn.GearModel.seed_study(b=0.0, Omega=0.8, chi=0.3, We=0.6)
    res = geardyn.strobe(model, y0, periods=2, monodromy=True)
    assert res.status == L.STATUS_OK
    y_ref, m_ref, _ = reference_map(model, y0, periods=2)
    np.testing.assert_allclose(res.y, y_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.monodromy, m_ref, rtol=0, atol=1e-8)


def test_tiny_backlash_converges_to_b_zero():
    """The b -> 0 limit is continuous: b = 1e-9 and b = 0 give the same map."""
    base = geardyn.GearModel.seed_study(Omega=0.61, We=1.0)
    r0 = geardyn.strobe(base.replace(b=0.0), [0.0, 0.0], periods=2)
    r1 = geardyn.strobe(base.replace(b=1e-9), [0.0, 0.0], periods=2)
    assert r0.status == r1.status == L.STATUS_OK
    np.testing.assert_allclose(r0.y, r1.y, atol=1e-7)
    assert math.isfinite(float(r0.y[0])) and abs(float(r0.y[0])) > 1e-3


def test_design_line_at_zero_backlash_has_no_divergent_zone():
    """``design --backlash 0``: every run at b = 0 completes (none is flagged divergent)."""
    from geardyn.gears import HelicalPair, OperatingPoint
    from geardyn.gears import design as D

    pair = HelicalPair.seed_table2()
    op = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0, backlash_um=0.0,
                        te_amplitude_um=1.5, zeta=0.04, bc_um=10.0)
    line = D.design_map(pair, op, rpm=np.linspace(3000, 16000, 6), backlash_um=[0.0], ics=5,
                        scheduler="serial", transient=100, record=32, lle_periods=50,
                        max_period=16)
    assert float(line["b"].values[0]) == 0.0
    assert int(line["divergent"].sum()) == 0
    zones = D.danger_zones(line)
    assert not any("divergent" in str(z) for z in zones), zones
