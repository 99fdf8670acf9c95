"""Shooting for periodic orbits and their Floquet data."""

import numpy as np
import pytest
from scipy.optimize import brentq

from conftest import linear_contact_multipliers, linear_contact_orbit
from geardyn import GearModel, shoot, strobe


def test_interval_a_has_three_stable_period_one_orbits(interval_a):
    found = {}
    for guess in [(0.8, 0.0), (1.0, -0.5), (0.3, -0.9)]:
        orb = shoot(interval_a, guess)
        assert orb.converged and orb.residual < 1e-10
        found[orb.label] = orb
    assert set(found) == {"1-0-0", "1-1-0", "1-1-1"}
    for orb in found.values():
        assert orb.stable and np.all(np.abs(orb.multipliers) < 1)
        # a fixed point of the map, checked with the map itself
        np.testing.assert_allclose(strobe(interval_a, orb.y0).y, orb.y0, atol=1e-10)
    ys = np.array([o.y0 for o in found.values()])
    assert np.min(np.linalg.norm(ys[:, None] - ys[None], axis=-1) + np.eye(3)) > 0.1
    assert found["1-0-0"].y1_min > interval_a.b  # never separates
    assert found["1-1-1"].y1_min < -interval_a.b  # reaches the back flank


def test_saddles_are_labelled_unstable(interval_a):
    orb = shoot(interval_a, (0.0, 0.0))
    assert orb.converged and not orb.stable and orb.label.startswith("U1-")
    assert abs(orb.multipliers[0]) > 1 > abs(orb.multipliers[1])


@pytest.mark.parametrize("guess,n", [((0.969, -0.207), 2), ((0.09, 0.498), 2),
                                     ((1.376, -0.103), 4)])
def test_higher_periods_and_liouville(guess, n):
    model = GearModel.seed_study(Omega=1.2)
    orb = shoot(model, guess, period=n)
    assert orb.converged and orb.period == n and orb.label.split("-")[0].lstrip("U") == str(n)
    # minimal period: not a fixed point of a lower iterate
    assert np.max(np.abs(strobe(model, orb.y0, n // 2).y - orb.y0)) > 1e-3
    assert np.linalg.det(orb.monodromy) == pytest.approx(model.liouville_det(n), rel=1e-10)
    assert len(orb.poincare_points) == n


def test_liouville_on_every_orbit_found(interval_a):
    rng = np.random.default_rng(3)
    n_conv = 0
    for guess in rng.uniform([-1.0, -1.5], [1.5, 1.5], size=(12, 2)):
        orb = shoot(interval_a, guess)
        if orb.converged:
            n_conv += 1
            det = np.prod(orb.multipliers).real
            assert det == pytest.approx(interval_a.liouville_det(1), rel=1e-10)
    assert n_conv >= 6


def test_linear_limit_orbit_and_multipliers():
    model = GearModel(chi=0.0, b=0.3, Omega=0.8, We=0.05, Wm=0.5)
    y0, _ = linear_contact_orbit(model)
    orb = shoot(model, y0 + [0.05, -0.05])
    assert orb.converged and orb.label == "1-0-0"
    np.testing.assert_allclose(orb.y0, y0, atol=1e-11)
    exact = linear_contact_multipliers(model)
    np.testing.assert_allclose(np.sort_complex(orb.multipliers), np.sort_complex(exact),
                               atol=1e-12)


def test_grazing_distances_are_continuous_signed(interval_a):
    orb = shoot(interval_a, (0.8, 0.0))
    assert orb.grazing_plus == pytest.approx(orb.y1_min - interval_a.b, abs=1e-12)
    tps = orb.turning_points
    assert len(tps) >= 2 and np.all(np.diff(tps[:, 0]) > 0)
    # follow the 1-0-0 orbit up in Omega until its minimum grazes y1 = b
    guess, om_lo, om_hi = orb.y0, 0.61, None
    for om in np.arange(0.615, 0.70, 0.005):
        o = shoot(interval_a.replace(Omega=om), guess)
        if o.grazing_plus < 0:
            om_hi = om
            break
        guess, om_lo = o.y0, om
    assert om_hi is not None

    def gplus(om):
        return shoot(interval_a.replace(Omega=om), guess, tol=1e-13).grazing_plus

    om_gr = brentq(gplus, om_lo, om_hi, xtol=1e-13)
    below = shoot(interval_a.replace(Omega=om_gr - 1e-7), guess)
    above = shoot(interval_a.replace(Omega=om_gr + 1e-7), guess)
    assert below.label == "1-0-0" and above.label.lstrip("U") == "1-1-0"
    assert 0 < below.grazing_plus < 1e-6 and -1e-6 < above.grazing_plus < 0
    # the map is C^1 at grazing: the multipliers are continuous
    np.testing.assert_allclose(below.multipliers, above.multipliers, atol=1e-2)


def test_non_convergence_is_a_status():
    model = GearModel(zeta=0.0, Wm=1.0, We=0.0, b=1e9)  # accelerates forever: no orbit
    orb = shoot(model, (0.0, 0.0), max_iter=5, bound=1e4)
    assert not orb.converged and orb.message
    # three iterations from this guess in the chaotic range are not enough (residual ~ 5e-2)
    orb = shoot(GearModel.seed_study(Omega=1.5), (0.3, 0.1), max_iter=3)
    assert not orb.converged and orb.iterations == 3
    assert orb.message == "no convergence in 3 iterations" and orb.residual > 1e-3


@pytest.mark.parametrize("kw,exc,match", [
    ({"period": 0}, ValueError, "period must be >= 1"),
    ({"period": -2}, ValueError, "period must be >= 1"),
    ({"period": 1.5}, TypeError, "period must be an integer"),
    ({"tol": 0.0}, ValueError, "tol must be finite and > 0"),
    ({"max_iter": 0}, ValueError, "max_iter must be >= 1"),
])
def test_bad_arguments(interval_a, kw, exc, match):
    with pytest.raises(exc, match=match):
        shoot(interval_a, (0.8, 0.0), **kw)


@pytest.mark.parametrize("guess,exc", [([[0.1, 0.2], [0.3, 0.4]], ValueError),
                                       ([np.nan, 0.0], ValueError), ([0.1], ValueError)])
def test_bad_guesses(interval_a, guess, exc):
    with pytest.raises(exc):
        shoot(interval_a, guess)
