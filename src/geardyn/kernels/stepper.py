"""One grid step of the exact non-smooth flow, with crossings located on the Taylor polynomials.

The step loop itself lives in ``periodmap`` (scalars only, no array arguments per step); it
calls ``resolve_step`` for the few steps that need it.  A step from ``tau_k`` to
``tau_k + h`` that stays in its region costs one 2x2 affine map
(``endmap``).  A step whose end lies in another region, or in which the velocity changes sign
(a turning point: the only place where the trajectory can leave and re-enter a region inside the
step), or whose cubic Hermite interpolant hides two turning points, is resolved exactly:
turning points and crossings of ``y1 = +-b`` are found as roots of the region's polynomial
solution (safeguarded Newton, to rounding), and the remainder of the step is continued in the
new region.  Limitation: a pair of turning points inside one step whose velocity has the same
sign at both step ends is found only through the Hermite vertex test; it can be missed when the
velocity between them stays within the interpolation error (of order h^3 max|y1^(4)| / 72) of
zero, which bounds the missed excursion by that value times h (default grid: h <= 0.25).

Decisions at tangency: a turning point that lies beyond a surface of its region by at most
``tangency_tol`` (``TANGENCY_RTOL = 1e-12`` times the magnitudes involved), or a segment end
that lies that close beyond it on its way back, is a grazing, not a crossing; a segment that
starts on or just beyond the surface leaves at its start.  The side of such an extremum is
rounding noise (a double root), and deciding by it started a storm of zero-length crossings
(status "chattering").  Every decision further from the surface than the tolerance is the
exact sign, so all other results are bitwise unchanged.

Inside a step the state is represented by its region ``r`` and a *virtual initial state* ``w``:
``x(theta) = Phi_r(theta) w + c_r(theta)``.  Entering region ``r'`` at ``theta_c`` replaces
``w`` by ``w' = Phi_r'(theta_c)^-1 (x(theta_c) - c_r'(theta_c))``; the tangent map follows as
``dw'/dx0 = Phi_r'(theta_c)^-1 S Phi_r(theta_c) dw/dx0`` with the saltation matrix ``S``
(``saltation_matrix``), which is the identity for this model's continuous vector field.

Lean map mode (``periodmap.run_steps_lean``): ``chord_stays`` takes a step as its affine map
when a precomputed chord enclosure (``chord_bounds``) proves y1 stays in its region,
``lean_stays`` when the Hermite enclosure ``y1_step_range`` does, and ``lean_cross`` resolves
a step with a single crossing with the floating-point operations of ``resolve_step`` but
without its event loop; every other step goes to ``resolve_step``.  States, tangent maps and
impacts are bitwise those of the full map.
"""

import numpy as np
from numba import njit

from . import STEP_KERNEL
from .layout import (
    EV_ENTER_BACK,
    EV_ENTER_CONTACT,
    EV_LEAVE_BACK,
    EV_LEAVE_CONTACT,
    EV_TURNING,
    MAX_EVENTS_PER_STEP,
    REGION_BACK,
    REGION_CONTACT,
    REGION_FREE,
    ST_GMINUS,
    ST_GPLUS,
    ST_NLOG,
    ST_P,
    ST_Q,
    ST_YMAX,
    ST_YMIN,
)


@njit(**STEP_KERNEL)
def region_of(y1, b):
    """Region index of displacement ``y1`` (contact strictly beyond +-b)."""
    if y1 > b:
        return REGION_CONTACT
    if y1 < -b:
        return REGION_BACK
    return REGION_FREE


@njit(**STEP_KERNEL)
def saltation_matrix(y1, y2, r_from, r_to):
    """Saltation matrix ``S = I + (f+ - f-) n^T / (n^T f-)`` at a crossing of ``y1 = +-b``.

    The gear model's force ``f(y1)`` is continuous across the switching surfaces, so
    ``f+ = f-`` and ``S`` is the identity.  Models with discontinuous forces (preload, impacts
    with restitution) replace this function.  Returned as the four entries (s00, s01, s10, s11).
    """
    return 1.0, 0.0, 0.0, 1.0


@njit(**STEP_KERNEL)
def _row(coef, k, r, row, w1, w2, th):
    """Value and theta-derivative of component ``row`` of ``Phi_r(th) w + c_r(th)``."""
    nc = coef.shape[2]
    v = 0.0
    d = 0.0
    for n in range(nc - 1, -1, -1):
        a = coef[k, r, n, row, 0] * w1 + coef[k, r, n, row, 1] * w2 + coef[k, r, n, row, 2]
        d = d * th + v
        v = v * th + a
    return v, d


