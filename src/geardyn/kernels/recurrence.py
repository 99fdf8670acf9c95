"""Recurrence mapping: exact point mapping with cells used only for bookkeeping.

Every initial condition is iterated with the true stroboscopic map (``advance_period``) until

* it has stayed ``att_hits`` consecutive periods in cells of one known attractor
  (``attr_cell[c] = a``), or
* it has stayed ``bas_hits`` consecutive periods in cells already labelled as basin of one
  attractor (``basin_cell[c] = a``; disabled with ``bas_hits = 0``), or
* it diverges (``|y| > bound``, outcome ``DIVERGED``), or
* ``max_iter`` periods have passed (outcome ``UNRESOLVED``: the caller identifies the end state
  with long integration and shooting, possibly discovering a new attractor).

Once an initial condition is resolved to attractor ``a``, every window cell its trajectory
visited and that is still unlabelled is labelled ``a`` (the basin bookkeeping of
Attractors.jl's recurrence mapper).  The initial conditions run in parallel; ``basin_cell`` is
shared between threads (int32 stores; a race can only change which of two trajectories that
crossed the same cell labels it first).  With ``bas_hits = 0`` the result is deterministic and
each label is that of the initial condition's own exact trajectory.
"""

import numpy as np
from numba import njit, prange

from .cellmap import cell_index
from .layout import N_STATS
from .periodmap import advance_period, reset_stats
from .stepper import region_of

DIVERGED = -2
UNRESOLVED = -3


@njit(parallel=True, cache=True)
def recurrence_map(coef, endmap, h, b, ics, lo1, lo2, d1, d2, n1, n2, attr_cell, basin_cell,
                   max_iter, att_hits, bas_hits, bound, label_visited):
    """Map every row of ``ics`` (m, 2) to an attractor index (see module docstring).

    Returns ``(label (m,) int32, iterations (m,) int32, y_end (m, 2))``; ``y_end`` is the
    state where the decision was taken (for ``UNRESOLVED`` the state after ``max_iter``
    periods, for identification by the caller).
    """
    m = ics.shape[0]
    label = np.empty(m, dtype=np.int32)
    iters = np.empty(m, dtype=np.int32)
    y_end = np.empty((m, 2))
    chunk = 64
    n_chunks = (m + chunk - 1) // chunk
    for ch in prange(n_chunks):
        x = np.empty(2)
        jac = np.eye(2)
        st = np.empty(N_STATS)
        log = np.empty((0, 4))
        visited = np.empty(max_iter + 1, dtype=np.int64)
        stop = min(m, (ch + 1) * chunk)
        for i in range(ch * chunk, stop):
            x[0] = ics[i, 0]
            x[1] = ics[i, 1]
            reset_stats(st, x[0])
            r = region_of(x[0], b)
            nv = 0
            cand_a = -1
            cnt_a = 0
            cand_b = -1
            cnt_b = 0
            out = UNRESOLVED
            it = 0
            while True:
                c = cell_index(x[0], x[1], lo1, lo2, d1, d2, n1, n2)
                if c >= 0:
                    visited[nv] = c
                    nv += 1
                    a = attr_cell[c]
                    if a >= 0:
                        if a == cand_a:
                            cnt_a += 1
                        else:
                            cand_a = a
                            cnt_a = 1
                        if cnt_a >= att_hits:
                            out = a
                            break
                    else:
                        cand_a = -1
                        cnt_a = 0
                    if bas_hits > 0:
                        lb = basin_cell[c]
                        if lb >= 0:
                            if lb == cand_b:
                                cnt_b += 1
                            else:
                                cand_b = lb
                                cnt_b = 1
                            if cnt_b >= bas_hits:
                                out = lb
                                break
                        else:
                            cand_b = -1
                            cnt_b = 0
                else:
                    cand_a = -1
                    cnt_a = 0
                    cand_b = -1
                    cnt_b = 0
                if it >= max_iter:
                    break
                r = advance_period(coef, endmap, h, b, x, r, jac, False, st, log, 0.0, bound)
                it += 1
                if r < 0:
                    out = DIVERGED
                    break
            label[i] = out
            iters[i] = it
            y_end[i, 0] = x[0]
            y_end[i, 1] = x[1]
            if out >= 0 and label_visited:
                for k in range(nv):
                    if basin_cell[visited[k]] < 0:
                        basin_cell[visited[k]] = out
    return label, iters, y_end
