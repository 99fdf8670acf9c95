"""Multi-initial-condition runs over many parameter values: the engine of bifurcation diagrams.

One call advances a batch of *tasks* in parallel (``prange`` over tasks).  A task is a chain of
*rows*; a row is one (parameter value, run) record.  A grid run is a chain of length one; a
parameter sweep is a chain over consecutive values, each row starting from the previous row's
final state.  Every row does, at its parameter value:

1. a transient of ``n_transient`` periods without the state-transition matrix.  With
   ``settle_tol > 0`` the transient stops early once the state repeats with some period
   ``n <= n_max`` over two consecutive cycles to ``settle_tol (1 + |x|)``; it is then advanced
   ``(remaining mod n)`` further periods so that the recorded window starts in the same cycle
   phase as the full transient would;
2. a window of ``max(n_record, n_lle)`` periods: the Poincare points of the first ``n_record``
   are recorded, the first ``n_lle`` carry the tangent dynamics with QR renormalisation each
   period (``lyapunov.advance_frame``, the exponent step of every Lyapunov kernel).  Once
   recording is over and the run has settled on an n-cycle, the remaining exponent periods
   reuse the cycle's per-period state-transition matrices (the tangent dynamics of a periodic
   orbit are periodic), and the state is advanced
   ``(remaining mod n)`` periods so that the final state has the phase of the full window;
3. reduction on the fly: period detection on the recorded points (smallest ``n <= n_max``
   with ``max_j |x_{j+n} - x_j|_inf <= period_tol (1 + scale)``), impacts ``p, q`` over the
   detected cycle (over the whole recorded window when aperiodic), ``y1`` extrema, the two
   exponents and the number of periods integrated.  With ``lean`` the map runs in its lean mode
   (``periodmap.run_steps``): the same points, impacts and exponents, no ``y1`` extrema (NaN).

Rows that diverge (or chatter) keep NaN points; the chain continues from the task's reset
state (a sweep's first start state).  Tasks are independent, so the result of a row does not
depend on which other tasks share the call: the basis of bit-identical resumption.

Tables of many parameter values are concatenated along the step axis (``coef``, ``endmap``);
value ``v`` uses the slice ``offs[v] : offs[v] + nst[v]`` with step ``hs[v]`` and half backlash
``bs[v]``.
"""

import math

import numpy as np
from numba import njit, prange

from . import STEP_KERNEL
from .layout import N_STATS, ST_P, ST_Q, ST_STATUS, ST_YMAX, ST_YMIN, STATUS_OK
from .lyapunov import advance_frame
from .periodmap import advance_period_mode, lean_bounds, reset_stats
from .stepper import region_of

# per-row integer outputs (iout columns)
IO_PERIOD, IO_P, IO_Q, IO_STATUS, IO_SETTLED, IO_WORK, IO_NLLE = 0, 1, 2, 3, 4, 5, 6
N_IOUT = 7
# per-row float outputs (fout columns)
FO_LLE, FO_LE2, FO_YMIN, FO_YMAX, FO_X1, FO_X2 = 0, 1, 2, 3, 4, 5
N_FOUT = 6


@njit(**STEP_KERNEL)
def _cycle_at(ring, j, n_max, tol):
    """Smallest ``n <= n_max`` with ``x_j ~ x_{j-n} ~ x_{j-2n}`` (ring of ``2 n_max + 1``
    states indexed mod its length), or 0."""
    size = ring.shape[0]
    a = j % size
    x0 = ring[a, 0]
    x1 = ring[a, 1]
    t = tol * (1.0 + max(abs(x0), abs(x1)))
    for n in range(1, n_max + 1):
        if j < 2 * n:
            break
        c = (j - n) % size
        if abs(ring[c, 0] - x0) <= t and abs(ring[c, 1] - x1) <= t:
            d = (j - 2 * n) % size
            if abs(ring[d, 0] - ring[c, 0]) <= t and abs(ring[d, 1] - ring[c, 1]) <= t:
                return n
    return 0


@njit(**STEP_KERNEL)
def detect_period(pts, n_max, tol):
    """Smallest ``n <= n_max`` such that the recorded points repeat with period n to
    ``tol (1 + max|pts|)``; 0 when none (or any point is not finite)."""
    m = pts.shape[0]
    scale = 0.0
    for j in range(m):
        for c in range(2):
            v = pts[j, c]
            if not math.isfinite(v):
                return 0
            scale = max(scale, abs(v))
    t = tol * (1.0 + scale)
    for n in range(1, min(n_max, m - 1) + 1):
        ok = True
        for j in range(m - n):
            if abs(pts[j + n, 0] - pts[j, 0]) > t or abs(pts[j + n, 1] - pts[j, 1]) > t:
                ok = False
                break
        if ok:
            return _converging_divisor(pts, n)
    return 0


