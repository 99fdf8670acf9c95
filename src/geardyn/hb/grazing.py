"""Grazing on harmonic-balance branches: the extrema of the surface functions of the series.

Along an HB branch a pair of switching phases of ``s_i(theta) = n_i . x(theta) - c_i`` is born
or dies where an extremum of ``s_i`` touches zero (a grazing of the HB signal).  The test
function continuous through it is the signed distance of that extremum to the surface,
``s_i(theta_e)`` with ``s_i'(theta_e) = 0``: it changes sign at the grazing while the number of
switching phases jumps by two.  Every extremum of every ``s_i`` over the base period
``[0, 2 pi)`` is found as a sign change of the trigonometric polynomial

    s_i'(theta) = sum_{k=1}^{H} k (cs_{ik} cos k theta - cc_{ik} sin k theta)

with the rigorous root search of ``kernels.surface_roots``, so that the continuation
machinery's grazing events (``geardyn.continuation.events``: the distances at turning points
matched by phase, located by Brent's method) run on HB branches as on shooting branches.
"""

from __future__ import annotations

import math

import numpy as np

from .kernels import ROOTS_OK, surface_roots
from .system import HBSystem

TWO_PI = 2.0 * math.pi
#: extrema of two surfaces closer than this (in theta) are one turning point of the orbit
SAME_PHASE = 1e-12 * TWO_PI


def surface_extrema(system: HBSystem, z: np.ndarray):
    """The turning points of the surface functions of the series ``z``.

    Returns
    -------
    turning : (k, 2) array of ``(theta / 2 pi, n_0 . x(theta))`` per turning point, sorted by
        phase (the layout of ``MapEvaluation.turning``: the phase over the series' period);
    graze : (k, m) array: ``s_i(theta)`` where the point is an extremum of ``s_i``, ``inf``
        elsewhere (so that it never signals a grazing of another surface).
    """
    H, d = system.H, system.d
    m = system.normals.shape[0]
    if m == 0:
        return np.empty((0, 2)), np.empty((0, 0))
    Z = np.asarray(z, dtype=float).reshape(2 * H + 1, d)
    poly = (Z @ system.normals.T).T                       # n_i . x(theta), (m, 2 H + 1)
    k = np.arange(1, H + 1)
    der = np.zeros_like(poly)
    der[:, 1::2] = k * poly[:, 2::2]
    der[:, 2::2] = -k * poly[:, 1::2]
    cap = 2 * H + 2
    th = np.empty((m, cap))
    dr = np.empty((m, cap), dtype=np.int64)
    cnt = np.zeros(m, dtype=np.int64)
    if surface_roots(der, np.zeros(m), th, dr, cnt) != ROOTS_OK:   # pragma: no cover
        raise RuntimeError("more extrema than a degree-H trigonometric polynomial has")
    phases = np.concatenate([th[i, :cnt[i]] for i in range(m)])
    which = np.concatenate([np.full(cnt[i], i) for i in range(m)])
    order = np.argsort(phases, kind="stable")
    phases, which = phases[order], which[order]
    rows: list[float] = []
    graze: list[np.ndarray] = []
    for t, i in zip(phases, which, strict=True):
        if not rows or t - rows[-1] > SAME_PHASE:
            rows.append(float(t))
            graze.append(np.full(m, np.inf))
        kt = k * t
        val = poly[i, 0] + poly[i, 1::2] @ np.cos(kt) + poly[i, 2::2] @ np.sin(kt)
        graze[-1][i] = float(val - system.offsets[i])
    if not rows:
        return np.empty((0, 2)), np.empty((0, m))
    t = np.array(rows)
    kt = np.outer(t, k)
    first = poly[0, 0] + np.cos(kt) @ poly[0, 1::2] + np.sin(kt) @ poly[0, 2::2]
    return np.column_stack(((t / TWO_PI) % 1.0, first)), np.array(graze)
