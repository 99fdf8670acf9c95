"""One period of the exact flow on the grid: the affine step where it is exact, ``turning_step``
where only the surfaces of one normal turn, ``resolve_step_ws`` for every other step.
"""

from numba import njit

from .. import STEP_KERNEL
from ..stepper import hermite_vertex
from .layout import (
    NO_TURNING_POINT,
    P_ENDMAP,
    P_FIRST,
    P_HW,
    P_NORMALS,
    P_OFFSETS,
    P_RATES,
    P_SIGNS,
    P_STICK_OF,
    P_UNIQUE,
    STATUS_DIVERGENT,
    STATUS_EVENT_OVERFLOW,
    STATUS_FORBIDDEN,
    STATUS_SLIDING_UNSUPPORTED,
    W_JT,
    W_PV,
    W_XN,
    st_graze,
    st_run,
    st_smax,
    st_smin,
    st_status,
)
from .step import make_workspace, resolve_step_ws, turning_step
from .surfaces import outside, region_of, surface_value


@njit(cache=True, error_model="numpy")
def reset_stats(P, st, x):
    """Start a statistics window at state ``x``."""
    normals = P[P_NORMALS]
    m = normals.shape[0]
    st[:] = 0.0
    st[st_run(m)] = -1.0
    for i in range(m):
        s = surface_value(normals, P[P_OFFSETS], i, x)
        st[st_smin(m, i)] = s
        st[st_smax(m, i)] = s
        st[st_graze(m, i)] = NO_TURNING_POINT


@njit(cache=True, error_model="numpy")
def start_region(P, x, st):
    r = region_of(P, x)
    if r < 0:
        st[st_status(P[P_NORMALS].shape[0])] = STATUS_FORBIDDEN
    return r


@njit(cache=True, error_model="numpy")
def run_period(P, x, r, jac, want_stm, st, log, tau0, bound, trace):
    """``run_period_ws`` with a fresh workspace."""
    return run_period_ws(P, x, r, jac, want_stm, st, log, tau0, bound, trace,
                         make_workspace(P, x.shape[0]))


@njit(error_model="numpy", **STEP_KERNEL)
def run_period_ws(P, x, r, jac, want_stm, st, log, tau0, bound, trace, W):
    """Advance ``x`` (in place) over one period from region ``r``; returns the end region or -1
    with the status in the statistics (divergence beyond ``bound``, event overflow, an
    undeclared region).  When ``trace`` has n_steps rows the state after each step goes there.
    ``W`` is the trajectory's workspace (``make_workspace``)."""
    endmap = P[P_ENDMAP]
    rates = P[P_RATES]
    normals = P[P_NORMALS]
    offsets = P[P_OFFSETS]
    signs = P[P_SIGNS]
    stick_of = P[P_STICK_OF]
    h = P[P_HW][0]
    twin = P[P_FIRST]
    unique_of = P[P_UNIQUE]
    n_steps = endmap.shape[0]
    d = x.shape[0]
    m = normals.shape[0]
    tracing = trace.shape[0] == n_steps
    # a step where only the surfaces of one normal turn is handled by turning_step when no
    # event log is kept (with a log, resolve_step_ws records the turning point's state)
    quick_turning = log.shape[0] == 0
    xn = W[W_XN]
    jt = W[W_JT]
    pv = W[W_PV]
    s0 = pv[0]
    v0 = pv[1]
    s1 = pv[2]
    v1 = pv[3]
    for i in range(m):
        s0[i] = surface_value(normals, offsets, i, x)
        acc = rates[0, r, i, d]
        for j in range(d):
            acc += rates[0, r, i, j] * x[j]
        v0[i] = acc
    for k in range(n_steps):
        ok = stick_of[r, 0] < 0
        turning = -1  # the distinct normal whose surfaces turn on the step (only their rates)
        if ok:
            for a in range(d):
                acc = endmap[k, r, a, d]
                for b in range(d):
                    acc += endmap[k, r, a, b] * x[b]
                xn[a] = acc
            for i in range(m):
                sn = surface_value(normals, offsets, i, xn)
                j0 = twin[i]
                if j0 < i:  # same normal as surface j0: the same rate row, the same rate
                    vn = v1[j0]
                else:
                    vn = rates[k + 1, r, i, d]
                    for j in range(d):
                        vn += rates[k + 1, r, i, j] * xn[j]
                if outside(signs[r, i], sn):
                    ok = False
                    break
                if (v0[i] > 0.0) != (vn > 0.0):
                    if unique_of[i] != turning and (turning >= 0 or not quick_turning):
                        ok = False
                        break
                    turning = unique_of[i]
                elif hermite_vertex(s0[i], v0[i], sn, vn, h) > 0.0:
                    ok = False
                    break
                s1[i] = sn
                v1[i] = vn
            if ok and turning >= 0:
                ok = turning_step(P, k, x, r, turning, st, W)
        if ok:
            if want_stm:
                for a in range(d):
                    for b in range(d):
                        acc = 0.0
                        for c in range(d):
                            acc += endmap[k, r, a, c] * jac[c, b]
                        jt[a, b] = acc
                for a in range(d):
                    for b in range(d):
                        jac[a, b] = jt[a, b]
            for a in range(d):
                x[a] = xn[a]
            for i in range(m):
                s0[i] = s1[i]
                v0[i] = v1[i]
                if s1[i] < st[st_smin(m, i)]:
                    st[st_smin(m, i)] = s1[i]
                elif s1[i] > st[st_smax(m, i)]:
                    st[st_smax(m, i)] = s1[i]
        else:
            r = resolve_step_ws(P, k, x, r, jac, want_stm, st, log, tau0 + k * h, W)
            if r < 0:
                st[st_status(m)] = STATUS_EVENT_OVERFLOW if r == -1 else (
                    STATUS_FORBIDDEN if r == -3 else STATUS_SLIDING_UNSUPPORTED)
                return -1
            for i in range(m):
                s0[i] = surface_value(normals, offsets, i, x)
                acc = rates[k + 1, r, i, d]
                for j in range(d):
                    acc += rates[k + 1, r, i, j] * x[j]
                v0[i] = acc
        if tracing:
            for a in range(d):
                trace[k, a] = x[a]
        for a in range(d):
            if not abs(x[a]) <= bound:
                st[st_status(m)] = STATUS_DIVERGENT
                return -1
    return r

