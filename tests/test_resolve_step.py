"""Unit tests of ``geardyn.kernels.stepper.resolve_step`` on hand-made single steps.

Each situation is built backwards from what must happen inside the step: a state prescribed
at an interior time ``theta*`` (a turning point, a crossing of y1 = +-b with a given velocity)
is carried back to the step start through the region's own Taylor polynomial, evaluated here
with numpy.  The kernel's events are then checked against that construction and against a
brute-force bisection of the polynomial, its end state against an independent ``solve_ivp``
integration of the piecewise vector field, and its state-transition matrix against central
finite differences of the step itself.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from geardyn import GearModel
from geardyn.kernels.layout import (
    EV_ENTER_BACK,
    EV_ENTER_CONTACT,
    EV_LEAVE_CONTACT,
    EV_TURNING,
    N_STATS,
    NO_TURNING_POINT,
    REGION_BACK,
    REGION_CONTACT,
    REGION_FREE,
    ST_GPLUS,
    ST_NLOG,
    ST_P,
    ST_Q,
    ST_STATUS,
    ST_YMAX,
    ST_YMIN,
)
from geardyn.kernels.periodmap import reset_stats
from geardyn.kernels.stepper import (
    hermite_hides_turning,
    region_of,
    resolve_step,
    stays_in_region,
)
from geardyn.stroboscopic import propagators

# Omega = 2: the strongest forcing of the seed's range (fast velocity changes inside a step)
MODEL = GearModel.seed_study(Omega=2.0, b=0.6)
P = propagators(MODEL)
B = MODEL.b
K = 5  # the step used unless a situation needs a particular one
THETA = np.linspace(0.0, 1.0, 2001)


# -- the region polynomials, evaluated independently of the kernel ---------------------------
def affine(k, r, th):
    """``Phi_r(th)`` (2x2) and ``c_r(th)`` (2,) of step ``k`` from the stored coefficients."""
    m = np.tensordot(np.asarray(th, dtype=float) ** np.arange(P.coef.shape[2]),
                     P.coef[k, r], axes=(0, 0))
    return m[:, :2], m[:, 2]


def state(k, r, w, th):
    phi, c = affine(k, r, th)
    return phi @ w + c


def through(k, r, th, x):
    """Start state ``w`` of step ``k`` whose region-``r`` solution passes through ``x`` at
    ``th``."""
    phi, c = affine(k, r, th)
    return np.linalg.solve(phi, np.asarray(x, dtype=float) - c)


def path(k, r, w):
    return np.array([state(k, r, w, t) for t in THETA])


def bisect(f, lo, hi, n=200):
    """Brute-force root of ``f`` in [lo, hi] (a sign change), to the last bit."""
    flo = f(lo)
    assert flo * f(hi) < 0.0, "no bracket"
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        fm = f(mid)
        if (fm < 0.0) == (flo < 0.0):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


# -- the kernel and the references -----------------------------------------------------------
def step(k, x0, want_stm=True):
    """Run ``resolve_step`` on step ``k`` from ``x0``: (region, x, jac, stats, events)."""
    x = np.array(x0, dtype=float)
    jac = np.eye(2)
    st = np.empty(N_STATS)
    reset_stats(st, x[0])
    log = np.zeros((16, 4))
    r_end = resolve_step(P.coef, P.endmap, k, P.h, B, x, region_of(x[0], B), jac, want_stm, st,
                         log, k * P.h)
    return r_end, x, jac, st, log[: int(st[ST_NLOG])]


def rhs(t, y):
    """The gear model's vector field with the dead-zone force (continuous in y1)."""
    m = MODEL
    f = y[0] - B if y[0] > B else (y[0] + B if y[0] < -B else 0.0)
    force = m.Wm + m.We * m.Omega**2 * np.cos(m.Omega * t + m.phi)
    return [y[1], force - 2 * m.zeta * m.cos_beta * y[1]
            - (1 + m.chi * np.cos(m.Omega * t)) * m.cos_beta * f]


