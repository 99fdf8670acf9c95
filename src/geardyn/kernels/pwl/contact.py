"""Contact events off the step's polynomials: the release of a sticking or sliding phase (a root
of its exit function), the accumulation point of a chatter sequence, and the entry into and exit
from Filippov sliding (see ``flow`` for the semantics).
"""

import math

from numba import njit

from .. import STEP_KERNEL
from .layout import (
    ACC_NOISE,
    ACC_WINDOW,
    EPS,
    NOISE_KAPPA,
    P_COEF,
    P_HARM,
    P_HW,
    P_NORMALS,
    P_OFFSETS,
    P_RVEL,
    P_SIGNS,
    P_STICK_OF,
)
from .surfaces import axis_of, field_value, noise_band, on_surface


# -- release of a sticking phase ------------------------------------------------------------------
@njit(error_model="numpy", **STEP_KERNEL)
def release_function(P, k, r, w, tau0, t, xs, fs, f2):
    """The exit function of the constrained region ``r`` at ``theta = t``, positive where the
    state leaves the constraint: sticking on a stop, ``sigma a(tau)``, the free field's normal
    acceleration at the stuck state signed so that it is positive when it pulls away from the
    stop; sliding on ``n . x = c`` between the base region (side -1, field ``f-``) and the other
    (side +1, ``f+``), ``max(-n.f-, n.f+)`` at the sliding state (sliding needs ``n.f- > 0 >
    n.f+``).  ``xs`` receives the constrained state, ``fs`` / ``f2`` the fields there."""
    coef = P[P_COEF]
    stick_of = P[P_STICK_OF]
    i = stick_of[r, 0]
    nc = coef.shape[2]
    d = w.shape[0]
    for a in range(d):
        acc = 0.0
        for n in range(nc - 1, -1, -1):
            row = coef[k, r, n, a, d]
            for j in range(d):
                row += coef[k, r, n, a, j] * w[j]
            acc = acc * t + row
        xs[a] = acc
    tau = tau0 + t * P[P_HW][0]
    field_value(P[P_HARM], stick_of[r, 2], P[P_HW][1], tau, xs, fs)
    if stick_of[r, 1] == 2:
        field_value(P[P_HARM], stick_of[r, 3], P[P_HW][1], tau, xs, f2)
        normals = P[P_NORMALS]
        gm = 0.0
        gp = 0.0
        for a in range(d):
            gm += normals[i, a] * fs[a]
            gp += normals[i, a] * f2[a]
        return max(-gm, gp)
    sign = -1.0 if stick_of[r, 1] == 0 else 1.0
    return sign * fs[P[P_RVEL][i]]


@njit(error_model="numpy", **STEP_KERNEL)
def release_time(P, k, r, w, tau0, ta, tb, xs, fs, f2):
    """First time in (ta, tb] where the release function turns positive, or -1."""
    ga = release_function(P, k, r, w, tau0, ta, xs, fs, f2)
    n_sub = 8
    for j in range(1, n_sub + 1):
        t = ta + (tb - ta) * j / n_sub
        g = release_function(P, k, r, w, tau0, t, xs, fs, f2)
        if g > 0.0:
            if ga > 0.0:
                return ta
            # Illinois method on [t_prev, t]
            lo = ta + (tb - ta) * (j - 1) / n_sub
            hi = t
            flo = ga
            fhi = g
            side = 0
            for _ in range(100):
                tm = (lo * fhi - hi * flo) / (fhi - flo)
                if not (lo <= tm <= hi):
                    tm = 0.5 * (lo + hi)
                fm = release_function(P, k, r, w, tau0, tm, xs, fs, f2)
                if fm > 0.0:
                    hi = tm
                    fhi = fm
                    if side == 1:
                        flo *= 0.5
                    side = 1
                else:
                    lo = tm
                    flo = fm
                    if side == -1:
                        fhi *= 0.5
                    side = -1
                if hi - lo <= 1e-15:
                    break
            return hi
        ga = g
    return -1.0



