"""The public kernels of ``geardyn.kernels.invariant`` against an independent computation.

The reference is ``geardyn.reference.reference_map``: ``scipy.integrate.solve_ivp`` (DOP853)
on the piecewise vector field with its variational equations and located crossings, which
shares no code with the Taylor-propagator kernels.  Each kernel's outputs are re-derived from it
with plain numpy: fixed points are fixed points of the reference map, preimages map onto their
targets, Jacobians are the reference monodromies, and the Lyapunov exponent is recomputed
period by period with the reference monodromies (the same renormalisation, done in numpy).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from geardyn import GearModel
from geardyn.kernels.invariant import (
    lyapunov_batch,
    newton_periodic_batch,
    preimage_path,
    preimages_batch,
)
from geardyn.reference import reference_map
from geardyn.stroboscopic import DEFAULT_BOUND, propagators, strobe

#: interval A: three stable period-1 orbits coexist with saddles
MODEL = GearModel.seed_study(Omega=0.61)
ARGS = propagators(MODEL).args


def test_newton_periodic_batch_finds_fixed_points_of_the_reference_map():
    starts = np.array([[0.8, 0.0], [1.0, -0.5], [0.3, -0.9], [1.3, 0.4], [0.5, -0.3]])
    xs, res = newton_periodic_batch(*ARGS, starts, 1, 1e-11, 40, DEFAULT_BOUND)
    assert xs.shape == (5, 2) and res.shape == (5,)
    good = np.isfinite(res)
    assert good[:3].all()  # the three stable orbits' guesses converge
    for x, r in zip(xs[good], res[good], strict=True):
        y, _, _ = reference_map(MODEL, x, 1)
        assert np.max(np.abs(y - x)) < 1e-9, (x, y)
        assert r <= 1e-8
    # the three stable orbits are three distinct fixed points
    d = np.abs(xs[:3, None, :] - xs[None, :3, :]).max(axis=2)
    assert np.all(d[~np.eye(3, dtype=bool)] > 1e-3)


def test_newton_periodic_batch_period_two():
    # a period-2 point is a fixed point of P^2 and (away from period-1 orbits) not of P
    m = GearModel.seed_study(Omega=1.2)
    args = propagators(m).args
    xs, res = newton_periodic_batch(*args, np.array([[1.3, -0.3], [1.0, 0.2]]), 2, 1e-11, 60,
                                    DEFAULT_BOUND)
    assert np.isfinite(res).any()
    for x in xs[np.isfinite(res)]:
        y2, _, _ = reference_map(m, x, 2)
        assert np.max(np.abs(y2 - x)) < 1e-9
        y1, _, _ = reference_map(m, x, 1)
        assert np.max(np.abs(y1 - x)) > 1e-4


def test_newton_periodic_batch_reports_failure_as_inf():
    # no iteration allowed from a start that is not a fixed point: the residual says so
    xs, res = newton_periodic_batch(*ARGS, np.array([[0.9, 0.1]]), 1, 1e-11, 0, DEFAULT_BOUND)
    assert res[0] == math.inf
    np.testing.assert_array_equal(xs[0], [0.9, 0.1])
    # a start that leaves the bound: inf as well
    _, res = newton_periodic_batch(*ARGS, np.array([[1e3, 1e3]]), 1, 1e-11, 40, 10.0)
    assert res[0] == math.inf


def test_preimage_path_inverts_the_reference_map():
    n = 2  # P^-2 along a segment of 4 targets
    x_start = np.array([0.9, 0.1])
    s = strobe(MODEL, x_start, n, monodromy=True)
    y_start, jac_start = np.asarray(s.y), np.asarray(s.monodromy)
    targets = y_start + np.linspace(0.0, 1.0, 5)[1:, None] * np.array([0.08, -0.05])
    xs, ok, jac = preimage_path(*ARGS, targets, x_start, y_start, jac_start, n, 1e-11,
                                DEFAULT_BOUND, 12)
    assert ok.all()
    for x, t, j in zip(xs, targets, jac, strict=True):
        y, mono, _ = reference_map(MODEL, x, n)
        np.testing.assert_allclose(y, t, rtol=0, atol=1e-9)
        np.testing.assert_allclose(j, mono, rtol=0, atol=1e-7)


def test_preimage_path_failure_is_flagged_and_nan():
    x_start = np.array([0.9, 0.1])
    s = strobe(MODEL, x_start, 1, monodromy=True)
    far = np.array([[1e5, 1e5]])  # no preimage inside the bound
    xs, ok, jac = preimage_path(*ARGS, far, x_start, np.asarray(s.y), np.asarray(s.monodromy),
                                1, 1e-11, 100.0, 3)
    assert not ok[0] and np.isnan(xs[0]).all() and np.isnan(jac[0]).all()


def test_preimages_batch_inverts_the_reference_map_from_each_anchor():
    """Every row from its own anchor: P^2 of each solution is its target (the reference map),
    the row equals ``preimage_path`` of that one target from that anchor, and a target with
    no preimage inside the bound is a NaN row flagged not ok."""
    n = 2
    anchors = np.array([[0.9, 0.1], [0.7, -0.2], [1.1, 0.3]])
    ys, jacs = [], []
    for a in anchors:
        s = strobe(MODEL, a, n, monodromy=True)
        ys.append(np.asarray(s.y))
        jacs.append(np.asarray(s.monodromy))
    ys, jacs = np.array(ys), np.array(jacs)
    targets = ys + np.array([[0.05, -0.03], [-0.04, 0.02], [1e5, 1e5]])
    xs, ok, jac = preimages_batch(*ARGS, targets, anchors, ys, jacs, np.full(3, n), 1e-11,
                                  100.0, 12)
    assert ok.tolist() == [True, True, False]
    assert np.isnan(xs[2]).all() and np.isnan(jac[2]).all()
    for k in range(2):
        y, mono, _ = reference_map(MODEL, xs[k], n)
        np.testing.assert_allclose(y, targets[k], rtol=0, atol=1e-9)
        np.testing.assert_allclose(jac[k], mono, rtol=0, atol=1e-7)
        one, ok1, j1 = preimage_path(*ARGS, targets[k:k + 1], anchors[k], ys[k], jacs[k], n,
                                     1e-11, 100.0, 12)
        assert ok1[0]
        np.testing.assert_array_equal(one[0], xs[k])
        np.testing.assert_array_equal(j1[0], jac[k])


def _reference_lle(model, x0, n_transient, n_periods):
    """The largest exponent of ``lyapunov_batch``'s algorithm, with the reference map."""
    x = np.asarray(x0, dtype=float)
    for _ in range(n_transient):  # one period per call: reference_map is fastest that way
        x, _, _ = reference_map(model, x, 1)
    v = np.array([1.0, 1.0 / math.sqrt(2.0)])
    v /= np.linalg.norm(v)
    acc = 0.0
    crossings_plus = 0
    for _ in range(n_periods):
        x, mono, ev = reference_map(model, x, 1)
        crossings_plus += sum(1 for _, bnd in ev if bnd > 0)
        w = mono @ v
        acc += math.log(np.linalg.norm(w))
        v = w / np.linalg.norm(w)
    return acc / (n_periods * model.period), crossings_plus


@pytest.mark.parametrize("x0", [[0.8, 0.0], [1.0, -0.5]], ids=["1-0-0", "1-1-0"])
def test_lyapunov_batch_matches_the_reference_computation(x0):
    n_tr, n_per = 30, 30
    lle, pm, qm = lyapunov_batch(*ARGS, np.array([x0]), n_tr, n_per, DEFAULT_BOUND)
    ref, cplus = _reference_lle(MODEL, x0, n_tr, n_per)
    assert lle[0] == pytest.approx(ref, abs=1e-9)
    assert lle[0] < 0  # a stable orbit
    # on the converged orbit every entry into contact has its exit: p = (+b crossings) / 2
    assert pm[0] * n_per == pytest.approx(cplus / 2, abs=1e-12)
    assert qm[0] == 0.0


def test_lyapunov_batch_divergence_is_nan():
    free = GearModel(zeta=0.0, Wm=1.0, We=0.0, b=1e9)  # free flight under a constant force
    lle, pm, qm = lyapunov_batch(*propagators(free).args, np.array([[0.0, 0.0]]), 10, 10, 1e3)
    assert np.isnan(lle[0]) and np.isnan(pm[0]) and np.isnan(qm[0])
