"""Turning points of two nearby orbits matched by phase (the events of a branch segment track
each turning point, and each sliding-surface hit, through the segment by its phase
``tau / (n T)``)."""

from __future__ import annotations

import math

import numpy as np


def cyclic(d):
    """Cyclic phase difference mapped to [-0.5, 0.5)."""
    return (np.asarray(d) + 0.5) % 1.0 - 0.5


def match_turning_points(pa: np.ndarray, pb: np.ndarray, max_gap: float = 0.1):
    """Pairs ``(i, j)`` matching turning points of two nearby orbits by phase.

    Equal counts: the cyclic shift of the phase-sorted lists with the least total phase gap.
    Different counts (a pair of interior extrema born or dead): nearest phase within ``max_gap``,
    each point used once.
    """
    ka, kb = len(pa), len(pb)
    if ka == 0 or kb == 0:
        return []
    ia, ib = np.argsort(pa), np.argsort(pb)
    if ka == kb:
        best, best_s = math.inf, 0
        for s in range(ka):
            gap = float(np.sum(np.abs(cyclic(pb[np.roll(ib, -s)] - pa[ia]))))
            if gap < best:
                best, best_s = gap, s
        rb = np.roll(ib, -best_s)
        return [(int(ia[i]), int(rb[i])) for i in range(ka)]
    pairs, used = [], set()
    for i in ia:
        gaps = np.abs(cyclic(pb - pa[i]))
        for j in np.argsort(gaps):
            if gaps[j] > max_gap:
                break
            if int(j) not in used:
                used.add(int(j))
                pairs.append((int(i), int(j)))
                break
    return pairs
