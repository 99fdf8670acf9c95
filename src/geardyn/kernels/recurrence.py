"""Recurrence mapping: exact point mapping with cells used only for bookkeeping.

Every initial condition is iterated with the true stroboscopic map (``advance_period``) until

* it has stayed ``att_hits`` consecutive periods in cells of one known attractor
  (``attr_cell[c] = a``), or
* it has stayed ``bas_hits`` consecutive periods in cells already labelled as basin of one
  attractor (``basin_cell[c] = a``; disabled with ``bas_hits = 0``), or
* it diverges (``|y| > bound``, outcome ``DIVERGED``), or
* ``max_iter`` periods have passed (outcome ``UNRESOLVED``: the caller identifies the end state
  with long integration and shooting, possibly discovering a new attractor).

Once an initial condition is resolved to attractor ``a``, the first ``VISIT_CAP`` window cells
its trajectory visited that are still unlabelled are labelled ``a`` (the basin bookkeeping of
Attractors.jl's recurrence mapper).  The initial conditions run in parallel in waves of
``WAVE`` rows: inside a wave ``basin_cell`` is read-only, and after the wave the visited cells
are labelled serially in row order, so the result does not depend on the number of threads or
their scheduling (bit-reproducible).  With ``bas_hits = 0`` each label is that of the initial
condition's own exact trajectory.
"""

import numpy as np
from numba import njit, prange

from .cellmap import cell_index
from .layout import N_STATS
from .periodmap import advance_period, reset_stats
from .stepper import region_of

DIVERGED = -2
UNRESOLVED = -3
WAVE = 16384
VISIT_CAP = 64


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
    vis = np.empty((min(m, WAVE), VISIT_CAP), dtype=np.int64)
    nvis = np.zeros(min(m, WAVE), dtype=np.int64)
    for w0 in range(0, m, WAVE):
        w1 = min(m, w0 + WAVE)
        n_chunks = (w1 - w0 + chunk - 1) // chunk
        for ch in prange(n_chunks):
            x = np.empty(2)
            jac = np.eye(2)
            st = np.empty(N_STATS)
            log = np.empty((0, 4))
            stop = min(w1, w0 + (ch + 1) * chunk)
            for i in range(w0 + ch * chunk, stop):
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
                        if nv < VISIT_CAP:
                            vis[i - w0, nv] = c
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
                    r = advance_period(coef, endmap, h, b, x, r, jac, False, st, log, 0.0,
                                       bound)
                    it += 1
                    if r < 0:
                        out = DIVERGED
                        break
                label[i] = out
                iters[i] = it
                nvis[i - w0] = nv
                y_end[i, 0] = x[0]
                y_end[i, 1] = x[1]
        if label_visited:  # serial, in row order: independent of thread scheduling
            for i in range(w0, w1):
                if label[i] >= 0:
                    for k in range(nvis[i - w0]):
                        c = vis[i - w0, k]
                        if basin_cell[c] < 0:
                            basin_cell[c] = label[i]
    return label, iters, y_end
