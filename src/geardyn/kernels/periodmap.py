"""The stroboscopic (period-T) map: one trajectory, a batch in parallel, and dense sampling.

``advance_period`` is the primitive every other kernel (Lyapunov exponents, cell mapping,
bifurcation diagrams) composes: it advances one state over one excitation period, optionally
multiplying the state-transition matrix, and accumulates impact counts, extrema, grazing
distances and the event log.
"""

import numpy as np
from numba import njit, prange

from .layout import (
    N_STATS,
    NO_TURNING_POINT,
    ST_GMINUS,
    ST_GPLUS,
    ST_NLOG,
    ST_P,
    ST_Q,
    ST_STATUS,
    ST_YMAX,
    ST_YMIN,
    STATUS_DIVERGENT,
    STATUS_EVENT_OVERFLOW,
    STATUS_OK,
)
from .stepper import advance_step, region_of


@njit(cache=True)
def reset_stats(st, y1):
    """Initialise a statistics vector for a trajectory starting at displacement ``y1``."""
    st[ST_P] = 0.0
    st[ST_Q] = 0.0
    st[ST_YMIN] = y1
    st[ST_YMAX] = y1
    st[ST_GPLUS] = NO_TURNING_POINT
    st[ST_GMINUS] = NO_TURNING_POINT
    st[ST_NLOG] = 0.0
    st[ST_STATUS] = STATUS_OK


@njit(cache=True)
def advance_period(coef, endmap, h, b, x, r, jac, want_stm, st, log, tau0, bound):
    """Advance ``x`` (in place) over one period from region ``r``; returns the end region.

    On divergence (``|y1|`` or ``|y2|`` above ``bound``) or chattering the status is written
    into ``st[ST_STATUS]`` and -1 is returned; ``x`` then holds the last finite state.
    """
    n_steps = endmap.shape[0]
    for k in range(n_steps):
        r = advance_step(coef, endmap, k, h, b, x, r, jac, want_stm, st, log, tau0 + k * h)
        if r < 0:
            st[ST_STATUS] = STATUS_EVENT_OVERFLOW
            return -1
        if not (abs(x[0]) <= bound and abs(x[1]) <= bound):
            st[ST_STATUS] = STATUS_DIVERGENT
            return -1
    return r


@njit(cache=True)
def orbit_map(coef, endmap, h, b, y0, n_periods, want_stm, bound, log_capacity):
    """Map one state ``n_periods`` periods.

    Returns ``(x_end, jac, st, log, poincare)`` with ``poincare[j]`` the state after period
    ``j + 1``.  ``log`` holds up to ``log_capacity`` events (see ``layout``).
    """
    x = y0.copy()
    jac = np.eye(2)
    st = np.empty(N_STATS)
    reset_stats(st, x[0])
    log = np.zeros((max(log_capacity, 1), 4))
    poincare = np.full((n_periods, 2), np.nan)
    period = h * endmap.shape[0]
    r = region_of(x[0], b)
    for j in range(n_periods):
        r = advance_period(coef, endmap, h, b, x, r, jac, want_stm, st, log, j * period, bound)
        if r < 0:
            break
        poincare[j, 0] = x[0]
        poincare[j, 1] = x[1]
    return x, jac, st, log[: min(int(st[ST_NLOG]), log_capacity)], poincare


@njit(parallel=True, cache=True)
def strobe_batch(coef, endmap, h, b, y0, n_periods, n_record, want_stm, bound):
    """Map every row of ``y0`` (m x 2) over ``n_periods`` periods, in parallel.

    Returns ``(y_end, poincare, monodromy, stats)``: end states (m, 2); the states after each of
    the last ``n_record`` periods (m, n_record, 2); the product of all state-transition matrices
    (m, 2, 2; identity when not ``want_stm``); statistics (m, N_STATS) over all periods.
    Diverged trajectories keep their last finite state and carry ``STATUS_DIVERGENT``; their
    unreached Poincaré points are NaN.
    """
    m = y0.shape[0]
    y_end = np.empty((m, 2))
    poincare = np.full((m, n_record, 2), np.nan)
    mono = np.zeros((m, 2, 2))
    stats = np.empty((m, N_STATS))
    first_rec = n_periods - n_record
    for i in prange(m):
        x = np.empty(2)
        x[0] = y0[i, 0]
        x[1] = y0[i, 1]
        jac = np.eye(2)
        st = np.empty(N_STATS)
        log = np.empty((0, 4))
        reset_stats(st, x[0])
        r = region_of(x[0], b)
        for j in range(n_periods):
            r = advance_period(coef, endmap, h, b, x, r, jac, want_stm, st, log, 0.0, bound)
            if r < 0:
                break
            if j >= first_rec:
                poincare[i, j - first_rec, 0] = x[0]
                poincare[i, j - first_rec, 1] = x[1]
        y_end[i, 0] = x[0]
        y_end[i, 1] = x[1]
        for a in range(2):
            for c in range(2):
                mono[i, a, c] = jac[a, c]
        for a in range(N_STATS):
            stats[i, a] = st[a]
    return y_end, poincare, mono, stats


@njit(cache=True)
def sample_trajectory(coef, endmap, h, b, y0, n_periods, bound, log_capacity):
    """States at every grid point ``tau = j h`` (exact), for dense output on a fine grid.

    Returns ``(states, n_done, st, log)``; ``states`` has shape (n_periods * n_steps + 1, 2).
    """
    n_steps = endmap.shape[0]
    states = np.full((n_periods * n_steps + 1, 2), np.nan)
    x = y0.copy()
    jac = np.eye(2)
    st = np.empty(N_STATS)
    reset_stats(st, x[0])
    log = np.zeros((max(log_capacity, 1), 4))
    states[0, 0] = x[0]
    states[0, 1] = x[1]
    r = region_of(x[0], b)
    idx = 0
    for _ in range(n_periods):
        for k in range(n_steps):
            r = advance_step(coef, endmap, k, h, b, x, r, jac, False, st, log, idx * h)
            if r < 0:
                st[ST_STATUS] = STATUS_EVENT_OVERFLOW
                return states, idx, st, log[: min(int(st[ST_NLOG]), log_capacity)]
            idx += 1
            states[idx, 0] = x[0]
            states[idx, 1] = x[1]
            if not (abs(x[0]) <= bound and abs(x[1]) <= bound):
                st[ST_STATUS] = STATUS_DIVERGENT
                return states, idx, st, log[: min(int(st[ST_NLOG]), log_capacity)]
    return states, idx, st, log[: min(int(st[ST_NLOG]), log_capacity)]
