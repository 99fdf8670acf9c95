"""Many periods: one trajectory with its event log (``orbit_map``), a dense trajectory
(``sample_trajectory``), a batch of trajectories in parallel (``strobe_batch``) and the Lyapunov
spectrum (``lyapunov_spectrum``); each allocates one workspace per trajectory (per chunk of
``BATCH_CHUNK`` trajectories in the batch).
"""

import math

import numpy as np
from numba import njit, prange

from .. import STEP_KERNEL
from .layout import BATCH_CHUNK, P_ENDMAP, P_HW, P_NORMALS, W_NO_TRACE, n_stats, st_nlog, st_status
from .period import reset_stats, run_period_ws, start_region
from .step import make_workspace


@njit(cache=True, error_model="numpy")
def orbit_map(P, y0, n_periods, want_stm, bound, log_capacity):
    """Map one state ``n_periods`` periods: ``(x_end, jac, st, log, poincare, region)``."""
    d = y0.shape[0]
    m = P[P_NORMALS].shape[0]
    x = y0.copy()
    jac = np.eye(d)
    st = np.empty(n_stats(m))
    reset_stats(P, st, x)
    log = np.zeros((max(log_capacity, 1), 4 + d))
    poincare = np.full((n_periods, d), np.nan)
    period = P[P_HW][0] * P[P_ENDMAP].shape[0]
    W = make_workspace(P, d)
    r = start_region(P, x, st)
    for j in range(n_periods):
        if r < 0:
            break
        r = run_period_ws(P, x, r, jac, want_stm, st, log, j * period, bound, W[W_NO_TRACE], W)
        if r < 0:
            break
        for a in range(d):
            poincare[j, a] = x[a]
    return x, jac, st, log[: min(int(st[st_nlog(m)]), log_capacity)], poincare, r


@njit(parallel=True, cache=True, error_model="numpy")
def strobe_batch(P, y0, n_periods, n_record, want_stm, bound):
    """Map every row of ``y0`` (n, d) ``n_periods`` periods in parallel: ``(y_end, poincare
    (n, n_record, d), monodromy (n, d, d), stats (n, n_stats))``; diverged or stopped
    trajectories keep their last state, unreached Poincaré points are NaN."""
    n = y0.shape[0]
    d = y0.shape[1]
    m = P[P_NORMALS].shape[0]
    ns = n_stats(m)
    y_end = np.empty((n, d))
    poincare = np.full((n, n_record, d), np.nan)
    mono = np.zeros((n, d, d))
    stats = np.empty((n, ns))
    first = n_periods - n_record
    n_chunks = (n + BATCH_CHUNK - 1) // BATCH_CHUNK
    for c in prange(n_chunks):
        # one set of arrays per chunk of trajectories (each trajectory starts them afresh)
        x = np.empty(d)
        jac = np.empty((d, d))
        st = np.empty(ns)
        log = np.empty((0, 4 + d))
        W = make_workspace(P, d)
        for t in range(c * BATCH_CHUNK, min(n, (c + 1) * BATCH_CHUNK)):
            run_batch_row(P, y0, t, n_periods, first, want_stm, bound, x, jac, st, log, W,
                          y_end, poincare, mono, stats)
    return y_end, poincare, mono, stats


@njit(error_model="numpy", **STEP_KERNEL)
def run_batch_row(P, y0, t, n_periods, first, want_stm, bound, x, jac, st, log, W, y_end,
                  poincare, mono, stats):
    """Row ``t`` of ``strobe_batch`` on the chunk's arrays ``x``, ``jac``, ``st``, ``W``."""
    d = y0.shape[1]
    ns = st.shape[0]
    for a in range(d):
        x[a] = y0[t, a]
        for b in range(d):
            jac[a, b] = 1.0 if a == b else 0.0
    reset_stats(P, st, x)
    r = start_region(P, x, st)
    for j in range(n_periods):
        if r < 0:
            break
        r = run_period_ws(P, x, r, jac, want_stm, st, log, 0.0, bound, W[W_NO_TRACE], W)
        if r < 0:
            break
        if j >= first:
            for a in range(d):
                poincare[t, j - first, a] = x[a]
    for a in range(d):
        y_end[t, a] = x[a]
        for b in range(d):
            mono[t, a, b] = jac[a, b]
    for a in range(ns):
        stats[t, a] = st[a]


@njit(cache=True, error_model="numpy")
def sample_trajectory(P, y0, n_periods, bound, log_capacity):
    """States at every grid point (n_periods * n_steps + 1, d), rows after ``n_done`` NaN."""
    d = y0.shape[0]
    m = P[P_NORMALS].shape[0]
    n_steps = P[P_ENDMAP].shape[0]
    states = np.full((n_periods * n_steps + 1, d), np.nan)
    x = y0.copy()
    jac = np.eye(d)
    st = np.empty(n_stats(m))
    reset_stats(P, st, x)
    log = np.zeros((max(log_capacity, 1), 4 + d))
    for a in range(d):
        states[0, a] = x[a]
    period = P[P_HW][0] * n_steps
    W = make_workspace(P, d)
    r = start_region(P, x, st)
    n_done = 0
    for j in range(n_periods):
        if r < 0:
            break
        trace = states[1 + j * n_steps: 1 + (j + 1) * n_steps]
        r = run_period_ws(P, x, r, jac, False, st, log, j * period, bound, trace, W)
        if r < 0:
            for i in range(n_steps):
                if np.isnan(trace[i, 0]):
                    break
                n_done += 1
            break
        n_done += n_steps
    return states, n_done, st, log[: min(int(st[st_nlog(m)]), log_capacity)]


@njit(cache=True, error_model="numpy")
def lyapunov_spectrum(P, y0, transient, periods, bound):
    """All d Lyapunov exponents (per unit tau) by QR of the exact per-period tangent maps after
    ``transient`` periods: ``(exponents, status)``."""
    d = y0.shape[0]
    m = P[P_NORMALS].shape[0]
    x = y0.copy()
    st = np.empty(n_stats(m))
    reset_stats(P, st, x)
    log = np.empty((0, 4 + d))
    period = P[P_HW][0] * P[P_ENDMAP].shape[0]
    jac = np.eye(d)
    W = make_workspace(P, d)
    r = start_region(P, x, st)
    for _ in range(transient):
        if r < 0:
            break
        r = run_period_ws(P, x, r, jac, False, st, log, 0.0, bound, W[W_NO_TRACE], W)
    sums = np.zeros(d)
    q = np.eye(d)
    for _ in range(periods):
        if r < 0:
            break
        jac = q.copy()
        r = run_period_ws(P, x, r, jac, True, st, log, 0.0, bound, W[W_NO_TRACE], W)
        if r < 0:
            break
        q, rr = np.linalg.qr(jac)
        for a in range(d):
            v = abs(rr[a, a])
            sums[a] += math.log(v) if v > 0.0 else -math.inf
            if rr[a, a] < 0.0:
                for b in range(d):
                    q[b, a] = -q[b, a]
    return sums / (periods * period), st[st_status(m)]