@njit(**STEP_KERNEL)
def _state(coef, k, r, w1, w2, th):
    """State ``(y1, y2)`` at ``th`` in region ``r`` from the virtual initial state ``w``."""
    nc = coef.shape[2]
    x1 = 0.0
    x2 = 0.0
    for n in range(nc - 1, -1, -1):
        x1 = x1 * th + (coef[k, r, n, 0, 0] * w1 + coef[k, r, n, 0, 1] * w2 + coef[k, r, n, 0, 2])
        x2 = x2 * th + (coef[k, r, n, 1, 0] * w1 + coef[k, r, n, 1, 1] * w2 + coef[k, r, n, 1, 2])
    return x1, x2


@njit(**STEP_KERNEL)
def _endpoint(endmap, k, r, w1, w2):
    """State at the step end (theta = 1) in region ``r`` from the virtual state ``w``."""
    return (endmap[k, r, 0, 0] * w1 + endmap[k, r, 0, 1] * w2 + endmap[k, r, 0, 2],
            endmap[k, r, 1, 0] * w1 + endmap[k, r, 1, 1] * w2 + endmap[k, r, 1, 2])


@njit(**STEP_KERNEL)
def _affine(coef, k, r, th):
    """Entries of ``Phi_r(th)`` and ``c_r(th)``: (p00, p01, p10, p11, c0, c1)."""
    nc = coef.shape[2]
    p00 = 0.0
    p01 = 0.0
    p10 = 0.0
    p11 = 0.0
    c0 = 0.0
    c1 = 0.0
    for n in range(nc - 1, -1, -1):
        p00 = p00 * th + coef[k, r, n, 0, 0]
        p01 = p01 * th + coef[k, r, n, 0, 1]
        p10 = p10 * th + coef[k, r, n, 1, 0]
        p11 = p11 * th + coef[k, r, n, 1, 1]
        c0 = c0 * th + coef[k, r, n, 0, 2]
        c1 = c1 * th + coef[k, r, n, 1, 2]
    return p00, p01, p10, p11, c0, c1


@njit(**STEP_KERNEL)
def _root(coef, k, r, row, w1, w2, target, ta, tb, fa, fb):
    """Root of ``component(row) - target`` in [ta, tb], given the bracketing values ``fa``,
    ``fb`` of opposite sign: Newton from the secant estimate, safeguarded by bisection."""
    if fa == 0.0:
        return ta
    if fb == 0.0:
        return tb
    lo = ta
    hi = tb
    flo = fa
    t = ta + (tb - ta) * fa / (fa - fb)
    for _ in range(60):
        f, d = _row(coef, k, r, row, w1, w2, t)
        f -= target
        if f == 0.0:
            return t
        if (f < 0.0) == (flo < 0.0):
            lo = t
            flo = f
        else:
            hi = t
        tn = t - f / d if d != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= 1e-15 or hi - lo <= 1e-15:
            return tn
        t = tn
    return t


@njit(**STEP_KERNEL)
def hermite_vertex(ya, da, yb, db, dt):
    """Fraction in (0, 1) of the interval where the cubic Hermite interpolant (values ``ya``,
    ``yb``, derivatives ``da``, ``db`` per unit time, interval length ``dt``) has its derivative
    extremum, when that extremum has the opposite sign of ``da`` although ``db`` has the sign of
    ``da`` (two hidden turning points); -1 otherwise."""
    m0 = dt * da
    m1 = dt * db
    qa = 6.0 * ya + 3.0 * m0 - 6.0 * yb + 3.0 * m1
    qb = -6.0 * ya - 4.0 * m0 + 6.0 * yb - 2.0 * m1
    if qa == 0.0:
        return -1.0
    tv = -qb / (2.0 * qa)
    if tv <= 0.0 or tv >= 1.0:
        return -1.0
    dv = m0 - qb * qb / (4.0 * qa)
    if (dv < 0.0) != (m0 < 0.0):
        return tv
    return -1.0


@njit(**STEP_KERNEL)
def hermite_hides_turning(y1a, y2a, y1b, y2b, dt):
    """True if the cubic Hermite interpolant of y1 on an interval of length ``dt`` (in tau) has
    two interior extrema although the velocity has the same sign at both ends."""
    return hermite_vertex(y1a, y2a, y1b, y2b, dt) > 0.0


