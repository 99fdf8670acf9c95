"""Numba kernel of harmonic balance: the switching phases of a truncated Fourier iterate.

``surface_roots`` finds every sign change in ``[0, 2 pi)`` of the trigonometric polynomials

    s_i(theta) = c0_i + sum_{k=1}^{H} cc_{ik} cos(k theta) + cs_{ik} sin(k theta)

(``s_i = n_i . x(theta) - c_i`` of the current iterate; ``s > 0`` is the ``+1`` side of the
surface, ``s <= 0`` its ``-1`` side, the model's rule for a state on a surface).  It is rigorous
up to a stated tolerance: on a sub-interval ``[a, b]`` of length ``h`` the polynomial stays within
``B2 h^2 / 8`` of its chord, ``B2 = sum_k k^2 |(cc_k, cs_k)|`` bounding ``|s''|``, and a sign change
between the ends is a single root when ``|s'(a)| > B2 h`` (``s'`` cannot vanish).  Intervals that
neither test settles are bisected (from a grid of ``8 H + 16`` intervals, to depth 60).  A
sub-interval whose enclosure keeps ``s`` on one side up to ``tol = 1e-13 (|c0| + sum_k |(cc_k,
cs_k)| + |c_i|)`` has no crossing: a tangency within rounding is not a switch.  Roots are
polished by Newton's method safeguarded by bisection to ``1e-15``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: surface_roots status: every root stored / more roots than the output capacity
ROOTS_OK = 0
ROOTS_OVERFLOW = 1


@njit(cache=True)
def _trig_eval(c0, cc, cs, th):
    """``s(theta)`` and ``s'(theta)`` by the rotation recurrence of ``(cos k th, sin k th)``."""
    c1, s1 = math.cos(th), math.sin(th)
    ck, sk = 1.0, 0.0
    val, der = c0, 0.0
    for k in range(cc.shape[0]):
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        val += cc[k] * ck + cs[k] * sk
        der += (k + 1) * (cs[k] * ck - cc[k] * sk)
    return val, der


@njit(cache=True)
def _polish(c0, cc, cs, a, sa, b):
    """The root in ``[a, b]`` (``s(a) = sa`` and ``s(b)`` of opposite classes)."""
    lo, hi = a, b
    neg_lo = sa <= 0.0
    x = 0.5 * (lo + hi)
    for _ in range(200):
        v, dv = _trig_eval(c0, cc, cs, x)
        if (v <= 0.0) == neg_lo:
            lo = x
        else:
            hi = x
        if hi - lo <= 1e-15 * (1.0 + abs(x)):
            break
        xn = x - v / dv if dv != 0.0 else 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 1e-16 * (1.0 + abs(x)):
            x = xn
            break
        x = xn
    return x