def reference_end(k, x0):
    t0 = k * P.h
    sol = solve_ivp(rhs, (t0, t0 + P.h), np.asarray(x0, dtype=float), method="DOP853",
                    rtol=1e-13, atol=1e-15)
    assert sol.success
    return sol.y[:, -1]


def fd_jacobian(k, x0, eps=1e-6):
    x0 = np.asarray(x0, dtype=float)
    cols = []
    for j in range(2):
        d = np.zeros(2)
        d[j] = eps
        cols.append((step(k, x0 + d, False)[1] - step(k, x0 - d, False)[1]) / (2 * eps))
    return np.column_stack(cols)


def check_end_and_stm(k, w):
    r_end, x, jac, st, _ = step(k, w)
    np.testing.assert_allclose(x, reference_end(k, w), rtol=0, atol=2e-11)
    np.testing.assert_allclose(jac, fd_jacobian(k, w), rtol=0, atol=2e-8)
    # Liouville: the step's det is exp(trace * h) whatever happened inside it
    assert np.linalg.det(jac) == pytest.approx(np.exp(MODEL.trace * P.h), rel=1e-12)
    return r_end, x, jac, st


# -- the situations ----------------------------------------------------------------------------
def test_turning_point_inside_contact():
    ts, y1s = 0.4, B + 0.3
    w = through(K, REGION_CONTACT, ts, [y1s, 0.0])
    pts = path(K, REGION_CONTACT, w)
    assert np.all(pts[:, 0] > B), "the construction must stay in contact"
    assert w[1] * pts[-1, 1] < 0.0  # one velocity sign change
    r_end, x, _, st, ev = step(K, w)
    assert r_end == REGION_CONTACT
    assert ev.shape == (1, 4) and ev[0, 3] == EV_TURNING
    assert ev[0, 0] == pytest.approx((K + ts) * P.h, abs=1e-13)
    assert ev[0, 1] == pytest.approx(y1s, abs=1e-13)
    assert st[ST_GPLUS] == pytest.approx(y1s - B, abs=1e-13)
    assert st[ST_P] == 0 and st[ST_Q] == 0
    # the exact extremum is recorded, not only the step ends
    assert st[ST_YMAX] == pytest.approx(max(y1s, w[0], x[0]), abs=1e-13)
    assert st[ST_YMIN] == pytest.approx(min(y1s, w[0], x[0]), abs=1e-13)
    np.testing.assert_allclose(x, state(K, REGION_CONTACT, w, 1.0), rtol=0, atol=1e-14)
    check_end_and_stm(K, w)


def test_turning_point_inside_free_flight():
    w = through(K, REGION_FREE, 0.7, [0.1, 0.0])
    assert np.all(np.abs(path(K, REGION_FREE, w)[:, 0]) <= B)
    r_end, _, _, st, ev = step(K, w)
    assert r_end == REGION_FREE and ev.shape == (1, 4) and ev[0, 3] == EV_TURNING
    assert ev[0, 0] == pytest.approx((K + 0.7) * P.h, abs=1e-13)
    assert st[ST_GPLUS] == pytest.approx(0.1 - B, abs=1e-13)
    check_end_and_stm(K, w)


@pytest.mark.parametrize("r0,y_cross,v_cross,kind,r_new", [
    (REGION_FREE, B, 0.3, EV_ENTER_CONTACT, REGION_CONTACT),
    (REGION_CONTACT, B, -0.3, EV_LEAVE_CONTACT, REGION_FREE),
    (REGION_FREE, -B, -0.3, EV_ENTER_BACK, REGION_BACK),
], ids=["into-contact", "out-of-contact", "into-back-contact"])
def test_one_crossing(r0, y_cross, v_cross, kind, r_new):
    ts = 0.45
    w = through(K, r0, ts, [y_cross, v_cross])
    assert region_of(w[0], B) == r0
    r_end, x, _, st, ev = step(K, w)
    assert r_end == r_new
    assert ev.shape == (1, 4) and ev[0, 3] == kind
    assert ev[0, 1] == y_cross and ev[0, 2] == pytest.approx(v_cross, abs=1e-13)
    # the crossing time: the construction's and a brute-force bisection of the polynomial
    tb = bisect(lambda t: state(K, r0, w, t)[0] - y_cross, 0.0, 1.0)
    assert tb == pytest.approx(ts, abs=1e-13)
    assert ev[0, 0] == pytest.approx((K + tb) * P.h, abs=1e-14 * P.h + 1e-15 * K * P.h)
    assert st[ST_P] == (1 if kind == EV_ENTER_CONTACT else 0)
    assert st[ST_Q] == (1 if kind == EV_ENTER_BACK else 0)
    assert st[ST_GPLUS] == NO_TURNING_POINT  # no turning point in these steps
    # after the crossing the state follows the new region's solution
    w_new = through(K, r_new, tb, state(K, r0, w, tb))
    np.testing.assert_allclose(x, state(K, r_new, w_new, 1.0), rtol=0, atol=1e-13)
    check_end_and_stm(K, w)


