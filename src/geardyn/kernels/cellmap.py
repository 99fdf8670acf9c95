"""Simple cell mapping (Hsu) on a uniform grid of the stroboscopic section, in compiled code.

The window ``[lo1, lo1 + n1 d1) x [lo2, lo2 + n2 d2)`` is cut into ``N = n1 n2`` cells, flat
index ``c = i1 n2 + i2``; index ``N`` is the *sink cell* (everything that leaves the window, or
diverges, and the sink itself).

* ``cell_images`` maps every cell centre of a source grid over one excitation period with the
  exact ``advance_period_lean`` (in parallel, the lean map mode: bitwise the image states of
  the full map, no extrema statistics) and returns the cell of a target grid its image lies
  in; ``scm_destinations`` is that of a grid onto itself, the cell-to-cell graph of simple
  cell mapping.
* ``scm_solve`` unravels that graph in one O(N) sweep (Hsu's algorithm): every cell belongs to a
  *group*; group 1 is the sink; groups >= 2 are the periodic groups (cycles of the graph, the
  cell images of attractors, of pieces of attractors, and occasionally spurious cycles) and the
  cells whose chains end in them (their domains of attraction).  ``step`` is the number of maps
  a cell needs to reach its group's cycle.
* ``cell_index`` locates a state in the grid (-1 outside, NaN-safe).
"""

import numpy as np
from numba import njit, prange

from .layout import N_STATS
from .periodmap import advance_period_lean, reset_stats
from .stepper import chord_bounds, region_of

SINK_GROUP = 1
CHUNK = 256


@njit(cache=True)
def cell_index(y1, y2, lo1, lo2, d1, d2, n1, n2):
    """Flat cell index of the state ``(y1, y2)``, or -1 if it lies outside the window."""
    if not (y1 >= lo1 and y2 >= lo2):  # also catches NaN
        return -1
    if not (y1 < lo1 + n1 * d1 and y2 < lo2 + n2 * d2):
        return -1
    i1 = int((y1 - lo1) / d1)
    i2 = int((y2 - lo2) / d2)
    if i1 >= n1:
        i1 = n1 - 1
    if i2 >= n2:
        i2 = n2 - 1
    return i1 * n2 + i2


@njit(cache=True)
def lean_workspace():
    """The work arrays of one thread's lean period maps (``advance_period_lean``): the state
    ``x`` (2,), the tangent map ``jac`` (2, 2; not propagated), the statistics ``st`` and an
    empty event log."""
    return np.empty(2), np.eye(2), np.empty(N_STATS), np.empty((0, 4))


@njit(parallel=True, cache=True)
def cell_images(coef, endmap, h, b, s_lo1, s_lo2, s_d1, s_d2, s_n1, s_n2, lo1, lo2, d1, d2,
                n1, n2, bound, exterior):
    """Cell of the grid ``(lo1, lo2, d1, d2, n1, n2)`` (``N = n1 n2`` cells) in which the
    image after one period of every cell centre of the *source* grid ``(s_lo1, ..., s_n2)``
    lies: ``N`` where it stayed outside, ``N + 1`` where the trajectory diverged.  Runs in
    parallel over chunks of source cells; the centres are never stored.

    ``exterior`` > 0: an image outside the grid is followed with the true map for up to
    ``exterior`` more periods and the cell where it re-enters is the destination (a cell and
    its re-entry cell lie in the same basin, so the graph stays exact at cell level while the
    sink shrinks to the states that stay outside); ``exterior = 0`` is Hsu's classic sink.
    """
    n_src = s_n1 * s_n2
    n_cells = n1 * n2
    dest = np.empty(n_src, dtype=np.int64)
    n_chunks = (n_src + CHUNK - 1) // CHUNK
    bounds = chord_bounds(coef)
    for ch in prange(n_chunks):
        x, jac, st, log = lean_workspace()
        stop = min(n_src, (ch + 1) * CHUNK)
        for c in range(ch * CHUNK, stop):
            i1 = c // s_n2
            i2 = c - i1 * s_n2
            x[0] = s_lo1 + (i1 + 0.5) * s_d1
            x[1] = s_lo2 + (i2 + 0.5) * s_d2
            reset_stats(st, x[0])
            r = region_of(x[0], b)
            r = advance_period_lean(coef, endmap, bounds, h, b, x, r, jac, False, st, log, 0.0,
                                    bound)
            k = -1
            if r >= 0:
                k = cell_index(x[0], x[1], lo1, lo2, d1, d2, n1, n2)
                extra = 0
                while k < 0 and extra < exterior:
                    r = advance_period_lean(coef, endmap, bounds, h, b, x, r, jac, False, st,
                                            log, 0.0, bound)
                    extra += 1
                    if r < 0:
                        break
                    k = cell_index(x[0], x[1], lo1, lo2, d1, d2, n1, n2)
            if r < 0:
                dest[c] = n_cells + 1
            else:
                dest[c] = n_cells if k < 0 else k
    return dest


