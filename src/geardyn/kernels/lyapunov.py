"""Lyapunov exponents of the stroboscopic map from the exact tangent dynamics.

The vector field of the gear model is continuous across the switching surfaces ``y1 = +-b``
(only its Jacobian jumps), so the saltation matrix at a transversal crossing is the identity and
the per-period state-transition matrix that ``advance_period`` accumulates -- the product of the
regions' flow Jacobians between exactly located crossings -- is the exact Jacobian of the
period map.  The exponents follow from the classical QR (Benettin / Shimada-Nagashima)
renormalisation: with an orthonormal frame ``Q_k``, ``M_k Q_k = Q_{k+1} R_{k+1}`` and
``lambda_i = sum_k log |R_k[i, i]| / (N T)`` (per unit of dimensionless time ``tau``).

``advance_period`` left-multiplies ``jac`` by the period's state-transition matrix; starting
from the identity it gives ``M_k``, and ``advance_frame`` forms ``M_k Q_k`` and renormalises.

Every kernel here takes the propagator tables first (``coef, endmap, h, b``, see
``geardyn.stroboscopic.Propagators.args``), keeps Python out of the step loop and stores no
trajectory.
"""

import math

import numpy as np
from numba import njit, prange

from . import STEP_KERNEL
from .layout import N_STATS, ST_P, ST_Q, ST_STATUS, STATUS_OK
from .periodmap import advance_period, reset_stats
from .stepper import region_of


@njit(**STEP_KERNEL)
def qr_renormalise(a, q):
    """Gram-Schmidt QR of the 2x2 matrix ``a``: writes the orthonormal factor into ``q`` and
    returns ``(log|R00|, log|R11|)``.  A column collapsed to zero returns ``-inf``."""
    c00 = a[0, 0]
    c10 = a[1, 0]
    r00 = math.sqrt(c00 * c00 + c10 * c10)
    if r00 == 0.0:
        q[0, 0] = 1.0
        q[1, 0] = 0.0
        q[0, 1] = 0.0
        q[1, 1] = 1.0
        return -math.inf, -math.inf
    u0 = c00 / r00
    u1 = c10 / r00
    r01 = u0 * a[0, 1] + u1 * a[1, 1]
    v0 = a[0, 1] - r01 * u0
    v1 = a[1, 1] - r01 * u1
    # one re-orthogonalisation pass (classical Gram-Schmidt twice is as good as Householder)
    corr = u0 * v0 + u1 * v1
    v0 -= corr * u0
    v1 -= corr * u1
    r11 = math.sqrt(v0 * v0 + v1 * v1)
    q[0, 0] = u0
    q[1, 0] = u1
    if r11 == 0.0:
        q[0, 1] = -u1
        q[1, 1] = u0
        return math.log(r00), -math.inf
    q[0, 1] = v0 / r11
    q[1, 1] = v1 / r11
    return math.log(r00), math.log(r11)


@njit(**STEP_KERNEL)
def advance_frame(jac, q, m00, m01, m10, m11):
    """One exponent step: ``jac = M q`` for the period's state-transition matrix
    ``M = [[m00, m01], [m10, m11]]`` and the frame ``q``, then its QR renormalisation into
    ``q``; returns ``(log|R00|, log|R11|)``.  The one implementation of the QR exponent step:
    ``lyapunov_window`` (and through it ``lyapunov_run``, ``invariant.lyapunov_batch``) and the
    diagram engine ``sweep.run_row`` (which reuses a settled cycle's matrices) call it."""
    jac[0, 0] = m00 * q[0, 0] + m01 * q[1, 0]
    jac[0, 1] = m00 * q[0, 1] + m01 * q[1, 1]
    jac[1, 0] = m10 * q[0, 0] + m11 * q[1, 0]
    jac[1, 1] = m10 * q[0, 1] + m11 * q[1, 1]
    return qr_renormalise(jac, q)