@njit(**STEP_KERNEL)
def _converging_divisor(pts, n):
    """``n`` or its smallest divisor ``d`` whose residual ``|x_{j+d} - x_j|`` clearly decays
    over the window: a slowly converging d-cycle (a multiplier near -1, next to a period
    doubling) closes with period 2d to tolerance before it closes with period d."""
    m = pts.shape[0]
    for d in range(1, n):
        if n % d != 0:
            continue
        q = (m - d) // 4
        if q < n:  # both quarter windows must cover a whole n-cycle
            continue
        first = 0.0
        last = 0.0
        for j in range(q):
            first = max(first, abs(pts[j + d, 0] - pts[j, 0]), abs(pts[j + d, 1] - pts[j, 1]))
            k = m - d - q + j
            last = max(last, abs(pts[k + d, 0] - pts[k, 0]), abs(pts[k + d, 1] - pts[k, 1]))
        if last < 0.8 * first:
            return d
    return n


@njit(**STEP_KERNEL)
def _advance_periods(coef, endmap, bounds, h, b, x, r, jac, st, log, bound, n, lean):
    """Advance ``x`` over up to ``n`` periods (stopping on failure); returns
    ``(region, periods done)`` -- used to phase-align a settled cycle with the full window."""
    done = 0
    for _ in range(n):
        r = advance_period_mode(coef, endmap, bounds, h, b, x, r, jac, False, st, log, 0.0,
                                bound, lean)
        done += 1
        if r < 0:
            break
    return r, done


@njit(cache=True)
def run_row(coef, endmap, bounds, h, b, x, n_transient, n_record, n_lle, settle_tol,
            period_tol, n_max, bound, pts, iout, fout, ring, ring_m, imp, lean):
    """One row (see the module docstring).  ``x`` (2,) is the start state, advanced in place
    to the final state; ``pts`` (n_record, 2), ``iout`` (N_IOUT,), ``fout`` (N_FOUT,) receive the
    results; ``ring`` (2 n_max + 1, 2), ``ring_m`` (n_max, 4), ``imp`` (n_record, 2) are
    scratch.  ``lean``: the lean map mode (``periodmap.advance_period_lean`` with the chord
    table ``bounds`` of ``coef``; the same points, impacts and exponents; ``FO_YMIN`` /
    ``FO_YMAX`` are then NaN)."""
    period = h * endmap.shape[0]
    st = np.empty(N_STATS)
    log = np.empty((0, 4))
    jac = np.eye(2)
    q = np.eye(2)
    work = 0
    for j in range(n_record):
        pts[j, 0] = math.nan
        pts[j, 1] = math.nan
    iout[IO_PERIOD] = 0
    iout[IO_P] = 0
    iout[IO_Q] = 0
    iout[IO_NLLE] = 0
    fout[FO_LLE] = math.nan
    fout[FO_LE2] = math.nan
    fout[FO_YMIN] = math.nan
    fout[FO_YMAX] = math.nan
    size = ring.shape[0]
    reset_stats(st, x[0])
    r = region_of(x[0], b)
    # -- 1. transient -----------------------------------------------------------------------
    ring[0, 0] = x[0]
    ring[0, 1] = x[1]
    settled = n_transient
    j = 0
    while j < n_transient:
        r = advance_period_mode(coef, endmap, bounds, h, b, x, r, jac, False, st, log, 0.0,
                                bound, lean)
        work += 1
        j += 1
        if r < 0:
            break
        if settle_tol > 0.0:
            ring[j % size, 0] = x[0]
            ring[j % size, 1] = x[1]
            n = _cycle_at(ring, j, n_max, settle_tol)
            if n > 0:
                settled = j
                extra = (n_transient - j) % n
                r, done = _advance_periods(coef, endmap, bounds, h, b, x, r, jac, st, log, bound,
                                           extra, lean)
                work += done
                break
    iout[IO_SETTLED] = settled
    if r < 0:
        iout[IO_STATUS] = int(st[ST_STATUS])
        iout[IO_WORK] = work
        fout[FO_X1] = x[0]
        fout[FO_X2] = x[1]
        return
    # -- 2. recorded / exponent window ------------------------------------------------------
    reset_stats(st, x[0])
    n_window = max(n_record, n_lle)
    s0 = 0.0
    s1 = 0.0
    ring[0, 0] = x[0]
    ring[0, 1] = x[1]
    k = 0
    n_lle_done = 0
    while k < n_window:
        p_before = st[ST_P]
        q_before = st[ST_Q]
        stm = k < n_lle
        if stm:
            jac[0, 0] = 1.0
            jac[0, 1] = 0.0
            jac[1, 0] = 0.0
            jac[1, 1] = 1.0
        r = advance_period_mode(coef, endmap, bounds, h, b, x, r, jac, stm, st, log, 0.0, bound,
                                lean)
        work += 1
        if r < 0:
            break
        if stm:
            slot = k % ring_m.shape[0]
            ring_m[slot, 0] = jac[0, 0]
            ring_m[slot, 1] = jac[0, 1]
            ring_m[slot, 2] = jac[1, 0]
            ring_m[slot, 3] = jac[1, 1]
            l0, l1 = advance_frame(jac, q, jac[0, 0], jac[0, 1], jac[1, 0], jac[1, 1])
            s0 += l0
            s1 += l1
            n_lle_done = k + 1
        if k < n_record:
            pts[k, 0] = x[0]
            pts[k, 1] = x[1]
            imp[k, 0] = st[ST_P] - p_before
            imp[k, 1] = st[ST_Q] - q_before
        k += 1
        ring[k % size, 0] = x[0]
        ring[k % size, 1] = x[1]
        # shortcut of the exponent window on a settled cycle (recording finished)
        if settle_tol > 0.0 and k >= n_record and k < n_lle:
            n = _cycle_at(ring, k, n_max, settle_tol)
            if n > 0:
                nm = ring_m.shape[0]
                for kk in range(k, n_lle):
                    src = (kk - n) % nm
                    dst = kk % nm
                    m00 = ring_m[src, 0]
                    m01 = ring_m[src, 1]
                    m10 = ring_m[src, 2]
                    m11 = ring_m[src, 3]
                    ring_m[dst, 0] = m00
                    ring_m[dst, 1] = m01
                    ring_m[dst, 2] = m10
                    ring_m[dst, 3] = m11
                    l0, l1 = advance_frame(jac, q, m00, m01, m10, m11)
                    s0 += l0
                    s1 += l1
                n_lle_done = n_lle
                extra = (n_window - k) % n
                r, done = _advance_periods(coef, endmap, bounds, h, b, x, r, jac, st, log, bound,
                                           extra, lean)
                work += done
                break
    iout[IO_WORK] = work
    fout[FO_X1] = x[0]
    fout[FO_X2] = x[1]
    if r < 0:
        iout[IO_STATUS] = int(st[ST_STATUS])
        for jj in range(n_record):
            pts[jj, 0] = math.nan
            pts[jj, 1] = math.nan
        return
    iout[IO_STATUS] = STATUS_OK
    iout[IO_NLLE] = n_lle_done
    if n_lle_done > 0:
        fout[FO_LLE] = s0 / (n_lle_done * period)
        fout[FO_LE2] = s1 / (n_lle_done * period)
    if not lean:
        fout[FO_YMIN] = st[ST_YMIN]
        fout[FO_YMAX] = st[ST_YMAX]
    n = detect_period(pts, n_max, period_tol)
    iout[IO_PERIOD] = n
    first = n_record - n if n > 0 else 0
    pp = 0.0
    qq = 0.0
    for jj in range(first, n_record):
        pp += imp[jj, 0]
        qq += imp[jj, 1]
    iout[IO_P] = int(pp)
    iout[IO_Q] = int(qq)