@njit(cache=True)
def surface_roots(coefs, offsets, out_theta, out_dir, out_count):
    """Sign changes of every surface polynomial over ``[0, 2 pi)`` (see the module docstring).

    coefs (m, 2 H + 1): real layout ``(c0, cc_1, cs_1, ..., cc_H, cs_H)`` of ``s_i`` (the offset
    already subtracted); offsets (m,): ``|c_i|`` for the tolerance only.  Writes the sorted roots
    of surface i to ``out_theta[i, :out_count[i]]`` with ``out_dir[i, j] = +1`` where ``s_i``
    becomes positive, ``-1`` where it becomes non-positive.  Returns ``ROOTS_OK`` or
    ``ROOTS_OVERFLOW`` (more roots than ``out_theta.shape[1]``).
    """
    m = coefs.shape[0]
    H = (coefs.shape[1] - 1) // 2
    cap = out_theta.shape[1]
    n_grid = 8 * H + 16
    two_pi = 2.0 * math.pi
    h_min = 1e-12 * two_pi
    cc = np.empty(H)
    cs = np.empty(H)
    # explicit stack of intervals (a, sa, da, b, sb, db, depth)
    stack = np.empty((64 * 2, 7))
    for i in range(m):
        c0 = coefs[i, 0]
        amp = abs(c0)
        b2 = 0.0
        for k in range(H):
            cc[k] = coefs[i, 2 * k + 1]
            cs[k] = coefs[i, 2 * k + 2]
            r = math.sqrt(cc[k] * cc[k] + cs[k] * cs[k])
            amp += r
            b2 += (k + 1) * (k + 1) * r
        tol = 1e-13 * (amp + abs(offsets[i]))
        cnt = 0
        g = two_pi / n_grid
        a = 0.0
        sa, da = _trig_eval(c0, cc, cs, a)
        for j in range(n_grid):
            b = (j + 1) * g
            sb, db = _trig_eval(c0, cc, cs, b)
            top = 0
            stack[0, 0], stack[0, 1], stack[0, 2] = a, sa, da
            stack[0, 3], stack[0, 4], stack[0, 5], stack[0, 6] = b, sb, db, 0.0
            top = 1
            while top > 0:
                top -= 1
                ia, isa, ida = stack[top, 0], stack[top, 1], stack[top, 2]
                ib, isb, idb, dep = stack[top, 3], stack[top, 4], stack[top, 5], stack[top, 6]
                h = ib - ia
                pos_a, pos_b = isa > 0.0, isb > 0.0
                split = False
                if pos_a != pos_b:
                    if h <= h_min or dep >= 60.0 or (abs(ida) > b2 * h and ida * idb > 0.0):
                        if cnt >= cap:
                            out_count[i] = cnt
                            return ROOTS_OVERFLOW
                        out_theta[i, cnt] = _polish(c0, cc, cs, ia, isa, ib)
                        out_dir[i, cnt] = 1 if pos_b else -1
                        cnt += 1
                    else:
                        split = True
                else:
                    bend = b2 * h * h / 8.0
                    if pos_a:
                        settled = min(isa, isb) - bend > -tol
                    else:
                        settled = max(isa, isb) + bend <= tol
                    if not settled and h > h_min and dep < 60.0:
                        split = True
                if split:
                    mid = 0.5 * (ia + ib)
                    sm, dm = _trig_eval(c0, cc, cs, mid)
                    # right half first so that the left half is processed first (sorted roots)
                    stack[top, 0], stack[top, 1], stack[top, 2] = mid, sm, dm
                    stack[top, 3], stack[top, 4], stack[top, 5] = ib, isb, idb
                    stack[top, 6] = dep + 1.0
                    top += 1
                    stack[top, 0], stack[top, 1], stack[top, 2] = ia, isa, ida
                    stack[top, 3], stack[top, 4], stack[top, 5] = mid, sm, dm
                    stack[top, 6] = dep + 1.0
                    top += 1
            a, sa, da = b, sb, db
        out_count[i] = cnt
    return ROOTS_OK


@njit(cache=True)
def indicator_coefficients(starts, ends, regions, n_regions, mmax, out):
    """``out[r, m + mmax] = C_{r,m} = (1 / 2 pi) sum_{[a, b] of r} int_a^b e^{-i m theta}``
    for ``m = -mmax..mmax``: per interval ``e^{-i m (a + b) / 2} 2 sin(m (b - a) / 2) / m``
    (``b - a`` at ``m = 0``), by the rotation recurrence in ``m``."""
    out[:, :] = 0.0
    inv = 1.0 / (2.0 * math.pi)
    for q in range(starts.shape[0]):
        r = regions[q]
        half = 0.5 * (ends[q] - starts[q])
        mid = 0.5 * (ends[q] + starts[q])
        out[r, mmax] += 2.0 * half * inv
        rot = complex(math.cos(mid), -math.sin(mid))
        s1, c1 = math.sin(half), math.cos(half)
        e = complex(1.0, 0.0)
        sk, ck = 0.0, 1.0
        for m in range(1, mmax + 1):
            e = e * rot
            sk, ck = sk * c1 + ck * s1, ck * c1 - sk * s1
            v = e * (2.0 * sk / m * inv)
            out[r, mmax + m] += v
            out[r, mmax - m] += v.conjugate()


