"""The exact stroboscopic map against independent references and invariants."""

import numpy as np
import pytest
from scipy.optimize import brentq

from conftest import linear_contact_orbit
from geardyn import GearModel, shoot, strobe
from geardyn.kernels.layout import EV_ENTER_BACK, EV_ENTER_CONTACT, EV_TURNING, ST_GPLUS
from geardyn.kernels.periodmap import strobe_batch
from geardyn.kernels.tables import build_tables
from geardyn.reference import reference_map
from geardyn.stroboscopic import map_orbit, propagators

SEED = GearModel.seed_study()


def _gplus(model, y0):
    return map_orbit(model, y0, 1, monodromy=False)[2][ST_GPLUS]


def _orbit_state(model, guess):
    orb = shoot(model, guess)
    assert orb.converged
    return orb


@pytest.fixture(scope="module")
def cases():
    """States covering non-impacting, single- and double-sided impacting, near-grazing motion."""
    a = GearModel.seed_study(Omega=0.61)
    out = []
    # the three stable period-1 orbits of interval A and two transients
    for guess in [(0.8, 0.0), (1.0, -0.5), (0.3, -0.9)]:
        out.append((a, np.array(guess), 3))
    out.append((a, np.array([0.0, 1.5]), 4))
    out.append((SEED, np.array([-1.0, 2.0]), 3))  # b = 0.6, Omega = 1.2, large motion
    out.append((GearModel.seed_study(b=0.2, Omega=1.6), np.array([0.4, 0.3]), 4))
    out.append((GearModel(b=0.0, Omega=0.9, We=0.4), np.array([0.1, 0.5]), 3))  # b = 0
    # near-grazing passages: from the 1-0-0 orbit's state, b chosen so that the trajectory's
    # lowest turning point lies at b + delta (delta < 0: a short separation)
    orb = _orbit_state(a, (0.8, 0.0))
    for delta in (1e-3, 1e-5, 1e-7, -1e-7, -1e-5, -1e-3):
        b = brentq(lambda bb, d=delta: _gplus(a.replace(b=bb), orb.y0) - d, 0.6, 0.7,
                   xtol=1e-15, rtol=1e-15)
        out.append((a.replace(b=b), orb.y0, 1))
    return out


def test_matches_solve_ivp_reference(cases):
    worst_y = worst_m = 0.0
    for model, y0, n in cases:
        res = strobe(model, y0, n, monodromy=True)
        y_ref, m_ref, _ = reference_map(model, y0, n, max_step=model.period / 400)
        assert res.status == 0
        worst_y = max(worst_y, np.max(np.abs(res.y - y_ref)))
        worst_m = max(worst_m, np.max(np.abs(res.monodromy - m_ref)) / max(
            1.0, np.max(np.abs(m_ref))))
    assert worst_y <= 1e-9
    assert worst_m <= 1e-7


def test_crossings_match_reference_events(cases):
    """Every crossing of y1 = +-b is found, at the reference's time, with the right counts."""
    for model, y0, n in cases:
        res = strobe(model, y0, n)
        _, _, log, _ = map_orbit(model, y0, n, monodromy=False)[1:]
        crossings = log[log[:, 3] != EV_TURNING]
        _, _, events = reference_map(model, y0, n, max_step=model.period / 400)
        assert len(crossings) == len(events)
        if len(events):
            ref = np.array(events)
            np.testing.assert_allclose(crossings[:, 0], ref[:, 0], atol=1e-9)
            np.testing.assert_array_equal(crossings[:, 1], ref[:, 1])
        entries_plus = np.sum(crossings[:, 3] == EV_ENTER_CONTACT)
        entries_minus = np.sum(crossings[:, 3] == EV_ENTER_BACK)
        assert (res.p, res.q) == (entries_plus, entries_minus)