@njit(parallel=True, cache=True)
def run_tasks(coef, endmap, offs, nst, hs, bs, rows_value, task_first, task_len, task_y0,
              task_reset, task_nlle, n_transient, n_record, settle_tol, period_tol, n_max,
              bound, lean=False):
    """Run every task (chain of rows) in parallel; see the module docstring.

    ``rows_value[i]`` is the table index of row ``i``; task ``t`` owns rows
    ``task_first[t] : task_first[t] + task_len[t]`` in chain order, starts from ``task_y0[t]``
    and computes exponents over ``task_nlle[t]`` periods per row; after a divergent row the
    chain continues from ``task_reset[t]``.  ``lean``: the lean map mode (see ``run_row``).

    Returns ``(pts (rows, n_record, 2), iout (rows, N_IOUT) int64, fout (rows, N_FOUT))``.
    """
    n_rows = rows_value.shape[0]
    pts = np.full((n_rows, n_record, 2), np.nan)
    iout = np.zeros((n_rows, N_IOUT), dtype=np.int64)
    fout = np.full((n_rows, N_FOUT), np.nan)
    n_tasks = task_first.shape[0]
    bounds = lean_bounds(coef, lean)
    for t in prange(n_tasks):
        ring = np.empty((2 * n_max + 1, 2))
        ring_m = np.empty((n_max, 4))
        imp = np.zeros((n_record, 2))
        x = np.empty(2)
        x[0] = task_y0[t, 0]
        x[1] = task_y0[t, 1]
        for i in range(task_first[t], task_first[t] + task_len[t]):
            v = rows_value[i]
            o = offs[v]
            n = nst[v]
            run_row(coef[o:o + n], endmap[o:o + n], bounds[o:o + n], hs[v], bs[v], x,
                    n_transient, n_record, task_nlle[t], settle_tol, period_tol, n_max, bound,
                    pts[i], iout[i], fout[i], ring, ring_m, imp, lean)
            if iout[i, IO_STATUS] != STATUS_OK:
                x[0] = task_reset[t, 0]
                x[1] = task_reset[t, 1]
    return pts, iout, fout