#: absolute margin added to the enclosure of ``y1_step_range`` (rounding of the end map, of the
#: Hermite extremum, and the Taylor tail of the tables, below 1e-16)
RANGE_MARGIN = 1e-9


@njit(**STEP_KERNEL)
def y1_step_range(coef, k, r, w1, w2, e1, e2, h):
    """Rigorous enclosure ``(lo, hi)`` of ``y1(theta)``, theta in [0, 1], on grid step ``k`` in
    region ``r`` from the state ``(w1, w2)`` whose step-end state is ``(e1, e2)``.

    In the step's unit time theta (tau = tau_k + theta h), ``y1(theta) = sum_n a_n theta^n`` with
    ``a_n = coef[k, r, n, 0] . (w1, w2, 1)``.  The cubic Hermite interpolant ``H`` of the end
    values ``w1, e1`` and end slopes ``h w2, h e2`` satisfies
    ``|y1 - H| <= M4 theta^2 (1 - theta)^2 / 24 <= M4 / 384`` on [0, 1], with ``M4`` the
    maximum of the fourth theta-derivative of y1 on [0, 1], and
    ``M4 <= sum_{n >= 4} n (n - 1) (n - 2) (n - 3) |a_n|``.  So ``[min H - E, max H + E]``,
    ``E`` = that bound + ``RANGE_MARGIN``, contains every value of y1 on the step; the extrema
    of ``H`` lie at the ends or at the real roots of ``H'`` inside (0, 1).
    """
    nc = coef.shape[2]
    m4 = 0.0
    for n in range(4, nc):
        a = coef[k, r, n, 0, 0] * w1 + coef[k, r, n, 0, 1] * w2 + coef[k, r, n, 0, 2]
        m4 += (n * (n - 1) * (n - 2) * (n - 3)) * abs(a)
    err = m4 / 384.0 + RANGE_MARGIN
    # H(t) = w1 + m0 t + c2 t^2 + c3 t^3,  H'(t) = m0 + qb t + qa t^2
    m0 = h * w2
    m1 = h * e2
    c2 = -3.0 * w1 - 2.0 * m0 + 3.0 * e1 - m1
    c3 = 2.0 * w1 + m0 - 2.0 * e1 + m1
    lo = min(w1, e1)
    hi = max(w1, e1)
    qa = 3.0 * c3
    qb = 2.0 * c2
    t0 = -1.0
    t1 = -1.0
    if qa == 0.0:
        if qb != 0.0:
            t0 = -m0 / qb
    else:
        disc = qb * qb - 4.0 * qa * m0
        if disc >= 0.0:
            # the two roots without cancellation: q = -(qb + sign(qb) sqrt(disc)) / 2
            sq = disc ** 0.5
            q = -0.5 * (qb + sq) if qb >= 0.0 else -0.5 * (qb - sq)
            t0 = q / qa
            if q != 0.0:
                t1 = m0 / q
    if 0.0 < t0 < 1.0:
        v = w1 + t0 * (m0 + t0 * (c2 + t0 * c3))
        lo = min(lo, v)
        hi = max(hi, v)
    if 0.0 < t1 < 1.0:
        v = w1 + t1 * (m0 + t1 * (c2 + t1 * c3))
        lo = min(lo, v)
        hi = max(hi, v)
    return lo - err, hi + err


@njit(**STEP_KERNEL)
def lean_stays(coef, k, r, w1, w2, e1, e2, h, b):
    """Lean-mode test for a step the fast path refused (a velocity sign change or hidden
    turning points) although it may stay in region ``r``: True when ``y1_step_range`` proves
    that y1 reaches no surface of ``r`` on the whole step.  The step is then the one affine map
    (its exact resolution would only locate turning points, which leave the virtual state
    unchanged, and end on the same ``endmap`` evaluation), so the state is unchanged too."""
    if region_of(e1, b) != r:
        return False
    lo, hi = y1_step_range(coef, k, r, w1, w2, e1, e2, h)
    if r == REGION_CONTACT:
        return lo > b
    if r == REGION_BACK:
        return hi < -b
    return lo >= -b and hi <= b