def test_short_separation_leave_turn_and_reenter_in_one_step():
    """Contact -> free flight -> contact inside one step: the flight's minimum b - 1e-3 is a
    prescribed turning point; both crossings are roots of the free-flight polynomial."""
    k = int(np.argmax([affine(j, REGION_FREE, 0.5)[1][1] for j in range(P.n_steps)]))
    tm, delta = 0.5, 1e-3  # k: the step where free flight accelerates most
    wf = through(k, REGION_FREE, tm, [B - delta, 0.0])
    t1 = bisect(lambda t: state(k, REGION_FREE, wf, t)[0] - B, 0.0, tm)
    t2 = bisect(lambda t: state(k, REGION_FREE, wf, t)[0] - B, tm, 1.0)
    w = through(k, REGION_CONTACT, t1, state(k, REGION_FREE, wf, t1))
    assert region_of(w[0], B) == REGION_CONTACT
    r_end, x, _, st, ev = step(k, w)
    assert r_end == REGION_CONTACT
    assert ev[:, 3].tolist() == [EV_LEAVE_CONTACT, EV_TURNING, EV_ENTER_CONTACT]
    np.testing.assert_allclose(ev[:, 0], (k + np.array([t1, tm, t2])) * P.h, rtol=0, atol=1e-13)
    assert ev[1, 1] == pytest.approx(B - delta, abs=1e-13)
    assert st[ST_P] == 1 and st[ST_YMIN] == pytest.approx(B - delta, abs=1e-13)
    check_end_and_stm(k, w)


def _hidden_pair_start(eps):
    """Start of a contact step whose velocity is ``-eps`` at an interior velocity minimum (a pair
    of turning points close to theta = 0.5 when eps > 0, none when eps < 0)."""
    m = MODEL
    om, cb = m.Omega, m.cos_beta
    # the step where the forcing grows fastest (velocity minimum with a large curvature)
    k = int(np.argmin(np.sin(om * (np.arange(P.n_steps) + 0.5) * P.h + m.phi)))
    tau = (k + 0.5) * P.h
    force = m.Wm + m.We * om**2 * np.cos(om * tau + m.phi)
    y2 = -eps
    y1 = B + (force - 2 * m.zeta * cb * y2) / (cb * (1 + m.chi * np.cos(om * tau)))  # y2' = 0
    return k, through(k, REGION_CONTACT, 0.5, [y1, y2])