def scm_destinations(coef, endmap, h, b, lo1, lo2, d1, d2, n1, n2, bound, exterior):
    """Image cell of every cell centre of the grid after one period (``N`` = sink: left the
    window or diverged): the cell-to-cell graph of simple cell mapping (``cell_images`` of
    the grid onto itself, divergence sent to the sink)."""
    dest = cell_images(coef, endmap, h, b, lo1, lo2, d1, d2, n1, n2, lo1, lo2, d1, d2, n1, n2,
                       bound, exterior)
    return np.minimum(dest, n1 * n2)


@njit(cache=True)
def scm_solve(dest):
    """Unravel the cell-to-cell graph ``dest`` (length N, values in 0..N; N = sink).

    Returns ``(group, periodic, step, group_period, n_groups)``:
    ``group[c]`` (N,) the group of cell c (1 = sink, >= 2 periodic groups), ``periodic[c]``
    whether c lies on its group's cycle, ``step[c]`` the number of maps to reach the cycle,
    ``group_period[g]`` the cycle length of group g (index 0 unused, sink = 1), ``n_groups``
    the largest group number.
    """
    n = dest.shape[0]
    group = np.zeros(n + 1, dtype=np.int64)
    periodic = np.zeros(n + 1, dtype=np.bool_)
    step = np.zeros(n + 1, dtype=np.int64)
    path = np.empty(n + 1, dtype=np.int64)
    gper = np.zeros(n + 2, dtype=np.int64)
    group[n] = SINK_GROUP
    periodic[n] = True
    gper[SINK_GROUP] = 1
    ng = SINK_GROUP
    for z in range(n):
        if group[z] != 0:
            continue
        length = 0
        c = z
        while group[c] == 0:
            group[c] = -1  # on the current path
            path[length] = c
            length += 1
            c = dest[c] if c < n else n
        if group[c] == -1:
            # a new cycle: c is on the current path
            ng += 1
            g = ng
            k = length - 1
            while path[k] != c:
                k -= 1
            gper[g] = length - k
            for j in range(k, length):
                periodic[path[j]] = True
                step[path[j]] = 0
            for j in range(k):
                step[path[j]] = k - j
        else:
            g = group[c]
            base = step[c]
            for j in range(length):
                step[path[j]] = base + length - j
        for j in range(length):
            group[path[j]] = g
    return group[:n], periodic[:n], step[:n], gper[: ng + 1], ng


@njit(cache=True)
def label_boundary(labels, n1, n2):
    """Boundary cells of a label grid (flat, ``c = i1 n2 + i2``): ``True`` where one of the
    (up to 8) neighbouring cells has another label, or where the label is an outcome code
    (< 0: sink, diverged, unresolved)."""
    out = np.zeros(n1 * n2, dtype=np.bool_)
    for i1 in range(n1):
        for i2 in range(n2):
            c = i1 * n2 + i2
            v = labels[c]
            if v < 0:
                out[c] = True
                continue
            for s1 in range(max(0, i1 - 1), min(n1, i1 + 2)):
                for s2 in range(max(0, i2 - 1), min(n2, i2 + 2)):
                    if labels[s1 * n2 + s2] != v:
                        out[c] = True
    return out


@njit(cache=True)
def scm_taint(dest, seed):
    """Cells whose cell-graph chain ``c, dest[c], dest[dest[c]], ...`` meets a ``seed`` cell
    or the sink (``dest = N``): ``tainted[c] = seed[c] or tainted[dest[c]]``, the sink
    tainted, a cycle without seed cells clean.  One O(N) sweep with path marking (as
    ``scm_solve``)."""
    n = dest.shape[0]
    state = np.zeros(n + 1, dtype=np.int8)  # 0 unknown, 1 tainted, 2 clean, 3 on the path
    state[n] = 1
    path = np.empty(n + 1, dtype=np.int64)
    for z in range(n):
        if state[z] != 0:
            continue
        length = 0
        c = z
        while state[c] == 0:
            if seed[c]:
                state[c] = 1
                break
            state[c] = 3
            path[length] = c
            length += 1
            c = dest[c]
        v = state[c]
        if v == 3:  # the chain closed on itself without meeting a seed cell
            v = 2
        for j in range(length):
            state[path[j]] = v
    return state[:n] == 1