@njit(cache=True)
def chord_bounds(coef):
    """Per grid step and region, the coefficients of a rigorous bound on the distance of y1
    from its chord: ``bounds[k, r] = (A1, A2, A3)`` with
    ``|y1(theta) - ((1 - theta) y1(0) + theta y1(1))| <= A1 |w1| + A2 |w2| + A3`` for theta in
    [0, 1] on step ``k`` in region ``r`` from the state ``(w1, w2)`` (lean map mode).

    With ``y1(theta) = sum_n a_n theta^n`` and ``a_n = coef[k, r, n, 0] . (w1, w2, 1)``, the
    distance from the chord is ``sum_{n >= 2} a_n (theta^n - theta)`` and
    ``max_[0, 1] (theta - theta^n) = (n - 1) n^(-n / (n - 1))``; ``A3`` includes
    ``RANGE_MARGIN`` (rounding of the end map, Taylor tail).  Computed once per table."""
    ns = coef.shape[0]
    nr = coef.shape[1]
    nc = coef.shape[2]
    out = np.zeros((ns, nr, 3))
    for k in range(ns):
        for r in range(nr):
            for n in range(2, nc):
                g = (n - 1.0) * float(n) ** (-n / (n - 1.0))
                for j in range(3):
                    out[k, r, j] += g * abs(coef[k, r, n, 0, j])
            for j in range(3):
                out[k, r, j] *= 1.0 + 1e-12
            out[k, r, 2] += RANGE_MARGIN
    return out


@njit(**STEP_KERNEL)
def chord_stays(bounds, k, r, x1, x2, n1, n2, b):
    """Lean-mode test of a step from ``(x1, x2)`` to ``(n1, n2)`` (both in region ``r``'s
    solution): True when the chord enclosure of ``chord_bounds`` proves that y1 stays inside
    region ``r`` on the whole step.  The step is then the one affine map, as in the full map
    (whose exact resolution of such a step only locates turning points and ends on the same
    ``endmap`` evaluation), without the fast path's turning-point tests."""
    dev = bounds[k, r, 0] * abs(x1) + bounds[k, r, 1] * abs(x2) + bounds[k, r, 2]
    if r == REGION_FREE:
        return min(x1, n1) - dev >= -b and max(x1, n1) + dev <= b
    if r == REGION_CONTACT:
        return min(x1, n1) - dev > b
    return max(x1, n1) + dev < -b


#: relative tolerance of the decisions at tangency: a turning point, or a segment end moving
#: back into its region, that lies beyond a surface ``y1 = bnd`` of its region by at most
#: ``tangency_tol`` is a grazing contact, not a crossing (see ``tangency_tol``)
TANGENCY_RTOL = 1e-12


@njit(**STEP_KERNEL)
def tangency_tol(bnd, y1a, y1b):
    """Scale-aware tolerance ``TANGENCY_RTOL * (|bnd| + |y1a| + |y1b|)`` of a decision at
    tangency between values ``y1a``, ``y1b`` and the surface ``y1 = bnd``.

    A trajectory that reaches beyond the surface by ``delta`` at a turning point has the
    crossing velocity ``sqrt(2 |y1''| delta)`` at both of its crossings; for ``delta`` at the
    level of the rounding of the polynomial values (a few ulps of ``|y1|``) the side of the
    computed extremum is a sign of rounding noise, and deciding by it starts a storm of
    zero-length crossings (each new region's solution, started exactly on the surface with a
    velocity of rounding size, finds its own extremum on the other side).  An excursion of at
    most this tolerance is not a crossing: the region's solution goes on through it (the force
    is continuous, so the state error is ``O(delta^(3/2))``, far below rounding), and it is not
    counted as an impact.  Every decision further than this from the surface is made by the
    exact sign, as before.
    """
    return TANGENCY_RTOL * (abs(bnd) + abs(y1a) + abs(y1b))


@njit(**STEP_KERNEL)
def _surface_of(r, rp, b):
    """The surface ``y1 = bnd`` between region ``r`` and a region ``rp`` it moves to."""
    if r == REGION_CONTACT or (r == REGION_FREE and rp == REGION_CONTACT):
        return b
    return -b


@njit(**STEP_KERNEL)
def _inward(r, bnd, v):
    """True when velocity ``v`` does not point out of region ``r`` through ``y1 = bnd``."""
    if r == REGION_FREE:
        return v <= 0.0 if bnd > 0.0 else v >= 0.0
    if r == REGION_CONTACT:
        return v >= 0.0
    return v <= 0.0


