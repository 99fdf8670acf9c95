"""Exact contact bookkeeping on the generic kernels (issue 18): every impact, sticking start and
release puts the state exactly on its stop, decisions right after such an event are taken
outside a stated noise band (no zero-speed impact storm after a release), and the monodromy of
a sticking phase is the constrained one."""

import math

import numpy as np
import pytest

from geardyn.flow import default_steps, orbit_flow, strobe_flow
from geardyn.kernels.pwl import flow as K
from geardyn.models import ImpactPair
from geardyn.reference import reference_flow
from geardyn.shooting import shoot_model
from support.contact_models import BouncingBall, OneSidedImpact, StopChain


def _starts(rng, n):
    return np.column_stack([rng.uniform(-2.0, 1.0, n), rng.uniform(-2.0, 2.0, n)])


@pytest.mark.parametrize("omega", [0.30, 0.35, 0.40])
def test_no_trajectory_is_lost_after_sticking_and_release(omega):
    """400 random starts over 20 periods: every one completes (status 0, no NaN Poincaré point),
    sticks and is released many times, and never lies beyond the stop."""
    model = OneSidedImpact(Omega=omega)
    y0 = _starts(np.random.default_rng(int(omega * 100)), 400)
    res = strobe_flow(model, y0, 20, record=20)
    assert np.count_nonzero(res.status) == 0
    assert not np.isnan(res.poincare).any()
    assert res.stats.sticking.sum() >= 200
    assert res.poincare[..., 0].max() <= 1.0


def test_no_trajectory_is_lost_at_other_parameters():
    rng = np.random.default_rng(18)
    for _ in range(10):
        model = OneSidedImpact(damping=rng.uniform(0.0, 0.3), F0=rng.uniform(-0.5, 2.0),
                               A=rng.uniform(0.0, 1.5), B=rng.uniform(-0.5, 0.5),
                               restitution=rng.uniform(0.0, 0.9), Omega=rng.uniform(0.2, 2.0))
        res = strobe_flow(model, _starts(rng, 10), 10, record=10)
        assert np.count_nonzero(res.status) == 0, model
        assert res.poincare[..., 0].max() <= 1.0


def test_events_put_the_state_exactly_on_the_stop():
    """Impacts, sticking starts and releases are logged with y = 1 to the bit, and sticking and
    release with zero velocity."""
    model = OneSidedImpact(Omega=0.30)
    _, _, st, log, _ = orbit_flow(model, [0.2, 0.5], 10, log_capacity=200_000)
    assert st.status == 0
    on = log[np.isin(log[:, 1], (K.EV_IMPACT, K.EV_STICK, K.EV_RELEASE))]
    assert np.count_nonzero(log[:, 1] == K.EV_RELEASE) >= 3
    assert np.all(on[:, 4] == 1.0)
    rest = on[on[:, 1] != K.EV_IMPACT]
    assert np.all(rest[:, 5] == 0.0)


def test_release_states_agree_with_the_reference():
    """After a stick-release cycle the state no longer depends on the chatter before it: the
    kernels and the solve_ivp reference (its own event logic) agree."""
    model = OneSidedImpact(Omega=0.30)
    y0 = [0.2, 0.5]
    res = strobe_flow(model, y0, 4)
    xr, _, _, sticking = reference_flow(model, y0, 4)
    assert res.status == 0 and sticking >= 2 and res.stats.sticking >= 2
    assert np.abs(res.y - xr).max() <= 1e-8


def test_rest_on_the_stop_is_stable_with_zero_multipliers():
    """The static equilibrium pressed onto the stop (F0 1.5, A 0.2, B 0.1, Omega 1): a stable
    fixed point whose monodromy is zero (one-sided finite differences from inside agree)."""
    model = OneSidedImpact(F0=1.5, A=0.2, B=0.1, Omega=1.0)
    y = np.array(model.static_equilibrium)
    np.testing.assert_array_equal(y, [1.0, 0.0])
    orbit = shoot_model(model, y)
    assert orbit.converged and orbit.stable
    assert not orbit.label.startswith("U")
    np.testing.assert_array_equal(orbit.monodromy, np.zeros((2, 2)))
    eps = 1e-7
    fd = np.column_stack([(strobe_flow(model, y - eps * e, 1).y - y) / -eps for e in np.eye(2)])
    np.testing.assert_allclose(fd, orbit.monodromy, atol=1e-9)


