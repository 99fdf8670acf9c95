"""The stroboscopic (period-T) map: one trajectory, a batch in parallel, and dense sampling.

``advance_period`` is the primitive every other kernel (Lyapunov exponents, cell mapping,
bifurcation diagrams) composes: it advances one state over one excitation period, optionally
multiplying the state-transition matrix, and accumulates impact counts, extrema, grazing
distances and the event log.  ``advance_period_lean`` is the lean map mode for brute-force
work (diagrams, basins): bitwise the same states, tangent maps and impacts, with cheaper step
tests, no turning-point resolution and no extrema statistics (see ``run_steps_lean``).
"""

import numpy as np
from numba import njit, prange

from . import STEP_KERNEL
from .layout import (
    N_STATS,
    NO_TURNING_POINT,
    REGION_BACK,
    REGION_CONTACT,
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
from .stepper import (
    chord_bounds,
    chord_stays,
    lean_cross,
    lean_stays,
    region_of,
    resolve_step,
    stays_in_region,
)


@njit(**STEP_KERNEL)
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


@njit(**STEP_KERNEL)
def _load(x, jac, st):
    """The step loop's local scalars from the state, tangent-map and statistics arrays."""
    return x[0], x[1], jac[0, 0], jac[0, 1], jac[1, 0], jac[1, 1], st[ST_YMIN], st[ST_YMAX]


@njit(**STEP_KERNEL)
def _store(x, jac, st, x1, x2, j00, j01, j10, j11, ymin, ymax):
    """Write the step loop's local scalars back (inverse of ``_load``)."""
    x[0] = x1
    x[1] = x2
    jac[0, 0] = j00
    jac[0, 1] = j01
    jac[1, 0] = j10
    jac[1, 1] = j11
    st[ST_YMIN] = ymin
    st[ST_YMAX] = ymax


@njit(**STEP_KERNEL)
def run_steps(coef, endmap, h, b, x, r, jac, want_stm, st, log, tau0, bound, trace):
    """Advance ``x`` (in place) over the ``n_steps`` grid steps of one period from region ``r``.

    The common step is one exact affine map on local scalars; ``resolve_step`` handles steps
    with turning points or crossings.  When ``trace`` has ``n_steps`` rows, the state after each
    step is written into it.  Returns the end region, or -1 with ``st[ST_STATUS]`` set on
    divergence (``|y1|`` or ``|y2|`` above ``bound``; ``x`` keeps the last state) or chattering.
    """
    n_steps = endmap.shape[0]
    tracing = trace.shape[0] == n_steps
    x1, x2, j00, j01, j10, j11, ymin, ymax = _load(x, jac, st)
    for k in range(n_steps):
        e00 = endmap[k, r, 0, 0]
        e01 = endmap[k, r, 0, 1]
        e10 = endmap[k, r, 1, 0]
        e11 = endmap[k, r, 1, 1]
        n1 = e00 * x1 + e01 * x2 + endmap[k, r, 0, 2]
        n2 = e10 * x1 + e11 * x2 + endmap[k, r, 1, 2]
        if stays_in_region(x1, x2, n1, n2, r, b, h):
            x1 = n1
            x2 = n2
            if want_stm:
                a00 = e00 * j00 + e01 * j10
                a01 = e00 * j01 + e01 * j11
                j10 = e10 * j00 + e11 * j10
                j11 = e10 * j01 + e11 * j11
                j00 = a00
                j01 = a01
            if n1 < ymin:
                ymin = n1
            elif n1 > ymax:
                ymax = n1
        else:
            _store(x, jac, st, x1, x2, j00, j01, j10, j11, ymin, ymax)
            r = resolve_step(coef, endmap, k, h, b, x, r, jac, want_stm, st, log, tau0 + k * h)
            x1, x2, j00, j01, j10, j11, ymin, ymax = _load(x, jac, st)
            if r < 0:
                st[ST_STATUS] = STATUS_EVENT_OVERFLOW
                break
        if tracing:
            trace[k, 0] = x1
            trace[k, 1] = x2
        if not (abs(x1) <= bound and abs(x2) <= bound):
            st[ST_STATUS] = STATUS_DIVERGENT
            r = -1
            break
    _store(x, jac, st, x1, x2, j00, j01, j10, j11, ymin, ymax)
    return r


@njit(**STEP_KERNEL)
def advance_period(coef, endmap, h, b, x, r, jac, want_stm, st, log, tau0, bound):
    """Advance ``x`` (in place) over one period from region ``r``; returns the end region.

    ``jac`` is left-multiplied by the period's state-transition matrix when ``want_stm``.  On
    divergence (``|y1|`` or ``|y2|`` above ``bound``) or chattering the status is written into
    ``st[ST_STATUS]`` and -1 is returned; ``x`` then holds the last state reached.
    """
    return run_steps(coef, endmap, h, b, x, r, jac, want_stm, st, log, tau0, bound, jac[:0])


@njit(**STEP_KERNEL)
def run_steps_lean(coef, endmap, bounds, h, b, x, r, jac, want_stm, st, log, tau0, bound):
    """The lean map mode of ``run_steps`` (no trace): bitwise the same states, tangent maps,
    impacts (``ST_P``, ``ST_Q``), status and end region.  ``bounds`` is
    ``stepper.chord_bounds(coef)``.

    A step is taken as its affine map when ``stepper.chord_stays`` proves y1 stays in its
    region (no turning-point tests), else when the full map's fast-path test
    ``stays_in_region`` passes, else when ``stepper.lean_stays`` proves that y1 reaches no
    surface (a turning point that the full map would locate); a step with one crossing goes to
    ``stepper.lean_cross`` (the floating-point operations of ``resolve_step`` without its
    event loop) and every other step to ``resolve_step``.  Taking a step without a crossing as
    its affine map gives bitwise the full map's state, since its exact resolution only locates
    turning points, which leave the virtual state unchanged, and ends on the same ``endmap``
    evaluation.  The extrema statistics ``ST_YMIN``, ``ST_YMAX``, ``ST_GPLUS``, ``ST_GMINUS``
    and the turning points of the log are not meaningful (only partly accumulated).
    """
    n_steps = endmap.shape[0]
    x1 = x[0]
    x2 = x[1]
    j00 = jac[0, 0]
    j01 = jac[0, 1]
    j10 = jac[1, 0]
    j11 = jac[1, 1]
    for k in range(n_steps):
        e00 = endmap[k, r, 0, 0]
        e01 = endmap[k, r, 0, 1]
        e10 = endmap[k, r, 1, 0]
        e11 = endmap[k, r, 1, 1]
        n1 = e00 * x1 + e01 * x2 + endmap[k, r, 0, 2]
        n2 = e10 * x1 + e11 * x2 + endmap[k, r, 1, 2]
        if (chord_stays(bounds, k, r, x1, x2, n1, n2, b)
                or stays_in_region(x1, x2, n1, n2, r, b, h)
                or lean_stays(coef, k, r, x1, x2, n1, n2, h, b)):
            x1 = n1
            x2 = n2
            if want_stm:
                a00 = e00 * j00 + e01 * j10
                a01 = e00 * j01 + e01 * j11
                j10 = e10 * j00 + e11 * j10
                j11 = e10 * j01 + e11 * j11
                j00 = a00
                j01 = a01
        else:
            ok, rn, z1, z2, c00, c01, c10, c11 = lean_cross(coef, endmap, k, h, b, r, x1, x2,
                                                             n1, n2, want_stm, j00, j01, j10,
                                                             j11)
            if ok:
                if rn == REGION_CONTACT:
                    st[ST_P] += 1.0
                elif rn == REGION_BACK:
                    st[ST_Q] += 1.0
                st[ST_NLOG] += 1.0
                r = rn
                x1 = z1
                x2 = z2
                j00 = c00
                j01 = c01
                j10 = c10
                j11 = c11
            else:
                x[0] = x1
                x[1] = x2
                jac[0, 0] = j00
                jac[0, 1] = j01
                jac[1, 0] = j10
                jac[1, 1] = j11
                r = resolve_step(coef, endmap, k, h, b, x, r, jac, want_stm, st, log,
                                 tau0 + k * h)
                x1 = x[0]
                x2 = x[1]
                j00 = jac[0, 0]
                j01 = jac[0, 1]
                j10 = jac[1, 0]
                j11 = jac[1, 1]
                if r < 0:
                    st[ST_STATUS] = STATUS_EVENT_OVERFLOW
                    break
        if not (abs(x1) <= bound and abs(x2) <= bound):
            st[ST_STATUS] = STATUS_DIVERGENT
            r = -1
            break
    x[0] = x1
    x[1] = x2
    jac[0, 0] = j00
    jac[0, 1] = j01
    jac[1, 0] = j10
    jac[1, 1] = j11
    return r


@njit(**STEP_KERNEL)
def advance_period_lean(coef, endmap, bounds, h, b, x, r, jac, want_stm, st, log, tau0,
                        bound):
    """``advance_period`` in the lean map mode (``run_steps_lean``; ``bounds`` is
    ``stepper.chord_bounds(coef)``): bitwise the same states, tangent maps, impacts and
    status, no extrema statistics."""
    return run_steps_lean(coef, endmap, bounds, h, b, x, r, jac, want_stm, st, log, tau0,
                          bound)


@njit(**STEP_KERNEL)
def advance_period_mode(coef, endmap, bounds, h, b, x, r, jac, want_stm, st, log, tau0, bound,
                        lean):
    """``advance_period_lean`` when ``lean`` (``bounds`` from ``lean_bounds``), else
    ``advance_period`` (``bounds`` unused)."""
    if lean:
        return run_steps_lean(coef, endmap, bounds, h, b, x, r, jac, want_stm, st, log, tau0,
                              bound)
    return run_steps(coef, endmap, h, b, x, r, jac, want_stm, st, log, tau0, bound, jac[:0])


@njit(cache=True)
def lean_bounds(coef, lean):
    """``stepper.chord_bounds(coef)`` when ``lean`` (the table of the lean map mode), else an
    empty array of the same kind."""
    if lean:
        return chord_bounds(coef)
    return np.zeros((0, coef.shape[1], 3))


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
def strobe_batch(coef, endmap, h, b, y0, n_periods, n_record, want_stm, bound, lean=False):
    """Map every row of ``y0`` (m x 2) over ``n_periods`` periods, in parallel.

    Returns ``(y_end, poincare, monodromy, stats)``: end states (m, 2); the states after each of
    the last ``n_record`` periods (m, n_record, 2); the product of all state-transition matrices
    (m, 2, 2; identity when not ``want_stm``); statistics (m, N_STATS) over all periods.
    ``lean``: the lean map mode (see ``run_steps_lean``; the extrema statistics are then NaN).
    Diverged trajectories keep their last finite state and carry ``STATUS_DIVERGENT``; their
    unreached Poincaré points are NaN.
    """
    m = y0.shape[0]
    y_end = np.empty((m, 2))
    poincare = np.full((m, n_record, 2), np.nan)
    mono = np.zeros((m, 2, 2))
    stats = np.empty((m, N_STATS))
    first_rec = n_periods - n_record
    bounds = lean_bounds(coef, lean)
    # rows in chunks (one set of work arrays per chunk: their allocation cost about as much as
    # a one-period map), small enough for every thread to get work
    chunk = max(1, min(64, m // 16))
    for ch in prange((m + chunk - 1) // chunk):
        x = np.empty(2)
        jac = np.empty((2, 2))
        st = np.empty(N_STATS)
        log = np.empty((0, 4))
        for i in range(ch * chunk, min(m, (ch + 1) * chunk)):
            x[0] = y0[i, 0]
            x[1] = y0[i, 1]
            jac[0, 0] = 1.0
            jac[0, 1] = 0.0
            jac[1, 0] = 0.0
            jac[1, 1] = 1.0
            reset_stats(st, x[0])
            r = region_of(x[0], b)
            for j in range(n_periods):
                r = advance_period_mode(coef, endmap, bounds, h, b, x, r, jac, want_stm, st,
                                        log, 0.0, bound, lean)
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
            if lean:
                for a in (ST_YMIN, ST_YMAX, ST_GPLUS, ST_GMINUS):
                    st[a] = np.nan
            for a in range(N_STATS):
                stats[i, a] = st[a]
    return y_end, poincare, mono, stats


@njit(cache=True)
def sample_trajectory(coef, endmap, h, b, y0, n_periods, bound, log_capacity):
    """States at every grid point ``tau = j h`` (exact), for dense output on a fine grid.

    Returns ``(states, n_done, st, log)``; ``states`` has shape (n_periods * n_steps + 1, 2)
    and rows after ``n_done`` are NaN when the run stopped early (divergence, chattering).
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
    period = h * n_steps
    n_done = 0
    for j in range(n_periods):
        trace = states[1 + j * n_steps: 1 + (j + 1) * n_steps]
        r = run_steps(coef, endmap, h, b, x, r, jac, False, st, log, j * period, bound, trace)
        if r < 0:
            # count the rows written before the stop
            for i in range(n_steps):
                if np.isnan(trace[i, 0]):
                    break
                n_done += 1
            break
        n_done += n_steps
    return states, n_done, st, log[: min(int(st[ST_NLOG]), log_capacity)]