@njit(**STEP_KERNEL)
def lean_cross(coef, endmap, k, h, b, r, w1, w2, y1e, y2e, want_stm, j00, j01, j10, j11):
    """Lean-mode resolution of a step with exactly one crossing and no turning point, from
    ``(w1, w2)`` in region ``r`` whose step end in ``r`` is ``(y1e, y2e)``.

    Performs exactly the floating-point operations of ``resolve_step`` on such a step (the
    same root, the same new virtual state, the same tangent map), without its event loop,
    statistics arrays and log: the result is bitwise that of ``resolve_step``.  Returns
    ``(ok, r_new, y1, y2, j00, j01, j10, j11)``; ``ok`` is False (nothing computed that the
    caller uses) when the step is not of that kind -- a velocity sign change or a hidden pair
    of turning points before or after the crossing, or a step end outside the new region --
    and the caller then resolves it with ``resolve_step``.
    """
    bad = (False, -1, 0.0, 0.0, j00, j01, j10, j11)
    # -- the first pass of resolve_step's event loop (tc = 0, tend = 1)
    if (w2 > 0.0 and y2e < 0.0) or (w2 < 0.0 and y2e > 0.0):
        return bad
    if w2 != 0.0 and hermite_vertex(w1, w2, y1e, y2e, (1.0 - 0.0) * h) > 0.0:
        return bad
    rp = region_of(y1e, b)
    if rp == r:
        return bad
    bnd = _surface_of(r, rp, b)
    if w1 != bnd and y1e != bnd and (w1 - bnd < 0.0) == (y1e - bnd < 0.0):
        return bad   # a start beyond the surface (after a grazing): resolve_step decides
    t_c = _root(coef, k, r, 0, w1, w2, bnd, 0.0, 1.0, w1 - bnd, y1e - bnd)
    y2x = _row(coef, k, r, 1, w1, w2, t_c)[0]
    if b == 0.0:
        r_new = rp
    elif r == REGION_FREE:
        r_new = REGION_CONTACT if bnd > 0.0 else REGION_BACK
    else:
        r_new = REGION_FREE
    q00, q01, q10, q11, d0, d1 = _affine(coef, k, r_new, t_c)
    det = q00 * q11 - q01 * q10
    u0 = bnd - d0
    u1 = y2x - d1
    nw1 = (q11 * u0 - q01 * u1) / det
    nw2 = (-q10 * u0 + q00 * u1) / det
    z1, z2 = _endpoint(endmap, k, r_new, nw1, nw2)
    # -- the second pass (from the crossing to the step end in r_new) must end the step
    if (y2x > 0.0 and z2 < 0.0) or (y2x < 0.0 and z2 > 0.0):
        return bad
    if y2x != 0.0 and hermite_vertex(bnd, y2x, z1, z2, (1.0 - t_c) * h) > 0.0:
        return bad
    if region_of(z1, b) != r_new:
        return bad
    if want_stm:
        p00, p01, p10, p11, _c0, _c1 = _affine(coef, k, r, t_c)
        s00, s01, s10, s11 = saltation_matrix(bnd, y2x, r, r_new)
        a00 = p00 * j00 + p01 * j10
        a01 = p00 * j01 + p01 * j11
        a10 = p10 * j00 + p11 * j10
        a11 = p10 * j01 + p11 * j11
        b00 = s00 * a00 + s01 * a10
        b01 = s00 * a01 + s01 * a11
        b10 = s10 * a00 + s11 * a10
        b11 = s10 * a01 + s11 * a11
        g00 = (q11 * b00 - q01 * b10) / det
        g01 = (q11 * b01 - q01 * b11) / det
        g10 = (-q10 * b00 + q00 * b10) / det
        g11 = (-q10 * b01 + q00 * b11) / det
        e00 = endmap[k, r_new, 0, 0]
        e01 = endmap[k, r_new, 0, 1]
        e10 = endmap[k, r_new, 1, 0]
        e11 = endmap[k, r_new, 1, 1]
        j00 = e00 * g00 + e01 * g10
        j01 = e00 * g01 + e01 * g11
        j10 = e10 * g00 + e11 * g10
        j11 = e10 * g01 + e11 * g11
    return True, r_new, z1, z2, j00, j01, j10, j11