def test_near_grazing_excursions_are_never_missed(cases):
    for delta, (model, y0, n) in zip((1e-3, 1e-5, 1e-7, -1e-7, -1e-5, -1e-3), cases[-6:],
                                     strict=True):
        res = strobe(model, y0, n)
        _, _, events = reference_map(model, y0, n, max_step=model.period / 400)
        assert res.y1_min - model.b == pytest.approx(delta, abs=1e-12)
        # delta > 0: stays in contact; delta < 0: one short separation (leave and re-enter,
        # or only re-enter where the start already lies in free flight)
        assert res.p == (0 if delta > 0 else 1)
        assert len(events) == (0 if delta > 0 else (2 if y0[0] > model.b else 1))


def test_liouville_on_every_step_and_period(cases):
    for model, y0, n in cases:
        res = strobe(model, y0, n, monodromy=True)
        assert np.linalg.det(res.monodromy) == pytest.approx(model.liouville_det(n), rel=1e-10)
    prop = propagators(SEED)
    dets = np.linalg.det(prop.endmap[:, :, :, :2])
    np.testing.assert_allclose(dets, np.exp(SEED.trace * prop.h), rtol=1e-13)


def test_monodromy_matches_central_differences(cases):
    eps = 1e-6
    for model, y0, n in cases[:7]:
        m = strobe(model, y0, n, monodromy=True).monodromy
        fd = np.empty((2, 2))
        for j in range(2):
            d = np.zeros(2)
            d[j] = eps
            fd[:, j] = (strobe(model, y0 + d, n).y - strobe(model, y0 - d, n).y) / (2 * eps)
        np.testing.assert_allclose(m, fd, rtol=2e-6, atol=2e-6 * np.abs(m).max())


def test_grid_independence(cases):
    """The propagators are exact: refining the grid changes nothing beyond rounding."""
    for model, y0, n in cases[:7]:
        ys = [strobe(model, y0, n, n_steps=k).y for k in (16, 37, 128)]
        assert np.max(np.abs(ys[0] - ys[2])) < 1e-11
        assert np.max(np.abs(ys[1] - ys[2])) < 1e-11


def test_taylor_truncation_has_the_expected_order():
    """With a truncated series of degree D the global error falls like h^D."""
    model = GearModel.seed_study(Omega=0.61)
    y0 = np.array([[1.0, -0.5]])
    exact = strobe(model, y0[0], 2).y
    errs = []
    for n in (64, 128, 256):
        coef, endmap, h, _ = build_tables(model.params, n, 4)
        y, *_ = strobe_batch(coef, endmap, h, model.b, y0, 2, 0, False, 1e6)
        errs.append(np.max(np.abs(y[0] - exact)))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.6) and np.all(orders < 5.5), orders


def test_permanent_contact_closed_form():
    model = GearModel(chi=0.0, b=0.3, Omega=0.5, We=0.05, Wm=0.5)
    y0, amp = linear_contact_orbit(model)
    assert amp < model.Wm / model.cos_beta  # stays in contact
    res = strobe(model, y0, 1)
    np.testing.assert_allclose(res.y, y0, atol=1e-12)
    assert res.p == 0 and res.q == 0
    mean = model.b + model.Wm / model.cos_beta
    assert 0.5 * (res.y1_max + res.y1_min) == pytest.approx(mean, abs=1e-12)
    assert 0.5 * (res.y1_max - res.y1_min) == pytest.approx(amp, abs=1e-12)


def test_shift_invariance_in_b():
    a = GearModel.seed_study(Omega=0.61)
    y0 = shoot(a, (1.0, -0.5)).y0  # 1-1-0: never enters y < -b
    for db in (0.1, -0.05):
        r1 = strobe(a, y0, 5)
        r2 = strobe(a.replace(b=a.b + db), y0 + [db, 0.0], 5)
        assert r1.q == 0 and r2.q == 0
        np.testing.assert_allclose(r2.y - [db, 0.0], r1.y, atol=1e-12)
        assert (r1.p, r2.p) == (5, 5)


