"""Batched Newton solvers on the exact period map: periodic points, preimages, exponents.

* ``newton_periodic_batch``: damped Newton on ``P^n(x) - x = 0`` from many starts in parallel
  (saddle search).  Jacobian ``M - I`` with the exact monodromy ``M = D P^n``.
* ``preimage_path``: the inverse map ``x = P^-n(y)`` along an ordered list of targets by
  Newton on ``P^n(x) - y = 0`` with continuation from the previous solution (the flow of the
  gear model is a homeomorphism -- Lipschitz vector field, unique solutions in both time
  directions -- so the solution is unique and *is* the backward-integrated state; each one is
  verified to ``tol``).  Used to grow stable manifolds of saddles; ``preimage_paths`` runs
  several such paths in parallel (the branches of the manifolds) and ``preimages_batch``
  solves many single targets, each from its own anchor, in parallel (their refinement).
* ``lyapunov_batch``: largest Lyapunov exponent and mean impacts per period after a transient
  (``lyapunov.lyapunov_window``, the one implementation of the QR exponents).
"""

import math

import numpy as np
from numba import njit, prange

from .layout import N_STATS
from .lyapunov import lyapunov_window
from .periodmap import advance_period, reset_stats
from .stepper import region_of


@njit(cache=True)
def _map_n(coef, endmap, h, b, x0, n, bound, x, jac, st, log):
    """``x = P^n(x0)``, ``jac = D P^n(x0)``; returns False on divergence or chattering."""
    x[0] = x0[0]
    x[1] = x0[1]
    jac[0, 0] = 1.0
    jac[0, 1] = 0.0
    jac[1, 0] = 0.0
    jac[1, 1] = 1.0
    reset_stats(st, x[0])
    r = region_of(x[0], b)
    for _ in range(n):
        r = advance_period(coef, endmap, h, b, x, r, jac, True, st, log, 0.0, bound)
        if r < 0:
            return False
    return True


@njit(cache=True)
def _newton(coef, endmap, h, b, x0, target, fixed, n, tol, max_iter, bound, xs, jac_out):
    """Newton on ``F(x) = P^n(x) - (x if fixed else target)``; solution into ``xs``, the
    monodromy at it into ``jac_out``.  Returns the final residual (inf on failure)."""
    st = np.empty(N_STATS)
    log = np.empty((0, 4))
    x = np.empty(2)
    y = np.empty(2)
    jac = np.eye(2)
    xt = np.empty(2)
    yt = np.empty(2)
    jt = np.eye(2)
    x[0] = x0[0]
    x[1] = x0[1]
    if not _map_n(coef, endmap, h, b, x, n, bound, y, jac, st, log):
        return math.inf
    if fixed:
        g0 = y[0] - x[0]
        g1 = y[1] - x[1]
    else:
        g0 = y[0] - target[0]
        g1 = y[1] - target[1]
    norm = max(abs(g0), abs(g1))
    for _ in range(max_iter):
        scale = 1.0 + (max(abs(x[0]), abs(x[1])) if fixed else max(abs(target[0]),
                                                                   abs(target[1])))
        if norm <= tol * scale:
            break
        a00 = jac[0, 0] - (1.0 if fixed else 0.0)
        a01 = jac[0, 1]
        a10 = jac[1, 0]
        a11 = jac[1, 1] - (1.0 if fixed else 0.0)
        det = a00 * a11 - a01 * a10
        if det == 0.0 or not math.isfinite(det):
            return math.inf
        dx0 = -(a11 * g0 - a01 * g1) / det
        dx1 = -(-a10 * g0 + a00 * g1) / det
        lam = 1.0
        accepted = False
        nt = math.inf
        ht0 = 0.0
        ht1 = 0.0
        while lam > 1.0 / 1024.0:
            xt[0] = x[0] + lam * dx0
            xt[1] = x[1] + lam * dx1
            if _map_n(coef, endmap, h, b, xt, n, bound, yt, jt, st, log):
                if fixed:
                    ht0 = yt[0] - xt[0]
                    ht1 = yt[1] - xt[1]
                else:
                    ht0 = yt[0] - target[0]
                    ht1 = yt[1] - target[1]
                nt = max(abs(ht0), abs(ht1))
                if nt < (1.0 - 0.25 * lam) * norm:
                    accepted = True
                    break
            lam *= 0.5
        if not accepted:
            break
        x[0] = xt[0]
        x[1] = xt[1]
        for i in range(2):
            for j in range(2):
                jac[i, j] = jt[i, j]
        g0 = ht0
        g1 = ht1
        norm = nt
    scale = 1.0 + (max(abs(x[0]), abs(x[1])) if fixed else max(abs(target[0]), abs(target[1])))
    xs[0] = x[0]
    xs[1] = x[1]
    for i in range(2):
        for j in range(2):
            jac_out[i, j] = jac[i, j]
    if norm <= 1e3 * tol * scale:
        return norm
    return math.inf


