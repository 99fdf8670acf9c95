"""Projection of points onto the stable manifold of a saddle orbit, batched in compiled code.

``project_to_stable_batch`` moves each point ``xs[i]`` along ``normals[i]`` onto the stable
manifold of the saddle orbit with Poincaré points ``sp`` (n, 2) of the period-n saddle: the
forward orbit of a point on the stable manifold converges to the saddle, so with ``k`` the
number of periods (``1 <= k <= k_max n``) after which the orbit of ``xs[i]`` comes closest to
a saddle point ``sp[j]``, Newton's method solves ``g(t) = u_j . (P^k(x + t v) - sp[j]) = 0``
for ``t`` (``u_j`` the left eigenvector of the unstable multiplier of the monodromy of ``P^n``
at ``sp[j]``, ``g'`` from the exact monodromy of ``P^k``).  The points are independent and run
in parallel; this replaces one Python ``strobe`` call per Newton step (issue 11).
"""

import numpy as np
from numba import njit, prange

from .invariant import _map_n
from .layout import N_STATS
from .periodmap import advance_period, reset_stats
from .stepper import region_of


@njit(parallel=True, cache=True)
def project_to_stable_batch(coef, endmap, h, b, xs, normals, sp, u_left, k_max, iterations,
                            max_shift, bound):
    """Project every ``xs[i]`` along ``normals[i]`` onto the saddle orbit's stable manifold
    (module docstring).

    Returns ``(proj (m, 2), ok (m,) bool)``; ``ok`` is False when the orbit diverged, the
    derivative vanished, or the shift ``|t|`` exceeds ``max_shift[i]``.
    """
    m = xs.shape[0]
    n = sp.shape[0]
    proj = np.empty((m, 2))
    ok = np.zeros(m, dtype=np.bool_)
    for i in prange(m):
        x = np.empty(2)
        jac = np.eye(2)
        st = np.empty(N_STATS)
        log = np.empty((0, 4))
        # the iterate that comes closest to a saddle point
        x[0] = xs[i, 0]
        x[1] = xs[i, 1]
        reset_stats(st, x[0])
        r = region_of(x[0], b)
        best = np.inf
        periods = 0
        jbest = 0
        for kk in range(k_max * n):
            r = advance_period(coef, endmap, h, b, x, r, jac, False, st, log, 0.0, bound)
            if r < 0:
                break
            for j in range(n):
                d = (x[0] - sp[j, 0]) ** 2 + (x[1] - sp[j, 1]) ** 2
                if d < best:
                    best = d
                    periods = kk + 1
                    jbest = j
        proj[i, 0] = xs[i, 0]
        proj[i, 1] = xs[i, 1]
        if periods == 0:
            continue
        u0 = u_left[jbest, 0]
        u1 = u_left[jbest, 1]
        p0 = sp[jbest, 0]
        p1 = sp[jbest, 1]
        v0 = normals[i, 0]
        v1 = normals[i, 1]
        t = 0.0
        good = True
        for _ in range(iterations):
            x[0] = xs[i, 0] + t * v0
            x[1] = xs[i, 1] + t * v1
            if not _map_n(coef, endmap, h, b, x, periods, bound, x, jac, st, log):
                good = False
                break
            g = u0 * (x[0] - p0) + u1 * (x[1] - p1)
            dg = u0 * (jac[0, 0] * v0 + jac[0, 1] * v1) + u1 * (jac[1, 0] * v0 + jac[1, 1] * v1)
            if dg == 0.0:
                good = False
                break
            dt = -g / dg
            t += dt
            if abs(dt) < 1e-13 * (1.0 + abs(t)):
                break
        if good and abs(t) <= max_shift[i]:
            proj[i, 0] = xs[i, 0] + t * v0
            proj[i, 1] = xs[i, 1] + t * v1
            ok[i] = True
    return proj, ok