# -- chatter and sliding --------------------------------------------------------------------------
@njit(error_model="numpy", **STEP_KERNEL)
def accumulation_time(harm, r, omega, tau, xs, p, jv, sg, u, e, fs):
    """Remaining time of a chatter sequence on the stop ``x[p] = c`` (normal velocity ``x[jv]``)
    after an impact at ``tau`` with post-impact speed ``u > 0`` away from it, restitution
    ``0 < e < 1``, in the free region ``r`` on the side ``sg``; ``xs`` is the stuck state (on the
    stop, zero normal velocity), ``fs`` scratch.

    In the oriented distance ``s = sg (x[p] - c) >= 0`` the flights obey
    ``s'' = a0 + a1 t + beta s'`` to first order: ``a0 < 0`` the normal acceleration at the stuck
    state (pressing), ``a1`` its rate along the constrained flow (``d/dtau`` of
    ``sg (A x + g)[jv]`` with ``x' = f_s``), ``beta = A[jv, jv]``.  A flight from speed ``u``
    lasts ``t = t0 (1 + beta t0 / 6 + a1 t0 / (3 |a|))`` and returns with speed
    ``u (1 + beta t0 / 3 - a1 t0 / (3 |a|))``, ``t0 = 2 u / |a|``, ``a = a0 + a1 (elapsed)``;
    the flights are summed until the next one is below rounding of the sum, and the rest of
    the geometric sequence ``t e / (1 - e)`` is added.  Under a constant field (the bouncing
    ball) this is the closed form ``2 u / (|a0| (1 - e))``; otherwise its error is
    ``O(T^3 (|beta| + |a1 / a0|)^2)`` for a remaining time ``T``.  Returns 0 when the field does
    not press into the stop."""
    field_value(harm, r, omega, tau, xs, fs)
    a0 = sg * fs[jv]
    if not a0 < 0.0:
        return 0.0
    fs[p] = 0.0
    fs[jv] = 0.0
    K = harm.shape[1]
    d = xs.shape[0]
    beta = 0.0
    a1 = 0.0
    for q in range(K):
        c = math.cos(q * omega * tau)
        s = math.sin(q * omega * tau)
        dc = -q * omega * s
        ds = q * omega * c
        beta += c * harm[r, q, 0, jv, jv] + s * harm[r, q, 1, jv, jv]
        acc = dc * harm[r, q, 0, jv, d] + ds * harm[r, q, 1, jv, d]
        for j in range(d):
            acc += (dc * harm[r, q, 0, jv, j] + ds * harm[r, q, 1, jv, j]) * xs[j]
            acc += (c * harm[r, q, 0, jv, j] + s * harm[r, q, 1, jv, j]) * fs[j]
        a1 += acc
    a1 *= sg
    total = 0.0
    for _ in range(1_000_000):
        a = a0 + a1 * total
        if not a < 0.0:
            break  # the field stops pressing: the sequence ends here
        t0 = 2.0 * u / -a
        t = t0 * (1.0 + beta * t0 / 6.0 + a1 * t0 / (-3.0 * a))
        total += t
        u *= e * (1.0 + beta * t0 / 3.0 - a1 * t0 / (-3.0 * a))
        if not u > 0.0:
            break
        if t * e <= EPS * total * (1.0 - e):
            total += t * e / (1.0 - e)
            break
    return total


@njit(error_model="numpy", **STEP_KERNEL)
def chatter_accumulates(P, i, r, tau, xp, jv, sg, vplus, acc, e, xs, fs):
    """The remaining time of the chatter sequence after an impact on surface i (post-impact
    state ``xp``, speed ``vplus`` away from the stop, normal acceleration ``acc < 0``), or -1
    while its flights are still resolved: it is accumulated once ``2 v+ / (|a| (1 - e))`` is
    below ``ACC_WINDOW`` of a grid step or the next flight rises less than ``ACC_NOISE`` noise
    bands (``accumulation_time`` from the stuck state ``xs``)."""
    normals = P[P_NORMALS]
    dt = 2.0 * vplus / (-acc * (1.0 - e))
    if dt <= ACC_WINDOW * P[P_HW][0] or vplus * vplus <= (
            -2.0 * acc * ACC_NOISE * noise_band(normals, P[P_OFFSETS], i, xp)):
        for a in range(xp.shape[0]):
            xs[a] = xp[a]
        xs[jv] = 0.0
        return accumulation_time(P[P_HARM], r, P[P_HW][1], tau, xs, axis_of(normals, i), jv, sg,
                                 vplus, e, fs)
    return -1.0


@njit(error_model="numpy", **STEP_KERNEL)
def points_back(P, i, r, rn, tau, xm, fm, fp):
    """At a crossing of surface i from region r into rn at ``xm``: whether rn's field points
    back into the surface beyond the rounding of the normal rates (``sigma n . f_rn <
    -NOISE_KAPPA eps sum_a |n_a| (|f_r,a| + |f_rn,a|)``), and ``n . f_rn`` (``fm``, ``fp``
    receive the two fields)."""
    normals = P[P_NORMALS]
    field_value(P[P_HARM], rn, P[P_HW][1], tau, xm, fp)
    field_value(P[P_HARM], r, P[P_HW][1], tau, xm, fm)
    qn = 0.0
    qs = 0.0
    for a in range(xm.shape[0]):
        qn += normals[i, a] * fp[a]
        qs += abs(normals[i, a]) * (abs(fp[a]) + abs(fm[a]))
    return P[P_SIGNS][rn, i] * qn < -NOISE_KAPPA * EPS * qs, qn


@njit(error_model="numpy", **STEP_KERNEL)
def sliding_exit(P, r, i, tau, xm, fm, fp):
    """Leave the sliding region r on surface i at ``xm`` (put on the surface): ``(region,
    rate)``, the side whose field points away (``n.f+ >= -n.f-``: the side +1) and its normal
    rate."""
    normals = P[P_NORMALS]
    stick_of = P[P_STICK_OF]
    on_surface(normals, P[P_OFFSETS], i, xm)
    field_value(P[P_HARM], stick_of[r, 2], P[P_HW][1], tau, xm, fm)
    field_value(P[P_HARM], stick_of[r, 3], P[P_HW][1], tau, xm, fp)
    gm = 0.0
    gp = 0.0
    for a in range(xm.shape[0]):
        gm += normals[i, a] * fm[a]
        gp += normals[i, a] * fp[a]
    if gp >= -gm:
        return stick_of[r, 3], gp
    return stick_of[r, 2], gm