@njit(**STEP_KERNEL)
def _log_event(st, log, tau, y1, y2, kind):
    n = int(st[ST_NLOG])
    if n < log.shape[0]:
        log[n, 0] = tau
        log[n, 1] = y1
        log[n, 2] = y2
        log[n, 3] = kind
    st[ST_NLOG] = n + 1


@njit(**STEP_KERNEL)
def _turning_point(st, log, tau, y1, b):
    if y1 < st[ST_YMIN]:
        st[ST_YMIN] = y1
    if y1 > st[ST_YMAX]:
        st[ST_YMAX] = y1
    if abs(y1 - b) < abs(st[ST_GPLUS]):
        st[ST_GPLUS] = y1 - b
    if abs(y1 + b) < abs(st[ST_GMINUS]):
        st[ST_GMINUS] = y1 + b
    _log_event(st, log, tau, y1, 0.0, EV_TURNING)


@njit(**STEP_KERNEL)
def stays_in_region(x1, x2, n1, n2, r, b, h):
    """Fast-path test: the step from (x1, x2) to (n1, n2), both computed in region ``r``, ends
    in ``r``, keeps the sign of the velocity and hides no pair of turning points."""
    return (
        region_of(n1, b) == r
        and (x2 > 0.0) == (n2 > 0.0)
        and not hermite_hides_turning(x1, x2, n1, n2, h)
    )