def test_hidden_pair_of_turning_points_is_caught_by_the_hermite_test():
    k, w = _hidden_pair_start(3e-3)
    pts = path(k, REGION_CONTACT, w)
    assert np.all(pts[:, 0] > B)
    assert w[1] > 0 and pts[-1, 1] > 0  # same velocity sign at both ends ...
    assert np.sum(np.diff(np.sign(pts[:, 1])) != 0) == 2  # ... and two sign changes inside
    end = state(k, REGION_CONTACT, w, 1.0)
    assert hermite_hides_turning(w[0], w[1], end[0], end[1], P.h)
    assert not stays_in_region(w[0], w[1], end[0], end[1], REGION_CONTACT, B, P.h)
    r_end, x, _, st, ev = step(k, w)
    assert r_end == REGION_CONTACT
    assert ev[:, 3].tolist() == [EV_TURNING, EV_TURNING]
    v = lambda t: state(k, REGION_CONTACT, w, t)[1]  # noqa: E731
    ta, tb = bisect(v, 0.0, 0.5), bisect(v, 0.5, 1.0)
    np.testing.assert_allclose(ev[:, 0], (k + np.array([ta, tb])) * P.h, rtol=0, atol=1e-13)
    y_tp = [state(k, REGION_CONTACT, w, t)[0] for t in (ta, tb)]
    np.testing.assert_allclose(ev[:, 1], y_tp, rtol=0, atol=1e-13)
    assert st[ST_YMAX] == pytest.approx(max(y_tp[0], x[0]), abs=1e-13)
    check_end_and_stm(k, w)


def test_no_hidden_pair_when_the_velocity_minimum_is_positive():
    k, w = _hidden_pair_start(-3e-3)
    end = state(k, REGION_CONTACT, w, 1.0)
    assert np.all(path(k, REGION_CONTACT, w)[:, 1] > 0)
    assert not hermite_hides_turning(w[0], w[1], end[0], end[1], P.h)
    r_end, x, _, st, ev = step(k, w)
    assert r_end == REGION_CONTACT and len(ev) == 0
    np.testing.assert_allclose(x, end, rtol=0, atol=1e-14)
    check_end_and_stm(k, w)


def test_stm_without_want_stm_is_left_alone():
    w = through(K, REGION_FREE, 0.45, [B, 0.3])
    jac0 = np.array([[2.0, 1.0], [0.5, 3.0]])
    x = w.copy()
    jac = jac0.copy()
    st = np.empty(N_STATS)
    reset_stats(st, x[0])
    resolve_step(P.coef, P.endmap, K, P.h, B, x, REGION_FREE, jac, False, st, np.zeros((0, 4)),
                 K * P.h)
    np.testing.assert_array_equal(jac, jac0)
    assert st[ST_NLOG] == 1  # counted although the log has no room
    # with want_stm the incoming Jacobian is left-multiplied by the step's matrix
    _, _, m_step, _, _ = step(K, w)
    x = w.copy()
    jac = jac0.copy()
    reset_stats(st, x[0])
    resolve_step(P.coef, P.endmap, K, P.h, B, x, REGION_FREE, jac, True, st, np.zeros((0, 4)),
                 K * P.h)
    np.testing.assert_allclose(jac, m_step @ jac0, rtol=1e-14, atol=1e-14)


# -- decisions at tangency ---------------------------------------------------------------------
def _grazing_start(k, r0, bnd, g, ts=0.5):
    """Start of step ``k`` in region ``r0`` whose solution has a turning point at ``bnd + g``
    at ``ts`` (the velocity is 0 there)."""
    return through(k, r0, ts, [bnd + g, 0.0])


ULP = np.spacing(B)
GRAZINGS = [  # (region of the extremum, the surface it grazes)
    (REGION_CONTACT, B), (REGION_FREE, B), (REGION_FREE, -B), (REGION_BACK, -B)]


@pytest.mark.parametrize("r0,bnd", GRAZINGS, ids=["contact-min", "free-max", "free-min",
                                                  "back-max"])