@njit(parallel=True, cache=True)
def newton_periodic_batch(coef, endmap, h, b, starts, n, tol, max_iter, bound):
    """Damped Newton on ``P^n(x) = x`` from every row of ``starts`` (m, 2), in parallel.

    Returns ``(x (m, 2), residual (m,))``; ``residual`` is inf where Newton failed.
    """
    m = starts.shape[0]
    xs = np.empty((m, 2))
    res = np.empty(m)
    for i in prange(m):
        xi = np.empty(2)
        ji = np.eye(2)
        dummy = np.zeros(2)
        res[i] = _newton(coef, endmap, h, b, starts[i], dummy, True, n, tol, max_iter, bound,
                         xi, ji)
        xs[i, 0] = xi[0]
        xs[i, 1] = xi[1]
    return xs, res


@njit(cache=True)
def _continue_to(coef, endmap, h, b, target, xc, yc, jc, n, tol, bound, max_halvings):
    """Continue the solution ``(xc, yc = P^n(xc), jc = D P^n(xc))`` of ``P^n(x) = y`` along
    the straight segment from ``yc`` to ``target``, in sub-steps that are halved (at most
    ``max_halvings`` times) when Newton fails; the guess for each sub-step is
    ``x + M^-1 (y_new - y)``.  Updates ``xc, yc, jc`` in place (to the last solved sub-step)
    and returns True when ``target`` was reached."""
    guess = np.empty(2)
    tgt = np.empty(2)
    xn = np.empty(2)
    jn = np.eye(2)
    y00 = yc[0]
    y01 = yc[1]
    s_done = 0.0
    ds = 1.0
    while s_done < 1.0:
        s_try = min(1.0, s_done + ds)
        tgt[0] = y00 + s_try * (target[0] - y00)
        tgt[1] = y01 + s_try * (target[1] - y01)
        det = jc[0, 0] * jc[1, 1] - jc[0, 1] * jc[1, 0]
        e0 = tgt[0] - yc[0]
        e1 = tgt[1] - yc[1]
        guess[0] = xc[0] + (jc[1, 1] * e0 - jc[0, 1] * e1) / det
        guess[1] = xc[1] + (-jc[1, 0] * e0 + jc[0, 0] * e1) / det
        res = _newton(coef, endmap, h, b, guess, tgt, False, n, tol, 30, bound, xn, jn)
        if math.isfinite(res):
            xc[0] = xn[0]
            xc[1] = xn[1]
            yc[0] = tgt[0]
            yc[1] = tgt[1]
            for a in range(2):
                for c in range(2):
                    jc[a, c] = jn[a, c]
            s_done = s_try
            ds = min(1.0, 2.0 * ds)
        else:
            ds *= 0.5
            if ds < 0.5**max_halvings:
                return False
    return True


@njit(cache=True)
def _store(j, xc, jc, out, ok, jacs):
    """Row ``j`` of a preimage result: the solution ``xc`` and its ``D P^n`` ``jc``."""
    out[j, 0] = xc[0]
    out[j, 1] = xc[1]
    ok[j] = True
    for a in range(2):
        for c in range(2):
            jacs[j, a, c] = jc[a, c]


@njit(cache=True)
def preimage_path(coef, endmap, h, b, targets, x_start, y_start, jac_start, n, tol, bound,
                  max_halvings):
    """Preimages ``x_j = P^-n(targets[j])`` along an ordered path of targets.

    ``(x_start, y_start = P^n(x_start), jac_start = D P^n(x_start))`` anchor the continuation.
    Each target is reached from the last solved one along the straight segment between them
    (``_continue_to``).  Returns ``(x (m, 2), ok (m,), jac (m, 2, 2))`` with
    ``jac[j] = D P^n(x_j)``; on failure the row is NaN and the anchor stays at the last
    solution.
    """
    m = targets.shape[0]
    out = np.full((m, 2), np.nan)
    ok = np.zeros(m, dtype=np.bool_)
    jacs = np.full((m, 2, 2), np.nan)
    xc = x_start.copy()
    yc = y_start.copy()
    jc = jac_start.copy()
    for j in range(m):
        if _continue_to(coef, endmap, h, b, targets[j], xc, yc, jc, n, tol, bound,
                        max_halvings):
            _store(j, xc, jc, out, ok, jacs)
    return out, ok, jacs