@njit(**STEP_KERNEL)
def resolve_step(coef, endmap, k, h, b, x, r, jac, want_stm, st, log, tau0):
    """Advance ``x`` (array of 2, in place) exactly over grid step ``k`` from region ``r``,
    through its turning points and crossings (see the module docstring).

    ``jac`` (2x2, in place) is left-multiplied by the step's state-transition matrix when
    ``want_stm``; ``st`` and ``log`` accumulate statistics and events; ``tau0`` is the absolute
    time of the step start (for the log).  Returns the region at the step end, or -1 if the step
    needed more than ``MAX_EVENTS_PER_STEP`` events (chattering).

    Works on the segment [tc, tend] of the current region's solution; the state at theta = 1
    from the virtual state ``w`` is the exact affine ``endmap`` (no polynomial evaluation);
    polynomials are evaluated only inside root finding.
    """
    w1 = x[0]
    w2 = x[1]
    # tangent map of the virtual state w with respect to the period's initial state
    j00 = jac[0, 0]
    j01 = jac[0, 1]
    j10 = jac[1, 0]
    j11 = jac[1, 1]
    tc = 0.0
    y1c = w1
    y2c = w2
    y1e, y2e = _endpoint(endmap, k, r, w1, w2)
    tend = 1.0
    split_checked = False
    nev = 0
    while True:
        nev += 1
        if nev > MAX_EVENTS_PER_STEP:
            return -1
        # -- a velocity turning point inside (tc, tend)?
        t_tp = -1.0
        if (y2c > 0.0 and y2e < 0.0) or (y2c < 0.0 and y2e > 0.0):
            t_tp = _root(coef, k, r, 1, w1, w2, 0.0, tc, tend, y2c, y2e)
        elif not split_checked and y2c != 0.0:
            tv = hermite_vertex(y1c, y2c, y1e, y2e, (tend - tc) * h)
            if tv > 0.0:
                # two turning points may hide inside: split at the Hermite velocity extremum
                split_checked = True
                tmid = tc + (tend - tc) * tv
                ymid, vmid = _state(coef, k, r, w1, w2, tmid)
                if (vmid < 0.0) != (y2c < 0.0):
                    tend = tmid
                    y1e = ymid
                    y2e = vmid
                    continue
        if t_tp >= 0.0:
            y1p = _row(coef, k, r, 0, w1, w2, t_tp)[0]
            rp = region_of(y1p, b)
            if rp != r and abs(y1p - _surface_of(r, rp, b)) <= tangency_tol(
                    _surface_of(r, rp, b), y1c, y1p):
                rp = r   # a grazing extremum within the tangency tolerance: no crossing
            if rp == r:
                _turning_point(st, log, tau0 + t_tp * h, y1p, b)
                tc = t_tp
                y1c = y1p
                y2c = 0.0
                continue
            t_hi = t_tp
        else:
            rp = region_of(y1e, b)
            if rp != r and _inward(r, _surface_of(r, rp, b), y2e) and abs(
                    y1e - _surface_of(r, rp, b)) <= tangency_tol(_surface_of(r, rp, b), y1c,
                                                                 y1e):
                rp = r   # just past a grazing extremum, on the way back: still in r
            if rp == r:
                if tend < 1.0:  # end of a split: go on to the step end
                    tc = tend
                    y1c = y1e
                    y2c = y2e
                    y1e, y2e = _endpoint(endmap, k, r, w1, w2)
                    tend = 1.0
                    continue
                break
            t_hi = tend
            y1p = y1e
        # -- crossing of the boundary between r and rp inside (tc, t_hi)
        bnd = _surface_of(r, rp, b)
        fa = y1c - bnd
        fb = y1p - bnd
        if fa == 0.0 or (fb != 0.0 and (fa < 0.0) == (fb < 0.0)):
            # the segment starts on the surface, or beyond it within the tangency tolerance
            # (after a grazing extremum): it leaves r at its start
            t_c = tc
        else:
            t_c = _root(coef, k, r, 0, w1, w2, bnd, tc, t_hi, fa, fb)
        y2x = _row(coef, k, r, 1, w1, w2, t_c)[0]
        if b == 0.0:
            # no backlash: the free region is the line y1 = 0 and f(y) = y on both sides, so
            # the new region is the one the trajectory reaches (rp, at the turning point or
            # the end of the segment); the sign of y2x cannot decide it, as it is 0 for a
            # start at rest on y1 = 0
            r_new = rp
        elif r == REGION_FREE:
            r_new = REGION_CONTACT if bnd > 0.0 else REGION_BACK
        else:
            r_new = REGION_FREE
        if r_new == REGION_CONTACT:
            st[ST_P] += 1.0
            kind = EV_ENTER_CONTACT
        elif r_new == REGION_BACK:
            st[ST_Q] += 1.0
            kind = EV_ENTER_BACK
        elif r == REGION_CONTACT:
            kind = EV_LEAVE_CONTACT
        else:
            kind = EV_LEAVE_BACK
        _log_event(st, log, tau0 + t_c * h, bnd, y2x, kind)
        # new virtual state in r_new:  Phi'(t_c) w' + c'(t_c) = (bnd, y2x)
        q00, q01, q10, q11, d0, d1 = _affine(coef, k, r_new, t_c)
        det = q00 * q11 - q01 * q10
        u0 = bnd - d0
        u1 = y2x - d1
        nw1 = (q11 * u0 - q01 * u1) / det
        nw2 = (-q10 * u0 + q00 * u1) / det
        if want_stm:
            p00, p01, p10, p11, _c0, _c1 = _affine(coef, k, r, t_c)
            s00, s01, s10, s11 = saltation_matrix(bnd, y2x, r, r_new)
            # A = S Phi_r(t_c) jw
            a00 = p00 * j00 + p01 * j10
            a01 = p00 * j01 + p01 * j11
            a10 = p10 * j00 + p11 * j10
            a11 = p10 * j01 + p11 * j11
            b00 = s00 * a00 + s01 * a10
            b01 = s00 * a01 + s01 * a11
            b10 = s10 * a00 + s11 * a10
            b11 = s10 * a01 + s11 * a11
            # jw' = Phi_r'(t_c)^-1 A
            j00 = (q11 * b00 - q01 * b10) / det
            j01 = (q11 * b01 - q01 * b11) / det
            j10 = (-q10 * b00 + q00 * b10) / det
            j11 = (-q10 * b01 + q00 * b11) / det
        w1 = nw1
        w2 = nw2
        r = r_new
        tc = t_c
        y1c = bnd
        y2c = y2x
        y1e, y2e = _endpoint(endmap, k, r, w1, w2)
        tend = 1.0
        split_checked = False
    # end of the step: x = Phi_r(1) w + c_r(1), jac = Phi_r(1) jw
    x[0] = y1e
    x[1] = y2e
    if y1e < st[ST_YMIN]:
        st[ST_YMIN] = y1e
    if y1e > st[ST_YMAX]:
        st[ST_YMAX] = y1e
    if want_stm:
        e00 = endmap[k, r, 0, 0]
        e01 = endmap[k, r, 0, 1]
        e10 = endmap[k, r, 1, 0]
        e11 = endmap[k, r, 1, 1]
        jac[0, 0] = e00 * j00 + e01 * j10
        jac[0, 1] = e00 * j01 + e01 * j11
        jac[1, 0] = e10 * j00 + e11 * j10
        jac[1, 1] = e10 * j01 + e11 * j11
    return r
