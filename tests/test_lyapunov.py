"""Lyapunov exponents: sum rule, periodic orbits against shooting, chaos against two nearby
trajectories, convergence history, bad input."""

import math

import numpy as np
import pytest

import geardyn
from geardyn import GearModel
from geardyn.lyapunov import lle_two_trajectories, lyapunov, lyapunov_many

# stable orbits with REAL multipliers (so that ln|mu_max| / (n T) differs from the trace / 2
# that any complex pair gives); guesses found by multi-IC runs, refined by shooting
REAL_ORBITS = [
    (1.115, 1, (1.0249, -0.0596), "1-1-0"),
    (1.15, 2, (1.3412, -0.3710), "2-1-0"),
    (1.27, 4, (-0.3431, 0.0809), "4-2-0"),
]


def _orbit(omega, n, guess):
    m = GearModel.seed_study(b=0.6, Omega=omega)
    o = geardyn.shoot(m, guess, period=n)
    assert o.converged and o.stable
    assert abs(o.multipliers[0].imag) < 1e-12, "test orbit must have real multipliers"
    return m, o


@pytest.mark.parametrize("omega, n, guess, label", REAL_ORBITS)
def test_lle_of_stable_orbit_equals_floquet(omega, n, guess, label):
    m, o = _orbit(omega, n, guess)
    assert o.label == label
    expected = math.log(abs(o.multipliers[0])) / (n * m.period)
    expected2 = math.log(abs(o.multipliers[1])) / (n * m.period)
    # distinct from the complex-pair value trace/2: the check has teeth
    assert abs(expected - m.trace / 2) > 5e-3
    res = lyapunov(m, o.y0, periods=4000 * n, transient=0, history=4)
    assert res.ok and res.periods == 4000 * n
    # finite-time QR estimate: the bias (frame alignment, non-normal monodromy) is O(1/(N T))
    assert res.exponents[0] == pytest.approx(expected, abs=1e-4)
    assert res.exponents[1] == pytest.approx(expected2, abs=1e-4)
    err = np.abs(res.history[:, 0] - expected)
    assert err[-1] < err[0]  # and it decreases with the averaging window
    assert res.sum_rule_error < 1e-6


@pytest.mark.parametrize("omega, y0", [(1.5, (0.8, 0.0)), (0.61, (1.0, -0.5)), (1.9, (0.3, 0.2))])
def test_sum_rule(omega, y0):
    m = GearModel.seed_study(b=0.6, Omega=omega)
    res = lyapunov(m, y0, periods=1500, transient=100)
    assert res.ok
    assert res.exponents[0] >= res.exponents[1]
    assert abs(res.exponents.sum() - (-2 * m.zeta * m.cos_beta)) < 1e-6
    assert res.trace == pytest.approx(m.trace)


def test_chaotic_point_two_trajectory_agreement():
    m = GearModel.seed_study(b=0.6, Omega=1.5)
    res = lyapunov(m, (0.8, 0.0), periods=3000, transient=500)
    two = lle_two_trajectories(m, (0.8, 0.0), periods=3000, transient=500, d0=1e-9)
    assert res.lle > 0.05  # clearly chaotic (per unit tau)
    assert two == pytest.approx(res.lle, rel=0.03)
    # and the periodic orbits really are not chaotic in the same estimator
    m2, o = _orbit(*REAL_ORBITS[0][:3])
    assert lle_two_trajectories(m2, o.y0, periods=300, transient=0) < 0


def test_history_converges_and_ends_at_result():
    m = GearModel.seed_study(b=0.6, Omega=1.5)
    res = lyapunov(m, (0.8, 0.0), periods=1000, transient=100, history=50)
    assert res.history.shape == (50, 2)
    assert np.array_equal(res.history_periods, 20 * np.arange(1, 51))
    np.testing.assert_allclose(res.history[-1], res.exponents, rtol=1e-12)
    # the sum rule holds along the whole history
    np.testing.assert_allclose(res.history.sum(axis=1), m.trace, atol=1e-6)
    late = res.history[25:, 0]
    assert late.max() - late.min() < 0.3 * res.lle


def test_many_matches_single():
    m = GearModel.seed_study(b=0.6, Omega=1.5)
    y0 = np.array([[0.8, 0.0], [1.0, -0.5], [0.3, -0.9]])
    ex, status = lyapunov_many(m, y0, periods=200, transient=50)
    assert np.all(status == 0)
    for i in range(3):
        one = lyapunov(m, y0[i], periods=200, transient=50)
        np.testing.assert_array_equal(ex[i], one.exponents)


def test_divergent_trajectory_reports_status():
    m = GearModel.seed_study(b=0.6, Omega=1.5)
    res = lyapunov(m, (10.0, 0.0), periods=50, transient=5, bound=5.0)
    assert not res.ok and res.status == 1
    assert np.all(np.isnan(res.exponents))


@pytest.mark.parametrize("kw, exc, match", [
    ({"periods": 0}, ValueError, "periods must be >= 1"),
    ({"periods": -3}, ValueError, "periods must be >= 1"),
    ({"transient": -1}, ValueError, "transient must be >= 0"),
    ({"periods": 2.5}, TypeError, "periods must be an integer"),
    ({"transient": 2_000_000}, ValueError, "max_periods"),
    ({"history": 0}, ValueError, "history must be >= 1"),
])
def test_bad_input(kw, exc, match):
    m = GearModel.seed_study(b=0.6, Omega=1.5)
    with pytest.raises(exc, match=match):
        lyapunov(m, (0.8, 0.0), **kw)


def test_bad_state_and_model():
    m = GearModel.seed_study(b=0.6, Omega=1.5)
    with pytest.raises(ValueError, match="finite"):
        lyapunov(m, (np.nan, 0.0))
    with pytest.raises(ValueError, match="one state"):
        lyapunov(m, [[0.8, 0.0], [0.1, 0.0]])
    with pytest.raises(TypeError, match="model must be a geardyn model"):
        lyapunov("model", (0.8, 0.0))
    with pytest.raises(ValueError, match="d0"):
        lle_two_trajectories(m, (0.8, 0.0), periods=10, transient=0, d0=0.0)
    # the limit can be lifted explicitly
    res = lyapunov(m, (0.8, 0.0), periods=5, transient=12, max_periods=12)
    assert res.transient == 12