@njit(parallel=True, cache=True)
def preimages_batch(coef, endmap, h, b, targets, xs, ys, jac_s, ns, tol, bound, max_halvings):
    """``x_j = P^-ns[j](targets[j])`` for every row, each continued from its own anchor
    ``(xs[j], ys[j] = P^ns[j](xs[j]), jac_s[j])`` (``_continue_to``), in parallel: the same
    solution as ``preimage_path`` of the one target from that anchor.  Returns
    ``(x (m, 2), ok (m,), jac (m, 2, 2))``, NaN rows where it failed."""
    m = targets.shape[0]
    out = np.full((m, 2), np.nan)
    ok = np.zeros(m, dtype=np.bool_)
    jacs = np.full((m, 2, 2), np.nan)
    for j in prange(m):
        xc = xs[j].copy()
        yc = ys[j].copy()
        jc = jac_s[j].copy()
        if _continue_to(coef, endmap, h, b, targets[j], xc, yc, jc, ns[j], tol, bound,
                        max_halvings):
            _store(j, xc, jc, out, ok, jacs)
    return out, ok, jacs


@njit(parallel=True, cache=True)
def preimage_paths(coef, endmap, h, b, targets, starts, xs, ys, jac_s, ns, tol, bound,
                   max_halvings):
    """Several independent ``preimage_path`` continuations in parallel: path ``k`` is
    ``targets[starts[k]:starts[k + 1]]``, continued with ``P^ns[k]`` from the anchor
    ``(xs[k], ys[k], jac_s[k])``.  Returns ``(x (m, 2), ok (m,), jac (m, 2, 2))`` over all
    targets: row for row what ``preimage_path`` gives for each path alone."""
    m = targets.shape[0]
    out = np.full((m, 2), np.nan)
    ok = np.zeros(m, dtype=np.bool_)
    jacs = np.full((m, 2, 2), np.nan)
    for k in prange(ns.shape[0]):
        xc = xs[k].copy()
        yc = ys[k].copy()
        jc = jac_s[k].copy()
        for j in range(starts[k], starts[k + 1]):
            if _continue_to(coef, endmap, h, b, targets[j], xc, yc, jc, ns[k], tol, bound,
                            max_halvings):
                _store(j, xc, jc, out, ok, jacs)
    return out, ok, jacs


@njit(parallel=True, cache=True)
def lyapunov_batch(coef, endmap, h, b, starts, n_transient, n_periods, bound):
    """Largest Lyapunov exponent (per unit tau) and mean impacts per period of each start.

    The exponent is ``lyapunov.lyapunov_window``'s, with the tangent vector starting along
    ``(1, 1 / sqrt 2)``.  Returns ``(lle (m,), p_mean (m,), q_mean (m,))``; NaN where the
    trajectory diverged.
    """
    m = starts.shape[0]
    lle = np.full(m, np.nan)
    pm = np.full(m, np.nan)
    qm = np.full(m, np.nan)
    period = h * endmap.shape[0]
    v0 = 1.0
    v1 = 1.0 / math.sqrt(2.0)
    nv = math.sqrt(v0 * v0 + v1 * v1)
    q0 = np.empty((2, 2))
    q0[0, 0] = v0 / nv
    q0[1, 0] = v1 / nv
    q0[0, 1] = -v1 / nv
    q0[1, 1] = v0 / nv
    for i in prange(m):
        sums, nd, _h, _x, _s, p, q = lyapunov_window(coef, endmap, h, b, starts[i], q0,
                                                     n_transient, n_periods, n_periods + 1,
                                                     bound)
        if n_periods > 0 and nd == n_periods:
            lle[i] = sums[0] / (n_periods * period)
            pm[i] = p / n_periods
            qm[i] = q / n_periods
    return lle, pm, qm