def test_batch_equals_single_and_records_poincare_points():
    a = GearModel.seed_study(Omega=0.61)
    rng = np.random.default_rng(0)
    y0 = rng.uniform([-1.5, -1.5], [2.0, 1.5], size=(64, 2))
    batch = strobe(a, y0, 6, record=3, monodromy=True)
    for i in (0, 17, 63):
        one = strobe(a, y0[i], 6, record=3, monodromy=True)
        np.testing.assert_array_equal(batch.y[i], one.y)
        np.testing.assert_array_equal(batch.poincare[i], one.poincare)
        np.testing.assert_array_equal(batch.monodromy[i], one.monodromy)
    np.testing.assert_array_equal(batch.poincare[:, -1], batch.y)
    three = strobe(a, y0, 3)
    np.testing.assert_allclose(strobe(a, three.y, 3).y, batch.y, atol=1e-13)


def test_divergence_is_flagged_not_nan():
    m = GearModel(zeta=0.0, Wm=1.0, We=0.0, b=1e9)  # free flight, constant force
    res = strobe(m, [0.0, 0.0], 200, bound=1e4)
    assert res.status == 1 and res.divergent
    assert np.all(np.isfinite(res.y))


@pytest.mark.parametrize("y0,exc,match", [
    ([1.0], ValueError, "shape"),
    ([[1.0, 2.0, 3.0]], ValueError, "shape"),
    ([np.nan, 0.0], ValueError, "finite"),
    ([0.0, np.inf], ValueError, "finite"),
    (np.zeros((0, 2)), ValueError, "m >= 1"),
    ("ab", TypeError, "array of floats"),
])
def test_bad_states(y0, exc, match):
    with pytest.raises(exc, match=match):
        strobe(SEED, y0)


@pytest.mark.parametrize("kw,exc,match", [
    ({"periods": 0}, ValueError, "periods must be >= 1"),
    ({"periods": -3}, ValueError, "periods must be >= 1"),
    ({"periods": 1.5}, TypeError, "periods must be an integer"),
    ({"periods": True}, TypeError, "periods must be an integer"),
    ({"record": 2, "periods": 1}, ValueError, "record must be <= periods"),
    ({"record": -1}, ValueError, "record must be >= 0"),
    ({"bound": 0.0}, ValueError, "bound must be finite and > 0"),
    ({"n_steps": 1}, ValueError, "n_steps must be >= 2"),
])
def test_bad_arguments(kw, exc, match):
    with pytest.raises(exc, match=match):
        strobe(SEED, [0.5, 0.0], **kw)


def test_model_type_checked():
    with pytest.raises(TypeError, match="GearModel"):
        strobe({"b": 0.6}, [0.0, 0.0])


def test_simulate_dense_output_is_exact_and_located():
    from geardyn import simulate

    a = GearModel.seed_study(Omega=0.61)
    orb = shoot(a, (1.0, -0.5))  # 1-1-0: one separation and one impact per period
    traj = simulate(a, orb.y0, 2, samples_per_period=50)
    assert traj.status == 0 and traj.y.shape == (101, 2)
    np.testing.assert_allclose(traj.tau[-1], 2 * a.period)
    np.testing.assert_allclose(traj.poincare, [orb.y0, orb.y0, orb.y0], atol=1e-10)
    # samples are exact states, not interpolants: a finer grid reproduces them
    fine = simulate(a, orb.y0, 2, samples_per_period=150)
    np.testing.assert_allclose(fine.y[::3], traj.y, atol=1e-12)
    kinds = traj.events[:, 3]
    assert np.sum(kinds == EV_ENTER_CONTACT) == 2
    impacts = traj.events[kinds == EV_ENTER_CONTACT]
    np.testing.assert_allclose(impacts[:, 1], a.b)
    assert np.all(impacts[:, 2] > 0)  # entering contact moving upwards
    with pytest.raises(ValueError, match="samples_per_period must be >= 2"):
        simulate(a, orb.y0, 1, samples_per_period=1)