@njit(cache=True)
def assemble(C, Ahat, ghat, X, H, n, rows, mmax, F, M):
    """``M[j, k + H] = sum_{r,p} C_{r, j - k - p n} Ahat_{r,p}`` (d x d, ``j = 0..rows - 1``) and
    ``F_j = sum_k M[j, k] X_k + sum_{r,p} C_{r, j - p n} ghat_{r,p}`` (``geardyn.hb.residual``)."""
    R, P, d = Ahat.shape[0], Ahat.shape[1], Ahat.shape[2]
    K = (P - 1) // 2
    for j in range(rows):
        for a in range(d):
            F[j, a] = 0.0
        for kk in range(2 * H + 1):
            k = kk - H
            for a in range(d):
                for b in range(d):
                    M[j, kk, a, b] = 0.0
            for r in range(R):
                for pp in range(P):
                    c = C[r, j - k - (pp - K) * n + mmax]
                    if c.real == 0.0 and c.imag == 0.0:
                        continue
                    for a in range(d):
                        for b in range(d):
                            M[j, kk, a, b] += c * Ahat[r, pp, a, b]
            for a in range(d):
                acc = F[j, a]
                for b in range(d):
                    acc += M[j, kk, a, b] * X[kk, b]
                F[j, a] = acc
        for r in range(R):
            for pp in range(P):
                c = C[r, j - (pp - K) * n + mmax]
                for a in range(d):
                    F[j, a] += c * ghat[r, pp, a]


@njit(cache=True)
def real_jacobian(M, H, out):
    """``out = P M Q``: the derivative of the real coefficients ``(Re F_0, 2 Re F_j, -2 Im F_j)``
    with respect to the real unknowns ``(a_0, a_l, b_l)`` (``X_{+-l} = (a_l -+ i b_l) / 2``)."""
    d = M.shape[2]
    for j in range(H + 1):
        for a in range(d):
            for l in range(H + 1):
                for b in range(d):
                    if l == 0:
                        da = M[j, H, a, b]
                        db = complex(0.0, 0.0)
                    else:
                        mp, mm = M[j, H + l, a, b], M[j, H - l, a, b]
                        da = 0.5 * (mp + mm)
                        db = complex(0.0, -0.5) * (mp - mm)
                    if j == 0:
                        if l == 0:
                            out[a, b] = da.real
                        else:
                            out[a, (2 * l - 1) * d + b] = da.real
                            out[a, 2 * l * d + b] = db.real
                    else:
                        ra, rb = (2 * j - 1) * d + a, 2 * j * d + a
                        if l == 0:
                            out[ra, b] = 2.0 * da.real
                            out[rb, b] = -2.0 * da.imag
                        else:
                            out[ra, (2 * l - 1) * d + b] = 2.0 * da.real
                            out[ra, 2 * l * d + b] = 2.0 * db.real
                            out[rb, (2 * l - 1) * d + b] = -2.0 * da.imag
                            out[rb, 2 * l * d + b] = -2.0 * db.imag


@njit(cache=True)
def switch_intervals(th, dr, cnt, signs0, lookup, crossings, intervals):
    """Merge the per-surface roots (``surface_roots``) into the crossings sorted by phase,
    ``crossings[q] = (theta, surface, direction)``, and the intervals between them with the
    region of each, ``intervals[q] = (start, end, region)`` over ``[0, 2 pi]``; ``signs0`` (m,)
    is the sign vector at ``theta = 0`` (changed in place).  A surface with an odd root count
    (a root at ``theta = 0 = 2 pi`` seen at one end only) loses the root nearest to 0 mod
    2 pi.  Returns the number of crossings; region -1 marks an undeclared region."""
    m = th.shape[0]
    two_pi = 2.0 * math.pi
    total = 0
    for i in range(m):
        total += cnt[i]
    th_all = np.empty(total)
    who = np.empty(total, dtype=np.int64)
    dirs = np.empty(total, dtype=np.int64)
    q = 0
    for i in range(m):
        skip = -1
        if cnt[i] % 2 == 1:
            best = two_pi
            for j in range(cnt[i]):
                dist = min(th[i, j], two_pi - th[i, j])
                if dist < best:
                    best, skip = dist, j
        for j in range(cnt[i]):
            if j == skip:
                continue
            th_all[q], who[q], dirs[q] = th[i, j], i, dr[i, j]
            q += 1
    order = np.argsort(th_all[:q])
    start = 0.0
    for c in range(q):
        e = order[c]
        code = 0
        for i in range(m):
            if signs0[i] > 0:
                code += 1 << i
        intervals[c, 0], intervals[c, 1], intervals[c, 2] = start, th_all[e], lookup[code]
        crossings[c, 0], crossings[c, 1], crossings[c, 2] = th_all[e], who[e], dirs[e]
        signs0[who[e]] = dirs[e]
        start = th_all[e]
    code = 0
    for i in range(m):
        if signs0[i] > 0:
            code += 1 << i
    intervals[q, 0], intervals[q, 1], intervals[q, 2] = start, two_pi, lookup[code]
    return q