def test_sticking_saltation_with_coupled_mass_against_finite_differences():
    """A mass resting on its stop drives a second mass through a spring-damper: the monodromy of
    the periodic orbit (zero-speed entry into sticking at tau = 0) has the constrained
    saltation S[o, p] = -A[o, v] (not the identity column of the old limit), two zero
    multipliers, and matches one-sided finite differences from inside the stop."""
    model = StopChain()
    guess = strobe_flow(model, [1.0, 0.0, 0.3, 0.0], 40).y
    orbit = shoot_model(model, guess)
    assert orbit.converged and orbit.stable, orbit.message
    y = orbit.y0
    assert y[0] == 1.0 and y[1] == 0.0
    eps = 1e-8
    fd = np.empty((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = eps
        if j < 2:  # the stuck mass: perturb into the allowed side only
            fd[:, j] = (strobe_flow(model, y - e, 1).y - strobe_flow(model, y, 1).y) / -eps
        else:
            fd[:, j] = (strobe_flow(model, y + e, 1).y - strobe_flow(model, y - e, 1).y) / (2 * eps)
    assert np.abs(fd - orbit.monodromy).max() <= 1e-3 * np.abs(fd).max()
    assert np.abs(orbit.monodromy[:, 0]).max() > 1e-2  # the coupling column is not zero
    assert np.sum(np.abs(orbit.multipliers) <= 1e-12) == 2


# -- accumulating impacts ------------------------------------------------------------------------
def test_bouncing_ball_sticks_at_the_accumulation_point():
    """Dropped from 1 m (g 9.81, e 0.9) the ball comes to rest at
    t_inf = sqrt(2 / g) (1 + e) / (1 - e) and lies exactly on the floor afterwards."""
    model = BouncingBall()
    x, _, st, log, _ = orbit_flow(model, [1.0, 0.0], 1, log_capacity=10_000)
    assert st.status == 0
    t_inf = math.sqrt(2.0 / 9.81) * 1.9 / 0.1
    stick = log[log[:, 1] == K.EV_STICK]
    assert len(stick) == 1 and abs(stick[0, 0] - t_inf) <= 1e-9
    assert np.array_equal(stick[0, 4:], [0.0, 0.0])
    assert np.array_equal(x, [0.0, 0.0])  # bitwise on the floor, at rest
    assert st.chatter.tolist() == [1] and st.chatter_cut == 1
    assert st.isolated_crossings.sum() == 0  # every impact belongs to the sequence
    _, _, _, sticking, ev = reference_flow(model, [1.0, 0.0], 1, events=True)
    assert sticking == 1 and abs(ev["stick"][0] - t_inf) <= 1e-8


def test_chatter_label_does_not_depend_on_the_resolution():
    """A sticking orbit of the impact pair: the number of impacts resolved before the
    accumulation point changes with the grid, the label (one chatter sequence) does not."""
    model = ImpactPair(force=-0.5, harmonics=((1, 0.7, 0.0),), restitution=0.5, lower=-0.5,
                       upper=0.5, Omega=1.0)
    y = strobe_flow(model, [0.1, 0.2], 20).y
    coarse = shoot_model(model, y)
    fine = shoot_model(model, coarse.y0, n_steps=8 * default_steps(model))
    assert coarse.converged and fine.converged
    assert coarse.label == fine.label and "ch1" in coarse.label
    assert coarse.crossings.sum() != fine.crossings.sum()
    np.testing.assert_allclose(fine.y0, coarse.y0, atol=1e-9)


def test_accumulation_under_a_varying_field_matches_the_reference():
    """The impact oscillator's chatter sequences accumulate under a time-varying pressing force
    with damping: the sticking times agree with the solve_ivp reference (resolved flights down
    to 1e-6 and the constant-field closed form, its own logic), the releases to rounding."""
    model = OneSidedImpact(Omega=0.35)
    y0 = [0.2, 0.5]
    _, _, st, log, _ = orbit_flow(model, y0, 4, log_capacity=200_000)
    _, _, _, sticking, ev = reference_flow(model, y0, 4, events=True)
    stick = log[log[:, 1] == K.EV_STICK][:, 0]
    release = log[log[:, 1] == K.EV_RELEASE][:, 0]
    assert st.sticking == sticking == len(ev["stick"]) and len(ev["release"]) == len(release)
    np.testing.assert_allclose(stick, ev["stick"], atol=1e-8)
    np.testing.assert_allclose(release, ev["release"], atol=1e-9)
    np.testing.assert_array_equal(st.isolated_crossings, ev["isolated"])


def test_impact_pair_leaves_the_stop_after_release():
    """An impact pair state that sticks on its lower stop and is released: the mass leaves the
    stop as the solve_ivp reference says (it was held there by ~4000 zero-speed impacts)."""
    model = ImpactPair(damping=0.05, harmonics=((1, 1.0, 0.0), (2, 0.0, 0.3)), lower=-0.3,
                       upper=0.3, restitution=0.6, Omega=0.8)
    y = [-0.24919991768339847, -0.21965222570590753]
    x, _, st, log, _ = orbit_flow(model, y, 2, log_capacity=100_000)
    xr, _, _, sticking = reference_flow(model, y, 2)
    assert st.status == 0 and st.sticking == sticking == 1
    assert np.count_nonzero(log[:, 1] == K.EV_IMPACT) < 100
    assert np.abs(x - xr).max() <= 1e-9
