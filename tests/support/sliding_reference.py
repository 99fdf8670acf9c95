"""An independent location of the crossing-sliding point of a forced oscillator with dry
friction and soft stops (spring beyond a clearance), nothing of geardyn:

    x'' + 2 zeta x' + x + k dz(x) + mu sign(x') = P cos(Omega t),
    dz(x) = x - gap (x > gap), x + gap (x < -gap), 0 otherwise.

The non-stop periodic orbit is found by Newton's method (``scipy.optimize.fsolve``) on the
period map integrated with ``solve_ivp`` (DOP853), one smooth piece at a time between its own
terminal events ``x' = 0`` and ``x = +-gap``.  At each reversal ``(t*, x*)`` reached from the side
``s = sign(x')`` the field it continues into has the acceleration
``a_new = P cos(Omega t*) - x* - k dz(x*) + s mu``; the crossing-sliding point is where
``-s a_new`` (the new side's rate away from ``x' = 0``) vanishes, located in ``mu`` by
bisection between friction levels with and without a crossing non-stop orbit."""

import math
import warnings

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve


def _dz(x, gap):
    return x - gap if x > gap else (x + gap if x < -gap else 0.0)


def period_map(y0, *, mu, P, Omega, zeta, k, gap, rtol=1e-13, atol=1e-14):
    """``(state after one period, reversals [(t, x, s)])`` of the non-stop motion from ``y0``
    (``x' != 0`` at the start)."""
    t, t_end = 0.0, 2.0 * math.pi / Omega
    z = np.array(y0, dtype=float)
    reversals = []
    while t < t_end:
        s = math.copysign(1.0, z[1]) if z[1] != 0.0 else -reversals[-1][2]
        zone = 1 if z[0] > gap else (-1 if z[0] < -gap else 0)

        def rhs(tt, zz, s=s, zone=zone):
            spring = k * (zz[0] - zone * gap) if zone else 0.0
            return [zz[1], P * math.cos(Omega * tt) - zz[0] - spring - 2 * zeta * zz[1] - s * mu]

        def rev(tt, zz):
            return zz[1]

        def edge(tt, zz, zone=zone):
            return zz[0] - (gap if zone >= 0 else -gap) if zone else (zz[0] - gap) * (zz[0] + gap)

        rev.terminal = edge.terminal = True
        rev.direction = -s
        sol = solve_ivp(rhs, (t, t_end), z, method="DOP853", rtol=rtol, atol=atol,
                        events=(rev, edge), first_step=1e-9)
        if sol.status != 1:
            return sol.y[:, -1].copy(), reversals
        which = 0 if len(sol.t_events[0]) else 1
        t = float(sol.t_events[which][0])
        z = sol.y_events[which][0].copy()
        if which == 0:
            z[1] = 0.0
            reversals.append((t, float(z[0]), s))
            if -s * _new_acceleration(t, z[0], s, mu, P, Omega, k, gap) <= 0.0:
                raise PastBoundary(f"the reversal at t = {t} points back (mu = {mu})")
            z[1] = -s * 1e-300   # continue on the other side (a crossing)
        else:
            z[0] = math.copysign(gap, z[0])
            z[0] = np.nextafter(z[0], math.copysign(math.inf, z[1]))  # into the zone ahead
    return z, reversals


class PastBoundary(Exception):
    """A reversal reached the sliding region: no non-stop motion at this friction level."""


def _new_acceleration(t, x, s, mu, P, Omega, k, gap):
    """The acceleration at a reversal ``(t, x)`` reached from the side ``s`` on the side it
    continues into (friction ``+s mu`` there, zero velocity)."""
    return P * math.cos(Omega * t) - x - k * _dz(x, gap) + s * mu


def crossing_rate(mu, guess, **p):
    """``min over reversals of -s a_new`` on the non-stop periodic orbit at ``mu``, and the
    orbit's start state."""
    def residual(y):
        return period_map(y, mu=mu, **p)[0] - y

    with warnings.catch_warnings():   # slow progress is judged by the residual below
        warnings.simplefilter("ignore", RuntimeWarning)
        y0 = fsolve(residual, guess, xtol=1e-13)
    _, revs = period_map(y0, mu=mu, **p)
    if np.max(np.abs(period_map(y0, mu=mu, **p)[0] - y0)) > 1e-10:
        raise PastBoundary(f"no non-stop periodic orbit found at mu = {mu}")
    rates = [-s * _new_acceleration(t, x, s, mu, p["P"], p["Omega"], p["k"], p["gap"])
             for t, x, s in revs]
    return min(rates), y0


def crossing_sliding_mu(lo, hi, guess, *, tol=1e-10, **p):
    """The friction level in ``(lo, hi)`` where the non-stop orbit's reversal reaches the
    boundary of the sliding region: secant estimates of the root of ``q(mu) = min(-s a_new)``
    from friction levels below it only (past the root there is no non-stop orbit, and close
    to it Newton's difference steps may leave it), each next level a thousandth of the
    remaining gap short of the estimate (halved back towards the last level where that is past
the root); the estimate once two successive ones agree to ``tol``."""
    y = np.array(guess, dtype=float)
    mu_a = lo
    q_a, y = crossing_rate(mu_a, y, **p)
    mu_b = lo + 1e-3 * (hi - lo)
    q_b, y = crossing_rate(mu_b, y, **p)
    last = math.inf
    for _ in range(50):
        est = mu_b - q_b * (mu_b - mu_a) / (q_b - q_a)
        if not lo < est < hi:
            raise ValueError(f"the secant estimate {est} left ({lo}, {hi})")
        if abs(est - last) <= tol:
            return est
        last = est
        target = est - 1e-3 * abs(est - mu_b)
        while True:   # past the root (q is not linear): back towards the last level below
            try:
                q_t, y_t = crossing_rate(target, y, **p)
                break
            except PastBoundary:
                target = 0.5 * (mu_b + target)
        mu_a, q_a, mu_b, q_b, y = mu_b, q_b, target, q_t, y_t
    raise RuntimeError("no convergence")
