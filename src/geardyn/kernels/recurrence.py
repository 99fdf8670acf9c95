"""Recurrence mapping: each initial condition's own trajectory, iterated until it converges.

Every initial condition is iterated with the exact stroboscopic map (``advance_period_lean``,
the lean map mode: bitwise the states of the full map) until

* it lies in a *verified region* ``k`` of a known periodic attractor ``pt_att[k]``: the
  ellipse ``e^T Q_k e < 1`` around the Poincaré point ``pts[k]`` (``e`` the offset from it,
  ``Q_k = [[pt_q[k, 0], pt_q[k, 1]], [pt_q[k, 1], pt_q[k, 2]]]``), a region whose every point
  is verified to reach the attractor's trapping disc (see
  ``geardyn.basins.attractors.trapping_regions``): the trajectory has converged to the
  attractor, outcome ``pt_att[k]``; or
* it has stayed ``chaos_hits`` consecutive periods in the occupied fine cells of the cloud of a
  known chaotic attractor ``c`` (``occ[c]``, an ``M x M`` grid over the box ``occ_box[c]``):
  outcome ``occ_att[c]``; or
* (only when a *trusted cell grid* is given: ``cell_lab`` over the cells of the grid
  ``(c_lo1, c_lo2, c_d1, c_d2, c_n1, c_n2)``, -1 where a cell is not trusted) after at least
  one period it lies in a trusted cell: outcome ``cell_lab`` of that cell, and ``by_cell`` is
  set (the certified cell mapping's shortcut, ``geardyn.basins.mappers.SCMMapper``; an empty
  ``cell_lab`` turns it off and every label is the trajectory's own fate); or
* it diverges (``|y| > bound``, outcome ``DIVERGED``); or
* ``max_iter`` periods have passed (outcome ``UNRESOLVED``: the caller identifies the end state
  with long integration and shooting, possibly discovering a new attractor).

Without a trusted cell grid no cell labels are shared between trajectories, so every label is
the fate of the initial condition's own trajectory, and the result does not depend on thread
scheduling (nor does it with one: the trusted labels are fixed inputs).
"""

import numpy as np
from numba import njit, prange

from .cellmap import cell_index, lean_workspace
from .periodmap import advance_period_lean, reset_stats
from .stepper import chord_bounds, region_of

DIVERGED = -2
UNRESOLVED = -3
CHUNK = 64


@njit(cache=True)
def converged_to(x0, x1, pts, pt_att, pt_q):
    """Attractor index of the first verified ellipse that contains the state, else -1."""
    for k in range(pts.shape[0]):
        e0 = x0 - pts[k, 0]
        e1 = x1 - pts[k, 1]
        if pt_q[k, 0] * e0 * e0 + 2.0 * pt_q[k, 1] * e0 * e1 + pt_q[k, 2] * e1 * e1 < 1.0:
            return pt_att[k]
    return -1


@njit(cache=True)
def in_cloud(x0, x1, occ, occ_box):
    """Index ``c`` of the first chaotic cloud whose occupied fine cells contain the state."""
    m = occ.shape[1]
    for c in range(occ.shape[0]):
        lo1 = occ_box[c, 0]
        hi1 = occ_box[c, 1]
        lo2 = occ_box[c, 2]
        hi2 = occ_box[c, 3]
        if x0 >= lo1 and x0 < hi1 and x1 >= lo2 and x1 < hi2:
            i1 = int((x0 - lo1) / (hi1 - lo1) * m)
            i2 = int((x1 - lo2) / (hi2 - lo2) * m)
            if i1 >= m:
                i1 = m - 1
            if i2 >= m:
                i2 = m - 1
            if occ[c, i1, i2]:
                return c
    return -1


@njit(parallel=True, cache=True)
def recurrence_map(coef, endmap, h, b, ics, pts, pt_att, pt_q, occ, occ_box, occ_att,
                   chaos_hits, max_iter, bound, cell_lab, c_lo1, c_lo2, c_d1, c_d2, c_n1, c_n2):
    """Map every row of ``ics`` (m, 2) to an attractor index (see module docstring).

    Returns ``(label (m,) int32, iterations (m,) int32, y_end (m, 2), by_cell (m,) bool)``;
    ``y_end`` is the state where the decision was taken (for ``UNRESOLVED`` the state after
    ``max_iter`` periods, for identification by the caller); ``by_cell`` marks the labels taken
    from a trusted cell.
    """
    m = ics.shape[0]
    label = np.empty(m, dtype=np.int32)
    iters = np.empty(m, dtype=np.int32)
    y_end = np.empty((m, 2))
    by_cell = np.zeros(m, dtype=np.bool_)
    use_cells = cell_lab.shape[0] > 0
    n_chunks = (m + CHUNK - 1) // CHUNK
    bounds = chord_bounds(coef)
    for ch in prange(n_chunks):
        x, jac, st, log = lean_workspace()
        stop = min(m, (ch + 1) * CHUNK)
        for i in range(ch * CHUNK, stop):
            x[0] = ics[i, 0]
            x[1] = ics[i, 1]
            reset_stats(st, x[0])
            r = region_of(x[0], b)
            cand = -1
            cnt = 0
            out = UNRESOLVED
            it = 0
            while True:
                a = converged_to(x[0], x[1], pts, pt_att, pt_q)
                if a >= 0:
                    out = a
                    break
                if occ.shape[0] > 0:
                    c = in_cloud(x[0], x[1], occ, occ_box)
                    if c >= 0:
                        if c == cand:
                            cnt += 1
                        else:
                            cand = c
                            cnt = 1
                        if cnt >= chaos_hits:
                            out = occ_att[c]
                            break
                    else:
                        cand = -1
                        cnt = 0
                if use_cells and it > 0:
                    k = cell_index(x[0], x[1], c_lo1, c_lo2, c_d1, c_d2, c_n1, c_n2)
                    if k >= 0 and cell_lab[k] >= 0:
                        out = cell_lab[k]
                        by_cell[i] = True
                        break
                if it >= max_iter:
                    break
                r = advance_period_lean(coef, endmap, bounds, h, b, x, r, jac, False, st, log,
                                        0.0, bound)
                it += 1
                if r < 0:
                    out = DIVERGED
                    break
            label[i] = out
            iters[i] = it
            y_end[i, 0] = x[0]
            y_end[i, 1] = x[1]
    return label, iters, y_end, by_cell