def test_grazing_extremum_within_rounding_is_one_turning_point_not_a_storm(r0, bnd):
    """A turning point within a few ulps of a surface, on either side of it: the computed
    extremum's side is rounding noise.  The kernel must take it as a grazing (one turning
    point, no crossing, no impact, the step ends in its region), never chatter, and end where
    an independent solve_ivp integration ends."""
    for k in range(0, P.n_steps, max(1, P.n_steps // 7)):
        for n_ulp in (-12, -5, -2, -1, 0, 1, 2, 5, 12):
            w = _grazing_start(k, r0, bnd, n_ulp * ULP)
            pts = path(k, r0, w)
            # the region's own solution moves away from the surface on both sides of ts
            if not (region_of(w[0], B) == r0 and region_of(pts[-1, 0], B) == r0):
                continue
            r_end, x, _, st, ev = step(k, w)
            assert r_end == r0, (k, n_ulp, ev)
            assert ev[:, 3].tolist() == [EV_TURNING], (k, n_ulp, ev)
            assert st[ST_P] == 0 and st[ST_Q] == 0
            assert abs(ev[0, 1] - bnd) <= 16 * ULP
            np.testing.assert_allclose(x, reference_end(k, w), rtol=0, atol=2e-11)


def test_excursion_beyond_the_tangency_tolerance_is_still_a_crossing_pair():
    """A 1e-10 dip out of contact (above the tolerance of about 2e-12 here) is resolved as
    before: leave, turn, re-enter, one impact."""
    k = K
    wf = _grazing_start(k, REGION_FREE, B, -1e-10)
    t1 = bisect(lambda t: state(k, REGION_FREE, wf, t)[0] - B, 0.0, 0.5)
    w = through(k, REGION_CONTACT, t1, state(k, REGION_FREE, wf, t1))
    r_end, x, _, st, ev = step(k, w)
    assert r_end == REGION_CONTACT
    assert ev[:, 3].tolist() == [EV_LEAVE_CONTACT, EV_TURNING, EV_ENTER_CONTACT]
    assert st[ST_P] == 1 and ev[1, 1] == pytest.approx(B - 1e-10, abs=1e-14)
    np.testing.assert_allclose(x, reference_end(k, w), rtol=0, atol=2e-11)


def test_chi0_grazing_orbit_at_b09_maps_without_chattering():
    """The chi = 0 permanent-contact orbit at the grazing of y1 = b (b = 0.9): its minimum
    lies 1 ulp below b.  The period map must not chatter and must agree with solve_ivp."""
    from geardyn.stroboscopic import map_orbit

    m = GearModel.seed_study(Omega=0.6959704705843224, b=0.9, chi=0.0)
    y0 = np.array([0.9010649999978849, -0.012853739923644298])
    y_end, _, st, _, _ = map_orbit(m, y0, 1, log_capacity=64)
    assert st[ST_STATUS] == 0 and st[ST_P] == 0   # status ok, the grazing is no impact

    def f(t, y):
        d = y[0] - m.b if y[0] > m.b else (y[0] + m.b if y[0] < -m.b else 0.0)
        return [y[1], m.Wm + m.We * m.Omega**2 * np.cos(m.Omega * t + m.phi)
                - 2 * m.zeta * m.cos_beta * y[1] - m.cos_beta * d]

    sol = solve_ivp(f, (0.0, m.period), y0, method="DOP853", rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(y_end, sol.y[:, -1], rtol=0, atol=1e-10)


@pytest.mark.parametrize("r0,bnd", GRAZINGS, ids=["contact-min", "free-max", "free-min",
                                                  "back-max"])
def test_step_ending_just_after_a_grazing_extremum_stays_in_its_region(r0, bnd):
    """The grazing extremum a few ulps beyond the surface, 1e-9 of a step before its end: the
    step end lies beyond the surface too (within the tangency tolerance), on its way back.
    It ends in its region with its turning points, no crossing, no impact."""
    seen = 0
    for k in range(0, P.n_steps, max(1, P.n_steps // 7)):
        for n_ulp in (-3, -1, 1, 3):
            w = _grazing_start(k, r0, bnd, n_ulp * ULP, ts=1.0 - 1e-9)
            if region_of(w[0], B) != r0:
                continue
            r_end, x, _, st, ev = step(k, w)
            seen += region_of(x[0], B) != r0
            assert r_end == r0, (k, n_ulp, ev)
            # turning points only (the construction may hold another one earlier in the step)
            assert np.all(ev[:, 3] == EV_TURNING) and np.min(np.abs(ev[:, 1] - bnd)) <= 16 * ULP
            assert st[ST_P] == 0 and st[ST_Q] == 0
            np.testing.assert_allclose(x, reference_end(k, w), rtol=0, atol=2e-11)
    assert seen > 0   # some step ends do lie beyond the surface