@njit(cache=True)
def lyapunov_window(coef, endmap, h, b, y0, q0, n_transient, n_periods, stride, bound):
    """Both exponents of the trajectory from ``y0`` after ``n_transient`` periods, from the
    orthonormal initial frame ``q0`` (2x2; its first column is the tangent vector whose growth
    gives the largest exponent).  The one implementation of the QR exponents of a trajectory:
    ``lyapunov_run`` (frame = identity) and ``invariant.lyapunov_batch`` use it.

    Returns ``(sums (2,), n_done, history (n_periods // stride, 2), x_end (2,), status, p, q)``:
    ``sums`` are the accumulated ``log|R_ii|`` over the ``n_done`` periods of the averaging
    window (divide by ``n_done T`` for the exponents); ``history[i]`` holds the running
    exponents (per unit tau) after ``(i + 1) stride`` periods (NaN where not reached).  ``p`` and
    ``q`` count impacts over the averaging window.
    """
    period = h * endmap.shape[0]
    x = y0.copy()
    st = np.empty(N_STATS)
    log = np.empty((0, 4))
    jac = np.eye(2)
    q = q0.copy()
    sums = np.zeros(2)
    n_hist = n_periods // stride
    hist = np.full((n_hist, 2), np.nan)
    reset_stats(st, x[0])
    r = region_of(x[0], b)
    for _ in range(n_transient):
        r = advance_period(coef, endmap, h, b, x, r, jac, False, st, log, 0.0, bound)
        if r < 0:
            return sums, 0, hist, x, int(st[ST_STATUS]), 0, 0
    reset_stats(st, x[0])
    n_done = 0
    for j in range(n_periods):
        jac[0, 0] = 1.0
        jac[0, 1] = 0.0
        jac[1, 0] = 0.0
        jac[1, 1] = 1.0
        r = advance_period(coef, endmap, h, b, x, r, jac, True, st, log, 0.0, bound)
        if r < 0:
            break
        l0, l1 = advance_frame(jac, q, jac[0, 0], jac[0, 1], jac[1, 0], jac[1, 1])
        sums[0] += l0
        sums[1] += l1
        n_done = j + 1
        if n_done % stride == 0:
            i = n_done // stride - 1
            hist[i, 0] = sums[0] / (n_done * period)
            hist[i, 1] = sums[1] / (n_done * period)
    return sums, n_done, hist, x, int(st[ST_STATUS]), int(st[ST_P]), int(st[ST_Q])


@njit(cache=True)
def lyapunov_run(coef, endmap, h, b, y0, n_transient, n_periods, stride, bound):
    """``lyapunov_window`` from the identity frame (see there for the returned tuple)."""
    return lyapunov_window(coef, endmap, h, b, y0, np.eye(2), n_transient, n_periods, stride,
                           bound)


@njit(parallel=True, cache=True)
def lyapunov_batch(coef, endmap, h, b, y0, n_transient, n_periods, bound):
    """``lyapunov_run`` for every row of ``y0`` (m x 2) in parallel, without history.

    Returns ``(exponents (m, 2) per unit tau, in QR order, n_done (m,), status (m,))``.
    """
    m = y0.shape[0]
    period = h * endmap.shape[0]
    out = np.full((m, 2), np.nan)
    n_done = np.zeros(m, dtype=np.int64)
    status = np.zeros(m, dtype=np.int64)
    for i in prange(m):
        sums, nd, _h, _x, s, _p, _q = lyapunov_run(coef, endmap, h, b, y0[i], n_transient,
                                                   n_periods, n_periods + 1, bound)
        n_done[i] = nd
        status[i] = s
        if nd > 0:
            out[i, 0] = sums[0] / (nd * period)
            out[i, 1] = sums[1] / (nd * period)
    return out, n_done, status


@njit(cache=True)
def two_trajectory_lle(coef, endmap, h, b, y0, d0, n_transient, n_periods, bound):
    """Largest exponent from two nearby trajectories (Benettin's original method).

    A companion state at distance ``d0`` is carried along the reference trajectory with the
    *nonlinear* map and pulled back to distance ``d0`` along the separation after every period.
    Independent of the tangent dynamics, hence a check on them.  Returns
    ``(lle per unit tau, n_done, status)``.
    """
    period = h * endmap.shape[0]
    x = y0.copy()
    st = np.empty(N_STATS)
    st2 = np.empty(N_STATS)
    log = np.empty((0, 4))
    jac = np.eye(2)
    reset_stats(st, x[0])
    r = region_of(x[0], b)
    for _ in range(n_transient):
        r = advance_period(coef, endmap, h, b, x, r, jac, False, st, log, 0.0, bound)
        if r < 0:
            return math.nan, 0, int(st[ST_STATUS])
    xp = np.empty(2)
    xp[0] = x[0] + d0 * math.sqrt(0.5)
    xp[1] = x[1] + d0 * math.sqrt(0.5)
    reset_stats(st2, xp[0])
    rp = region_of(xp[0], b)
    total = 0.0
    n_done = 0
    for j in range(n_periods):
        r = advance_period(coef, endmap, h, b, x, r, jac, False, st, log, 0.0, bound)
        rp = advance_period(coef, endmap, h, b, xp, rp, jac, False, st2, log, 0.0, bound)
        if r < 0 or rp < 0:
            break
        d1 = xp[0] - x[0]
        d2 = xp[1] - x[1]
        d = math.sqrt(d1 * d1 + d2 * d2)
        if d == 0.0:
            return -math.inf, j + 1, STATUS_OK
        total += math.log(d / d0)
        xp[0] = x[0] + d1 * (d0 / d)
        xp[1] = x[1] + d2 * (d0 / d)
        rp = region_of(xp[0], b)
        n_done = j + 1
    status = int(st[ST_STATUS]) if st[ST_STATUS] != STATUS_OK else int(st2[ST_STATUS])
    if n_done == 0:
        return math.nan, 0, status
    return total / (n_done * period), n_done, status
